"""Cleaning of marker and joint trajectories (dissertation 5.1.2, with the Kalman filter of 5.1.1).

5.1.2 lists the clean-up steps a capture needs after tracking: fill short stretches of missing
marker data "with a spline matching the chosen endpoints", and remove jitter either by predicting
the marker's true state "similar to the Kalman filter", by a moving average, or by "a low
bandwidth filter". Each has a function here:

* :func:`fill_gaps` - cubic spline (or linear / PCHIP) over short interior NaN gaps;
* :func:`kalman_smooth` - constant-velocity Kalman filter + Rauch-Tung-Striebel smoother (5.1.1),
  which also bridges gaps by prediction;
* :func:`moving_average` - centred, NaN-aware;
* :func:`lowpass` - zero-phase Butterworth.

All functions work along axis 0 (time) of an array ``(T, ...)``: marker trajectories ``(T, M, 3)``,
flat channels ``(T, D)`` or a single channel ``(T,)``. Every trailing coordinate is treated as an
independent scalar signal. Missing samples are ``NaN``. Inputs are never modified in place.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import interpolate
from scipy import signal as sps

__all__ = ["fill_gaps", "kalman_smooth", "lowpass", "moving_average"]

FloatArray = NDArray[np.float64]


def _as_series(x: ArrayLike, name: str = "x", min_len: int = 1) -> FloatArray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0:
        raise ValueError(f"{name} must have shape (T, ...) with time on axis 0; got a scalar")
    if arr.shape[0] < min_len:
        raise ValueError(f"{name} must have at least {min_len} frames on axis 0; got {arr.shape}")
    if np.isinf(arr).any():
        raise ValueError(f"{name} contains infinite values; mark missing samples with NaN")
    return arr


def _nan_runs(missing: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Start (inclusive) and stop (exclusive) indices of the True runs of a 1-D mask."""
    padded = np.concatenate([[False], missing, [False]]).astype(np.int8)
    edges = np.diff(padded)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def _bridgeable(missing: NDArray[np.bool_], max_gap: int | None) -> NDArray[np.bool_]:
    """Frames of interior gaps no longer than ``max_gap`` (edge gaps are never bridgeable)."""
    out = np.zeros_like(missing)
    starts, stops = _nan_runs(missing)
    T = missing.shape[0]
    for s, e in zip(starts, stops, strict=True):
        if s == 0 or e == T:
            continue
        if max_gap is None or e - s <= max_gap:
            out[s:e] = True
    return out


def fill_gaps(
    x: ArrayLike,
    max_gap: int | None = 30,
    method: Literal["spline", "pchip", "linear"] = "spline",
) -> FloatArray:
    """Fill short interior NaN gaps of trajectories by interpolation (5.1.2).

    The dissertation: "If the missing motion constitutes a minimal number of frames, another
    alternative is to fill the space with a spline matching the chosen endpoints." For every
    coordinate, a spline is fitted through *all* valid samples of that coordinate (so the fill
    matches position and, for the cubic spline, velocity and curvature at both ends of the gap)
    and evaluated in the gaps.

    Parameters
    ----------
    x : (T, ...) array
        Trajectories with time on axis 0, e.g. markers ``(T, M, 3)`` or channels ``(T, D)``.
        Missing samples are ``NaN``; each trailing coordinate is filled independently.
    max_gap : int or None
        Longest gap, in frames, that is filled. ``None`` fills every interior gap.
    method : {"spline", "pchip", "linear"}
        ``"spline"``: cubic spline (``scipy.interpolate.CubicSpline``, not-a-knot ends);
        ``"pchip"``: shape-preserving cubic (no overshoot); ``"linear"``: straight line.

    Returns
    -------
    (T, ...) array
        A copy with the short interior gaps filled.

    Notes
    -----
    Left as NaN, on purpose: gaps longer than ``max_gap`` (a spline over a long occlusion
    invents motion; the dissertation suggests the frequency bands of neighbouring markers for
    those), *edge* gaps before the first or after the last valid sample (extrapolating a cubic
    diverges), and coordinates with fewer than two valid samples. Use :func:`kalman_smooth` to
    bridge long gaps by constant-velocity prediction instead.
    """
    arr = _as_series(x)
    if max_gap is not None and (int(max_gap) != max_gap or max_gap < 1):
        raise ValueError(f"max_gap must be a positive integer or None; got {max_gap!r}")
    if method not in ("spline", "pchip", "linear"):
        raise ValueError(f"method must be 'spline', 'pchip' or 'linear'; got {method!r}")
    T = arr.shape[0]
    flat = arr.reshape(T, -1).copy()
    missing = np.isnan(flat)
    if not missing.any():
        return flat.reshape(arr.shape)
    t = np.arange(T, dtype=np.float64)
    # Markers lose all three coordinates together, so group columns sharing a NaN pattern and
    # fit one multi-column spline per group.
    cols = np.flatnonzero(missing.any(axis=0))
    patterns, inverse = np.unique(missing[:, cols].T, axis=0, return_inverse=True)
    for g, pattern in enumerate(patterns):
        group = cols[np.asarray(inverse).ravel() == g]
        valid = ~pattern
        if valid.sum() < 2:
            continue
        fill = _bridgeable(pattern, None if max_gap is None else int(max_gap))
        if not fill.any():
            continue
        tv, yv = t[valid], flat[np.ix_(valid, group)]
        if method == "spline":
            f = interpolate.CubicSpline(tv, yv, axis=0)
            values = f(t[fill])
        elif method == "pchip":
            values = interpolate.PchipInterpolator(tv, yv, axis=0)(t[fill])
        else:
            values = np.stack([np.interp(t[fill], tv, yv[:, c]) for c in range(len(group))], 1)
        flat[np.ix_(fill, group)] = values
    return flat.reshape(arr.shape)


