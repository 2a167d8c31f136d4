"""Issue 5's browser acceptance: an expert annotates with the keyboard while the take plays,
answers 20 survey questions with the keyboard, and the analysis page shows them."""

from __future__ import annotations

import pytest
from django.contrib.auth.models import Group
from django.test import Client

from laban.models import EffortAnnotation
from learning.models import Job
from motionlab import synthetic
from motions import services
from motions.models import Take
from surveys import services as survey_services
from surveys.models import Campaign, Response

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def make_take(name: str, intensity: float, seed: int) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0, intensity=intensity, seed=seed),
        meta=services.TakeMeta(name=name, content="punch"),
        source=Take.Source.SYNTHETIC,
    )


def login(browser, live_server, django_user_model, username: str, role: str):
    user = django_user_model.objects.create_user(username, password="x-Test-pw-9")
    user.groups.add(Group.objects.get_or_create(name=role)[0])
    client = Client()
    client.force_login(user)
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    context.add_cookies(
        [{"name": "sessionid", "value": client.cookies["sessionid"].value, "url": live_server.url}]
    )
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    return user, page, errors


def ready_campaign(researcher, low: Take, high: Take) -> Campaign:
    from jobs.tasks import run_job

    campaign = survey_services.create_campaign(
        data={
            "name": "punch weight",
            "low_take": low,
            "high_take": high,
            "alphas": [-1.0, 0.0, 0.5, 1.0, 1.5, 2.0],
            "controls": "both",
            "questions_per_segment": 2,
            "factor": "weight",
            "pole": "strong",
        },
        user=researcher,
    )
    run_job(campaign.job_id)
    assert Job.objects.get(pk=campaign.job_id).state == "succeeded"
    campaign.refresh_from_db()
    return campaign


def assert_pair_framed_alike(page) -> None:
    """Left and Right at the same scale and camera distance, mirrored about the centre: a
    figure drawn nearer (bigger) than the other could bias the pairwise judgement."""
    left, right = page.evaluate("() => window.__survey.framing()")
    assert (left["name"], right["name"]) == ("Left", "Right")
    assert right["scale"] == pytest.approx(left["scale"], rel=0.01)
    assert right["distance"] == pytest.approx(left["distance"], rel=0.01)
    width = page.evaluate("() => document.getElementById('sv-stage').clientWidth")
    assert left["centreX"] < width / 2 < right["centreX"]
    assert left["centreX"] + right["centreX"] == pytest.approx(width, abs=0.02 * width)


