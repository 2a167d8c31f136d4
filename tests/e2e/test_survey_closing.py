"""An expert answering a survey when the researcher closes the campaign: the page says the
campaign closed and that the pair on screen was not saved, instead of "Saved"."""

from __future__ import annotations

import pytest

from surveys.models import Campaign, Response

from .test_expert_flow import login, make_take, ready_campaign

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def test_answering_after_the_campaign_closed_is_refused_and_the_page_says_so(
    browser, live_server, django_user_model
):
    researcher = django_user_model.objects.create_user("closer-res", password="x-Test-pw-9")
    campaign = ready_campaign(
        researcher, make_take("punch low", 0.5, 1), make_take("punch high", 1.5, 2)
    )
    expert, page, errors = login(
        browser, live_server, django_user_model, "closer-expert", "laban_expert"
    )
    page.goto(f"{live_server.url}/survey/{campaign.pk}/")
    page.wait_for_function("() => window.__survey && window.__survey.ready", timeout=30_000)
    page.keyboard.press("1")
    page.wait_for_function(
        "() => window.__survey.answered === 1 && window.__survey.ready", timeout=30_000
    )
    # The next pair is on screen when the campaign closes.
    Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.CLOSED)
    page.keyboard.press("2")
    page.wait_for_function("() => window.__survey.closed", timeout=10_000)
    assert page.text_content("#sv-prompt") == "Survey closed"
    message = page.text_content("#sv-message")
    assert "This campaign was closed" in message and "was not saved" in message
    assert "Saved" not in page.text_content("#sv-status")
    assert page.locator(".sv-choice:enabled").count() == 0
    assert Response.objects.filter(expert=expert).count() == 1
    assert errors == []


def test_a_researcher_closes_the_campaign_from_its_analysis_page(
    browser, live_server, django_user_model
):
    """The analysis page's "Close campaign" (researchers only, after a confirm) closes it
    through POST .../close/ and the header then says closed; experts see no such button."""
    owner = django_user_model.objects.create_user("closing-owner", password="x-Test-pw-9")
    low, high = make_take("punch low", 0.5, 3), make_take("punch high", 1.5, 4)
    campaign = ready_campaign(owner, low, high)
    _, expert_page, _ = login(browser, live_server, django_user_model, "close-exp", "laban_expert")
    # The analysis page is the researchers' (its API is): an expert gets the role page.
    shown = expert_page.goto(f"{live_server.url}/surveys/{campaign.pk}/")
    assert shown is not None and shown.status == 403
    assert "This page is for researchers or admins" in expert_page.inner_text("main")
    assert expert_page.locator("#close-campaign").count() == 0

    _, page, errors = login(browser, live_server, django_user_model, "close-res", "researcher")
    page.goto(f"{live_server.url}/surveys/{campaign.pk}/")
    page.wait_for_selector("#close-campaign:not([hidden])", timeout=30_000)
    button = page.locator("#close-campaign")
    page.once("dialog", lambda dialog: dialog.accept())
    button.click()
    page.wait_for_function(
        "() => document.getElementById('analysis-info').textContent.includes('closed')",
        timeout=10_000,
    )
    assert button.is_hidden()
    campaign.refresh_from_db()
    assert campaign.state == Campaign.State.CLOSED and campaign.closed_at is not None
    assert errors == []
