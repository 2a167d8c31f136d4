"""Issue 19's acceptance: a whole study in the browser, as the people in it would run it.

A researcher uploads two takes, sets their intensity in the takes list, makes a panel for two
Laban experts; each expert finds it under My work and annotates both takes with the keyboard;
the researcher closes the panel and reads the agreement; makes a survey; both experts answer
it from My work (some answers "cannot tell") until it says finished; the researcher reads the
analysis with its ties and intervals. The test itself makes no API call: every step is a
click or a key in a page. The one thing it does in place of a process is the worker's part
(the survey's generation job runs here, as the other browser tests run their jobs).
"""

from __future__ import annotations

import pytest

from laban.models import EffortAnnotation, Panel
from learning.models import Job
from motionlab import io as mio
from motionlab import synthetic
from motions.models import Take
from surveys.models import Campaign, Response

from .test_expert_flow import login

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def upload(page, path, name: str) -> None:
    page.set_input_files("#up-file", str(path))
    page.fill('#upload-form input[name="name"]', name)
    page.fill('#upload-form input[name="content"]', "punch")
    page.click("#upload-submit")
    page.wait_for_function(
        f"() => document.querySelector('#upload-result')?.textContent.includes({name!r})",
        timeout=30_000,
    )


def set_intensity(page, take: Take, value: str) -> None:
    """Select only this take in the list and set its intensity through "Edit selected"."""
    if page.is_visible("#clear-selection"):
        page.click("#clear-selection")
    page.locator(f'tr[data-take="{take.pk}"] td.col-select input').check()
    page.click("#edit-selected")
    page.wait_for_selector("#edit-dialog[open]")
    page.select_option('#edit-form select[name="intensity"]', value)
    page.click("#edit-save")
    page.wait_for_function(
        f"() => document.querySelector('tr[data-take=\"{take.pk}\"]')"
        f"?.children[5]?.textContent === {value!r}"
    )


def annotate_with_keys(page, weight_steps: int) -> None:
    """Mark a span while the take plays and give it a Weight, all from the keyboard."""
    page.wait_for_function(
        "() => window.__annotate && window.__annotate.ready === true", timeout=30_000
    )
    before = page.evaluate("() => window.__annotate.annotations.length")
    page.locator("canvas").first.click()  # keyboard focus on the page, not a form field
    page.keyboard.press(" ")  # play
    page.wait_for_timeout(250)
    page.keyboard.press("[")
    page.wait_for_timeout(600)
    page.keyboard.press("]")  # the editor opens on the span
    page.keyboard.press("2")  # Weight
    for _ in range(weight_steps):
        page.keyboard.press("ArrowRight")  # +0.05 each
    page.keyboard.press("Enter")  # save
    page.wait_for_function(
        f"() => window.__annotate.annotations.length === {before + 1}", timeout=10_000
    )


def answer_everything(page, keys: list[str]) -> int:
    """Answer until the survey says it is done; returns how many answers were given."""
    page.wait_for_function(
        "() => window.__survey && (window.__survey.ready || window.__survey.done)",
        timeout=30_000,
    )
    given = 0
    while not page.evaluate("() => window.__survey.done"):
        before = page.evaluate("() => window.__survey.answered")
        page.keyboard.press(keys[given % len(keys)])
        given += 1
        page.wait_for_function(
            f"() => window.__survey.done || (window.__survey.ready"
            f" && window.__survey.answered > {before})",
            timeout=30_000,
        )
        assert given < 200, "the survey never finished"
    return given


