"""Foot contacts: find where a take plants its feet, and keep generated feet planted.

Generated motion moves the root and the leg angles each on its own. Extrapolating between an
exhausted and an active take (7.5) carries the hips' height and the knees' bend past both
inputs independently, so at ``alpha = 2`` the feet of a standing figure float (12 cm above the
floor on the Bandai Namco raise-up-both-hands takes) and at ``alpha = -2`` sink through it
(20 cm), and a walk's planted foot slides (70 cm/s). An expert judging Effort beside a control
sees that first. The cure animators use is the one here:

1. :func:`detect_contacts` - a foot (its ankle joint) is planted where it is near the take's
   floor and nearly still: height within ``height`` leg lengths of the floor (the 5th
   percentile of both ankles' heights) and speed below ``speed`` leg lengths per second.
   Runs shorter than ``min_seconds`` are dropped and gaps as short are closed.
2. The caller says where each planted foot should be (for interpolation, see
   ``motionlab.laban.interpolation``: the inputs' own planted feet).
3. :func:`lock_feet` moves each leg there with analytic two-bone IK (hip, knee, ankle): the knee
   bends about its current hinge axis until the hip-ankle distance is right, then the hip
   swings the leg onto the goal; the foot keeps its world orientation. Where a goal lies out
   of the leg's reach, the whole body is lowered just enough (a smoothed per-frame drop on the
   topmost joint with position channels). Corrections fade in and out over ``blend_frames``
   around each planted run, so nothing pops.
4. :func:`lift_toes` (``lock_feet(toe_floor=...)``) - an extrapolated foot can pitch its toes
   through the ground while its ankle is fine; where a toe dips under the inputs' lowest toe
   the foot turns about its ankle until the toe is on it.

Where every correction is zero (``alpha = 0`` or ``1`` on that take's own clock) the motion is
returned as it was, bit for bit. Vertical is ``+Y`` (the project's convention).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from motionlab import rotations as rot
from motionlab.kinematics import (
    POSITION_CHANNELS,
    RIG_MAPPINGS,
    STANDARD_JOINTS,
    Motion,
    Skeleton,
    forward_kinematics,
    rest_positions,
)

__all__ = [
    "CONTACT_HEIGHT",
    "CONTACT_MIN_SECONDS",
    "CONTACT_SPEED",
    "MAX_DROP",
    "FootLock",
    "Leg",
    "clean_legs",
    "detect_contacts",
    "find_legs",
    "frames_for",
    "leg_length",
    "lift_toes",
    "lock_feet",
    "no_correction",
    "plant_like",
    "runs",
    "toe_floor",
    "toe_positions",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Planted: ankle within this many leg lengths of the floor...
CONTACT_HEIGHT = 0.08
#: ... and slower than this many leg lengths per second ...
CONTACT_SPEED = 0.3
#: ... for at least this long (shorter runs and gaps are noise).
CONTACT_MIN_SECONDS = 0.1
#: Lowering the body to reach a goal stops at this many leg lengths.
MAX_DROP = 0.25
#: Corrections fade in before and out after each planted run over this long.
BLEND_SECONDS = 0.15
UP = 1


@dataclass(frozen=True)
class Leg:
    """Joint indices of one leg: ``hip`` (femur), ``knee`` (tibia), ``ankle`` (foot); ``toe``
    is the toe's offset in the ankle's frame (its toe joint's, else the foot's end site), or
    ``None`` when the foot has neither."""

    side: str
    hip: int
    knee: int
    ankle: int
    toe: tuple[float, float, float] | None = None


def _is_ancestor(parents: NDArray[np.int64], ancestor: int, j: int) -> bool:
    while j >= 0:
        j = int(parents[j])
        if j == ancestor:
            return True
    return False


def find_legs(skeleton: Skeleton) -> list[Leg]:
    """The two legs of a humanoid rig, or ``[]`` when its legs cannot be told.

    Legs are named as in the standard skeleton (``LEFT_FEMUR``...) or in a known rig's mapping
    (Bandai Namco ``UpperLeg_L``, CMU ``LeftUpLeg``, Character Creator ``CC_Base_L_Thigh``);
    only the leg joints need to be present, and each knee must hang below its hip and each
    ankle below its knee (twist joints in between are fine).
    """
    names = set(skeleton.names)
    rest = rest_positions(skeleton)
    tables = [{j: j for j in STANDARD_JOINTS}] + [m.joints for m in RIG_MAPPINGS.values()]
    for table in tables:
        legs = []
        for side in ("LEFT", "RIGHT"):
            trio = [table[f"{side}_{part}"] for part in ("FEMUR", "TIBIA", "FOOT")]
            if not set(trio) <= names:
                break
            hip, knee, ankle = (skeleton.index(n) for n in trio)
            p = skeleton.parents
            if not (_is_ancestor(p, hip, knee) and _is_ancestor(p, knee, ankle)):
                break
            if (
                min(
                    np.linalg.norm(rest[knee] - rest[hip]), np.linalg.norm(rest[ankle] - rest[knee])
                )
                <= 0
            ):
                break  # a zero-length thigh or shin has no knee to bend
            legs.append(Leg(side.lower(), hip, knee, ankle, _toe_offset(skeleton, ankle)))
        if len(legs) == 2:
            return legs
    return []


def _toe_offset(skeleton: Skeleton, ankle: int) -> tuple[float, float, float] | None:
    """The longest rest offset from the ankle to a child joint (the toes), else to one of
    its end sites; ``None`` when the ankle has neither or they coincide with it."""
    offsets = np.asarray(skeleton.offsets, dtype=np.float64)
    children = [offsets[j] for j in range(skeleton.n_joints) if int(skeleton.parents[j]) == ankle]
    if not children:
        ends = np.asarray(skeleton.end_site_parents) == ankle
        children = list(np.asarray(skeleton.end_sites, dtype=np.float64)[ends])
    if not children:
        return None
    best = max(children, key=lambda o: float(np.linalg.norm(o)))
    if not float(np.linalg.norm(best)) > 0:
        return None
    return (float(best[0]), float(best[1]), float(best[2]))


def toe_positions(legs: list[Leg], positions: FloatArray, rotations: FloatArray) -> FloatArray:
    """World toe positions (T, L, 3) from forward kinematics; NaN for a leg without a toe."""
    out = np.full((positions.shape[0], len(legs), 3), np.nan)
    for k, g in enumerate(legs):
        if g.toe is not None:
            out[:, k] = positions[:, g.ankle] + rot.rotate(rotations[:, g.ankle], np.array(g.toe))
    return out


def toe_floor(worlds: list[tuple[FloatArray, FloatArray]], legs: list[Leg]) -> float | None:
    """The lowest toe height of the inputs an edit came from, given their forward kinematics
    (world positions, world rotations), or ``None`` when no leg has a toe."""
    if not any(g.toe is not None for g in legs):
        return None
    return min(float(np.nanmin(toe_positions(legs, pos, wrot)[..., UP])) for pos, wrot in worlds)


def lift_toes(
    motion: Motion,
    legs: list[Leg],
    floor: float,
    world: tuple[FloatArray, FloatArray] | None = None,
) -> tuple[Motion, float]:
    """``motion`` with every toe at or above ``floor``: where a toe dips under it (an
    extrapolated foot pitched through the ground) the foot turns about its ankle, in the
    vertical plane of ankle and toe, until the toe is on the floor; the ankle stays where it
    is and the joints below the foot keep their local rotations. The turn is zero wherever
    the toe is on or above the floor, so it is continuous in time as the toe's path is; a
    motion whose toes never dip comes back as it was. A foot pointing straight down turns
    towards the front of its shin (:func:`_ahead`). Returns the motion and the largest lift
    of a toe (how far it moved up), in the take's length units."""
    sk = motion.skeleton
    if motion.n_frames == 0 or not any(g.toe is not None for g in legs):
        return motion, 0.0
    pos, wrot = world or forward_kinematics(sk.parents, motion.rotations, motion.translations)
    toes = toe_positions(legs, pos, wrot)
    scale = max(leg_length(sk, legs), 1e-9)
    low = np.nan_to_num(floor - toes[..., UP], nan=0.0)
    if not (low > 1e-9 * scale).any():
        return motion, 0.0
    rotations = motion.rotations.copy()
    lifted = _turn_toes(rotations, pos, wrot, toes, low, legs, sk, floor, scale)
    return Motion(sk, motion.frame_time, rotations, motion.translations), lifted


