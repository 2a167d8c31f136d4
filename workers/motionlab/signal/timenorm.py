"""Time normalisation of performances (dissertation 7.3).

To average performances of the Neutral Phrase across dancers, 7.3 normalised them in time:
"clipping the phrases by the points of initiation and conclusion of movement (determined by zero
derivative for angular velocity). Each phrase was decomposed into the first 7 Fourier transform
harmonics (same as a laplacian pyramid) and reconstructed with a universal time of 1000 frames."

* :func:`movement_bounds` finds initiation and conclusion. "Zero angular velocity" is never
  exactly zero in captured data, so the test is an angular *speed threshold*: the movement spans
  from the first to the last frame whose speed exceeds ``threshold``.
* :func:`time_normalize` clips, keeps the mean and the first ``n_harmonics`` Fourier harmonics
  and samples the truncated series at ``length`` evenly spaced times.

Non-periodic ends: a phrase does not end where it starts, and the discrete Fourier series of
such a segment treats the jump from the last to the first frame as part of the signal, so
truncating the harmonics rings at both ends (Gibbs). By default (``detrend=True``) the straight
line between the first and last frames is removed before the FFT and added back afterwards; the
residual starts and ends at 0 and its periodic extension is continuous, so 7 harmonics describe
it well, and the output's end values stay close to the clip's (the truncated residual is only
approximately 0 there). ``detrend=False`` is the literal
"first 7 harmonics" of the clip, exact for periodic signals.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import rotations

__all__ = ["angular_speed", "movement_bounds", "time_normalize"]

FloatArray = NDArray[np.float64]
Kind = Literal["auto", "quaternion", "angle"]
Reduce = Literal["max", "sum"]


def angular_speed(
    x: ArrayLike, dt: float, kind: Kind = "auto", reduce: Reduce = "max"
) -> FloatArray:
    """Per-interval angular speed of a take, shape ``(T - 1,)``, in radians per second (6.3).

    ``kind="quaternion"``: ``x`` is ``(T, J, 4)`` (or ``(T, 4)``) and the speed of joint ``j`` is
    ``|ω_j|`` from :func:`rotations.angular_velocity` (the rotation angle between successive
    frames over ``dt``). ``kind="angle"``: ``x`` is ``(T,)`` or ``(T, D)`` (or ``(T, ...)``)
    angles in radians and the speed of each channel is ``|Δθ| / dt``. ``kind="auto"`` treats a
    ``(T, J, 4)`` array as quaternions and anything else as angles (pass ``"quaternion"`` for
    a single joint's ``(T, 4)``). The per-joint or per-channel speeds are combined by
    ``reduce``: ``"max"`` (any part of the body moving) or ``"sum"``.
    """
    arr = np.asarray(x, dtype=np.float64)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive finite number; got {dt!r}")
    if kind not in ("auto", "quaternion", "angle"):
        raise ValueError(f"kind must be 'auto', 'quaternion' or 'angle'; got {kind!r}")
    if reduce not in ("max", "sum"):
        raise ValueError(f"reduce must be 'max' or 'sum'; got {reduce!r}")
    if arr.ndim == 0 or arr.shape[0] < 2:
        raise ValueError(f"x must have shape (T, ...) with T >= 2 frames; got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError("x contains NaN or infinite values; clean the take first")
    is_quat = kind == "quaternion" or (kind == "auto" and arr.ndim == 3 and arr.shape[-1] == 4)
    if is_quat:
        if arr.shape[-1] != 4 or arr.ndim not in (2, 3):
            raise ValueError(f"quaternions must have shape (T, J, 4) or (T, 4); got {arr.shape}")
        speed = np.linalg.norm(rotations.angular_velocity(arr, dt), axis=-1)
    else:
        speed = np.abs(np.diff(arr, axis=0)) / dt
    speed = speed.reshape(speed.shape[0], -1)
    return np.asarray(speed.max(axis=1) if reduce == "max" else speed.sum(axis=1))


def movement_bounds(
    x: ArrayLike,
    dt: float,
    threshold: float,
    kind: Kind = "auto",
    reduce: Reduce = "max",
) -> tuple[int, int]:
    """Frames of initiation and conclusion of movement (7.3), ``(start, end)`` inclusive.

    The angular speed (:func:`angular_speed`) of interval ``t`` is that between frames ``t`` and
    ``t + 1``. ``start`` is the first frame whose following interval exceeds ``threshold``
    (rad/s), ``end`` the frame after the last such interval, so ``x[start : end + 1]`` is the
    movement including the frames where it leaves and returns to rest. The dissertation uses
    "zero derivative for angular velocity"; a threshold is the robust form of that test for
    noisy captures (smooth the take first, e.g. with :func:`~motionlab.signal.cleaning.lowpass`,
    if jitter alone exceeds the threshold).

    Raises ``ValueError`` if no interval exceeds the threshold (the take never moves).
    """
    if not (np.isfinite(threshold) and threshold >= 0):
        raise ValueError(f"threshold must be a non-negative finite speed; got {threshold!r}")
    speed = angular_speed(x, dt, kind, reduce)
    moving = np.flatnonzero(speed > threshold)
    if moving.size == 0:
        raise ValueError(
            f"no movement: the angular speed never exceeds threshold {threshold} rad/s "
            f"(maximum {speed.max():.4g} rad/s)"
        )
    return int(moving[0]), int(moving[-1]) + 1


def time_normalize(
    x: ArrayLike,
    n_harmonics: int = 7,
    length: int = 1000,
    clip: bool = True,
    *,
    dt: float = 1.0,
    threshold: float | None = None,
    bounds: tuple[int, int] | None = None,
    detrend: bool = True,
) -> FloatArray:
    """Clip to the movement, keep the first Fourier harmonics, resample to ``length`` (7.3).

    Parameters
    ----------
    x : (T, ...) array
        Real signals with time on axis 0: joint angles, or log-map vectors of quaternion joints
        (e.g. ``rotations.log_at(mean, quats)``; quaternions themselves are not a vector space).
    n_harmonics : int
        Harmonics kept besides the mean (DC): ``k = 1 .. n_harmonics`` of the clip's FFT (7 in the
        dissertation). All higher coefficients are zeroed. If the clip has fewer, all are kept.
    length : int
        Output frames (the dissertation's "universal time of 1000 frames"), >= 2.
    clip : bool
        Clip to the movement first. The bounds are ``bounds`` if given, otherwise
        :func:`movement_bounds` of ``x`` as angles with ``dt`` and ``threshold`` (then
        required). For a quaternion take, compute ``bounds`` from the quaternions with
        :func:`movement_bounds` and pass them.
    dt, threshold, bounds :
        See ``clip``. ``bounds`` are inclusive frame indices ``(start, end)``.
    detrend : bool
        Remove the line between the clip's end values before the FFT and add it back
        afterwards (module docstring); ``False`` keeps the plain truncated Fourier series.

    Returns
    -------
    (length, ...) array
        Output frame ``s`` is the truncated series at clip time ``s (L - 1) / (length - 1)`` for a
        clip of ``L`` frames, so the first and last output frames correspond to the clip's first
        and last frames.
    """
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[0] < 2:
        raise ValueError(f"x must have shape (T, ...) with T >= 2 frames; got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError("x contains NaN or infinite values; clean the take first")
    if int(n_harmonics) != n_harmonics or n_harmonics < 0:
        raise ValueError(f"n_harmonics must be a non-negative integer; got {n_harmonics!r}")
    if int(length) != length or length < 2:
        raise ValueError(f"length must be an integer >= 2; got {length!r}")
    if clip:
        if bounds is None:
            if threshold is None:
                raise ValueError("clip=True needs bounds=(start, end) or a speed threshold")
            bounds = movement_bounds(arr, dt, threshold, kind="angle")
        start, end = (int(b) for b in bounds)
        if not 0 <= start < end < arr.shape[0]:
            raise ValueError(
                f"bounds must satisfy 0 <= start < end < {arr.shape[0]}; got {tuple(bounds)}"
            )
        arr = arr[start : end + 1]
    L = arr.shape[0]
    flat = arr.reshape(L, -1)
    t = np.arange(L, dtype=np.float64)
    tau = np.linspace(0.0, L - 1.0, int(length))
    if detrend:
        slope = (flat[-1] - flat[0]) / (L - 1)
        resid = flat - flat[0] - np.outer(t, slope)
    else:
        resid = flat
    X = np.fft.rfft(resid, axis=0)  # (L // 2 + 1, C)
    K = min(int(n_harmonics), X.shape[0] - 1)
    k = np.arange(K + 1)
    # Real trigonometric series: (1/L) [X_0 + 2 Σ Re(X_k e^{2πi k τ / L})]; the Nyquist term of
    # an even-length clip (k = L/2) appears once in the DFT, so it is not doubled.
    weight = np.where(k == 0, 1.0, 2.0)
    if L % 2 == 0 and K == L // 2:
        weight[-1] = 1.0
    phase = 2.0 * np.pi * np.outer(tau, k) / L  # (length, K + 1)
    coef = X[: K + 1] * (weight / L)[:, None]
    out = np.cos(phase) @ coef.real - np.sin(phase) @ coef.imag
    if detrend:
        out += flat[0] + np.outer(tau, slope)
    return out.reshape((int(length), *arr.shape[1:]))
