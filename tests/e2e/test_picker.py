"""The take picker of the job launcher in a real headless Chromium: a search ranks exact and
source takes before generated ones, takes the job cannot use are greyed with the reason and
cannot be chosen, and one Escape closes the list for good (it does not reopen over the next
field). All takes are SYNTHETIC."""

from __future__ import annotations

import pytest

from motionlab import synthetic
from motions import services
from motions.models import Take
from tests.e2e.test_expert_flow import login
from tests.jobs.spine_fixtures import make_rigid_cmu_take, synthetic_cmu_motion

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def _take(name: str, source: str, spine: bool = True) -> Take:
    motion = synthetic_cmu_motion(0.5) if spine else synthetic.phrase("walk", seconds=0.5)
    return services.create_take_from_motion(
        motion=motion, meta=services.TakeMeta(name=name), source=source
    )


OPTIONS = "#f-take-results li[role=option]"


def test_the_picker_ranks_greys_ineligible_takes_and_closes_on_one_escape(
    browser, live_server, django_user_model
):
    # Made first, so the server's newest-first order would put them last: the ranking lifts
    # the exact match and the source take.
    exact = make_rigid_cmu_take(name="high")
    source = make_rigid_cmu_take(name="walk high", seed=1)
    # Generated takes' names contain their sources' names.
    generated = [_take(f"walk high → interpolate α {a}", Take.Source.GENERATED) for a in (1, 2)]
    # A prefix match, but of no known rig (no spine): ranked after every usable take.
    rigid = _take("high humanoid", Take.Source.SYNTHETIC, spine=False)
    _, page, errors = login(browser, live_server, django_user_model, "e2e-picker", "researcher")
    page.goto(f"{live_server.url}/jobs/new/?type=spine_exaggerate")
    page.wait_for_selector("#f-take")
    assert "deformable spine" in page.inner_text(".picker-needs")
    page.click("#f-take")
    page.keyboard.type("high")
    page.wait_for_function(
        f"() => document.querySelectorAll('{OPTIONS}').length === 5"
        " && document.querySelector('#f-take-results').dataset.query === 'high'"
        " && document.querySelector('#f-take').dataset.state === ''",
        timeout=10000,
    )
    order = page.eval_on_selector_all(OPTIONS, "els => els.map(e => Number(e.dataset.take))")
    # Exact name, then the source take, then generated; the take no spine job can use last.
    assert order[:2] == [exact.pk, source.pk]
    assert set(order[2:4]) == {g.pk for g in generated} and order[4] == rigid.pk
    greyed = page.locator(f'{OPTIONS}[data-take="{rigid.pk}"]')
    assert "is-ineligible" in (greyed.get_attribute("class") or "")
    assert greyed.get_attribute("aria-disabled") == "true"
    assert "needs a deformable spine" in greyed.inner_text()
    assert page.locator(f"{OPTIONS}.is-ineligible").count() == 1
    greyed.click(force=True)  # aria-disabled: Playwright would refuse a plain click
    assert page.locator(".picker-chips .chip").count() == 0
    # One Escape closes the list and keeps the text; nothing reopens it.
    page.keyboard.press("Escape")
    page.wait_for_timeout(500)
    assert page.locator("#f-take-results").is_hidden()
    assert page.input_value("#f-take") == "high"
    page.keyboard.press("Tab")
    page.wait_for_timeout(400)
    assert page.locator("#f-take-results").is_hidden()
    assert page.evaluate("document.activeElement.id") != "f-take"
    # Back in the field, the list opens again and Enter picks the first usable take.
    page.click("#f-take")
    page.wait_for_selector("#f-take-results:not([hidden])")
    page.wait_for_function(
        f"() => document.querySelectorAll('{OPTIONS}').length === 5", timeout=10000
    )
    page.keyboard.press("Enter")
    page.wait_for_selector(f'.picker-chips .chip[data-take="{exact.pk}"]')
    # A take the URL puts in the field that the input cannot use is flagged on its chip.
    page.goto(f"{live_server.url}/jobs/new/?type=spine_exaggerate&take={rigid.pk}")
    page.wait_for_selector(f'.picker-chips .chip.is-ineligible[data-take="{rigid.pk}"]')
    chip = page.locator(f'.picker-chips .chip[data-take="{rigid.pk}"]')
    assert "deformable spine" in (chip.get_attribute("title") or "")
    assert errors == []