def test_an_expert_annotates_answers_twenty_questions_and_the_analysis_shows_them(
    browser, live_server, django_user_model
):
    take = make_take("synthetic punch", 1.5, 1)
    expert, page, errors = login(
        browser, live_server, django_user_model, "lma-expert", "laban_expert"
    )
    # 1. annotate a span with the keyboard while the take plays
    page.goto(f"{live_server.url}/annotate/{take.pk}/")
    page.wait_for_function(
        "() => window.__annotate && window.__annotate.ready === true", timeout=30000
    )
    page.locator("canvas").first.click()  # keyboard focus on the page, not a form field
    page.keyboard.press(" ")  # play
    page.wait_for_timeout(300)
    page.keyboard.press("[")  # span starts at the current frame
    page.wait_for_timeout(700)
    page.keyboard.press("]")  # ... and ends here; the editor opens
    page.keyboard.press("2")  # choose Weight
    for _ in range(4):
        page.keyboard.press("ArrowRight")  # +0.05 each
    page.keyboard.press("Enter")  # save
    page.wait_for_function("() => window.__annotate.annotations.length === 1", timeout=10000)
    saved = EffortAnnotation.objects.get(annotator=expert, take=take)
    assert saved.end_frame > saved.start_frame
    assert saved.weight == pytest.approx(0.2, abs=1e-6)

    # Backspace / Delete on the focused Weight slider edit nothing and delete nothing
    page.keyboard.press("2")  # the saved annotation stays selected: focus its Weight slider
    assert page.evaluate("() => document.activeElement.id") == "f-weight"
    page.keyboard.press("Backspace")
    page.keyboard.press("Delete")
    page.wait_for_timeout(400)
    assert EffortAnnotation.objects.filter(annotator=expert, take=take).count() == 1
    assert page.evaluate("() => window.__annotate.annotations.length") == 1
    # the Delete button deletes, and the toast's Undo brings the annotation back
    page.click("#ed-delete")
    page.wait_for_function("() => window.__annotate.annotations.length === 0", timeout=10000)
    assert EffortAnnotation.objects.filter(annotator=expert, take=take).count() == 0
    page.click("#an-undo-btn")
    page.wait_for_function("() => window.__annotate.annotations.length === 1", timeout=10000)
    restored = EffortAnnotation.objects.get(annotator=expert, take=take)
    assert (restored.start_frame, restored.end_frame) == (saved.start_frame, saved.end_frame)
    assert restored.weight == pytest.approx(0.2, abs=1e-6)

    # 2. answer 20 survey questions with the keyboard
    researcher = django_user_model.objects.create_user("lab-researcher", password="x-Test-pw-9")
    researcher.groups.add(Group.objects.get_or_create(name="researcher")[0])
    campaign = ready_campaign(
        researcher,
        make_take("synthetic punch low", 0.5, 2),
        make_take("synthetic punch high", 1.5, 3),
    )
    page.goto(f"{live_server.url}/survey/{campaign.pk}/")
    keys = ["ArrowLeft", "ArrowRight", "ArrowDown", "1", "2"]
    for i in range(20):
        page.wait_for_function(
            f"() => window.__survey && window.__survey.ready === true"
            f" && window.__survey.answered === {i}",
            timeout=30000,
        )
        if i == 0:
            assert_pair_framed_alike(page)
        page.keyboard.press(keys[i % len(keys)])
    page.wait_for_function("() => window.__survey.answered === 20", timeout=30000)
    assert Response.objects.filter(expert=expert, question__campaign=campaign).count() == 20
    assert all(
        r.response_ms is not None
        for r in Response.objects.filter(expert=expert, question__campaign=campaign)
    )

    # 2b. the campaign form sends attention checks as a boolean (a checkbox, on by default),
    # and errors are summarised next to the submit button
    _, form, form_errors = login(
        browser, live_server, django_user_model, "lab-form-r", "researcher"
    )
    form.goto(f"{live_server.url}/surveys/?new")
    form.wait_for_function("() => window.__surveys && window.__surveys.ready === true")
    checks = form.locator("#f-attention_checks")
    assert checks.get_attribute("type") == "checkbox" and checks.is_checked()
    form.click("#submit-survey")  # no name, no takes
    form.wait_for_selector("#error-summary")
    assert "Name" in form.inner_text("#error-summary")
    assert "Name" in form.inner_text("#form-error")
    form.fill("#f-name", "form weight")
    form.evaluate(
        f"() => window.__surveys.setTakes({campaign.low_take_id}, {campaign.high_take_id})"
    )
    form.click("#submit-survey")
    form.wait_for_function(
        "() => /created/.test(document.getElementById('submit-status').textContent)",
        timeout=30000,
    )
    assert Campaign.objects.get(name="form weight").attention_checks is True
    assert form_errors == []

    # 3. the researcher's analysis page shows them
    _, analysis, analysis_errors = login(
        browser, live_server, django_user_model, "lab-viewer-r", "researcher"
    )
    analysis.goto(f"{live_server.url}/surveys/{campaign.pk}/")
    analysis.wait_for_function(
        "() => window.__analysis && window.__analysis.ready === true", timeout=30000
    )
    assert analysis.evaluate("() => window.__analysis.analysis.responses") == 20
    assert analysis.evaluate("() => window.__analysis.plotsRendered") >= 1
    analysis.screenshot(path="/tmp/ems-e2e-analysis.png", full_page=True)
    assert errors == [] and analysis_errors == []
