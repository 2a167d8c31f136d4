"""Job result pages and the interpolation family in a real headless Chromium."""

from __future__ import annotations

import re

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


# Cells of the result, their text and whether it wraps onto more than one line.
RESULT_CELLS = """() => [...document.querySelectorAll("#job-result td, #job-result th")]
  .map((c) => {
  const range = document.createRange();
  range.selectNodeContents(c);
  const lines = new Set([...range.getClientRects()].map((r) => Math.round(r.top)));
  return {text: c.textContent.trim(), num: c.classList.contains('num'), lines: lines.size};
})"""

# Elements of the result panel that stick out of it (a scroll box's content scrolls inside).
STICKING_OUT = """() => {
  const panel = document.querySelector('#result-panel').getBoundingClientRect();
  const out = [];
  for (const el of document.querySelectorAll('#result-panel *')) {
    if (!el.getClientRects().length) continue;
    let scrolled = false;
    for (let p = el.parentElement; p && p.id !== 'result-panel'; p = p.parentElement) {
      if (['auto', 'scroll'].includes(getComputedStyle(p).overflowX)) scrolled = true;
    }
    const r = el.getBoundingClientRect();
    if (!scrolled && r.right > panel.right + 1) out.push(el.tagName + '.' + el.className);
  }
  return out;
}"""


def test_result_tables_name_their_rows_round_numbers_and_never_clip(logged_in_page, live_server):
    low = make_take("synthetic walk low", "walk", 0.5, 3)
    high = make_take("synthetic walk high", "walk", 1.5, 4)
    job = run_job("interpolate", low_take=low.pk, high_take=high.pk, alphas=[-1.25, 0.5, 1.75, 2.0])
    page = logged_in_page
    page.set_viewport_size({"width": 900, "height": 900})  # narrow: tables must still fit
    open_job(page, live_server, job)
    # The params block shows the params; the result does not repeat them.
    for key in ("alphas", "low_take", "high_take", "timing"):
        assert key in job.result and key in job.params
        assert page.locator(f'#job-result tr[data-key="{key}"]').count() == 0, key
    assert page.locator('#job-params tr[data-key="alphas"]').count() == 1
    # The feet table: named columns, one row per alpha.
    feet = page.locator("#job-result tr[data-key='per_alpha'] table.records-table")
    heads = feet.locator("thead th").all_inner_texts()
    assert heads[0] == "Alpha" and any("correction" in h.lower() for h in heads), heads
    assert feet.locator("tbody tr").count() == 4
    cells = page.evaluate(RESULT_CELLS)
    numbers = [c for c in cells if c["num"]]
    assert numbers, cells
    assert all(c["lines"] == 1 for c in numbers), [c for c in numbers if c["lines"] > 1]
    assert not [c["text"] for c in cells if re.search(r"\de[-+]?\d", c["text"])]
    assert page.evaluate(STICKING_OUT) == []
    page.screenshot(path="/tmp/ems-e2e-job-interpolate.png", full_page=True)
    assert page.js_errors == []


def test_spine_exaggerate_ranges_print_no_rounding_noise(logged_in_page, live_server):
    from tests.jobs.spine_fixtures import make_deformable_take

    take = make_deformable_take(c=1.5)
    job = Job.objects.get(pk=take.source_job_id)
    page = logged_in_page
    page.set_viewport_size({"width": 900, "height": 900})
    open_job(page, live_server, job)
    texts = page.locator("#ranges-table td").all_inner_texts()
    assert texts and not [t for t in texts if re.search(r"\de[-+]?\d", t)], texts
    heads = page.locator("#ranges-table thead th").all_inner_texts()
    assert heads[0] == "Segment" and "Length ratio, input" in heads
    angles = [t for t in texts if "°" in t]
    assert angles and all(re.fullmatch(r"-?\d+\.\d° – -?\d+\.\d°", t) for t in angles), angles
    assert page.evaluate(STICKING_OUT) == []
    assert page.js_errors == []
