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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from motionlab import rotations as rot
from motionlab.signal.cleaning import lowpass

from .representation import SpineRepresentation

__all__ = ["exaggerate", "exaggerate_deviation", "spine_angles"]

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