def _turn_toes(
    rotations: FloatArray,
    pos: FloatArray,
    wrot: FloatArray,
    toes: FloatArray,
    low: FloatArray,
    legs: list[Leg],
    sk: Skeleton,
    floor: float,
    scale: float,
) -> float:
    """:func:`lift_toes`'s turn, on local ``rotations`` in place, from the forward kinematics
    ``pos``/``wrot``, the toes (:func:`toe_positions`) and how far each is under ``floor``
    (``low``); returns the largest lift."""
    lifted = 0.0
    for k, g in enumerate(legs):
        f = low[:, k] > 1e-9 * scale
        if g.toe is None or not f.any():
            continue
        a = pos[f, g.ankle]
        v = toes[f, k] - a
        length = np.linalg.norm(v, axis=-1)
        rise = np.clip(floor - a[:, UP], -length, length)  # the toe's height over the ankle
        p = int(sk.parents[g.ankle])
        parent = wrot[f, p] if p >= 0 else rot.identity(int(f.sum()))
        ahead = _ahead(v, parent, np.array(g.toe), 1e-12 * scale)
        target = ahead * np.sqrt(np.maximum(length**2 - rise**2, 0.0))[:, None]
        target[:, UP] = rise
        new = rot.multiply(_arc(v, target), wrot[f, g.ankle])
        rotations[f, g.ankle] = rot.normalize(rot.multiply(rot.conjugate(parent), new))
        lifted = max(lifted, float((rise - v[:, UP]).max()))
    return lifted


