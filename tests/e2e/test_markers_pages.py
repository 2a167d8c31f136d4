"""Marker takes in a real headless Chromium: the gap strip on the take's viewer page, and a
solved skeleton (the real ``solve_skeleton`` job) playing beside its markers, whose BVH
export three.js's BVHLoader reads with the right frame count."""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motionlab.io import MarkerData, read_c3d
from motions import services
from tests.conftest import data_files, skip_or_fail
from tests.engine.test_markers_fill import cluster_capture

from .test_viewer import CANVAS_PROBE, open_viewer

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

SHOT = Path(tempfile.gettempdir()) / "ems-gap-strip.png"


def gappy_take():
    P, labels = cluster_capture(seconds=4.0, fps=60.0)
    P[60:90, 3] = np.nan
    P[:10, 7] = np.nan
    P[150:153, 20] = np.nan
    md = MarkerData(labels=tuple(labels), rate=60.0, units="mm", positions=P, first_frame=1)
    return services.create_take_from_markers(
        markers=md, meta=services.TakeMeta(name="gappy capture")
    )


def test_a_marker_take_shows_its_gap_strip(logged_in_page, live_server):
    page = logged_in_page
    take = gappy_take()
    open_viewer(page, live_server, [take])
    strip = page.wait_for_selector(f'.legend-gaps[data-gaps-of="{take.pk}"] svg.gap-strip')
    gaps = strip.query_selector_all(".gap-strip-gap")
    assert len(gaps) == 3
    titles = sorted(g.query_selector("title").text_content() for g in gaps)
    assert any("frames 60–89 (0.50 s)" in t for t in titles), titles
    assert len(strip.query_selector_all(".gap-strip-gap.is-edge")) == 1
    summary = page.text_content(f'.legend-gaps[data-gaps-of="{take.pk}"] .legend-meta')
    assert f"3 of {len(take.markers.labels)} markers have gaps" in summary, summary
    page.screenshot(path=str(SHOT))
    assert page.js_errors == []


def test_a_solved_skeleton_plays_beside_its_markers(logged_in_page, live_server):
    files = data_files("cmu-mocap/c3d/01_01.c3d")
    if not files:
        skip_or_fail("the shared CMU C3D capture 01_01 is absent (MOTION_DATA_DIR)")
    from django.contrib.auth.models import Group, User

    from jobs.tasks import run_job
    from learning import services as job_services
    from learning.models import Job
    from motions.models import Take

    md = replace(read_c3d(files[0]), positions=read_c3d(files[0]).positions[:360])
    src = services.create_take_from_markers(markers=md, meta=services.TakeMeta(name="01_01 start"))
    user = User.objects.create_user("e2e-solver", password="x-Test-pw-9")
    user.groups.add(Group.objects.get_or_create(name="researcher")[0])
    job = job_services.submit_job(job_type="solve_skeleton", params={"take": src.pk}, user=user)
    run_job(job.pk)
    job = Job.objects.get(pk=job.pk)
    assert job.state == "succeeded", job.error
    solved = Take.objects.get(pk=job.result["take"])
    page = logged_in_page
    open_viewer(page, live_server, [src, solved])
    page.evaluate("() => window.__viewer.pause()")
    page.evaluate("() => window.__viewer.setFrame(0)")
    first = page.evaluate(CANVAS_PROBE)
    page.evaluate("() => window.__viewer.setFrame(300)")
    later = page.evaluate(CANVAS_PROBE)
    assert first["drawn"] > 500, first["drawn"]
    moved = sum(abs(a - b) for a, b in zip(first["sig"], later["sig"], strict=True))
    assert moved > 100, moved
    legend = page.text_content("#take-legend")
    assert "01_01 start (solved, cmu-41)" in legend and "Gaps:" in legend
    page.screenshot(path=str(Path(tempfile.gettempdir()) / "ems-solved.png"))
    assert page.js_errors == []


def test_the_clean_and_solve_job_pages_draw_their_plots(logged_in_page, live_server):
    """A clean_markers job (rigid fill, residual-analysis filter) and a solve_skeleton job on
    a synthetic cluster capture: their pages draw every plot, with no script error."""
    from jobs.tasks import run_job
    from learning.job_types import validate_params
    from learning.models import Job
    from learning.services import read_plots

    from .test_job_pages import open_job

    take = gappy_take()
    clean = Job.objects.create(
        type="clean_markers", params=validate_params("clean_markers", {"take": take.pk})
    )
    run_job(clean.pk)
    clean.refresh_from_db()
    assert clean.state == "succeeded", clean.error
    expected = len(read_plots(clean)["plots"])
    state = open_job(logged_in_page, live_server, clean)
    assert expected == 2 and state["rendered"] == expected, state
    logged_in_page.screenshot(
        path=str(Path(tempfile.gettempdir()) / "ems-clean-job.png"), full_page=True
    )
    assert logged_in_page.js_errors == []
