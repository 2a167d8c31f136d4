"""Specification of the gap report (motionlab.markers.gaps)."""

from __future__ import annotations

import numpy as np
import pytest

from motionlab.io import read_c3d
from motionlab.markers.gaps import find_gaps, gap_report
from tests.conftest import data_files, skip_or_fail


def _capture(T: int = 100, M: int = 3) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.normal(size=(T, M, 3))


def test_each_gap_is_reported_with_start_length_and_seconds():
    p = _capture()
    p[10:25, 0] = np.nan  # interior, 15 frames
    p[0:4, 1] = np.nan  # leading edge
    p[97:, 1, 2] = np.nan  # one coordinate lost is a lost marker
    report = gap_report(p, ["A", "B", "C"], rate=50.0)
    a, b, c = report["markers"]
    assert a["gaps"] == [
        {"start": 10, "length": 15, "start_s": 0.2, "length_s": 0.3, "edge": False}
    ]
    assert a["fraction_missing"] == pytest.approx(0.15)
    assert [(g["start"], g["length"], g["edge"]) for g in b["gaps"]] == [
        (0, 4, True),
        (97, 3, True),
    ]
    assert b["gap_count"] == 2 and b["longest_s"] == pytest.approx(4 / 50)
    assert c == {
        "label": "C",
        "fraction_missing": 0.0,
        "gap_count": 0,
        "longest_s": 0.0,
        "gaps": [],
    }
    assert report["fraction_missing"] == pytest.approx((15 + 4 + 3) / 300)
    assert report["frame_count"] == 100 and report["rate"] == 50.0


def test_gaps_are_ordered_by_marker_then_frame():
    p = _capture()
    p[50:52, 2] = np.nan
    p[5:7, 2] = np.nan
    p[80, 0] = np.nan
    assert [(g.marker, g.start, g.stop) for g in find_gaps(p)] == [
        (0, 80, 81),
        (2, 5, 7),
        (2, 50, 52),
    ]


def test_it_rejects_bad_shapes_labels_and_rates():
    with pytest.raises(ValueError, match=r"\(T, M, 3\)"):
        gap_report(np.zeros((10, 3)), ["A"], 100.0)
    with pytest.raises(ValueError, match="labels"):
        gap_report(_capture(), ["A"], 100.0)
    with pytest.raises(ValueError, match="rate"):
        gap_report(_capture(), ["A", "B", "C"], 0.0)


def test_the_report_of_a_real_capture_matches_its_missing_samples():
    files = data_files("cmu-mocap/c3d/01_01.c3d")
    if not files:
        skip_or_fail("the shared CMU C3D capture 01_01 is absent (MOTION_DATA_DIR)")
    md = read_c3d(files[0])
    report = gap_report(md.positions, md.labels, md.rate)
    missing = np.isnan(md.positions).any(axis=-1)
    for m, entry in enumerate(report["markers"]):
        assert sum(g["length"] for g in entry["gaps"]) == int(missing[:, m].sum())
    assert report["fraction_missing"] == pytest.approx(float(missing.mean()))
