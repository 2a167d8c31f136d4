"""Temporal filter, smoother and squash-and-stretch exaggeration (dissertation 8.3)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab.io import read_c3d
from motionlab.spine.exaggeration import exaggerate, exaggerate_deviation, spine_angles
from motionlab.spine.representation import SpineRepresentation, decode, take_from_markers
from motionlab.spine.ukf import filter_spine, jitter, smooth_spine
from tests.conftest import data_files


def noisy_spine(T: int = 240, seed: int = 0) -> tuple[SpineRepresentation, SpineRepresentation]:
    """SYNTHETIC: a smooth 3-segment spine and a jittery per-frame estimate of it."""
    rng = np.random.default_rng(seed)
    t = np.arange(T) / 120
    L = 1 + 0.05 * np.sin(2 * np.pi * 0.8 * t)[:, None] * np.ones(3)
    logs = 0.2 * np.stack([np.sin(2 * np.pi * 0.5 * t + k) for k in range(9)], 1).reshape(T, 3, 3)
    truth = SpineRepresentation.from_parts(L, rot.exp(logs), 1 / 120)
    noisy = SpineRepresentation.from_parts(
        L + 0.01 * rng.standard_normal(L.shape),
        rot.exp(logs + 0.02 * rng.standard_normal(logs.shape)),
        1 / 120,
    )
    return truth, noisy


def _err(a: SpineRepresentation, b: SpineRepresentation) -> float:
    return float(
        np.mean((a.lengths - b.lengths) ** 2) + np.mean(rot.distance(a.rotations, b.rotations) ** 2)
    )


def _positions(rep: SpineRepresentation) -> np.ndarray:
    from motionlab.spine.representation import SpineBase

    base = SpineBase(np.array([-1, 0, 1, 2]), np.full(3, 0.2), rot.identity(3))
    T = rep.n_frames
    return decode(rep, base, np.zeros((T, 3)), rot.identity(T))


def test_the_causal_ukf_cuts_jitter_and_error_of_a_noisy_estimate() -> None:
    truth, noisy = noisy_spine()
    f = filter_spine(noisy)
    assert jitter(_positions(f)) < 0.3 * jitter(_positions(noisy))
    assert _err(f, truth) < _err(noisy, truth)


def test_the_ukf_is_causal() -> None:
    _, noisy = noisy_spine()
    a = filter_spine(noisy)
    cut = SpineRepresentation(*(x[:100] for x in (
        noisy.lengths, noisy.rotations, noisy.length_velocity, noisy.length_acceleration,
        noisy.angular_velocity, noisy.angular_acceleration)), noisy.frame_time)  # fmt: skip
    b = filter_spine(cut)
    assert_allclose(a.lengths[:99], b.lengths[:99], atol=1e-12)


def test_the_smoother_removes_noise() -> None:
    truth, noisy = noisy_spine()
    s = smooth_spine(noisy, 4.0)
    assert _err(s, truth) < 0.5 * _err(noisy, truth)


def test_exaggeration_is_neutral_at_one_half_and_the_variant_at_gain_one() -> None:
    truth, _ = noisy_spine()
    for out in (exaggerate(truth, 0.5), exaggerate_deviation(truth, 1.0)):
        assert_allclose(out.lengths, truth.lengths, atol=1e-6)
        assert_allclose(rot.distance(out.rotations, truth.rotations), 0, atol=1e-6)


def test_the_recursion_is_the_fir_filter_derived_in_the_docstring() -> None:
    _truth, noisy = noisy_spine()
    c = 3.0
    out = exaggerate(noisy, c)
    L = noisy.lengths
    d = np.vstack([np.zeros((1, L.shape[1])), np.diff(L, axis=0)])
    assert_allclose(out.lengths, L + (c - 0.5) * d, atol=1e-9)


def test_bad_inputs_raise_value_errors() -> None:
    with pytest.raises(ValueError, match="SpineRepresentation"):
        filter_spine(np.zeros((3, 3)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="points"):
        jitter(np.zeros((2, 3)))


@pytest.mark.parametrize("path", data_files("cmu-mocap-c3d-extra/85_02.c3d"), ids=lambda p: p.name)
def test_amplification_widens_ratio_and_angle_ranges_monotonically_on_real_data(
    motion_data_dir, path
) -> None:
    rep = take_from_markers(read_c3d(path)).rep

    def ranges(r: SpineRepresentation) -> tuple[float, float]:
        return float(np.ptp(r.lengths, axis=0).mean()), float(
            np.ptp(spine_angles(r), axis=0).mean()
        )

    for knob, values in ((exaggerate, (0.5, 2.0, 8.0)), (exaggerate_deviation, (1.0, 1.5, 2.5))):
        rs = [ranges(knob(rep, v)) for v in values]
        for k in range(2):
            assert rs[0][k] < rs[1][k] < rs[2][k], (knob.__name__, rs)
    # Below one half (towards 0) the literal recursion diminishes the ratios.
    assert ranges(exaggerate(rep, 0.0))[0] < ranges(rep)[0]


@pytest.mark.parametrize(
    "path", data_files("cmu-mocap-c3d-extra/cmu_02_05.c3d"), ids=lambda p: p.name
)
def test_on_short_takes_the_bend_axes_follow_the_knob_more_reliably_than_the_bend_angle(
    motion_data_dir, path
) -> None:
    """Short 30 fps windows (38 frames, the length of a reconstructed Bandai take on which a
    reviewer saw one segment's bend angle narrow at c = 1.5). The bend angle is the length of
    the per-axis rotation vector, so it folds where a segment passes its rest direction.
    Measured on 02_05's 12 windows x 4 knob steps: per-axis ranges widen on 46 of 48, the bend
    angle's on 43 (over the CMU captures 01, 85 and 02: 238 and 223 of 240). Whole captures
    widen on both measures (the test above and the spine_exaggerate job tests)."""
    from motionlab.spine.exaggeration import spine_axis_angles
    from motionlab.spine.pipeline import exaggerate_spine

    rep = take_from_markers(read_c3d(path)).rep
    axis_ok = angle_ok = steps = 0
    for start in range(0, rep.n_frames - 4 * 39, 4 * 37):
        cut = slice(start, start + 4 * 38, 4)
        short = SpineRepresentation.from_parts(
            rep.lengths[cut], rep.rotations[cut], rep.frame_time * 4
        )
        prev = None
        for c in (0.5, 0.75, 1.0, 1.5, 2.0):
            out = exaggerate_spine(short, c, "stable")
            axes, bend = np.ptp(spine_axis_angles(out), axis=0), np.ptp(spine_angles(out), axis=0)
            if prev is not None:
                moving = prev[0] > 1e-6
                steps += 1
                axis_ok += bool(np.all(axes[moving] > prev[0][moving]))
                angle_ok += bool(np.all(bend > prev[1]))
            prev = (axes, bend)
    assert steps >= 40
    assert axis_ok >= 0.95 * steps and axis_ok > angle_ok, (axis_ok, angle_ok, steps)