def test_a_whole_study_runs_in_the_browser(browser, live_server, django_user_model, tmp_path):
    from jobs.tasks import run_job

    _, rpage, rerrors = login(browser, live_server, django_user_model, "rita", "researcher")
    experts = {
        name: login(browser, live_server, django_user_model, name, "laban_expert")
        for name in ("ann", "bob")
    }

    # 1. The researcher uploads two takes and sets their intensity in the takes list.
    low_file, high_file = tmp_path / "punch_low.bvh", tmp_path / "punch_high.bvh"
    low_file.write_text(mio.write_bvh(synthetic.phrase("punch", seconds=2.0, intensity=0.6)))
    high_file.write_text(mio.write_bvh(synthetic.phrase("punch", seconds=2.0, intensity=1.4)))
    rpage.goto(f"{live_server.url}/takes/")
    rpage.click("#upload-toggle")
    upload(rpage, low_file, "study punch low")
    upload(rpage, high_file, "study punch high")
    low, high = Take.objects.get(name="study punch low"), Take.objects.get(name="study punch high")
    rpage.goto(f"{live_server.url}/takes/?search=study")
    rpage.locator(f'tr[data-take="{high.pk}"]').wait_for()
    set_intensity(rpage, low, "low")
    set_intensity(rpage, high, "high")
    low.refresh_from_db()
    high.refresh_from_db()
    assert (low.intensity, high.intensity) == ("low", "high")

    # 2. A panel for the two experts, made on My work.
    rpage.goto(f"{live_server.url}/work/")
    rpage.click("#toggle-panel-form")
    rpage.fill("#panel-name", "Punch study")
    for name in ("study punch low", "study punch high"):
        rpage.fill("#panel-takes", name)
        rpage.locator("#panel-takes-results li", has_text=name).first.click()
    rpage.press("#panel-takes", "Escape")
    for name in experts:
        rpage.check(f"#panel-experts input[value='{name}']")
    rpage.click("#create-panel")
    rpage.wait_for_selector("#researcher-panels-body tr[data-panel]")
    panel = Panel.objects.get(name="Punch study")

    # 3. Each expert finds it under My work and annotates both takes, moving on with "Next".
    for i, (user, page, _) in enumerate(experts.values()):
        page.goto(f"{live_server.url}/work/")
        row = page.locator(f"#expert-panels-body tr[data-panel='{panel.pk}']")
        row.wait_for()
        assert "none of 2 takes annotated yet" in row.inner_text()
        row.locator("a", has_text="study punch low").click()
        annotate_with_keys(page, weight_steps=4 + i)
        strip = page.locator("#an-panel-strip")
        assert "1 of 2 takes annotated" in strip.inner_text()
        strip.locator("a[data-next]").click()
        annotate_with_keys(page, weight_steps=10 + i)
        page.wait_for_function(
            "() => document.querySelector('#an-panel-strip').textContent.includes('All done')"
        )
        page.goto(f"{live_server.url}/work/")
        row.wait_for()
        assert "all 2 takes annotated" in row.inner_text()
        assert EffortAnnotation.objects.filter(annotator=user, panel=panel).count() == 2

    # 4. The researcher sees both done, closes the panel and reads the agreement.
    rpage.reload()
    prow = rpage.locator(f"#researcher-panels-body tr[data-panel='{panel.pk}']")
    prow.wait_for()
    for name in experts:
        assert "2 / 2 takes" in prow.locator(f"li[data-expert='{name}']").inner_text()
    rpage.once("dialog", lambda d: d.accept())
    prow.locator("button[data-action='close']").click()
    rpage.wait_for_selector(f"#researcher-panels-body tr[data-panel='{panel.pk}'] .state-closed")
    panel.refresh_from_db()
    assert not panel.is_open
    prow.locator("a", has_text="study punch high").click()
    cell = '.ag-table tr.ag-whole td[data-factor="weight"]'
    rpage.wait_for_selector(cell, timeout=30_000)
    shown = rpage.inner_text(cell)
    assert "AC2" in rpage.text_content(".ag-legend") and shown.strip()

    # 5. A survey on the two takes, made with the campaign form.
    rpage.goto(f"{live_server.url}/surveys/?new")
    rpage.wait_for_function("() => window.__surveys && window.__surveys.ready === true")
    rpage.fill("#f-name", "Punch weight")
    for field, name in (("f-low_take", "study punch low"), ("f-high_take", "study punch high")):
        rpage.fill(f"#{field}", name)
        rpage.locator(f"#{field}-results li", has_text=name).first.click()
    rpage.fill("#f-alphas", "0, 1, 2")
    rpage.fill("#f-questions_per_segment", "1")
    rpage.select_option("#f-factor", "weight")
    rpage.click("#submit-survey")
    rpage.wait_for_function(
        "() => /created/.test(document.getElementById('submit-status').textContent)",
        timeout=30_000,
    )
    campaign = Campaign.objects.get(name="Punch weight")
    assert (campaign.low_take_id, campaign.high_take_id) == (low.pk, high.pk)
    run_job(campaign.job_id)  # the worker's part
    assert Job.objects.get(pk=campaign.job_id).state == "succeeded"
    rpage.wait_for_selector("#open-campaign", timeout=30_000)  # the form saw it become ready
    total = campaign.questions.count()
    assert total > 0

    # 6. Both experts answer it from My work until it says finished.
    for keys, (_, page, _) in zip(
        (["1", "ArrowDown", "2"], ["2", "1", "ArrowDown", "1"]), experts.values(), strict=True
    ):
        page.goto(f"{live_server.url}/work/")
        srow = page.locator(f"#expert-surveys-body tr[data-survey='{campaign.pk}']")
        srow.wait_for()
        assert srow.get_attribute("data-status") == "new"
        srow.locator("a", has_text="Start").click()
        assert answer_everything(page, keys) == total
        assert page.locator("#sv-done").is_visible()
        page.goto(f"{live_server.url}/work/")
        srow.wait_for()
        assert srow.get_attribute("data-status") == "finished"
        assert "Finished" in srow.inner_text() and srow.locator("a").count() == 0
    responses = Response.objects.filter(question__campaign=campaign)
    assert responses.count() == 2 * total
    ties = responses.filter(choice="cannot_tell").count()
    assert ties > 0

    # 7. The researcher reads the analysis: ties kept, strengths with intervals.
    rpage.goto(f"{live_server.url}/surveys/{campaign.pk}/")
    rpage.wait_for_function(
        "() => window.__analysis && window.__analysis.ready === true", timeout=30_000
    )
    rpage.wait_for_selector("#strengths-panel table", timeout=30_000)
    assert rpage.evaluate("() => window.__analysis.analysis.responses") == 2 * total
    assert "“cannot tell” is" in rpage.inner_text("#tie-parameter")
    assert rpage.locator("#strengths-panel .ci-bar .ci-range").count() >= 3
    assert rpage.locator("#effects-panel tbody tr").count() == 2
    rpage.screenshot(path=str(tmp_path / "analysis.png"), full_page=True)

    for _, _, errors in experts.values():
        assert errors == []
    assert rerrors == []