def _ahead(v: FloatArray, parent: FloatArray, toe: FloatArray, eps: float) -> FloatArray:
    """Unit horizontal directions (N, 3) of the vertical planes :func:`lift_toes` turns feet
    in: the ankle-to-toe vectors ``v``'s own. A foot pointing straight down (or up) has none,
    and the shortest arc to the floor would be no turn at all (the toe stayed under it): such
    a foot turns towards where its toe points at rest under the shin (``parent``, the shin's
    world rotations), in front of the leg; +Z if that is vertical too."""
    flat = v.copy()
    flat[:, UP] = 0.0
    rest = rot.rotate(parent, toe)
    rest[:, UP] = 0.0
    n = np.linalg.norm(flat, axis=-1, keepdims=True)
    flat = np.where(n > eps, flat, rest)
    n = np.linalg.norm(flat, axis=-1, keepdims=True)
    forward = np.zeros_like(flat)
    forward[:, 2] = 1.0
    return np.where(n > eps, flat / np.maximum(n, 1e-300), forward)


def leg_length(skeleton: Skeleton, legs: list[Leg]) -> float:
    """Mean rest length hip-knee-ankle of ``legs`` (the scale of every threshold here)."""
    rest = rest_positions(skeleton)
    lengths = [
        np.linalg.norm(rest[g.knee] - rest[g.hip]) + np.linalg.norm(rest[g.ankle] - rest[g.knee])
        for g in legs
    ]
    return float(np.mean(lengths)) if lengths else 0.0


