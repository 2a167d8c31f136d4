"""My work (issue 19, item 1): a researcher makes a panel in the browser and watches it; an
expert finds the panel and their surveys under My work, with their own progress."""

from __future__ import annotations

import pytest

from laban import services as laban_services
from laban.models import Panel
from surveys import services as survey_services
from surveys.models import Response

from .test_expert_flow import login, make_take, ready_campaign

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def pick_take(page, field: str, name: str) -> None:
    page.fill(f"#{field}", name)
    page.locator(f"#{field}-results li", has_text=name).first.click()


def test_a_researcher_makes_watches_and_closes_a_panel_the_expert_works_from(
    browser, live_server, django_user_model
):
    low, high = make_take("punch low", 0.6, 1), make_take("punch high", 1.4, 2)
    researcher, rpage, rerrors = login(
        browser, live_server, django_user_model, "rita", "researcher"
    )
    ann, epage, eerrors = login(browser, live_server, django_user_model, "ann", "laban_expert")
    login(browser, live_server, django_user_model, "bob", "laban_expert")

    rpage.goto(f"{live_server.url}/work/")
    rpage.click("#toggle-panel-form")
    rpage.click("#create-panel")  # nothing filled: the form says what is missing, no request
    assert "name" in rpage.inner_text("#err-name").lower()
    assert rpage.inner_text("#err-experts")
    assert not Panel.objects.exists()
    rpage.fill("#panel-name", "Punches round 1")
    pick_take(rpage, "panel-takes", "punch low")
    pick_take(rpage, "panel-takes", "punch high")
    rpage.press("#panel-takes", "Escape")  # the list closes and frees the fields below
    assert rpage.locator("#panel-takes-results").is_hidden()
    rpage.check("#panel-experts input[value='ann']")
    rpage.check("#panel-experts input[value='bob']")
    rpage.click("#create-panel")
    rpage.wait_for_selector("#researcher-panels-body tr[data-panel]")
    panel = Panel.objects.get()
    assert panel.name == "Punches round 1" and panel.created_by == researcher
    assert {t.name for t in panel.takes.all()} == {"punch low", "punch high"}

    # The expert sees the panel with both takes to annotate, and their survey progress.
    campaign = ready_campaign(researcher, low, high)
    epage.goto(f"{live_server.url}/work/")
    row = epage.locator("#expert-panels-body tr[data-panel]")
    row.wait_for()
    assert "none of 2 takes annotated yet" in row.inner_text()
    assert epage.locator("#researcher-panels").is_hidden()
    survey = epage.locator(f"#expert-surveys-body tr[data-survey='{campaign.pk}']")
    assert survey.get_attribute("data-status") == "new"
    assert survey.locator("a", has_text="Start").get_attribute("href") == f"/survey/{campaign.pk}/"

    laban_services.create_annotation(
        annotator=ann, take=low, data={"start_frame": 0, "end_frame": 20, "weight": 0.6}
    )
    total = campaign.questions.count()
    epage.reload()
    row.wait_for()
    assert "1 of 2 takes annotated" in row.inner_text()
    # The take link leads to its annotation page.
    assert row.locator("a", has_text="punch high").get_attribute("href") == f"/annotate/{high.pk}/"

    # On the annotation page of a panel take, a strip gives the progress and the next take.
    row.locator("a", has_text="punch low").click()
    strip = epage.locator("#an-panel-strip")
    strip.wait_for()
    assert (
        "Punches round 1" in strip.inner_text() and "1 of 2 takes annotated" in strip.inner_text()
    )
    assert strip.locator("a[data-next]").get_attribute("href") == f"/annotate/{high.pk}/"

    # The researcher sees each expert's count, then closes the panel.
    rpage.reload()
    prow = rpage.locator(f"#researcher-panels-body tr[data-panel='{panel.pk}']")
    prow.wait_for()
    assert "1 / 2 takes" in prow.locator("li[data-expert='ann']").inner_text()
    assert "0 / 2 takes" in prow.locator("li[data-expert='bob']").inner_text()
    rpage.once("dialog", lambda d: d.accept())
    prow.locator("button[data-action='close']").click()
    rpage.wait_for_selector(f"#researcher-panels-body tr[data-panel='{panel.pk}'] .state-closed")
    panel.refresh_from_db()
    assert not panel.is_open and panel.closed_at is not None

    # Once every question is answered the survey says finished and offers nothing.
    while (question := survey_services.next_question(campaign=campaign, expert=ann)) is not None:
        survey_services.record_response(
            campaign=campaign, expert=ann, data={"question": question["id"], "choice": "left"}
        )
    assert Response.objects.filter(question__campaign=campaign, expert=ann).count() == total > 0
    epage.goto(f"{live_server.url}/work/")
    survey.wait_for()
    assert survey.get_attribute("data-status") == "finished"
    assert "Finished" in survey.inner_text() and survey.locator("a").count() == 0
    assert not rerrors and not eerrors
