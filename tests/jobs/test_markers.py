"""The ``clean_markers`` job: a cleaned copy of a C3D take, with provenance and plots."""

from __future__ import annotations

import numpy as np
import pytest

from learning.models import Job
from motionlab.io import MarkerData
from motions import services
from motions.models import Take
from tests.conftest import data_files, skip_or_fail
from tests.engine.test_markers_fill import cluster_capture

from ..backend.conftest import assert_error_shape
from .helpers import submit

pytestmark = pytest.mark.database


def marker_take(gap: tuple[int, int, int] | None = (5, 100, 140), noise: float = 0.0) -> Take:
    P, labels = cluster_capture(seconds=6.0, fps=60.0)
    if noise:
        P = P + np.random.default_rng(0).normal(scale=noise, size=P.shape)
    if gap:
        m, s, e = gap
        P[s:e, m] = np.nan
    md = MarkerData(labels=tuple(labels), rate=60.0, units="mm", positions=P, first_frame=1)
    return services.create_take_from_markers(
        markers=md, meta=services.TakeMeta(name="raw capture", content="walk")
    )


def test_clean_markers_makes_a_new_take_and_leaves_the_source_alone(researcher):
    src = marker_take()
    before = services.load_markers(src).copy()
    job = submit(researcher, "clean_markers", take=src.pk, fill="rigid", filter={"type": "none"})
    assert job.state == "succeeded", job.error
    r = job.result
    assert r["filled"] == [
        {"marker": src.markers.labels[5], "start": 100, "length": 40, "method": "rigid"}
    ]
    assert r["unfilled"] == [] and r["filter"] == {"type": "none"}
    new = Take.objects.get(pk=r["take"])
    assert new.kind == Take.Kind.MARKERS and new.source == Take.Source.GENERATED
    assert new.provenance["job"] == job.pk and new.provenance["source_takes"] == [src.pk]
    assert list(new.source_takes.values_list("pk", flat=True)) == [src.pk]
    assert new.source_job_id == job.pk and list(new.markers.labels) == list(src.markers.labels)
    cleaned = services.load_markers(new)
    assert np.isfinite(cleaned[100:140, 5]).all()
    truth, _ = cluster_capture(seconds=6.0, fps=60.0)
    assert np.sqrt(np.mean((cleaned[100:140, 5] - truth[100:140, 5]) ** 2)) < 5.0
    np.testing.assert_array_equal(services.load_markers(src), before)  # unchanged, NaN included
    assert "trajectory-" + src.markers.labels[5] in r["plots"]
    # The new take's page has a gap report too, now without the gap.
    gaps = researcher.get(f"/api/takes/{new.pk}/gaps/").json()
    assert gaps["fraction_missing"] == 0.0


def test_auto_with_the_default_filter_reports_the_chosen_cutoff(researcher):
    src = marker_take(noise=1.0)
    job = submit(researcher, "clean_markers", take=src.pk)
    assert job.state == "succeeded", job.error
    r = job.result
    assert r["filled"][0]["method"] in ("rigid", "pca", "pattern", "spline", "linear")
    assert (
        r["filter"]["type"] == "butterworth" and r["filter"]["cutoff_source"] == "residual analysis"
    )
    assert 0 < r["filter"]["cutoff_hz"] < 30
    plots = researcher.get(f"/api/jobs/{job.pk}/plots/").json()
    ids = [p["id"] for p in plots.get("plots", plots if isinstance(plots, list) else [])]
    assert "residual-analysis" in ids


def test_gaps_over_max_gap_are_listed_unfilled(researcher):
    src = marker_take(gap=(3, 60, 200))  # 140 frames, 2.3 s
    job = submit(
        researcher,
        "clean_markers",
        take=src.pk,
        fill="spline",
        max_gap=1.0,
        filter={"type": "none"},
    )
    assert job.state == "succeeded", job.error
    assert job.result["filled"] == []
    (u,) = job.result["unfilled"]
    assert (u["start"], u["length"]) == (60, 140) and "max_gap" in u["reason"]


def _refused(client, params, field):
    takes, jobs = Take.objects.count(), Job.objects.count()
    r = client.post("/api/jobs/", {"type": "clean_markers", "params": params}, format="json")
    error = assert_error_shape(r, 400)
    assert Take.objects.count() == takes and Job.objects.count() == jobs
    assert field in str(error["fields"]), error
    return error


def test_bad_input_is_a_400_with_nothing_written(researcher, take):
    src = marker_take()
    err = _refused(researcher, {"take": take.pk}, "take")
    assert "skeleton" in str(err["fields"])
    err = _refused(researcher, {"take": src.pk, "max_gap": 60.0}, "max_gap")
    assert "longer than the take" in str(err["fields"])
    err = _refused(
        researcher,
        {"take": src.pk, "filter": {"type": "butterworth", "cutoff_hz": 30.0}},
        "cutoff_hz",
    )
    assert "Nyquist" in str(err["fields"])
    err = _refused(researcher, {"take": src.pk, "markers": ["NOPE"]}, "markers")
    assert "NOPE" in str(err["fields"])
    _refused(researcher, {"take": src.pk, "fill": "magic"}, "fill")
    _refused(researcher, {"take": src.pk, "filter": {"type": "magic"}}, "filter")
    _refused(researcher, {"take": src.pk, "filter": {"cutof_hz": 6}}, "filter")


@pytest.mark.parametrize("role", ["viewer", "laban_expert"])
def test_only_researchers_and_admins_clean_takes(client_for, role):
    src = marker_take()
    r = client_for(role).post(
        "/api/jobs/", {"type": "clean_markers", "params": {"take": src.pk}}, format="json"
    )
    assert_error_shape(r, 403)


def test_cleaning_a_real_capture_fills_its_interior_gaps():
    files = data_files("dart-c3d-samples/nick_freeform_001.c3d")
    if not files:
        skip_or_fail("the shared DART C3D capture nick_freeform_001 is absent (MOTION_DATA_DIR)")
    from motionlab.io import read_c3d
    from motionlab.markers.clean import clean_markers
    from motionlab.markers.gaps import find_gaps

    md = read_c3d(files[0])
    interior = [g for g in find_gaps(md.positions) if not g.edge and g.length <= 60]
    counts = np.bincount([g.marker for g in interior], minlength=md.n_markers)
    chosen = [md.labels[m] for m in np.argsort(counts)[-3:]]
    res = clean_markers(
        md.positions,
        md.labels,
        md.rate,
        fill="auto",
        max_gap=60,
        filter_type="none",
        markers=chosen,
    )
    expected = sum(counts[md.labels.index(c)] for c in chosen)
    assert len(res.fill.filled) + len(res.fill.unfilled) >= expected > 0
    for g in res.fill.filled:
        m = md.labels.index(g["marker"])
        assert np.isfinite(res.positions[g["start"] : g["start"] + g["length"], m]).all()
    assert len(res.fill.filled) >= 0.9 * expected
