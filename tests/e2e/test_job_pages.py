"""Job result pages and the interpolation family in a real headless Chromium."""

from __future__ import annotations

import pytest

from learning.models import Job
from motionlab import synthetic
from motions import services
from motions.models import Take

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def make_take(name: str, phrase: str, intensity: float, seed: int) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase(phrase, seconds=2.0, intensity=intensity, seed=seed),
        meta=services.TakeMeta(
            name=name, content=phrase, intensity="high" if intensity > 1 else "low"
        ),
        source=Take.Source.SYNTHETIC,
    )


def run_job(job_type: str, **params) -> Job:
    from jobs.tasks import run_job as task
    from learning.services import validate_params

    job = Job.objects.create(type=job_type, params=validate_params(job_type, params))
    task(job.pk)
    job.refresh_from_db()
    assert job.state == "succeeded", job.error
    return job


def open_job(page, live_server, job: Job) -> dict:
    page.goto(f"{live_server.url}/jobs/{job.pk}/")
    page.wait_for_function(
        "() => window.__jobPage && window.__jobPage.ready === true", timeout=30000
    )
    return page.evaluate(
        "() => ({rendered: window.__jobPage.plotsRendered,"
        " svgs: document.querySelectorAll('svg').length})"
    )


@pytest.mark.parametrize("kind", ["bands", "intensity_train", "timenorm"])
def test_a_finished_job_page_draws_every_plot(kind, logged_in_page, live_server):
    if kind == "bands":
        job = run_job(
            "bands",
            take=make_take("synthetic punch", "punch", 1.5, 1).pk,
            joints=["RightForeArm", "Chest"],
        )
    else:
        high = [make_take(f"synthetic wave high {s}", "wave", 1.5, s).pk for s in range(2)]
        low = [make_take(f"synthetic wave low {s}", "wave", 0.5, 10 + s).pk for s in range(2)]
        job = (
            run_job("intensity_train", high_takes=high, low_takes=low)
            if kind == "intensity_train"
            else run_job("timenorm", takes=high + low, length=200)
        )
    from learning.services import read_plots

    expected = len(read_plots(job)["plots"])
    state = open_job(logged_in_page, live_server, job)
    assert expected > 0 and state["rendered"] == expected, state
    logged_in_page.screenshot(path=f"/tmp/ems-e2e-job-{kind}.png", full_page=True)
    assert logged_in_page.js_errors == []


def test_the_interpolation_family_plays_with_an_alpha_slider(logged_in_page, live_server):
    low = make_take("synthetic reach low", "reach", 0.5, 3)
    high = make_take("synthetic reach high", "reach", 1.5, 4)
    job = run_job("interpolate", low_take=low.pk, high_take=high.pk, alphas=[-1.0, 0.5, 2.0])
    page = logged_in_page
    state = open_job(page, live_server, job)
    assert state["rendered"] >= 1
    assert page.locator(f"a[href*='family={job.pk}']").count() >= 1
    page.goto(f"{live_server.url}/viewer/?family={job.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)
    assert page.evaluate("() => window.__viewer.setAlpha(2)") == 2
    assert page.evaluate("() => window.__viewer.alpha") == 2
    page.screenshot(path="/tmp/ems-e2e-family.png")
    assert page.js_errors == []


def test_the_dashboard_shows_counts_and_jobs_to_an_admin(browser, live_server, django_user_model):
    from django.test import Client

    make_take("synthetic walk", "walk", 1.0, 7)
    Job.objects.create(type="positions", state="failed", error="disk on fire\ntraceback")
    admin = django_user_model.objects.create_superuser("dash-admin", password="x-Test-pw-9")
    client = Client()
    client.force_login(admin)
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    context.add_cookies(
        [{"name": "sessionid", "value": client.cookies["sessionid"].value, "url": live_server.url}]
    )
    page = context.new_page()
    page.goto(f"{live_server.url}/dashboard/")
    page.wait_for_function(
        "() => window.__dashboard && window.__dashboard.ready === true", timeout=30000
    )
    assert page.evaluate("() => window.__dashboard.data.counts.takes") == 1
    assert "disk on fire" in page.inner_text("body")
    page.screenshot(path="/tmp/ems-e2e-dashboard.png", full_page=True)
    context.close()
