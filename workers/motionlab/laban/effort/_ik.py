"""Arm paths: straighten or curve a wrist's path and put the arm on it (the Space edit).

Band gains scale a path's wiggles and its size together, so they barely change how direct it
is, and neither does smoothing it locally: an arc moved towards its own centre is a smaller arc
that turns just as much. The Space edit acts on each *movement* of the path instead. The wrist
path ``p(t)`` (relative to the pelvis, world axes) is cut where its speed has a clear minimum
(the hand stopping or turning back, :func:`movement_bounds`); within each movement from ``a``
to ``b`` the chord ``L(t) = p(a) + f(t) (p(b) - p(a))`` is walked at the path's own pace
(``f`` the fraction of the movement's path length covered by ``t``). The goal is
``p(t) + β (L(t) - p(t))``: ``β = 1`` makes each movement a straight line (Direct), ``β < 0``
bows it further out (Indirect); the movement's ends, where the offset is 0, stay where they
were, so the path stays continuous. The offset is smoothed over a few frames so that the
joins between movements do not kink.

:func:`arm_ik` then moves each arm's wrist onto its goal with analytic two-bone IK on the
humerus and radius joints of the take's own rig (as :func:`motionlab.contact.lock_feet` does
for legs): the elbow bends about its current hinge until the shoulder-wrist distance is right,
then the shoulder swings the arm onto the goal. Near full extension the elbow's turn is capped
(:data:`ELBOW_GAIN`; goals stop at 98% of a straight arm), so that the edit changes smoothly
with ``β`` where exact IK would snap a straight elbow; the wrist then lands a little short of
its goal. Only local rotations change, so bone lengths
stay exactly those of the rig; the hand keeps its rotation relative to the forearm.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from motionlab import rotations as rot

FloatArray = NDArray[np.float64]

__all__ = ["arm_ik", "chord_offset", "movement_bounds"]


def movement_bounds(path: FloatArray, frame_time: float) -> NDArray[np.intp]:
    """Frames ``[0, ..., T - 1]`` that cut a path (T, 3) into movements: the clear minima of
    its speed (smoothed over 2 frames), at least 0.2 s apart, each below half of the faster of
    the two speed peaks around it (``find_peaks`` prominence)."""
    T = path.shape[0]
    speed = np.linalg.norm(np.gradient(path, frame_time, axis=0), axis=-1)
    speed = gaussian_filter1d(speed, 2.0, mode="nearest")
    top = float(speed.max()) if T else 0.0
    cuts: list[int] = []
    if top > 0 and T > 4:
        minima, _ = find_peaks(
            -speed, distance=max(round(0.2 / frame_time), 1), prominence=0.2 * top
        )
        cuts = [int(c) for c in minima if 0 < c < T - 1]
    return np.array([0, *cuts, T - 1], dtype=np.intp)


#: Largest elbow turn (radians) per forearm length of change of the shoulder-wrist distance.
ELBOW_GAIN = 4.0


def chord_offset(path: FloatArray, frame_time: float, beta: float) -> FloatArray:
    """The offset ``β (L(t) - p(t))`` (T, 3) that straightens (``β > 0``) or curves a path."""
    T = path.shape[0]
    out = np.zeros_like(path)
    if T < 3 or beta == 0:
        return out
    steps = np.linalg.norm(np.diff(path, axis=0), axis=-1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    bounds = movement_bounds(path, frame_time)
    for a, b in itertools.pairwise(bounds):
        length = arc[b] - arc[a]
        if b - a < 2 or not length > 0:
            continue
        f = (arc[a : b + 1] - arc[a]) / length
        chord = path[a] + f[:, None] * (path[b] - path[a])
        out[a : b + 1] = beta * (chord - path[a : b + 1])
    return gaussian_filter1d(out, 1.5, axis=0, mode="nearest")


def _arc(x: FloatArray, y: FloatArray) -> FloatArray:
    xn = x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-300)
    yn = y / np.maximum(np.linalg.norm(y, axis=-1, keepdims=True), 1e-300)
    q = np.concatenate([1.0 + np.sum(xn * yn, axis=-1, keepdims=True), np.cross(xn, yn)], -1)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(n > 1e-12, q / np.maximum(n, 1e-300), rot.identity(q.shape[:-1]))


def arm_ik(
    rotations: FloatArray,
    parents: NDArray[np.int64],
    world_pos: FloatArray,
    world_rot: FloatArray,
    chain: tuple[int, int, int],
    goals: FloatArray,
) -> FloatArray:
    """Local rotations (T, J, 4) with the wrist ``chain[2]`` of ``chain = (shoulder, elbow,
    wrist)`` moved onto ``goals`` (T, 3) by two-bone IK (module docstring). ``rotations`` are
    the take's local rotations and ``world_pos``/``world_rot`` its forward kinematics; only the
    shoulder's and the elbow's local rotations change."""
    s, e, w = chain
    a, b, c = world_pos[:, s], world_pos[:, e], world_pos[:, w]
    u, v = a - b, c - b
    l1 = np.linalg.norm(u, axis=-1)
    l2 = np.linalg.norm(v, axis=-1)
    hinge = np.cross(u, v)
    hn = np.linalg.norm(hinge, axis=-1)
    ok = hn > 1e-4 * l1 * l2
    if not ok.all():
        # A straight arm has no hinge of its own: use its usual hinge in the shoulder's frame.
        if ok.any():
            local = rot.rotate(rot.conjugate(world_rot[ok, s]), hinge[ok] / hn[ok, None])
            usual = local.mean(axis=0)
        else:
            usual = np.zeros(3)
        if np.linalg.norm(usual) < 1e-6:
            usual = np.cross(rot.rotate(rot.conjugate(world_rot[0, s]), u[0]), [0.0, 1.0, 0.0])
            if np.linalg.norm(usual) < 1e-6:
                usual = np.array([0.0, 0.0, 1.0])
        fallback = rot.rotate(world_rot[:, s], usual)
        fallback = fallback - np.sum(fallback * u, -1, keepdims=True) * u / np.maximum(
            l1[:, None] ** 2, 1e-300
        )
        hinge = np.where(ok[:, None], hinge, fallback)
    cos_now = np.clip(np.sum(u * v, axis=-1) / (l1 * l2), -1.0, 1.0)
    # Goals stop at 98% of a straight arm; an arm already straighter than that may stay as
    # straight as it is, but no straighter. Near full extension the elbow angle goes as the
    # square root of the distance it lacks, so a goal a millimetre further out would snap a
    # nearly straight elbow open: a burst of angular acceleration that reads as Sudden.
    now = np.linalg.norm(c - a, axis=-1)
    reach = np.maximum((l1 + l2) * 0.98, np.minimum(now, (l1 + l2) * (1 - 1e-9)))
    dist = np.clip(np.linalg.norm(goals - a, axis=-1), np.abs(l1 - l2) * 1.001 + 1e-12, reach)
    cos_goal = np.clip((l1**2 + l2**2 - dist**2) / (2 * l1 * l2), -1.0, 1.0)
    # The elbow turns by at most ELBOW_GAIN radians per forearm length of change in the
    # shoulder-wrist distance: exact IK turns a straight elbow by the square root of that
    # change, an infinite rate at zero that makes the edit (and the model's reading of it)
    # jump for the smallest straightening of a straight arm. The shoulder's swing still
    # points the arm at the goal.
    turn = np.arccos(cos_goal) - np.arccos(cos_now)
    limit = ELBOW_GAIN * np.abs(dist - now) / np.minimum(l1, l2)
    bend = rot.from_axis_angle(hinge, np.clip(turn, -limit, limit))
    c_bent = b + rot.rotate(bend, v)
    swing = _arc(c_bent - a, goals - a)
    out = rotations.copy()
    ps = int(parents[s])
    parent_s = world_rot[:, ps] if ps >= 0 else rot.identity(a.shape[0])
    out[:, s] = rot.normalize(
        rot.multiply(rot.conjugate(parent_s), rot.multiply(swing, world_rot[:, s]))
    )
    pe = int(parents[e])
    out[:, e] = rot.normalize(
        rot.multiply(rot.conjugate(world_rot[:, pe]), rot.multiply(bend, world_rot[:, e]))
    )
    return out
