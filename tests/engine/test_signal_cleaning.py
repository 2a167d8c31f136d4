"""Specifications of motionlab.signal.cleaning (dissertation 5.1.1-5.1.2)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab.signal import cleaning

FS = 120.0
DT = 1.0 / FS


def smooth_markers(T: int = 600, M: int = 4) -> np.ndarray:
    """Synthetic, smooth marker trajectories (T, M, 3) in millimetres."""
    t = np.arange(T) * DT
    freqs = np.array([0.4, 0.7, 1.1])
    phases = np.arange(M)[:, None] * 0.5 + np.arange(3)[None, :] * 0.3
    return 300.0 * np.sin(2 * np.pi * freqs[None, None, :] * t[:, None, None] + phases[None])


# ------------------------------------------------------------------------------- fill_gaps


def test_fill_gaps_reproduces_a_smooth_trajectory_within_tolerance() -> None:
    truth = smooth_markers()
    x = truth.copy()
    x[100:115, 0, :] = np.nan  # a 15-frame occlusion of marker 0
    x[300:320, 2, :] = np.nan
    x[400:405, 3, 1] = np.nan  # a single coordinate missing
    filled = cleaning.fill_gaps(x, max_gap=30)
    assert not np.isnan(filled).any()
    assert_allclose(filled, truth, atol=1.5)  # 1.5 mm (0.5 %) over 20 frames of a 300 mm swing
    assert_allclose(filled[400:405, 3], truth[400:405, 3], atol=0.01)
    assert_allclose(filled[~np.isnan(x)], truth[~np.isnan(x)])  # valid samples untouched


def test_fill_gaps_leaves_long_and_edge_gaps_missing() -> None:
    x = smooth_markers(T=300, M=1)[:, 0, :].copy()
    x[:5] = np.nan  # leading edge gap
    x[100:160] = np.nan  # 60 frames, longer than max_gap
    x[200:210] = np.nan  # short interior gap
    x[-3:] = np.nan  # trailing edge gap
    filled = cleaning.fill_gaps(x, max_gap=20)
    assert np.isnan(filled[:5]).all() and np.isnan(filled[-3:]).all()
    assert np.isnan(filled[100:160]).all()
    assert not np.isnan(filled[200:210]).any()


@pytest.mark.parametrize("method", ["spline", "pchip", "linear"])
def test_fill_gaps_methods_fill_a_linear_ramp_exactly(method: str) -> None:
    x = np.linspace(0.0, 10.0, 50)[:, None] * np.array([1.0, -2.0])
    gappy = x.copy()
    gappy[20:25] = np.nan
    assert_allclose(cleaning.fill_gaps(gappy, max_gap=5, method=method), x, atol=1e-9)


def test_fill_gaps_does_not_modify_its_input_and_rejects_bad_arguments() -> None:
    x = np.array([0.0, np.nan, 2.0])
    cleaning.fill_gaps(x)
    assert np.isnan(x[1])
    with pytest.raises(ValueError, match="max_gap"):
        cleaning.fill_gaps(x, max_gap=0)
    with pytest.raises(ValueError, match="method"):
        cleaning.fill_gaps(x, method="cubic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="scalar"):
        cleaning.fill_gaps(3.0)


# --------------------------------------------------------------------------------- lowpass


def test_butterworth_is_zero_phase_for_a_sine_below_cutoff() -> None:
    t = np.arange(2400) * DT
    x = np.sin(2 * np.pi * 1.0 * t)
    y = cleaning.lowpass(x, cutoff_hz=6.0, fs=FS)
    inner = slice(240, -240)  # away from the edge transients
    assert_allclose(y[inner], x[inner], atol=2e-3)  # same phase and amplitude
    # Cross-correlation peaks at zero lag: no delay.
    lags = np.arange(-20, 21)
    xc = [np.dot(x[inner], np.roll(y, lag)[inner]) for lag in lags]
    assert lags[int(np.argmax(xc))] == 0


def test_butterworth_attenuates_above_cutoff() -> None:
    t = np.arange(2400) * DT
    high = np.sin(2 * np.pi * 30.0 * t)
    y = cleaning.lowpass(np.stack([high, 2 * high], axis=1), cutoff_hz=6.0, fs=FS)
    assert np.abs(y[240:-240]).max() < 1e-3


def test_lowpass_rejects_nan_bad_cutoff_and_too_short_signals() -> None:
    x = np.zeros(100)
    with pytest.raises(ValueError, match="NaN"):
        cleaning.lowpass(np.where(np.arange(100) == 5, np.nan, x), 6.0, FS)
    with pytest.raises(ValueError, match="cutoff_hz"):
        cleaning.lowpass(x, 60.0, FS)
    with pytest.raises(ValueError, match="frames"):
        cleaning.lowpass(np.zeros(10), 6.0, FS)


# -------------------------------------------------------------------------- moving_average


def test_moving_average_is_centred_and_keeps_a_line() -> None:
    x = np.arange(20, dtype=float)
    y = cleaning.moving_average(x, 5)
    assert_allclose(y[2:-2], x[2:-2])  # a centred window does not shift a ramp
    assert_allclose(y[0], np.mean(x[:3]))  # truncated window at the start


def test_moving_average_skips_nan_samples() -> None:
    x = np.array([1.0, np.nan, 3.0, 5.0, np.nan, np.nan, np.nan])
    y = cleaning.moving_average(x, 3)
    assert_allclose(y[:5], [1.0, 2.0, 4.0, 4.0, 5.0])
    assert np.isnan(y[5:]).all()
    with pytest.raises(ValueError, match="odd"):
        cleaning.moving_average(x, 4)


# ---------------------------------------------------------------------------- kalman_smooth


def noisy_constant_velocity_track(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    T = 1200
    t = np.arange(T) * DT
    start = np.array([[0.0, 100.0, 1000.0], [50.0, -20.0, 900.0]])
    velocity = np.array([[300.0, -50.0, 10.0], [0.0, 120.0, -40.0]])  # mm/s
    truth = start[None] + t[:, None, None] * velocity[None]
    return truth, truth + rng.normal(scale=2.0, size=truth.shape)


def test_kalman_smoother_reduces_noise_rms_on_a_constant_velocity_track() -> None:
    truth, noisy = noisy_constant_velocity_track()
    smoothed = cleaning.kalman_smooth(noisy, DT, process_noise=10.0, measurement_noise=4.0)
    rms_before = np.sqrt(np.mean((noisy - truth) ** 2))
    rms_after = np.sqrt(np.mean((smoothed - truth) ** 2))
    assert rms_after < 0.25 * rms_before


def test_kalman_smoother_bridges_gaps_by_prediction() -> None:
    truth, noisy = noisy_constant_velocity_track(seed=1)
    gappy = noisy.copy()
    gappy[400:520, 0, :] = np.nan  # a full second of occlusion
    gappy[700:705, 1, 2] = np.nan
    smoothed = cleaning.kalman_smooth(gappy, DT, process_noise=10.0, measurement_noise=4.0)
    assert not np.isnan(smoothed).any()
    assert np.abs(smoothed[400:520, 0] - truth[400:520, 0]).max() < 2.0  # mm
    limited = cleaning.kalman_smooth(gappy, DT, 10.0, 4.0, max_gap=60)
    assert np.isnan(limited[400:520, 0]).all() and not np.isnan(limited[700:705]).any()


def test_kalman_smoother_keeps_edges_missing_unless_asked_to_extrapolate() -> None:
    truth, noisy = noisy_constant_velocity_track(seed=2)
    gappy = noisy.copy()
    gappy[:30, 0, 0] = np.nan
    gappy[-30:, 1, 1] = np.nan
    gappy[:, 1, 0] = np.nan  # a coordinate never seen
    out = cleaning.kalman_smooth(gappy, DT, 10.0, 4.0)
    assert np.isnan(out[:30, 0, 0]).all() and np.isnan(out[-30:, 1, 1]).all()
    assert np.isnan(out[:, 1, 0]).all()
    ext = cleaning.kalman_smooth(gappy, DT, 10.0, 4.0, edges="extrapolate")
    assert np.abs(ext[:30, 0, 0] - truth[:30, 0, 0]).max() < 3.0
    assert np.isnan(ext[:, 1, 0]).all()


def test_kalman_smoother_validates_noise_parameters() -> None:
    with pytest.raises(ValueError, match="process_noise"):
        cleaning.kalman_smooth(np.zeros((10, 3)), DT, process_noise=0.0, measurement_noise=1.0)
    with pytest.raises(ValueError, match="dt"):
        cleaning.kalman_smooth(np.zeros((10, 3)), -1.0, 1.0, 1.0)
