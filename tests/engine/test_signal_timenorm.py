"""Specifications of motionlab.signal.timenorm (dissertation 7.3)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from motionlab import rotations
from motionlab.signal import timenorm

DT = 1.0 / 120.0


def harmonic_signal(t: np.ndarray, period: float) -> np.ndarray:
    """Mean plus harmonics 1, 2 and 3 of ``period``, two channels."""
    w = 2 * np.pi * t / period
    a = 0.5 + np.cos(w) + 0.3 * np.sin(2 * w + 0.4) - 0.2 * np.cos(3 * w)
    b = -1.0 + 0.7 * np.sin(w) + 0.1 * np.cos(3 * w + 1.0)
    return np.stack([a, b], axis=1)


def rest_move_rest(rest: int = 100, move: int = 300) -> np.ndarray:
    """Angles (T, 2): still, a smooth bell-shaped movement, still again."""
    s = np.linspace(0, 1, move)
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5  # minimum-jerk 0 -> 1
    moving = np.stack([1.2 * ramp, -0.5 * ramp], axis=1)
    return np.concatenate([np.zeros((rest, 2)), moving, np.tile(moving[-1], (rest, 1))])


@pytest.mark.parametrize("length", [2, 50, 1000, 1337])
def test_time_normalization_outputs_the_requested_length(length: int) -> None:
    x = np.random.default_rng(0).normal(size=(321, 3, 2))
    out = timenorm.time_normalize(x, length=length, clip=False)
    assert out.shape == (length, 3, 2)


def test_a_signal_built_from_three_harmonics_is_unchanged() -> None:
    L = 400
    x = harmonic_signal(np.arange(L), period=L)
    for k in (3, 7):
        same = timenorm.time_normalize(x, n_harmonics=k, length=L, clip=False, detrend=False)
        assert_allclose(same, x, atol=1e-12)
    # Resampled to 1000 frames it is the same function on the finer grid.
    fine = timenorm.time_normalize(x, length=1000, clip=False, detrend=False)
    assert_allclose(fine, harmonic_signal(np.linspace(0, L - 1, 1000), period=L), atol=1e-12)


def test_harmonics_beyond_the_cut_are_removed() -> None:
    L = 256
    t = np.arange(L)
    low = np.sin(2 * np.pi * 2 * t / L)
    high = 0.5 * np.sin(2 * np.pi * 12 * t / L)
    out = timenorm.time_normalize(low + high, n_harmonics=7, length=L, clip=False, detrend=False)
    assert_allclose(out, low, atol=1e-12)


def test_detrending_handles_a_phrase_that_does_not_end_where_it_starts() -> None:
    L = 300
    s = np.linspace(0, 1, L)
    x = 2.0 * s + 0.3 * np.sin(2 * np.pi * s)  # net displacement 2
    with_trend = timenorm.time_normalize(x, length=L, clip=False, detrend=True)
    literal = timenorm.time_normalize(x, length=L, clip=False, detrend=False)
    assert np.abs(with_trend - x).max() < 1e-2
    assert np.abs(literal - x).max() > 0.1  # the end-to-start jump rings without detrending


def test_bounds_detection_finds_a_synthetic_rest_move_rest() -> None:
    x = rest_move_rest(rest=100, move=300)
    start, end = timenorm.movement_bounds(x, DT, threshold=0.01)
    # A minimum-jerk movement leaves rest gently, so a few frames pass below the threshold.
    assert 100 <= start <= 110 and 389 <= end <= 399


def test_bounds_detection_works_on_quaternion_takes() -> None:
    angles = rest_move_rest(rest=80, move=200)[:, 0]
    q = rotations.from_axis_angle(np.array([0.0, 0.0, 1.0]), angles)  # (T, 4)
    take = np.stack([q, rotations.identity(len(q))], axis=1)  # (T, 2, 4): one still joint
    start, end = timenorm.movement_bounds(take, DT, threshold=0.01)
    assert 80 <= start <= 90 and 269 <= end <= 279
    single = timenorm.movement_bounds(q, DT, threshold=0.01, kind="quaternion")
    assert single == (start, end)


def test_a_take_that_never_moves_is_rejected() -> None:
    with pytest.raises(ValueError, match="no movement"):
        timenorm.movement_bounds(np.zeros((50, 3)), DT, threshold=0.01)


def test_time_normalization_clips_to_the_movement() -> None:
    x = rest_move_rest(rest=100, move=300)
    out = timenorm.time_normalize(x, clip=True, dt=DT, threshold=0.05)
    start, end = timenorm.movement_bounds(x, DT, 0.05)
    clipped = x[start : end + 1]
    assert out.shape == (1000, 2)
    assert_allclose(out[0], clipped[0], atol=0.02)
    assert_allclose(out[-1], clipped[-1], atol=0.02)
    same = timenorm.time_normalize(x, bounds=(start, end))
    assert_allclose(same, out)
    with pytest.raises(ValueError, match="threshold"):
        timenorm.time_normalize(x)


@settings(max_examples=25, deadline=None)
@given(L=st.integers(8, 400), length=st.integers(2, 500), seed=st.integers(0, 2**32 - 1))
def test_a_constant_or_linear_signal_survives_any_resampling(
    L: int, length: int, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    c, slope = rng.normal(size=2)
    x = c + slope * np.arange(L)
    out = timenorm.time_normalize(x, length=length, clip=False)
    assert_allclose(out, c + slope * np.linspace(0, L - 1, length), atol=1e-9)


def test_time_normalize_validates_its_arguments() -> None:
    x = np.zeros((20, 2))
    with pytest.raises(ValueError, match="length"):
        timenorm.time_normalize(x, length=1, clip=False)
    with pytest.raises(ValueError, match="bounds"):
        timenorm.time_normalize(x, bounds=(5, 50))
    with pytest.raises(ValueError, match="n_harmonics"):
        timenorm.time_normalize(x, n_harmonics=-1, clip=False)
