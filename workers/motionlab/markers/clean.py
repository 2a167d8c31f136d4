"""The whole clean-up of a marker capture (5.1.2): fill the gaps, then remove the jitter.

Filtering is zero-phase: a Butterworth low-pass run forwards and backwards
(:func:`motionlab.signal.cleaning.lowpass`), or the constant-velocity Kalman filter with its
Rauch-Tung-Striebel smoother (:func:`motionlab.signal.cleaning.kalman_smooth`). When no cut-off
is given it comes from Winter's residual analysis (:func:`residual_cutoff`). Samples still
missing after the fill stay missing; each run of visible samples is filtered on its own, and a
run too short for the filter's edge padding is left as captured.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionlab.signal.cleaning import kalman_smooth, lowpass

from .fill import FillResult, fill_markers
from .gaps import missing_mask

__all__ = [
    "FILTERS",
    "CleanResult",
    "clean_markers",
    "filter_markers",
    "residual_cutoff",
    "residuals",
]

FloatArray = NDArray[np.float64]

FILTERS = ("butterworth", "kalman", "none")


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(padded)
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def _lowpass_runs(P: FloatArray, cutoff_hz: float, fs: float, order: int) -> FloatArray:
    """Butterworth on every visible run of every marker long enough for the filter."""
    out = P.copy()
    pad = 3 * (2 * int(np.ceil(order / 2)) + 1)
    visible = ~missing_mask(P)
    complete = visible.all(axis=0)
    if complete.any() and P.shape[0] > pad:  # one call for every marker that has no gap
        out[:, complete] = lowpass(P[:, complete], cutoff_hz, fs, order)
    for m in np.flatnonzero(~complete):
        for s, e in _runs(visible[:, m]):
            if e - s > pad:
                out[s:e, m] = lowpass(P[s:e, m], cutoff_hz, fs, order)
    return out


def residuals(P: FloatArray, fs: float, cutoffs: FloatArray, order: int = 2) -> FloatArray:
    """Winter's residual ``R(fc)``: RMS difference between the data and its low-pass at each
    cut-off, over every visible sample (all markers and coordinates pooled)."""
    visible = ~missing_mask(P)
    out = np.empty(len(cutoffs))
    for i, fc in enumerate(cutoffs):
        f = _lowpass_runs(P, float(fc), fs, order)
        d = (P - f)[visible]
        out[i] = np.sqrt(np.mean(d**2)) if d.size else np.nan
    return out


def residual_cutoff(positions: Any, fs: float, order: int = 2) -> dict[str, Any]:
    """The cut-off by Winter's residual analysis (Winter, *Biomechanics and Motor Control of
    Human Movement*, 2.2.4.4).

    Above the signal's band the residual ``R(fc)`` is what the filter removes of the noise;
    for white noise its square is a straight line in ``fc`` that falls to zero at the Nyquist
    frequency, and extended back to ``fc = 0`` it meets the axis at the noise variance ``a²``
    (Winter fits the line to ``R`` itself; its curvature there biases ``a`` upwards and the
    cut-off down). The chosen cut-off is the lowest one whose residual is no more than ``a``:
    below it the filter would remove signal as well. The line is fitted over cut-offs between
    ``0.25 fs`` and ``0.45 fs``.

    Returns ``{"cutoff_hz", "noise_rms", "cutoffs", "residuals"}`` (the curve, for a plot).
    """
    P = np.asarray(positions, dtype=np.float64)
    if P.ndim != 3 or P.shape[-1] != 3:
        raise ValueError(f"positions must have shape (T, M, 3); got {P.shape}")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a positive number; got {fs!r}")
    step = max(round(fs / 120.0, 2), 0.25)
    cutoffs = np.arange(step, 0.45 * fs + 1e-9, step)
    R = residuals(P, fs, cutoffs, order)
    high = cutoffs >= 0.25 * fs
    # White noise of variance s² leaves s² (1 - fc / (fs/2)) in the residual's *square*: a
    # straight line in fc there, whose intercept is the noise variance.
    slope, intercept = np.polyfit(cutoffs[high], R[high] ** 2, 1)
    a = float(np.sqrt(max(intercept, 0.0)))
    below = np.flatnonzero(a >= R)
    fc = float(cutoffs[below[0]]) if below.size else float(cutoffs[-1])
    return {
        "cutoff_hz": fc,
        "noise_rms": a,
        "cutoffs": cutoffs,
        "residuals": R,
        "slope": float(slope),
    }


def filter_markers(
    positions: Any,
    fs: float,
    kind: str = "butterworth",
    cutoff_hz: float | None = None,
    order: int = 4,
) -> tuple[FloatArray, dict[str, Any]]:
    """Zero-phase filtering of marker trajectories ``(T, M, 3)`` (NaN = missing, kept).

    ``butterworth`` needs ``cutoff_hz`` in ``(0, fs/2)``; without one it is chosen by
    :func:`residual_cutoff`. ``kalman`` takes the measurement noise from the same analysis
    (``noise_rms²``) and the process noise from the data's accelerations. Returns the filtered
    array and what was done: ``{"type", "order", "cutoff_hz", "cutoff_source": "given" |
    "residual analysis", "noise_rms"?, "analysis"?}`` (``analysis``: the residual curve,
    ``{"cutoffs", "residuals"}`` arrays, when the cut-off was chosen).
    """
    P = np.asarray(positions, dtype=np.float64)
    if kind not in FILTERS:
        raise ValueError(f"filter type must be one of {', '.join(FILTERS)}; got {kind!r}")
    if kind == "none":
        return P.copy(), {"type": "none"}
    if cutoff_hz is not None and not 0 < cutoff_hz < fs / 2:
        raise ValueError(
            f"cutoff_hz must lie in (0, {fs / 2:g}) (the Nyquist frequency); got {cutoff_hz}"
        )
    info: dict[str, Any] = {"type": kind, "order": int(order)}
    analysis: dict[str, Any] | None = None
    if cutoff_hz is None or kind == "kalman":
        analysis = residual_cutoff(P, fs)
    if kind == "butterworth":
        if cutoff_hz is None:
            assert analysis is not None
            cutoff_hz = float(analysis["cutoff_hz"])
            info.update(cutoff_source="residual analysis", noise_rms=analysis["noise_rms"])
            info["analysis"] = {"cutoffs": analysis["cutoffs"], "residuals": analysis["residuals"]}
        else:
            info["cutoff_source"] = "given"
        info["cutoff_hz"] = float(cutoff_hz)
        return _lowpass_runs(P, float(cutoff_hz), fs, int(order)), info
    assert analysis is not None
    dt = 1.0 / fs
    noise = max(float(analysis["noise_rms"]), 1e-6)
    acc = np.diff(P, n=2, axis=0) / dt**2
    q = float(np.nanvar(acc)) * dt if np.isfinite(acc).any() else 1.0
    out = kalman_smooth(P, dt, max(q, 1e-9), noise**2)
    out[missing_mask(P)] = np.nan
    info.update(measurement_noise=noise**2, process_noise=q, noise_rms=noise)
    info.pop("order")
    return out, info


@dataclass
class CleanResult:
    """The cleaned positions, the fill's record and the filter's."""

    positions: FloatArray
    fill: FillResult
    filter: dict[str, Any] = field(default_factory=dict)


def clean_markers(
    positions: Any,
    labels: tuple[str, ...] | list[str],
    rate: float,
    fill: str = "auto",
    max_gap: int | None = None,
    filter_type: str = "butterworth",
    cutoff_hz: float | None = None,
    order: int = 4,
    markers: list[str] | None = None,
    seed: int = 0,
) -> CleanResult:
    """Fill (:func:`~motionlab.markers.fill.fill_markers`), then filter (:func:`filter_markers`)
    the chosen ``markers`` (all by default; the others are returned as captured)."""
    P = np.asarray(positions, dtype=np.float64)
    filled = fill_markers(P, labels, rate, fill, max_gap, markers, seed=seed)
    index = {lab: i for i, lab in enumerate(labels)}
    cols = [index[x] for x in markers] if markers else list(range(P.shape[1]))
    out = filled.positions.copy()
    smooth, info = filter_markers(out[:, cols], rate, filter_type, cutoff_hz, order)
    out[:, cols] = smooth
    return CleanResult(positions=out, fill=filled, filter=info)
