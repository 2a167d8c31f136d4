"""Squash-and-stretch exaggeration of the deformable spine (dissertation 8.3).

8.3 writes the knob as a recursion on the length ratios::

    l_i(t) = l_i(t-1) + v_i(t-1) + c · a_i(t-1)

"where c < 1/2 to amplify, preferably with c < 0, and c > 1/2 signals to diminish", and applies
"the same manner" to the spine angles. :func:`exaggerate` implements it literally: the output
``l'`` is integrated from its own previous value with the *input's* velocity and acceleration
(per frame: ``v dt`` and ``a dt²`` of :class:`~.representation.SpineRepresentation`), and the
rotations the same way on their log maps (deviations from the base pose).

What the recursion does (checked analytically and on the CMU captures, see the tests): with the
central-difference ``v`` and second-difference ``a`` of the representation,
``l(t-1) + v(t-1) + ½ a(t-1) = l(t)`` exactly, so **c = 1/2 is the neutral setting** (output =
input). For other ``c`` the increments become ``Δl'(t) = Δl(t) + (c - ½)(Δl(t) - Δl(t-1))``,
which sums to (the ends are held, so ``Δl(0) = 0``)::

    l'(t) = l(t) + (c - ½) · Δl(t),      Δl(t) = l(t) - l(t-1)

a first-order FIR filter, ``(½ + c) l(t) - (c - ½) l(t-1)``: stable for every ``c``, no drift. For
``c > ½`` it adds a multiple of the frame-to-frame change, which boosts fast changes: the range of
ratios and angles **widens monotonically as c grows above ½**. For ``-½ < c < ½`` it is a blend of
``l(t)`` and ``l(t-1)`` that **diminishes** them (strongest at ``c = 0``); only for ``c < -½`` does
it amplify again, with a sign-flipped (lagging) change. So the text's "amplify below ½, diminish
above" is the opposite of what the recursion does for ``c`` near ½ (it holds only for ``c < -½``, in
the sense of a larger range). At 120 Hz the added term is a fraction of one frame's change, so the
visible effect is a slight lead or lag plus amplified noise, not a pose-scale squash and stretch.

:func:`exaggerate_deviation` is therefore offered beside it as the usable knob: the deviation of
each ratio and angle from its zero-phase low-pass (the slow "content" of the pose) is scaled by
``gain`` (1 neutral, > 1 exaggerate, < 1 diminish), which widens or narrows the expressive
changes monotonically and never amplifies beyond ``gain``.

Measured on the CMU capture cmu_02_05 (120 Hz, 6 trunk segments), from c = 0.5 to 1.5: the
recursion widens the length-ratio ranges by 2-59 % per segment but changes the bend-angle ranges
(magnitudes of the log maps) by only 0-5 %, and not monotonically (at c = 0.75 two segments
narrow); the deviation knob (gain 2c) widens every range strictly, ratios by 46-159 % and
angles by 14-68 %. The platform
(:mod:`.pipeline`) therefore offers both under one ``c`` (1/2 neutral) and defaults to the stable
one.

:func:`exaggerate_limbs` carries the knob over to "the limbs whose movement coincides with the
spine's" (8.3): each limb joint gets the knob scaled by how much its motion coincides with the
spine's (:func:`limb_weights`, the correlation of angular speeds over time, clipped at 0), and
the same scheme runs on its local rotation's log map about the joint's mean rotation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from motionlab import rotations as rot
from motionlab.signal.cleaning import lowpass

from .representation import SpineRepresentation

__all__ = [
    "exaggerate",
    "exaggerate_deviation",
    "exaggerate_limbs",
    "limb_weights",
    "spine_angles",
    "spine_axis_angles",
]

FloatArray = NDArray[np.float64]


def _check(rep: SpineRepresentation) -> None:
    if not isinstance(rep, SpineRepresentation):
        raise ValueError(f"rep must be a SpineRepresentation; got {type(rep).__name__}")


def _recursion(x: FloatArray, v: FloatArray, a: FloatArray, c: float) -> FloatArray:
    """``x'(t) = x'(t-1) + v(t-1) + c·a(t-1)``, ``x'(0) = x(0)``, along axis 0 (per frame units)."""
    out = np.empty_like(x)
    out[0] = x[0]
    if x.shape[0] > 1:
        out[1:] = x[0] + np.cumsum(v[:-1] + c * a[:-1], axis=0)
    return out


