"""The admin site moves jobs, panels and campaigns only through their services.

Its change forms used to write any field: a closed panel ticked open again, a closed campaign
set back to ready (taking answers again), a succeeded job set to running (live forever), and
Add made jobs no worker would ever receive and campaigns with no questions.
"""

from __future__ import annotations

import pytest
from django.contrib.messages import get_messages
from django.test import Client

from laban.models import Panel
from learning.models import Job
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from surveys.models import Campaign

from .conftest import make_user

pytestmark = pytest.mark.django_db


@pytest.fixture
def admin_browser() -> Client:
    browser = Client()
    browser.force_login(make_user("admin", "root"))
    return browser


def synthetic_take(level: str) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", intensity=1.5 if level == "high" else 0.5, seconds=1.0),
        meta=motion_services.TakeMeta(name=f"synthetic punch ({level})", intensity=level),
        source=Take.Source.SYNTHETIC,
    )


def texts(response) -> list[str]:
    return [str(m) for m in get_messages(response.wsgi_request)]


# ------------------------------------------------------------------ jobs


def test_a_jobs_state_and_params_cannot_be_typed_in(admin_browser):
    job = Job.objects.create(type="positions", params={"take": 1}, state=Job.State.SUCCEEDED)
    response = admin_browser.post(
        f"/admin/learning/job/{job.pk}/change/",
        {"type": "spine_train", "state": "running", "progress": "0.5", "params": "{}"},
    )
    assert response.status_code == 302
    job.refresh_from_db()
    assert (job.type, job.state, job.progress, job.params) == (
        "positions",
        Job.State.SUCCEEDED,
        0.0,
        {"take": 1},
    )
    page = admin_browser.get(f"/admin/learning/job/{job.pk}/change/").content.decode()
    assert 'name="state"' not in page and 'name="params"' not in page


def test_jobs_are_not_added_in_the_admin(admin_browser):
    assert admin_browser.get("/admin/learning/job/add/").status_code == 403
    response = admin_browser.post(
        "/admin/learning/job/add/", {"type": "no_such_type", "state": "queued", "params": "{}"}
    )
    assert response.status_code == 403 and not Job.objects.exists()


def test_retrying_an_uploads_import_in_the_admin_says_why_not(admin_browser):
    job = Job.objects.create(
        type="import",
        params={"upload": "uploads/gone.bvh", "filename": "big.bvh", "meta": {}},
        state=Job.State.FAILED,
    )
    response = admin_browser.post(
        "/admin/learning/job/", {"action": "retry", "_selected_action": [str(job.pk)]}
    )
    assert response.status_code == 302  # not a 500
    assert any("upload it again" in t for t in texts(response))
    assert Job.objects.count() == 1


# ------------------------------------------------------------------ panels


def test_a_closed_panel_is_not_reopened_nor_changed_through_its_form(admin_browser):
    from laban.services import close_panel

    expert = make_user("laban_expert", "ann")
    first, second = synthetic_take("low"), synthetic_take("high")
    panel = Panel.objects.create(name="p")
    panel.takes.add(first)
    panel.experts.add(expert)
    close_panel(panel=panel)
    response = admin_browser.post(
        f"/admin/laban/panel/{panel.pk}/change/",
        {"name": "renamed", "is_open": "on", "takes": [second.pk], "experts": []},
    )
    assert response.status_code == 302
    panel.refresh_from_db()
    assert panel.name == "renamed" and not panel.is_open and panel.closed_at is not None
    assert list(panel.takes.all()) == [first] and list(panel.experts.all()) == [expert]


def test_an_open_panels_takes_and_experts_stay_editable(admin_browser):
    take, expert = synthetic_take("low"), make_user("laban_expert", "ann")
    panel = Panel.objects.create(name="p")
    response = admin_browser.post(
        f"/admin/laban/panel/{panel.pk}/change/",
        {"name": "p", "is_open": "", "takes": [take.pk], "experts": [expert.pk]},
    )
    assert response.status_code == 302
    panel.refresh_from_db()
    assert panel.is_open and list(panel.takes.all()) == [take]
    assert list(panel.experts.all()) == [expert]


# ------------------------------------------------------------------ campaigns


@pytest.fixture
def campaign() -> Campaign:
    return Campaign.objects.create(
        name="weight survey",
        low_take=synthetic_take("low"),
        high_take=synthetic_take("high"),
        alphas=[0.5],
        factor="weight",
        pole="strong",
        state=Campaign.State.READY,
    )


def change_campaign(browser: Client, campaign: Campaign, **fields):
    inline = {
        "segments-TOTAL_FORMS": "0",
        "segments-INITIAL_FORMS": "0",
        "segments-MIN_NUM_FORMS": "0",
        "segments-MAX_NUM_FORMS": "1000",
    }
    return browser.post(
        f"/admin/surveys/campaign/{campaign.pk}/change/",
        {"name": campaign.name, **inline, **fields},
    )


def test_a_closed_campaign_is_not_reopened_through_its_form(admin_browser, campaign):
    from surveys.services import close_campaign

    close_campaign(campaign=campaign)
    response = change_campaign(
        admin_browser, campaign, name="renamed", state="ready", alphas="[1.5]", factor="time"
    )
    assert response.status_code == 302
    campaign.refresh_from_db()
    assert campaign.name == "renamed"
    assert (campaign.state, campaign.alphas, campaign.factor) == ("closed", [0.5], "weight")


def test_campaigns_close_through_the_admin_action_and_are_not_added_there(admin_browser, campaign):
    response = admin_browser.post(
        "/admin/surveys/campaign/",
        {"action": "close_campaigns", "_selected_action": [str(campaign.pk)]},
    )
    assert response.status_code == 302
    campaign.refresh_from_db()
    assert campaign.state == Campaign.State.CLOSED and campaign.closed_at is not None
    assert admin_browser.get("/admin/surveys/campaign/add/").status_code == 403