def _butter_padlen(sos: FloatArray) -> int:
    # scipy's own default for sosfiltfilt (3 * (2 * sections + 1) minus trailing zero taps).
    n_zeros = min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    return 3 * (2 * len(sos) + 1 - n_zeros)


def lowpass(x: ArrayLike, cutoff_hz: float, fs: float, order: int = 4) -> FloatArray:
    """Zero-phase Butterworth low-pass along axis 0 (5.1.2, "a low bandwidth filter").

    A digital Butterworth filter of the given ``order`` (second-order sections,
    ``scipy.signal.butter``) is run forwards and backwards (``scipy.signal.sosfiltfilt``), so the
    output has no phase lag: features stay where they were in time, which matters when
    comparing takes. The forward-backward pass squares the magnitude response, so the gain at
    ``cutoff_hz`` is ``1/2`` (-6 dB) rather than the single pass's ``1/sqrt(2)`` and the roll-off is
    twice as steep (``2 * order``).

    Parameters
    ----------
    x : (T, ...) array
        Signals with time on axis 0. Must not contain NaN (a NaN would spread over the whole
        channel); fill gaps first with :func:`fill_gaps` or :func:`kalman_smooth`.
    cutoff_hz : float
        Cut-off frequency in Hz, ``0 < cutoff_hz < fs / 2``.
    fs : float
        Sampling rate in Hz (120 for the dissertation's captures, 5.1).
    order : int
        Butterworth order, >= 1.

    Raises
    ------
    ValueError
        For NaN input, a cut-off outside ``(0, fs/2)``, or a signal shorter than the filter's
        edge padding (``3 * (2 * ceil(order / 2) + 1)`` frames).
    """
    arr = _as_series(x)
    if not fs > 0:
        raise ValueError(f"fs must be positive; got {fs}")
    if not 0 < cutoff_hz < fs / 2:
        raise ValueError(f"cutoff_hz must lie in (0, fs/2) = (0, {fs / 2}); got {cutoff_hz}")
    if int(order) != order or order < 1:
        raise ValueError(f"order must be a positive integer; got {order!r}")
    if np.isnan(arr).any():
        raise ValueError(
            "x contains NaN; lowpass needs complete signals (fill gaps with fill_gaps or "
            "kalman_smooth first)"
        )
    sos = sps.butter(int(order), cutoff_hz, btype="low", fs=fs, output="sos")
    padlen = _butter_padlen(sos)
    if arr.shape[0] <= padlen:
        raise ValueError(
            f"x needs more than {padlen} frames for an order-{order} zero-phase filter; "
            f"got shape {arr.shape}"
        )
    return np.asarray(sps.sosfiltfilt(sos, arr, axis=0), dtype=np.float64)


