"""A smooth time warp of a take: play it faster or slower, evenly or where it already moves.

The rate ``r(t)`` (output seconds per source second, inverted: ``r = 2`` plays twice as fast)
is ``exp(tempo + contrast * z(t))``, clipped to ``[RATE_MIN, RATE_MAX]``; ``z`` is the
standardised, smoothed log speed of the body (:func:`speed_profile`), so ``contrast > 0``
quickens the quick parts and slows the slow ones (a more Sudden rhythm at the same overall
tempo) and ``tempo`` changes the tempo evenly. The output clock ``u(t) = ∫ dt / r`` is sampled
every source frame time and ends exactly on the source's last frame (the last interval lasts
0.5 to 1.5 frames, :func:`sample_times`). The knob editor resamples the log-map signals of its band
decomposition and the travelling translations with a cubic spline (:func:`spline_resample`):
linear interpolation is a low-pass filter that would smooth away part of the detail the Time
and Flow descriptors read, so that a faster take could read *less* Sudden. :func:`resample`
does the same for a plain take (normalised lerp of quaternions, linear translations).
Translations that never change (the rig's bone offsets) are copied, not interpolated, so
bones keep their exact lengths.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from motionlab import rotations as rot
from motionlab.kinematics import Motion

FloatArray = NDArray[np.float64]

__all__ = [
    "RATE_MAX",
    "RATE_MIN",
    "rate_profile",
    "resample",
    "sample_times",
    "speed_profile",
    "spline_resample",
]

#: The warp's rate limits (the issue's edit-size limits).
RATE_MIN = 0.5
RATE_MAX = 2.0


def speed_profile(speed2: FloatArray, frame_time: float) -> FloatArray:
    """``z(t)``: the log of a squared-speed curve, smoothed over 0.25 s, standardised and
    clipped to ``[-2, 2]`` (all zeros for a take that never changes speed)."""
    s = np.log(np.maximum(speed2, 1e-12))
    s = gaussian_filter1d(s, max(0.25 / frame_time, 0.5), mode="nearest")
    sd = s.std()
    if not sd > 1e-9:
        return np.zeros_like(s)
    return np.clip((s - s.mean()) / sd, -2.0, 2.0)


def rate_profile(z: FloatArray, tempo: float, contrast: float) -> FloatArray:
    """``clip(exp(tempo + contrast z), RATE_MIN, RATE_MAX)`` per source frame."""
    return np.clip(np.exp(tempo + contrast * z), RATE_MIN, RATE_MAX)


def sample_times(rate: FloatArray, frame_time: float) -> FloatArray:
    """Source frame positions (fractional indices) of the output frames for a rate curve."""
    T = rate.shape[0]
    if T < 2:
        return np.zeros(1)
    # Output frames elapsed at each source frame: a rate r plays a source frame in 1/r frames.
    inv = 1.0 / rate
    u = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]))])
    # The output is sampled every output frame on the warped clock (so that the samples move
    # continuously with the rate) and ends exactly on the source's last frame: the last
    # interval is stretched or the last sample added so that it lasts 0.5 to 1.5 frames.
    # Cutting at the last whole frame instead drops the take's last frame the moment the rate
    # rises above 1, and a take's end can carry its largest jerk: a step of 0.4 reference SDs
    # of Flow for an edit of 1e-7 in tempo, which no solve can step over. (Stretching the
    # whole clock to end there is no better: its samples then jump off the source frames when
    # the frame count changes, and a spline between frames smooths frame-to-frame detail.)
    whole = int(np.floor(u[-1] + 1e-9))
    k = np.arange(whole + 1, dtype=np.float64)
    if u[-1] - whole >= 0.5:
        k = np.append(k, u[-1])
    else:
        k[-1] = u[-1]
    if k.shape[0] < 2:
        k = np.array([0.0, u[-1]])
    return np.clip(np.interp(k, u, np.arange(T, dtype=np.float64)), 0.0, T - 1.0)


def resample(
    motion: Motion, frames: FloatArray, varying: NDArray[np.bool_] | None = None
) -> Motion:
    """``motion`` at fractional source frames ``frames`` (M,): slerped rotations, linearly
    interpolated translations of the joints in ``varying`` (default: those whose translation
    changes over the take); the others' translations are copied exactly."""
    T = motion.n_frames
    f = np.clip(np.asarray(frames, dtype=np.float64), 0.0, T - 1)
    i0 = np.minimum(np.floor(f).astype(np.intp), T - 2) if T > 1 else np.zeros(f.shape, np.intp)
    w = f - i0
    i1 = np.minimum(i0 + 1, T - 1)
    q0 = motion.rotations[i0]
    q1 = rot.align_hemisphere(motion.rotations[i1], q0)
    # A normalised lerp is within 1e-4 rad of slerp for the small steps between frames.
    q = rot.normalize(q0 + w[:, None, None] * (q1 - q0))
    if varying is None:
        varying = np.ptp(motion.translations, axis=0).max(axis=-1) > 0
    t = np.broadcast_to(motion.translations[0], (f.shape[0], *motion.translations.shape[1:])).copy()
    if varying.any():
        tv = motion.translations[:, varying]
        t[:, varying] = tv[i0] + w[:, None, None] * (tv[i1] - tv[i0])
    return Motion(motion.skeleton, motion.frame_time, q, t)


def spline_resample(x: FloatArray, frames: FloatArray) -> FloatArray:
    """A signal ``x`` (T, ...) at fractional frames (M,) by a not-a-knot cubic spline."""
    T = x.shape[0]
    if T < 4:
        idx = np.clip(np.rint(frames).astype(np.intp), 0, T - 1)
        return x[idx]
    flat = x.reshape(T, -1)
    out = CubicSpline(np.arange(T, dtype=np.float64), flat, axis=0)(np.clip(frames, 0, T - 1))
    return np.asarray(out).reshape(frames.shape[0], *x.shape[1:])
