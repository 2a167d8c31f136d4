"""The issue-20 floors on the shared C3D captures, on a smaller sample than ``make bench``
(tests/bench/bench_markers.py holds the measurement; these tests call the same code)."""

from __future__ import annotations

import pytest

from motionlab.io import read_c3d
from motionlab.spine.markersets import detect_marker_set
from tests.bench.bench_markers import filter_check, gap_errors, rms
from tests.conftest import skip_or_fail

pytestmark = pytest.mark.data

TAKES = ("cmu-mocap/c3d/01_01.c3d", "pycgm-plugingait-samples/Movement_trial.c3d")


def _capture(motion_data_dir, rel):
    path = motion_data_dir / rel
    if not path.is_file():
        skip_or_fail(f"the shared capture {rel} is absent")
    md = read_c3d(path)
    return md, detect_marker_set(md.labels)


@pytest.mark.parametrize("rel", TAKES)
def test_rigid_and_pca_fill_one_second_gaps_at_half_the_spline_error_or_better(
    motion_data_dir, rel
):
    md, ms = _capture(motion_data_dir, rel)
    errs = gap_errors(md, ms, per_marker=2, seconds=(1.0,), methods=("spline", "rigid", "pca"))[1.0]
    spline = rms(errs["spline"])
    assert rms(errs["rigid"]) <= 0.5 * spline, {k: rms(v) for k, v in errs.items()}
    assert rms(errs["pca"]) <= 0.5 * spline, {k: rms(v) for k, v in errs.items()}


def test_auto_is_within_ten_percent_of_the_best_single_method(motion_data_dir):
    md, ms = _capture(motion_data_dir, TAKES[0])
    errs = gap_errors(md, ms, per_marker=1, seconds=(0.5, 1.0), seed=3)
    overall = {m: rms([v for sec in errs for v in errs[sec][m]]) for m in errs[1.0]}
    best = min(v for k, v in overall.items() if k != "auto")
    assert overall["auto"] <= 1.1 * best, overall


def test_the_residual_cutoff_halves_the_error_of_2mm_noise_without_moving_peaks(motion_data_dir):
    md, _ = _capture(motion_data_dir, TAKES[0])
    f = filter_check(md)
    assert f["after"] <= 0.5 * f["before"], f
    assert abs(f["mean_shift"]) <= 0.1 and f["within_one"] >= 0.95, f
    assert f["causal_mean_shift"] > 2.0, f  # what a one-pass filter would do instead