def moving_average(x: ArrayLike, window: int) -> FloatArray:
    """Centred moving average along axis 0 (5.1.2, "run a moving average across the series").

    Output frame ``t`` is the mean of the valid samples in ``[t - h, t + h]`` with
    ``h = (window - 1) / 2``. At the ends the window is truncated to the frames that exist
    (no padding is invented), so the first and last ``h`` frames average fewer samples. NaN
    samples are skipped; a frame whose whole window is NaN stays NaN.

    Parameters
    ----------
    x : (T, ...) array
        Signals with time on axis 0.
    window : int
        Odd window length in frames, >= 1 (odd so that the window is centred).
    """
    arr = _as_series(x)
    if int(window) != window or window < 1 or window % 2 == 0:
        raise ValueError(f"window must be an odd positive integer; got {window!r}")
    h = int(window) // 2
    T = arr.shape[0]
    flat = arr.reshape(T, -1)
    valid = ~np.isnan(flat)
    # Centre each column before the running sums so long, offset signals keep their precision.
    with np.errstate(all="ignore"):
        offset = np.where(valid.any(axis=0), np.nanmean(np.where(valid, flat, np.nan), 0), 0.0)
    vals = np.where(valid, flat - offset, 0.0)
    csum = np.concatenate([np.zeros((1, flat.shape[1])), np.cumsum(vals, axis=0)])
    ccnt = np.concatenate([np.zeros((1, flat.shape[1])), np.cumsum(valid, axis=0)])
    idx = np.arange(T)
    lo = np.maximum(idx - h, 0)
    hi = np.minimum(idx + h + 1, T)
    total = csum[hi] - csum[lo]
    count = ccnt[hi] - ccnt[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(count > 0, total / np.maximum(count, 1) + offset, np.nan)
    return out.reshape(arr.shape)


def kalman_smooth(
    x: ArrayLike,
    dt: float,
    process_noise: float,
    measurement_noise: float,
    max_gap: int | None = None,
    edges: Literal["nan", "extrapolate"] = "nan",
) -> FloatArray:
    """Constant-velocity Kalman filter + Rauch-Tung-Striebel smoother per coordinate (5.1.1).

    Every coordinate (each marker's x, y, z, or each channel) is an independent 1-D track with
    the state ``x = [position, velocity]`` and the dissertation's linear model (5.1.1, no
    control input ``u``)::

        x(t) = A x(t-1) + w,   A = [[1, dt], [0, 1]],   w ~ N(0, Q)
        z(t) = H x(t) + v,     H = [1, 0],              v ~ N(0, R)

    with ``Q = q [[dt³/3, dt²/2], [dt²/2, dt]]`` (continuous white-noise acceleration of spectral
    density ``q = process_noise``) and ``R = measurement_noise``. The forward pass is the
    dissertation's time update / measurement update cycle (Fig. 5.2); at a NaN frame the
    measurement update is skipped, so the state is carried across the gap by prediction. A
    backward Rauch-Tung-Striebel pass then smooths with all measurements, past and future, which
    is what off-line cleaning wants (5.1.2: "predict the actual state of the marker and do
    smoothing based on the predicted true position"). All coordinates run in one vectorised
    loop over time.

    Parameters
    ----------
    x : (T, ...) array
        Trajectories, e.g. markers ``(T, M, 3)``; NaN marks missing samples.
    dt : float
        Frame interval in seconds (1/120 for the dissertation's captures).
    process_noise : float
        ``q`` > 0, white acceleration noise spectral density in ``units² / s³``. Larger values
        follow the data more closely.
    measurement_noise : float
        ``R`` > 0, variance of the measurement noise in ``units²`` (e.g. ``1.0`` for 1 mm jitter
        on millimetre data).
    max_gap : int or None
        Interior gaps longer than this many frames are left NaN; ``None`` bridges all of them.
    edges : {"nan", "extrapolate"}
        Frames before the first / after the last valid sample of a coordinate: ``"nan"`` (the
        default) keeps them missing, ``"extrapolate"`` fills them with the smoother's constant-
        velocity extrapolation. Coordinates with no valid sample stay NaN either way.

    Returns
    -------
    (T, ...) array
        Smoothed positions (the first state component).

    Notes
    -----
    The prior at frame 0 is the first valid measurement with a diffuse covariance, so the
    result does not depend on an arbitrary initial velocity.
    """
    arr = _as_series(x, min_len=2)
    for name, value in (
        ("dt", dt),
        ("process_noise", process_noise),
        ("measurement_noise", measurement_noise),
    ):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    if max_gap is not None and (int(max_gap) != max_gap or max_gap < 1):
        raise ValueError(f"max_gap must be a positive integer or None; got {max_gap!r}")
    if edges not in ("nan", "extrapolate"):
        raise ValueError(f"edges must be 'nan' or 'extrapolate'; got {edges!r}")

    T = arr.shape[0]
    Z = arr.reshape(T, -1)
    C = Z.shape[1]
    observed = ~np.isnan(Z)
    any_obs = observed.any(axis=0)
    first = np.where(any_obs, observed.argmax(axis=0), 0)
    z0 = np.where(any_obs, Z[first, np.arange(C)], 0.0)

    q, r = float(process_noise), float(measurement_noise)
    q00, q01, q11 = q * dt**3 / 3.0, q * dt**2 / 2.0, q * dt
    # Diffuse prior: variances 1e6 times the measurement noise and the observed velocity
    # spread, so the first measurements dominate without wrecking the covariance arithmetic.
    steps = np.diff(Z, axis=0)
    vel_var = r / dt**2
    if np.isfinite(steps).any():
        vel_var = max(vel_var, float(np.nanvar(steps)) / dt**2)

    m0, m1 = z0.copy(), np.zeros(C)
    p00, p01, p11 = np.full(C, 1e6 * r), np.zeros(C), np.full(C, 1e6 * vel_var)
    # Filtered means and predicted (prior) moments, kept for the backward pass.
    fm0, fm1 = np.empty((T, C)), np.empty((T, C))
    fp00, fp01, fp11 = np.empty((T, C)), np.empty((T, C)), np.empty((T, C))
    pm0, pm1 = np.empty((T, C)), np.empty((T, C))
    pp00, pp01, pp11 = np.empty((T, C)), np.empty((T, C)), np.empty((T, C))
    for t in range(T):
        if t > 0:  # time update: x- = A x, P- = A P A^T + Q
            m0 = m0 + dt * m1
            p00, p01, p11 = (
                p00 + 2 * dt * p01 + dt * dt * p11 + q00,
                p01 + dt * p11 + q01,
                p11 + q11,
            )
        pm0[t], pm1[t], pp00[t], pp01[t], pp11[t] = m0, m1, p00, p01, p11
        obs = observed[t]
        if obs.any():  # measurement update where there is a measurement
            S = p00 + r
            innov = np.where(obs, Z[t] - m0, 0.0)
            k0, k1 = p00 / S, p01 / S
            m0 = m0 + np.where(obs, k0 * innov, 0.0)
            m1 = m1 + np.where(obs, k1 * innov, 0.0)
            # (I - K H) P- written so that the r / S factor is exact for diffuse priors.
            n00, n01, n11 = p00 * (r / S), p01 * (r / S), p11 - p01 * p01 / S
            p00, p01, p11 = (
                np.where(obs, n00, p00),
                np.where(obs, n01, p01),
                np.where(obs, n11, p11),
            )
        fm0[t], fm1[t], fp00[t], fp01[t], fp11[t] = m0, m1, p00, p01, p11

    # Rauch-Tung-Striebel: x_s(t) = x(t) + G (x_s(t+1) - x-(t+1)), G = P(t) A^T P-(t+1)^-1.
    s0, s1 = fm0[-1].copy(), fm1[-1].copy()
    out = np.empty((T, C))
    out[-1] = s0
    for t in range(T - 2, -1, -1):
        a00, a01, a11 = pp00[t + 1], pp01[t + 1], pp11[t + 1]
        det = a00 * a11 - a01 * a01
        # P(t) A^T = [[p00 + dt p01, p01], [p01 + dt p11, p11]]
        b00, b01 = fp00[t] + dt * fp01[t], fp01[t]
        b10, b11 = fp01[t] + dt * fp11[t], fp11[t]
        g00, g01 = (b00 * a11 - b01 * a01) / det, (b01 * a00 - b00 * a01) / det
        g10, g11 = (b10 * a11 - b11 * a01) / det, (b11 * a00 - b10 * a01) / det
        d0, d1 = s0 - pm0[t + 1], s1 - pm1[t + 1]
        s0, s1 = fm0[t] + g00 * d0 + g01 * d1, fm1[t] + g10 * d0 + g11 * d1
        out[t] = s0

    keep = observed.copy()
    for c in np.flatnonzero(any_obs & ~observed.all(axis=0)):
        keep[:, c] |= _bridgeable(~observed[:, c], None if max_gap is None else int(max_gap))
        if edges == "extrapolate":
            obs_idx = np.flatnonzero(observed[:, c])
            keep[: obs_idx[0], c] = True
            keep[obs_idx[-1] + 1 :, c] = True
    out[~keep] = np.nan
    return out.reshape(arr.shape)
