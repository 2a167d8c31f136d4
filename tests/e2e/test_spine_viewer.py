"""The spine view (/spine/<take>/) in a real headless Chromium, against the live test server.

A researcher opens a deformable take made by the real ``spine_exaggerate`` job path (helper
fixture in tests.jobs.spine_fixtures.py, SYNTHETIC data): the rigid and deformable takes
are drawn, the length-ratio chart has one line per spine segment, moving the exaggeration
knob fetches ``?c=`` and redraws the charts while the takes keep playing, and "Create
exaggerated take" queues a ``spine_exaggerate`` job.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from django.urls import Resolver404, resolve

from tests.conftest import REPO_ROOT

from .test_viewer import CANVAS_PROBE

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

# The README's picture is refreshed only when asked (EMS_UPDATE_SCREENSHOTS=1): a test run
# leaves the work tree as it found it.
SCREENSHOT = (
    REPO_ROOT / "docs" / "spine.png"
    if os.environ.get("EMS_UPDATE_SCREENSHOTS") == "1"
    else Path(tempfile.gettempdir()) / "ems-spine.png"
)


def _spine_endpoint_exists() -> bool:
    try:
        resolve("/api/takes/1/spine/")
    except Resolver404:
        return False
    return True


@pytest.fixture
def researcher(django_user_model):
    from django.contrib.auth.models import Group

    user = django_user_model.objects.create_user("e2e-researcher", password="x-Test-pw-9")
    user.groups.add(Group.objects.get_or_create(name="researcher")[0])
    return user


@pytest.fixture
def researcher_page(browser, live_server, researcher):
    from django.test import Client

    client = Client()
    client.force_login(researcher)
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    context.add_cookies(
        [{"name": "sessionid", "value": client.cookies["sessionid"].value, "url": live_server.url}]
    )
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.js_errors = errors  # type: ignore[attr-defined]
    yield page
    context.close()


@pytest.fixture
def deformable_take(researcher):
    if not _spine_endpoint_exists():
        pytest.skip("GET /api/takes/{id}/spine/ is not routed yet (helper A's spine read API)")
    from tests.jobs.spine_fixtures import make_deformable_take

    return make_deformable_take(researcher)


def test_the_spine_view_draws_both_takes_charts_and_previews_the_knob(
    researcher_page, live_server, deformable_take
):
    from learning.models import Job

    page = researcher_page
    take = deformable_take
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url) if "/spine/" in r.url else None)

    page.goto(f"{live_server.url}/spine/{take.pk}/")
    page.wait_for_function(
        "() => window.__spine && window.__spine.state !== 'loading'", timeout=30000
    )
    state = page.evaluate(
        "() => ({state: __spine.state, error: __spine.error, segments: __spine.segments,"
        " rigid: __spine.rigidTake, charts: __spine.charts, curves: __spine.curves})"
    )
    assert state["state"] == "ready", state
    # The shaded body is the default; the toggle and the B key give the stick figure.
    assert page.evaluate("() => __spine.drawing") == "body"
    assert page.is_checked("#spine-body")
    page.keyboard.press("b")
    assert page.evaluate("() => __spine.drawing") == "stick"
    assert not page.is_checked("#spine-body")
    page.click("#spine-body")
    assert page.evaluate("() => __spine.drawing") == "body"
    segments = state["segments"]
    assert len(segments) >= 2, segments
    # One line per segment in the length-ratio chart (and in the angle chart).
    assert state["charts"]["length_ratios"]["lines"] == len(segments), state
    assert state["charts"]["angles"]["lines"] == len(segments), state
    assert state["curves"]["neutral"] >= 1, state  # the spine curve is drawn
    if state["rigid"] is not None:
        assert page.evaluate("() => __spine.viewer.actors.length") == 2
        # Side by side the two floating labels stand apart, never one over the other.
        page.wait_for_timeout(300)
        boxes = page.evaluate(
            "() => [...document.querySelectorAll('.mv-label')].filter((e) => e.offsetParent)"
            ".map((e) => { const r = e.getBoundingClientRect();"
            " return [r.left, r.top, r.right, r.bottom]; })"
        )
        assert len(boxes) == 2, boxes
        (l1, t1, r1, b1), (l2, t2, r2, b2) = boxes
        assert r1 <= l2 or r2 <= l1 or b1 <= t2 or b2 <= t1, boxes

    # The canvas shows figures (not an empty scene), and they move while playing.
    page.evaluate("() => { __spine.pause(); __spine.setFrame(0); }")
    first = page.evaluate(CANVAS_PROBE)
    assert first["drawn"] > 500, first["drawn"]
    page.evaluate("() => __spine.play()")
    page.wait_for_function("() => __spine.frame > 10", timeout=10000)

    # Moving the knob: a debounced ?c= fetch, a new chart, and playback goes on.
    before = state["charts"]["length_ratios"]["signature"]
    page.evaluate("() => __spine.setC(1.5)")
    page.wait_for_function(
        "() => __spine.preview && __spine.preview.c === 1.5 || __spine.previewError", timeout=15000
    )
    assert page.evaluate("() => __spine.previewError") is None
    assert any("c=1.5" in u for u in requests), requests
    after = page.evaluate("() => __spine.charts")
    assert after["length_ratios"]["lines"] == len(segments)
    assert after["length_ratios"]["signature"] != before
    assert page.evaluate("() => __spine.playing") is True
    assert page.evaluate("() => __spine.curves.preview") >= 1
    assert "exaggerated" in page.inner_text("#knob-value")

    # Side by side is the default; the overlay toggle puts both takes on one spot.
    page.click("#overlay")
    assert page.evaluate("() => __spine.layout") == "overlay"
    page.click("#overlay")
    page.evaluate("() => { __spine.pause(); __spine.setFrame(40); }")
    page.wait_for_timeout(200)
    SCREENSHOT.parent.mkdir(exist_ok=True)
    page.screenshot(path=str(SCREENSHOT), full_page=True)

    # "Create exaggerated take" queues spine_exaggerate with this c (CSRF like the other pages).
    page.click("#btn-create")
    page.wait_for_selector("#created-job-link", timeout=15000)
    job_id = page.evaluate("() => __spine.job")
    job = Job.objects.get(pk=job_id)
    assert job.type == "spine_exaggerate"
    assert job.params["take"] == take.pk and abs(job.params["c"] - 1.5) < 1e-9
    assert job.params["limbs"] is False and job.params["rig"] == "standard"
    assert page.get_attribute("#created-job-link", "href") == f"/jobs/{job_id}/"
    # "Limbs too" asks for the limbs that move with the spine as well.
    page.check("#limbs")
    page.click("#btn-create")
    page.wait_for_function(f"() => __spine.job !== null && __spine.job !== {job_id}", timeout=15000)
    limbs = Job.objects.get(pk=page.evaluate("() => __spine.job"))
    assert limbs.params["limbs"] is True and limbs.params["rig"] == "standard"
    assert page.js_errors == []


def test_a_take_without_spine_data_explains_how_to_get_one(
    researcher_page, live_server, researcher
):
    if not _spine_endpoint_exists():
        pytest.skip("GET /api/takes/{id}/spine/ is not routed yet (helper A's spine read API)")
    from tests.jobs.spine_fixtures import make_rigid_cmu_take

    take = make_rigid_cmu_take(researcher)
    page = researcher_page
    page.goto(f"{live_server.url}/spine/{take.pk}/")
    page.wait_for_function(
        "() => window.__spine && window.__spine.state !== 'loading'", timeout=30000
    )
    assert page.evaluate("() => __spine.state") == "no-spine"
    # Said across the page's width below the drawn take, not in a box over the stage.
    assert "No deformable spine yet" in page.inner_text("#spine-explain")
    assert page.locator("#viewer-message").is_hidden()
    box = page.locator("#spine-explain").bounding_box()
    assert box is not None and box["width"] > 0.9 * 1280 - 60
    href = page.get_attribute("#link-reconstruct", "href") or ""
    assert "type=spine_reconstruct" in href and f"take={take.pk}" in href
    # The CMU-named rig carries its own multi-joint spine: the view offers to use it.
    captured = page.get_attribute("#link-captured", "href") or ""
    assert "type=spine_exaggerate" in captured and f"take={take.pk}" in captured
    assert "c=0.5" in captured
    assert page.js_errors == []


def test_a_take_no_spine_job_can_use_says_what_a_spine_needs(
    researcher_page, live_server, researcher
):
    """A skeleton of no known rig: no reconstruct or exaggerate link (both would be refused),
    what a spine needs, and links to the takes that have one."""
    from motionlab import synthetic
    from motions import services
    from motions.models import Take
    from tests.jobs.spine_fixtures import make_deformable_take

    with_spine = make_deformable_take(researcher)
    take = services.create_take_from_motion(
        motion=synthetic.phrase("walk", seconds=1.0),
        meta=services.TakeMeta(name="synthetic humanoid"),
        source=Take.Source.SYNTHETIC,
    )
    page = researcher_page
    page.goto(f"{live_server.url}/spine/{take.pk}/")
    page.wait_for_function(
        "() => window.__spine && window.__spine.state !== 'loading'", timeout=30000
    )
    assert page.evaluate("() => __spine.state") == "no-spine"
    text = page.inner_text("#spine-explain")
    assert "No spine job can use this take" in text and "known rigs" in text
    assert page.locator("#link-reconstruct").count() == 0
    assert page.locator("#link-captured").count() == 0
    links = page.eval_on_selector_all(
        "a.spine-with-data", "as => as.map(a => a.getAttribute('href'))"
    )
    assert links == [f"/spine/{with_spine.pk}/"]
    assert page.js_errors == []


def test_the_job_pages_of_the_spine_jobs(researcher_page, live_server, researcher):
    if not _spine_endpoint_exists():
        pytest.skip("GET /api/takes/{id}/spine/ is not routed yet (helper A's spine read API)")
    from tests.jobs.spine_fixtures import make_rigid_cmu_take, run_job_now

    takes = [
        make_rigid_cmu_take(researcher, seconds=5.0, seed=s, style=0.7 + 0.2 * s) for s in range(3)
    ]
    train = run_job_now(
        "spine_train",
        {"takes": [takes[0].pk, takes[1].pk], "test_takes": [takes[2].pk]},
        researcher,
    )
    assert train.state == "succeeded", train.error
    metrics = train.result["metrics"]
    page = researcher_page
    page.goto(f"{live_server.url}/jobs/{train.pk}/")
    page.wait_for_function("() => window.__jobPage && window.__jobPage.ready", timeout=30000)
    learners = page.eval_on_selector_all(
        "#learner-table tbody tr", "rows => rows.map(r => r.dataset.learner)"
    )
    assert set(learners) == set(metrics["test_mse"]) | set(metrics["train_mse"])
    selected = page.eval_on_selector_all(
        "#learner-table tr.is-selected", "rows => rows.map(r => r.dataset.learner)"
    )
    assert selected == [metrics["selected"]]
    tables = page.eval_on_selector_all(".metric-table", "ts => ts.map(t => t.dataset.table)")
    assert tables == [name for name, rows in metrics["tables"].items() if rows]
    assert metrics["units"] in page.inner_text("#spine-units")
    page.screenshot(path="/tmp/ems-e2e-job-spine_train.png", full_page=True)

    rec = run_job_now("spine_reconstruct", {"model": train.result["model"], "take": takes[2].pk})
    assert rec.state == "succeeded", rec.error
    page.goto(f"{live_server.url}/jobs/{rec.pk}/")
    page.wait_for_function("() => window.__jobPage && window.__jobPage.ready", timeout=30000)
    assert page.get_attribute("#open-spine", "href") == f"/spine/{rec.result['take']}/"
    page.click("#open-spine")
    page.wait_for_function(
        "() => window.__spine && window.__spine.state !== 'loading'", timeout=30000
    )
    assert page.evaluate("() => __spine.state") == "ready"
    assert page.evaluate("() => __spine.rigidTake") == str(takes[2].pk)

    # spine_exaggerate's job page: one row of ranges per spine segment, input vs result.
    ex = run_job_now("spine_exaggerate", {"take": takes[0].pk, "c": 1.5})
    assert ex.state == "succeeded", ex.error
    page.goto(f"{live_server.url}/jobs/{ex.pk}/")
    page.wait_for_function("() => window.__jobPage && window.__jobPage.ready", timeout=30000)
    segments = page.eval_on_selector_all(
        "#ranges-table tbody tr", "rows => rows.map(r => r.dataset.segment)"
    )
    assert segments == ex.result["segments"]
    assert page.js_errors == []


def test_an_exaggerated_take_opens_at_its_own_c_against_the_neutral_spine(
    researcher_page, live_server, researcher
):
    if not _spine_endpoint_exists():
        pytest.skip("GET /api/takes/{id}/spine/ is not routed yet (helper A's spine read API)")
    from tests.jobs.spine_fixtures import make_deformable_take

    take = make_deformable_take(researcher, c=1.5)
    page = researcher_page
    neutral_fetches: list[str] = []
    page.on("request", lambda r: neutral_fetches.append(r.url) if "c=0.5" in r.url else None)
    page.goto(f"{live_server.url}/spine/{take.pk}/")
    page.wait_for_function(
        "() => window.__spine && window.__spine.state !== 'loading'", timeout=30000
    )
    state = page.evaluate(
        "() => ({state: __spine.state, c: __spine.c, preview: __spine.preview,"
        " refs: document.querySelectorAll('#chart-length-ratios path.ref-line').length,"
        " lines: __spine.charts.length_ratios.lines, segments: __spine.segments.length})"
    )
    assert state["state"] == "ready", state
    assert state["c"] == 1.5 and state["preview"]["c"] == 1.5, state
    assert neutral_fetches, "the neutral spine (c=0.5) was not fetched"
    assert state["lines"] == state["segments"] and state["refs"] == state["segments"], state
    # Back to neutral: the preview goes, the neutral spine is drawn alone.
    page.click("#btn-neutral")
    page.wait_for_function("() => __spine.preview === null", timeout=10000)
    assert page.evaluate("() => __spine.c") == 0.5
    assert page.evaluate("() => __spine.curves.preview") == 0
    assert page.js_errors == []


def test_the_spine_page_has_the_take_viewers_login_and_role_rules(client, django_user_model):
    from django.contrib.auth.models import Group

    r = client.get("/spine/5/")
    assert r.status_code == 302 and "/login/" in r["Location"]
    nobody = django_user_model.objects.create_user("no-role", password="x-Test-pw-9")
    client.force_login(nobody)
    assert client.get("/spine/5/").status_code == 403
    viewer = django_user_model.objects.create_user("a-viewer", password="x-Test-pw-9")
    viewer.groups.add(Group.objects.get_or_create(name="viewer")[0])
    client.force_login(viewer)
    r = client.get("/spine/5/")
    assert r.status_code == 200
    assert b"assets/spine.js" in r.content and b"assets/spine.css" in r.content
    assert client.get("/viewer/").status_code == 200  # same rule as the take viewer


def test_spine_links_show_only_for_takes_a_spine_job_can_use(
    researcher_page, live_server, researcher
):
    from motionlab import synthetic
    from motions import services
    from motions.models import Take
    from tests.jobs.spine_fixtures import make_rigid_cmu_take

    usable = make_rigid_cmu_take(researcher)
    unknown_rig = services.create_take_from_motion(
        motion=synthetic.phrase("walk", seconds=1.0),
        meta=services.TakeMeta(name="synthetic humanoid"),
        source=Take.Source.SYNTHETIC,
    )
    page = researcher_page
    page.goto(f"{live_server.url}/takes/")
    page.wait_for_selector(f'tr[data-take="{unknown_rig.pk}"]')
    page.wait_for_selector(f'tr[data-take="{usable.pk}"] a.spine-link')
    assert page.locator(f'tr[data-take="{unknown_rig.pk}"] a.spine-link').count() == 0
    page.goto(f"{live_server.url}/viewer/?takes={usable.pk},{unknown_rig.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)
    hrefs = page.eval_on_selector_all(
        "#take-legend a.legend-spine:not(.legend-annotate)",
        "as => as.map(a => a.getAttribute('href'))",
    )
    assert hrefs == [f"/spine/{usable.pk}/"]
    assert page.js_errors == []