def _per_frame(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Central velocity and second difference per frame, ends held (as in the representation)."""
    xp = np.concatenate([x[:1], x, x[-1:]], axis=0)
    return 0.5 * (xp[2:] - xp[:-2]), xp[2:] - 2.0 * xp[1:-1] + xp[:-2]


def exaggerate(rep: SpineRepresentation, c: float) -> SpineRepresentation:
    """The 8.3 recursion on the length ratios and (log-map) spine angles; c = 1/2 is neutral.

    See the module docstring for what ``c`` does. The ratios use the representation's own
    velocity and acceleration; the angles use the same central differences of their log maps.
    """
    _check(rep)
    if not np.isfinite(c):
        raise ValueError(f"c must be finite; got {c}")
    dt = rep.frame_time
    L = _recursion(rep.lengths, rep.length_velocity * dt, rep.length_acceleration * dt * dt, c)
    logs = rot.log(rot.canonicalize(rep.rotations))
    lv, la = _per_frame(logs)
    R = rot.exp(_recursion(logs, lv, la, c))
    return SpineRepresentation.from_parts(L, R, dt)


def exaggerate_deviation(
    rep: SpineRepresentation, gain: float, cutoff_hz: float = 1.0
) -> SpineRepresentation:
    """Scale the deviations from a zero-phase low-pass by ``gain`` (1 neutral), a stable knob.

    ``x' = lp(x) + gain · (x - lp(x))`` for the ratios and the rotations' log maps, with
    ``lp`` a Butterworth low-pass at ``cutoff_hz`` (:func:`motionlab.signal.cleaning.lowpass`).
    Takes shorter than 30 frames are scaled about their mean instead.
    """
    _check(rep)
    if not np.isfinite(gain):
        raise ValueError(f"gain must be finite; got {gain}")
    fs = 1.0 / rep.frame_time

    def scale(x: FloatArray) -> FloatArray:
        base = lowpass(x, cutoff_hz, fs) if x.shape[0] >= 30 else x.mean(axis=0, keepdims=True)
        return base + gain * (x - base)

    L = scale(rep.lengths)
    R = rot.exp(scale(rot.log(rot.canonicalize(rep.rotations))))
    return SpineRepresentation.from_parts(L, R, rep.frame_time)


def spine_angles(rep: SpineRepresentation) -> FloatArray:
    """Bend angle of each segment from its base direction, radians (T, S)."""
    _check(rep)
    return rot.distance(rep.rotations, rot.IDENTITY)


def spine_axis_angles(rep: SpineRepresentation) -> FloatArray:
    """Each segment's rotation from its base as a rotation vector (angle x axis), radians
    (T, S, 3): the bend about each axis of the segment's frame (a segment between two control
    points swings about two of them and never twists about its own direction).

    The bend angle of :func:`spine_angles` is this vector's length. Scaling the deviations of
    the log maps (:func:`exaggerate_deviation`) widens every component's range, but a length
    can fold: a segment that passes its rest direction gets a larger smallest angle too, so
    on a short take its range of bend angles can narrow while every axis's widens (measured
    on a 38-frame take at 30 fps, c = 1.5: 0.93x). Ranges per axis are the measure that
    follows the knob.
    """
    _check(rep)
    return 2.0 * rot.log(rot.canonicalize(rep.rotations))


def _speed(q: FloatArray, dt: float) -> FloatArray:
    """Angular speed (T, ...) with the ends held, from consecutive rotations."""
    if q.shape[0] < 2:
        return np.zeros(q.shape[:-1])
    w = np.linalg.norm(rot.angular_velocity(q, dt), axis=-1)
    return np.concatenate([w[:1], 0.5 * (w[:-1] + w[1:]), w[-1:]], axis=0)


def limb_weights(
    local_rotations: FloatArray, frame_time: float, rep: SpineRepresentation,
    joints: tuple[int, ...] | list[int],
) -> FloatArray:  # fmt: skip
    """How much each joint's movement coincides with the spine's, in [0, 1] (per joint).

    The Pearson correlation over time between the joint's angular speed and the spine's mean
    angular speed, clipped at 0: a limb that moves when (and as much as) the spine moves gets a
    weight near 1, one that moves on its own near 0.
    """
    _check(rep)
    q = np.asarray(local_rotations, dtype=np.float64)
    if q.ndim != 3 or q.shape[-1] != 4 or q.shape[0] != rep.n_frames:
        raise ValueError(f"local_rotations must be ({rep.n_frames}, J, 4); got {q.shape}")
    spine = np.linalg.norm(rep.angular_velocity, axis=-1).mean(axis=1)
    limbs = _speed(q[:, list(joints)], frame_time)
    out = np.zeros(len(joints))
    a = spine - spine.mean()
    for k in range(len(joints)):
        b = limbs[:, k] - limbs[:, k].mean()
        den = float(np.sqrt((a * a).sum() * (b * b).sum()))
        out[k] = max(0.0, float((a * b).sum()) / den) if den > 1e-12 else 0.0
    return out


def exaggerate_limbs(
    local_rotations: FloatArray, frame_time: float, rep: SpineRepresentation, c: float,
    joints: tuple[int, ...] | list[int], variant: str = "stable", cutoff_hz: float = 1.0,
) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """The spine's knob applied to limb joints in proportion to :func:`limb_weights`.

    Joint ``j`` gets ``c_j = 1/2 + w_j (c - 1/2)``; its local rotation's log map about its mean
    rotation goes through the 8.3 recursion (``variant="recursion"``) or the deviation scaling
    with gain ``2 c_j`` (``"stable"``). ``c = 1/2`` returns the input rotations (up to sign).
    Returns the new local rotations (T, J, 4) and the weights.
    """
    if not np.isfinite(c):
        raise ValueError(f"c must be finite; got {c}")
    if variant not in ("stable", "recursion"):
        raise ValueError(f"variant must be 'stable' or 'recursion'; got {variant!r}")
    q = rot.normalize(np.asarray(local_rotations, dtype=np.float64))
    w = limb_weights(q, frame_time, rep, joints)
    out = q.copy()
    fs = 1.0 / frame_time
    for k, j in enumerate(joints):
        cj = 0.5 + w[k] * (c - 0.5)
        m = rot.mean(q[:, j])
        x = rot.log_at(m, q[:, j])
        if variant == "recursion":
            v, a = _per_frame(x)
            y = _recursion(x, v, a, cj)
        else:
            base = lowpass(x, cutoff_hz, fs) if x.shape[0] >= 30 else x.mean(0, keepdims=True)
            y = base + 2.0 * cj * (x - base)
        out[:, j] = rot.multiply(m, rot.exp(y))
    return rot.normalize(out), w
