"""A researcher previews a campaign in the player and nothing is stored; an expert's row on
/surveys/ follows their own progress to "Finished", and a finished survey revisited shows its
done card with no stuck "Loading…"."""

from __future__ import annotations

import re

import pytest

from surveys.models import Response, Serve

from .test_expert_flow import login, make_take, ready_campaign

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def answer_until(page, answered: int, key: str = "1") -> None:
    while page.evaluate("() => window.__survey.answered") < answered:
        page.wait_for_function(
            "() => window.__survey.ready || window.__survey.done", timeout=30_000
        )
        if page.evaluate("() => window.__survey.done"):
            return
        before = page.evaluate("() => window.__survey.answered")
        page.keyboard.press(key)
        page.wait_for_function(f"() => window.__survey.answered > {before}", timeout=30_000)


def visible_loading(page) -> list[str]:
    found = page.get_by_text(re.compile(r"Loading"))
    return [found.nth(i).inner_text() for i in range(found.count()) if found.nth(i).is_visible()]


def test_a_researcher_previews_every_pair_and_no_answer_is_stored(
    browser, live_server, django_user_model
):
    owner, page, errors = login(
        browser, live_server, django_user_model, "preview-res", "researcher"
    )
    campaign = ready_campaign(
        owner, make_take("punch low", 0.5, 5), make_take("punch high", 1.5, 6)
    )
    total = campaign.questions.count()
    # From the campaigns list, the researcher's row offers a preview.
    page.goto(f"{live_server.url}/surveys/")
    page.click(f"tr[data-survey='{campaign.pk}'] a:has-text('Preview')")
    page.wait_for_function("() => window.__survey && window.__survey.ready", timeout=30_000)
    assert page.evaluate("() => window.__survey.preview") is True
    banner = page.inner_text("#sv-preview")
    assert banner.startswith("Preview — answers are not recorded")
    assert page.text_content("#sv-progress-text") == f"0 / {total} answered"
    page.keyboard.press("1")
    page.wait_for_function("() => window.__survey.answered === 1", timeout=30_000)
    assert "Not recorded (preview)" in page.text_content("#sv-status")
    answer_until(page, total, key="0")
    page.wait_for_function("() => window.__survey.done", timeout=30_000)
    assert "nothing was stored" in page.text_content("#sv-done-text")
    assert Response.objects.filter(question__campaign=campaign).count() == 0
    assert Serve.objects.filter(question__campaign=campaign).count() == 0
    assert visible_loading(page) == []
    assert errors == []


def test_an_experts_row_says_continue_then_finished_and_the_revisit_is_not_stuck(
    browser, live_server, django_user_model
):
    owner = django_user_model.objects.create_user("progress-owner", password="x-Test-pw-9")
    campaign = ready_campaign(
        owner, make_take("punch low", 0.5, 7), make_take("punch high", 1.5, 8)
    )
    total = campaign.questions.count()
    expert, page, errors = login(
        browser, live_server, django_user_model, "progress-expert", "laban_expert"
    )
    row = f"tr[data-survey='{campaign.pk}']"
    page.goto(f"{live_server.url}/surveys/")
    page.wait_for_selector(f"{row} .sv-my-progress", timeout=30_000)
    assert page.inner_text(f"{row} .sv-my-progress") == f"0 / {total} answered"
    page.click(f"{row} a:has-text('Start')")
    page.wait_for_function("() => window.__survey && window.__survey.ready", timeout=30_000)
    assert page.locator("#sv-preview").count() == 0  # an expert's answers count
    answer_until(page, 2)
    page.goto(f"{live_server.url}/surveys/")
    page.wait_for_selector(f"{row} .sv-my-progress", timeout=30_000)
    assert page.inner_text(f"{row} .sv-my-progress") == f"2 / {total} answered"
    page.click(f"{row} a:has-text('Continue')")
    page.wait_for_function("() => window.__survey && window.__survey.ready", timeout=30_000)
    answer_until(page, total)
    page.wait_for_function("() => window.__survey.done", timeout=30_000)
    assert Response.objects.filter(expert=expert, question__campaign=campaign).count() == total

    page.goto(f"{live_server.url}/surveys/")
    page.wait_for_selector(f"{row} .sv-my-progress", timeout=30_000)
    assert page.inner_text(f"{row} .sv-my-progress") == f"Finished · {total} / {total}"
    assert page.locator(f"{row} a:has-text('Continue'), {row} a:has-text('Start')").count() == 0
    assert page.locator(f"{row} a:has-text('Answer')").count() == 0

    # Revisiting the finished survey: the done card, and no "Loading…" box over it.
    page.goto(f"{live_server.url}/survey/{campaign.pk}/")
    page.wait_for_function("() => window.__survey && window.__survey.done", timeout=30_000)
    page.wait_for_load_state("networkidle")
    assert page.locator("#sv-done").is_visible()
    assert page.locator("#sv-message").is_hidden()
    assert visible_loading(page) == []
    assert errors == []


def test_the_analysis_page_shows_ties_intervals_and_the_per_expert_effect(
    browser, live_server, django_user_model
):
    from django.contrib.auth.models import Group

    from surveys import services as survey_services

    owner = django_user_model.objects.create_user("analysis-owner", password="x-Test-pw-9")
    campaign = ready_campaign(
        owner, make_take("punch low", 0.5, 9), make_take("punch high", 1.5, 10)
    )
    group = Group.objects.get_or_create(name="laban_expert")[0]
    for n, name in enumerate(("ana", "ben", "cat")):
        expert = django_user_model.objects.create_user(name, password="x-Test-pw-9")
        expert.groups.add(group)
        # Answers stored through the service an expert's page calls: left, right, cannot tell
        # in turn, each expert starting elsewhere, so there are ties and disagreements.
        for i in range(campaign.questions.count()):
            q = survey_services.next_question(campaign=campaign, expert=expert)
            assert q is not None
            choice = ("left", "right", "cannot_tell")[(i + n) % 3]
            survey_services.record_response(
                campaign=campaign, expert=expert, data={"question": q["id"], "choice": choice}
            )
    _, page, errors = login(browser, live_server, django_user_model, "analysis-res", "researcher")
    page.goto(f"{live_server.url}/surveys/{campaign.pk}/")
    page.wait_for_selector("#strengths-panel table", timeout=30_000)
    page.wait_for_load_state("networkidle")
    assert "“cannot tell” is" in page.inner_text("#tie-parameter")
    head = page.locator("#strengths-panel thead th").all_inner_texts()
    assert head[:4] == ["α", "Strength", "95 % CI (bootstrap over experts)", "Interval"]
    alphas = page.locator("#strengths-panel tbody tr td:first-child").all_inner_texts()
    assert alphas == ["−1", "0", "0.5", "1", "1.5", "2"]
    assert page.locator("#strengths-panel .ci-bar .ci-range").count() == 6
    for cell in page.locator("#strengths-panel tbody tr td:nth-child(3)").all_inner_texts():
        assert re.fullmatch(r"\[−?\d+\.\d\d, −?\d+\.\d\d\]", cell), cell
    experts = page.locator("#effects-panel tbody tr td:first-child").all_inner_texts()
    assert sorted(experts) == ["ana", "ben", "cat"]
    assert page.locator("#preview-link").is_visible()
    assert visible_loading(page) == []
    assert errors == []
