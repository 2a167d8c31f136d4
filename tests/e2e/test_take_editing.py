"""Managing takes in the browser: a researcher searches the list (the URL is the state), sets
the intensity of two selected takes at once, edits one take's performer, deletes one after a
confirm (its row and its files go), re-uploads a file the list already holds only when asked
to; a viewer sees none of the edit or delete controls."""

from __future__ import annotations

import pytest

from motionlab import io as mio
from motionlab import synthetic
from motions import services, storage
from motions.models import Take
from tests.e2e.test_expert_flow import login

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def make(name: str, content: str, seed: int, **meta) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase("walk" if content == "run" else content, seconds=0.6, seed=seed),
        meta=services.TakeMeta(name=name, content=content, **meta),
        source=Take.Source.SYNTHETIC,
    )


def row(page, take: Take):
    return page.locator(f'tr[data-take="{take.pk}"]')


def cell(page, take: Take, column: int) -> str:
    """The text of a row's cell; columns: 0 select, 1 name, 2 performer, 3 content, 4 style,
    5 intensity."""
    return row(page, take).locator("td").nth(column).inner_text().strip()


def test_a_researcher_searches_bulk_sets_intensity_edits_and_deletes_takes(
    browser, live_server, django_user_model
):
    one = make("walk one", "walk", 1)
    two = make("walk two", "walk", 2, performer="Ann")
    run = make("run three", "run", 3, style="proud")
    _, page, errors = login(browser, live_server, django_user_model, "e2e-editor", "researcher")

    # The URL is the state: the box is filled and the list filtered.
    page.goto(f"{live_server.url}/takes/?search=walk")
    row(page, one).wait_for()
    assert page.input_value("#take-search") == "walk"
    assert row(page, run).count() == 0 and row(page, two).count() == 1
    # Suggestions come from the whole database through the facets, not from loaded rows.
    page.wait_for_function(
        "() => [...document.querySelectorAll('#options-performer option')]"
        ".some((o) => o.value === 'Ann')"
    )

    # Typing filters after a pause and replaces the history entry rather than adding one.
    depth = page.evaluate("history.length")
    page.fill("#take-search", "run")
    row(page, run).wait_for()
    page.wait_for_function("() => location.search === '?search=run'")
    assert row(page, one).count() == 0
    assert page.evaluate("history.length") == depth
    page.fill("#take-search", "walk")
    row(page, two).wait_for()
    page.wait_for_function("() => location.search === '?search=walk'")

    # Two selected takes to high intensity at once.
    row(page, one).locator("td.col-select input").check()
    row(page, two).locator("td.col-select input").check()
    page.click("#edit-selected")
    page.wait_for_selector("#edit-dialog[open]")
    assert page.is_hidden("#edit-name-field")  # a name is set one take at a time
    page.select_option('#edit-form select[name="intensity"]', "high")
    page.click("#edit-save")
    page.wait_for_selector("#edit-dialog:not([open])", state="attached")
    page.wait_for_function(
        f"() => document.querySelector('tr[data-take=\"{two.pk}\"]')"
        "?.children[5]?.textContent === 'high'"
    )
    assert cell(page, one, 5) == "high"
    assert "intensity to high on the 2 selected takes" in page.inner_text("#takes-notice")
    assert {t.intensity for t in Take.objects.filter(pk__in=[one.pk, two.pk])} == {"high"}
    assert Take.objects.get(pk=run.pk).intensity == "neutral"  # not selected

    # One take's performer, from its row.
    row(page, one).locator("button.action-edit").click()
    page.wait_for_selector("#edit-dialog[open]")
    assert page.input_value('#edit-form input[name="name"]') == "walk one"
    page.fill('#edit-form input[name="performer"]', "Bob")
    page.click("#edit-save")
    page.wait_for_function(
        f"() => document.querySelector('tr[data-take=\"{one.pk}\"]')"
        "?.children[2]?.textContent === 'Bob'"
    )
    one.refresh_from_db()
    assert one.performer.name == "Bob" and one.name == "walk one"

    # Delete one take after a confirm that names it: the row and the files go.
    folder = storage.media_path(two.data_path)
    assert folder.is_dir() and any(folder.iterdir())
    row(page, two).locator("button.action-delete").click()
    page.wait_for_selector("#delete-dialog[open]")
    assert "“walk two”" in page.inner_text("#delete-prompt")
    page.click("#delete-cancel")  # cancelling deletes nothing
    assert Take.objects.filter(pk=two.pk).exists()
    row(page, two).locator("button.action-delete").click()
    page.click("#delete-confirm")
    row(page, two).wait_for(state="detached")
    assert not Take.objects.filter(pk=two.pk).exists()
    page.wait_for_function(
        "() => document.querySelector('#takes-notice').textContent.includes('Deleted')"
    )
    assert not folder.exists()
    assert errors == []


def test_uploading_a_file_twice_shows_the_take_it_matches_and_uploads_anyway_when_asked(
    browser, live_server, django_user_model, tmp_path
):
    _, page, errors = login(browser, live_server, django_user_model, "e2e-dup", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    good = tmp_path / "walk.bvh"
    good.write_text(mio.write_bvh(synthetic.phrase("walk", seconds=1.0)))
    page.set_input_files("#up-file", str(good))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-open")
    first = Take.objects.get()
    page.set_input_files("#up-file", str(good))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-anyway")
    assert f"take {first.pk}" in page.inner_text("#upload-error")
    assert page.get_attribute("#upload-duplicate-link", "href") == f"/viewer/?takes={first.pk}"
    assert Take.objects.count() == 1
    page.click("#upload-anyway")
    page.wait_for_selector("#upload-open")
    assert Take.objects.count() == 2
    assert errors == []


@pytest.mark.parametrize("role", ["viewer", "laban_expert"])
def test_viewers_and_experts_see_no_edit_or_delete_controls(
    role, browser, live_server, django_user_model
):
    take = make("walk one", "walk", 1)
    _, page, errors = login(browser, live_server, django_user_model, f"e2e-{role}-3", role)
    page.goto(f"{live_server.url}/takes/")
    row(page, take).locator("a.export-link").first.wait_for()
    row(page, take).locator("td.col-select input").check()
    for selector in (
        "button.action-edit", "button.action-delete", "#edit-selected", "#delete-selected",
        "#edit-dialog", "#delete-dialog",
    ):  # fmt: skip
        assert page.locator(selector).count() == 0, selector
    assert errors == []