def runs(mask: BoolArray) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` of the True runs of a 1-d mask (stop exclusive)."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(s), int(e)) for s, e in zip(edges[::2], edges[1::2], strict=True)]


def clean(mask: BoolArray, min_frames: int) -> BoolArray:
    """Close gaps shorter than ``min_frames`` inside a 1-d mask, then drop runs as short."""
    out = np.asarray(mask, dtype=bool).copy()
    if min_frames <= 1:
        return out
    for s, e in runs(~out):
        if s > 0 and e < out.shape[0] and e - s < min_frames:
            out[s:e] = True
    for s, e in runs(out):
        if e - s < min_frames:
            out[s:e] = False
    return out


def frames_for(seconds: float, frame_time: float) -> int:
    """How many frames (at least one) ``seconds`` last at ``frame_time``."""
    return max(round(seconds / frame_time), 1)


def clean_legs(
    mask: BoolArray, frame_time: float, min_seconds: float = CONTACT_MIN_SECONDS
) -> BoolArray:
    """:func:`clean` on each leg's column of a ``(T, L)`` planted mask, runs and gaps shorter
    than ``min_seconds`` removed."""
    k = frames_for(min_seconds, frame_time)
    out = np.asarray(mask, dtype=bool).copy()
    for i in range(out.shape[1]):
        out[:, i] = clean(out[:, i], k)
    return out


def detect_contacts(
    motion: Motion,
    legs: list[Leg],
    height: float = CONTACT_HEIGHT,
    speed: float = CONTACT_SPEED,
    min_seconds: float = CONTACT_MIN_SECONDS,
    positions: FloatArray | None = None,
) -> BoolArray:
    """Planted feet ``(T, len(legs))`` of a take (module docstring, step 1).

    ``positions`` are the take's world joint positions if already computed.
    """
    if not legs:
        return np.zeros((motion.n_frames, 0), dtype=bool)
    pos = (
        positions
        if positions is not None
        else forward_kinematics(motion.skeleton.parents, motion.rotations, motion.translations)[0]
    )
    ankles = pos[:, [g.ankle for g in legs]]
    scale = leg_length(motion.skeleton, legs)
    if motion.n_frames < 2 or scale <= 0:
        return np.zeros((motion.n_frames, len(legs)), dtype=bool)
    h = ankles[..., UP]
    floor = np.percentile(h, 5)
    v = np.linalg.norm(np.gradient(ankles, motion.frame_time, axis=0), axis=-1)
    planted = (h - floor < height * scale) & (v < speed * scale)
    return clean_legs(planted, motion.frame_time, min_seconds)


def _arc(x: FloatArray, y: FloatArray) -> FloatArray:
    """Shortest-arc quaternions turning direction ``x`` onto ``y`` (..., 3)."""
    xn = x / np.linalg.norm(x, axis=-1, keepdims=True)
    yn = y / np.linalg.norm(y, axis=-1, keepdims=True)
    q = np.concatenate([1.0 + np.sum(xn * yn, axis=-1, keepdims=True), np.cross(xn, yn)], -1)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(n > 1e-12, q / np.maximum(n, 1e-300), rot.identity(q.shape[:-1]))


def _ease(x: FloatArray) -> FloatArray:
    """Smoothstep on [0, 1]: zero slope at both ends, so a fade changes no velocity."""
    return x * x * (3.0 - 2.0 * x)


def _spread(
    ankle: FloatArray, goal: FloatArray, planted: BoolArray, blend_frames: int
) -> FloatArray:
    """Each frame's ankle correction for one leg: ``goal - ankle`` on planted frames; around
    each planted run it continues the run's edge correction, value and rate (one-sided
    difference inside the run), under a smoothstep weight that falls to zero over
    ``blend_frames`` (fewer where two runs are closer than two fades). With ``w = 1`` and
    ``w' = 0`` at the edge, position and velocity both meet the run's: the foot slows onto
    its footprint instead of stopping dead (a jump of 5 cm/frame² at every footfall with a
    constant fade). Where no correction is needed it is zero everywhere."""
    T = ankle.shape[0]
    delta = np.zeros_like(ankle)
    spans = runs(planted)
    for s, e in spans:
        delta[s:e] = goal[s:e] - ankle[s:e]
    gaps: list[tuple[tuple[int, int] | None, tuple[int, int] | None]] = [
        (None, spans[0]), *itertools.pairwise(spans), (spans[-1], None)
    ] if spans else []  # fmt: skip
    for before, after in gaps:
        lo = before[1] if before else 0  # first frame of the gap
        hi = after[0] if after else T  # one past its last frame
        gap = hi - lo
        width = min(blend_frames, gap // 2 if (before and after) else gap)
        if width < 1:
            continue
        k = np.arange(1, width + 1)
        w = _ease(1.0 - k / (width + 1.0))[:, None]
        if before:
            s, e = before
            rate = delta[e - 1] - delta[e - 2] if e - s > 1 else np.zeros(3)
            delta[lo - 1 + k] += w * (delta[e - 1] + k[:, None] * rate)
        if after:
            s, e = after
            rate = delta[s + 1] - delta[s] if e - s > 1 else np.zeros(3)
            delta[hi - k] += w * (delta[s] - k[:, None] * rate)
    return delta


def _straight_hinge(
    pos: FloatArray, wrot: FloatArray, legs: list[Leg], k: int, frames: BoolArray
) -> FloatArray:
    """Knee hinge axes for frames where leg ``k`` is straight (it has no bend of its own).

    The usual hinge of this leg, in its hip's frame, over the frames of the take where the
    knee is bent; for a leg never bent, the body's right-pointing axis (hip to hip), the
    hinge of a knee that bends forward. Either is made perpendicular to the thigh.
    """
    g = legs[k]
    u_all = pos[:, g.hip] - pos[:, g.knee]
    v_all = pos[:, g.ankle] - pos[:, g.knee]
    h_all = np.cross(u_all, v_all)
    size = np.linalg.norm(u_all, axis=-1) * np.linalg.norm(v_all, axis=-1)
    bent = np.linalg.norm(h_all, axis=-1) > 1e-3 * np.maximum(size, 1e-300)
    if bent.any():
        local = rot.rotate(rot.conjugate(wrot[bent, g.hip]), h_all[bent])
        usual = np.mean(local / np.linalg.norm(local, axis=-1, keepdims=True), axis=0)
    else:
        usual = np.zeros(3)
    if np.linalg.norm(usual) > 1e-6:
        hinge = rot.rotate(wrot[frames, g.hip], usual)
    else:
        sides = {leg.side: leg.hip for leg in legs}
        if {"left", "right"} <= set(sides):
            hinge = pos[frames, sides["right"]] - pos[frames, sides["left"]]
        else:
            hinge = rot.rotate(wrot[frames, g.hip], np.array([0.0, 0.0, 1.0]))
    thigh = u_all[frames] / np.linalg.norm(u_all[frames], axis=-1, keepdims=True)
    hinge = hinge - np.sum(hinge * thigh, axis=-1, keepdims=True) * thigh
    n = np.linalg.norm(hinge, axis=-1, keepdims=True)
    # Perpendicular to the thigh in any case: a last resort where the axis ran along it.
    spare = np.cross(
        thigh, np.array([0.0, 0.0, 1.0]) if abs(thigh[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    )
    return np.where(n > 1e-9, hinge / np.maximum(n, 1e-300), spare)


def _position_root(skeleton: Skeleton, legs: list[Leg]) -> int | None:
    """The topmost joint with position channels, if it carries both legs."""
    for j, ch in enumerate(skeleton.channels):
        if any(c in POSITION_CHANNELS for c in ch):
            carries = all(j == g.hip or _is_ancestor(skeleton.parents, j, g.hip) for g in legs)
            return j if carries else None
    return None


def no_correction() -> dict[str, float | int]:
    """The report of :func:`lock_feet` when nothing was corrected (or planting was off)."""
    return {"frames": 0, "max_correction": 0.0, "max_lift": 0.0, "max_drop": 0.0,
            "max_residual": 0.0, "max_toe_lift": 0.0}  # fmt: skip


def _with_toes(
    out: Motion,
    motion: Motion,
    legs: list[Leg],
    toe_floor: float | None,
    report: dict[str, float | int],
    world: tuple[FloatArray, FloatArray] | None,
) -> tuple[Motion, dict[str, float | int]]:
    """:func:`lock_feet`'s last step: :func:`lift_toes` on ``out`` (``motion`` after the ankle
    pass, ``world`` its forward kinematics), and the frames changed by either pass."""
    if toe_floor is None:
        return out, report
    out, lifted = lift_toes(out, legs, toe_floor, world)
    report["max_toe_lift"] = lifted
    if lifted > 0:
        changed = np.any(out.rotations != motion.rotations, axis=(1, 2))
        changed |= np.any(out.translations != motion.translations, axis=(1, 2))
        report["frames"] = int(changed.sum())
    return out, report


def lock_feet(
    motion: Motion,
    legs: list[Leg],
    planted: BoolArray,
    goals: FloatArray,
    blend_frames: int = 4,
    world: tuple[FloatArray, FloatArray] | None = None,
    floor: float | None = None,
    toe_floor: float | None = None,
) -> tuple[Motion, dict[str, float | int]]:
    """``motion`` with each planted ankle moved onto its goal (module docstring, step 3).

    ``planted`` (T, L) and ``goals`` (T, L, 3) per frame and leg (goals are read only where
    planted). ``world`` is the motion's forward kinematics (positions, rotations) if the
    caller has it. ``floor``, if given, is the lowest height an ankle may take, planted or
    not: an extrapolated swing foot that would dip under it (25 cm under the inputs' lowest
    ankle at alpha -2 between a tired and an active run) is lifted onto it by the same leg
    IK; the lift is continuous in time, as the ankle's own path is. Returns the motion and a
    report: ``frames`` changed, largest ankle ``max_correction``, largest ``max_lift`` onto
    the floor, body ``max_drop`` and ``max_residual`` (the largest distance left between a
    planted ankle and its goal: out of reach even after the capped drop, or no joint to
    lower), in the take's length units. With ``toe_floor`` no toe is left under it
    (:func:`lift_toes`, after the ankles; the report's ``max_toe_lift``).
    """
    T = motion.n_frames
    sk = motion.skeleton
    report = no_correction()
    if not legs or T == 0:
        return motion, report
    pos, wrot = world or forward_kinematics(sk.parents, motion.rotations, motion.translations)
    rotations, translations, _, _, active = _ankle_pass(
        motion.rotations, motion.translations, pos, wrot, sk, legs, planted, goals,
        blend=blend_frames, floor=floor, scale=leg_length(sk, legs),
        root=_position_root(sk, legs), keep_straight=False, report=report,
    )  # fmt: skip
    if not active:
        return _with_toes(motion, motion, legs, toe_floor, report, (pos, wrot))
    out = Motion(sk, motion.frame_time, rotations, translations)
    # What the IK could not do (a goal out of reach even after the capped drop, or no joint
    # to lower): the largest distance left between a planted ankle and its goal.
    world_out = forward_kinematics(sk.parents, rotations, translations)
    reached = world_out[0][:, [g.ankle for g in legs]]
    left = np.linalg.norm(reached - goals, axis=-1)[planted]
    report["max_residual"] = float(left.max()) if left.size else 0.0
    return _with_toes(out, motion, legs, toe_floor, report, world_out)


def _ankle_pass(
    rotations: FloatArray,
    translations: FloatArray,
    pos: FloatArray,
    wrot: FloatArray,
    sk: Skeleton,
    legs: list[Leg],
    planted: BoolArray,
    goals: FloatArray,
    *,
    blend: int,
    floor: float | None,
    scale: float,
    root: int | None,
    keep_straight: bool,
    report: dict[str, float | int],
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, bool]:
    """:func:`lock_feet`'s ankle pass (module docstring, step 3) on arrays: local rotations
    and translations (T, J, ...) with their forward kinematics ``pos``/``wrot``. Returns new
    rotations, translations, the legs' world positions and rotations after the pass (the
    other joints' as given, lowered with the body), and whether anything was corrected; fills
    ``report`` (all but ``max_residual``). The inputs are not modified.

    With ``keep_straight`` a leg straighter than the IK's reach (0.999 of a straight leg for
    the body's drop, 0.9999 for the knee) counts as reaching as far as it is: a correction of
    a micrometre then neither lowers a straight-legged stance nor bends its straight knee by
    1.6 degrees on the first frame it touches (a jump that an edit's model reads as a burst
    of acceleration and jerk). :class:`FootLock` locks so; :func:`lock_feet` does not.
    """
    T = rotations.shape[0]
    tol = 1e-9 * max(scale, 1e-9)
    ankle = pos[:, [g.ankle for g in legs]]
    delta = np.stack(
        [_spread(ankle[:, k], goals[:, k], planted[:, k], blend) for k in range(len(legs))],
        axis=1,
    )
    if floor is not None:
        lift = np.maximum(floor - (ankle[..., UP] + delta[..., UP]), 0.0)
        delta[..., UP] += lift
        report["max_lift"] = float(lift.max())
    active = np.linalg.norm(delta, axis=-1) > tol
    if not active.any():
        return rotations, translations, pos, wrot, False
    goal = ankle + delta

    # Lower the body where a goal is out of the leg's reach.
    up = np.zeros(3)
    up[UP] = 1.0
    need = np.zeros((T, len(legs)))
    for k, g in enumerate(legs):
        full = np.linalg.norm(pos[:, g.knee] - pos[:, g.hip], axis=-1) + np.linalg.norm(
            pos[:, g.ankle] - pos[:, g.knee], axis=-1
        )
        reach = 0.999 * full
        if keep_straight:
            now = np.linalg.norm(pos[:, g.ankle] - pos[:, g.hip], axis=-1)
            reach = np.maximum(reach, np.minimum(now, full * (1 - 1e-9)))
        d = goal[:, k] - pos[:, g.hip]
        horizontal2 = np.sum(d * d, axis=-1) - d[:, UP] ** 2
        s = np.sqrt(np.maximum(reach**2 - horizontal2, 0.0))
        # Lowering helps only a goal below reach; one too far sideways stays out of reach.
        below = active[:, k] & (horizontal2 < reach**2)
        need[:, k] = np.where(below, np.maximum(-s - d[:, UP], 0.0), 0.0)
    # Never more than a quarter leg: a goal further out is a bad goal, not a reason to squat.
    drop = np.minimum(need.max(axis=1), MAX_DROP * scale)
    rotations = rotations.copy()
    translations = translations.copy()
    wrot = wrot.copy()
    if root is not None and drop.max() > tol:
        sigma = max(blend / 2.0, 0.5)
        drop = gaussian_filter1d(maximum_filter1d(drop, 2 * int(3 * sigma) + 1), sigma)
        move = -drop[:, None] * up
        p = int(sk.parents[root])
        if p >= 0:
            move = rot.rotate(rot.conjugate(wrot[:, p]), move)
        translations[:, root] += move
        pos = pos - drop[:, None, None] * up
        report["max_drop"] = float(drop.max())
        # The eased drop reaches frames and feet whose goals needed nothing (a swing foot,
        # the frames around a planted run): their ankles go back to where they were.
        active |= (drop > tol)[:, None]
    else:
        pos = pos.copy()

    parents = sk.parents
    for k, g in enumerate(legs):
        f = active[:, k]
        if not f.any():
            continue
        a, b, c, t = pos[f, g.hip], pos[f, g.knee], pos[f, g.ankle], goal[f, k]
        u, v = a - b, c - b
        l1, l2 = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
        hinge = np.cross(u, v)
        ok = np.linalg.norm(hinge, axis=-1) > 1e-6 * l1 * l2
        if not ok.all():
            hinge = np.where(ok[:, None], hinge, _straight_hinge(pos, wrot, legs, k, f))
        cos_now = np.sum(u * v, axis=-1) / (l1 * l2)
        reach = (l1 + l2) * 0.9999
        if keep_straight:
            reach = np.maximum(reach, np.minimum(np.linalg.norm(c - a, axis=-1),
                                                 (l1 + l2) * (1 - 1e-9)))  # fmt: skip
        dist = np.clip(np.linalg.norm(t - a, axis=-1), np.abs(l1 - l2) * 1.0001, reach)
        cos_goal = (l1**2 + l2**2 - dist**2) / (2 * l1 * l2)
        bend = rot.from_axis_angle(
            hinge, np.arccos(np.clip(cos_goal, -1, 1)) - np.arccos(np.clip(cos_now, -1, 1))
        )
        c_bent = b + rot.rotate(bend, v)
        swing = _arc(c_bent - a, t - a)
        both = rot.multiply(swing, bend)
        hip_new = rot.multiply(swing, wrot[f, g.hip])
        knee_new = rot.multiply(both, wrot[f, g.knee])
        ph = int(parents[g.hip])
        pk, pa = int(parents[g.knee]), int(parents[g.ankle])
        hip_parent = wrot[f, ph] if ph >= 0 else rot.identity(int(f.sum()))
        knee_parent = hip_new if pk == g.hip else rot.multiply(swing, wrot[f, pk])
        ankle_parent = knee_new if pa == g.knee else rot.multiply(both, wrot[f, pa])
        for j, parent_new, new in (
            (g.hip, hip_parent, hip_new),
            (g.knee, knee_parent, knee_new),
            (g.ankle, ankle_parent, wrot[f, g.ankle]),
        ):
            rotations[f, j] = rot.normalize(rot.multiply(rot.conjugate(parent_new), new))
        # The leg's new world transforms (the foot keeps its world orientation; the knee and
        # the ankle move with the swing and the bend), for a toe pass without kinematics.
        wrot[f, g.hip], wrot[f, g.knee] = hip_new, knee_new
        if pa != g.knee:
            wrot[f, pa] = ankle_parent
        pos[f, g.knee] = a + rot.rotate(swing, b - a)
        pos[f, g.ankle] = a + rot.rotate(swing, c_bent - a)
    report["frames"] = int(active.any(axis=1).sum())
    report["max_correction"] = float(np.linalg.norm(delta, axis=-1).max())
    return rotations, translations, pos, wrot, True


class FootLock:
    """:func:`lock_feet` prepared once per rig, for callers that lock many edits of one take.

    The Effort knob editor (``motionlab.laban.effort``) locks the feet of every candidate edit
    it evaluates (thousands per solve), so what :func:`lock_feet` recomputes on every call is
    computed here once: the rest length of the legs (a forward-kinematics pass of the rest
    pose) and the joint that lowers the body. The caller passes the edit's forward kinematics
    (of the legs at least), and the toe pass reads the legs' world transforms that the ankle
    pass updates, so :meth:`lock` runs no forward kinematics of its own. The algorithm is
    :func:`lock_feet`'s, with straight legs kept straight (:func:`_ankle_pass`,
    ``keep_straight``).
    """

    def __init__(self, skeleton: Skeleton, legs: list[Leg]) -> None:
        self.skeleton = skeleton
        self.legs = legs
        self.scale = leg_length(skeleton, legs) if legs else 0.0
        self.root = _position_root(skeleton, legs) if legs else None
        self.ankles = [g.ankle for g in legs]

    def lock(
        self,
        rotations: FloatArray,
        translations: FloatArray,
        pos: FloatArray,
        wrot: FloatArray,
        planted: BoolArray,
        goals: FloatArray,
        *,
        blend: int,
        floor: float | None,
        toe_floor: float | None,
    ) -> tuple[FloatArray, FloatArray, dict[str, float | int]]:
        """Local rotations and translations with the planted feet on ``goals`` (T, L, 3).

        ``pos``/``wrot`` are the forward kinematics of the legs of ``rotations`` (the inputs
        are not modified). The report is :func:`lock_feet`'s without ``max_residual`` (the
        caller measures it on its own final forward kinematics).
        """
        report = no_correction()
        legs = self.legs
        if not legs or rotations.shape[0] == 0:
            return rotations, translations, report
        sk = self.skeleton
        rotations, translations, pos, wrot, active = _ankle_pass(
            rotations, translations, pos, wrot, sk, legs, planted, goals, blend=blend,
            floor=floor, scale=self.scale, root=self.root, keep_straight=True, report=report,
        )  # fmt: skip
        if not active:
            rotations = rotations.copy()
        if toe_floor is not None and any(g.toe is not None for g in legs):
            toes = toe_positions(legs, pos, wrot)
            low = np.nan_to_num(toe_floor - toes[..., UP], nan=0.0)
            scale = max(self.scale, 1e-9)
            report["max_toe_lift"] = _turn_toes(
                rotations, pos, wrot, toes, low, legs, sk, toe_floor, scale
            )
        return rotations, translations, report


def plant_like(
    motion: Motion,
    reference: Motion,
    planted: BoolArray | None = None,
    legs: list[Leg] | None = None,
) -> tuple[Motion, dict[str, float | int]]:
    """``motion``, an edit of ``reference``'s joint angles, with its feet back on ``reference``'s.

    For edits that keep the reference's root path and clock and change the angles (a band
    equalizer, a band mix on one take's root): amplified or mixed leg bands move a planted foot
    although the body travels as before, so it skates. Each foot ``planted`` (default: where
    ``reference`` plants it, :func:`detect_contacts`) is put on the reference's own ankle
    position by :func:`lock_feet`, the correction eased in and out over
    :data:`BLEND_SECONDS`, and no ankle goes below the reference's lowest. Where the edit left
    the feet where they were, nothing changes, bit for bit. Returns the motion and
    :func:`lock_feet`'s report.
    """
    if motion.n_frames != reference.n_frames:
        raise ValueError(
            f"the edit has {motion.n_frames} frames and its reference {reference.n_frames}"
        )
    legs = find_legs(motion.skeleton) if legs is None else legs
    if not legs or motion.n_frames == 0:
        return motion, no_correction()
    ref = forward_kinematics(
        reference.skeleton.parents, reference.rotations, reference.translations
    )
    if planted is None:
        planted = detect_contacts(reference, legs, positions=ref[0])
    goals = ref[0][:, [g.ankle for g in legs]]
    blend = frames_for(BLEND_SECONDS, motion.frame_time)
    floor = float(goals[..., UP].min())
    return lock_feet(motion, legs, planted, goals, blend_frames=blend, floor=floor,
                     toe_floor=toe_floor([ref], legs))  # fmt: skip
