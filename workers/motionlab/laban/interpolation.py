"""Interpolating and extrapolating between a low- and a high-intensity take (dissertation 7.5).

7.5: "The two example motion segments were aligned using dynamic time warping. Then the low and
high were interpolated and extrapolated for values alpha = -2, ..., 2. Since the interpolation and
extrapolation was performed on adjoining angles, spherical interpolation was employed." The
extrapolations (``alpha > 1``) looked "much 'stronger' in appearance than any of the original motion
capture recordings", which is the knob the platform exposes.

Steps, each a documented choice:

1. **Alignment** (:func:`align_takes`). DTW (3.1, 7.3) with the geodesic cost summed over all
   joints' *local* rotations (``motionlab.signal.dtw``, ``metric="geodesic"``). The path runs
   ``(low frame, high frame)`` and defines the common warped time axis: one frame per path step.
2. **Rotations.** Per warped frame and joint, ``slerp(q_low, q_high, alpha)`` (6.1.2):
   ``alpha = 0`` is the low take, ``alpha = 1`` the high take, values above ``1`` continue
   along the same geodesic at constant angular rate. Below ``0`` the extrapolation continues
   from the low take with the *smoothed* difference, ``q_low exp(alpha S(ln(q_low* q_high)))``
   (:func:`extrapolate_below_low`), ``S`` a centred moving average over
   ``EXTRAPOLATION_SMOOTH_SECONDS`` either side (of the low take's frame time, in path steps),
   just as the ``"blend"`` clock (step 4) extrapolates a smoothed rate difference. Why: the
   difference of two aligned poses changes fast where one take moves and the other does not
   (the high take's extra arm swing, an elbow it bends and the low take does not, its DTW
   dwells and catch-ups), and subtracting that part does not remove motion, it adds its
   mirror image: the arms swing the other way, twice as far, at ``alpha = -2``. Measured on
   the ten Bandai Namco raise-up-both-hands pairs (exhausted vs active) on the ``"blend"``
   clock, the plain slerp made ``alpha = -2`` *faster* than the low take (mean arm speed 1.08
   against 0.76 rad/s on pair 1, on a clock 2.2 times as long) and the neutral-reference
   intensity model of :mod:`motionlab.laban.intensity` (trained on the other nine pairs)
   called up to 45% of its moving frames high (49% at ``alpha = -1``), where the low take
   itself gets at most 9%. "Less" of a motion is bounded by stillness; what carries on below
   the low take is the slow part of the difference: posture (the slump) and the reach of the
   movement, with the tempo from the clock. Now pair 1 at ``alpha = -2`` moves its arms at
   0.49 rad/s and no pair has a frame called high at ``alpha = -2`` or ``-1``. Above ``1``
   adding more of the high take's extra motion is the exaggeration 7.5 sought, so that side
   keeps the geodesic. ``alpha = 0`` is still the low take exactly, and the rule is
   continuous in ``alpha`` (not smooth: its slope changes at 0).
3. **Translations** (the root's travel, and any other position channels). Interpolating root
   *positions* and root *velocities* on the warped axis is the same thing (the per-step
   displacements telescope), so the only real choice is where the result starts. Extrapolating
   the start point as well would put an ``alpha = 2`` character at ``2 p_high(0) - p_low(0)``, a
   meaningless place. So the displacement from each take's first frame is interpolated and
   extrapolated, ``(1 - alpha) (p_low - p_low(0)) + alpha (p_high - p_high(0))``, and added to a
   start point interpolated with ``alpha`` clamped to ``[0, 1]``. ``alpha = 0, 1`` give the takes
   exactly;
   ``alpha = 2`` starts where the high take starts and travels (and bobs) twice the high take's
   excess over the low one. Displacements are in the world frame: the two takes are assumed
   to face the same way, as repeated captures of one phrase in one session do.
4. **Timing.** DTW discards timing, which 7.3 suspected "may be a crucial difference between
   high and low intensity performances". ``timing`` chooses the output clock:

   * ``"low"`` / ``"high"`` - the result is resampled onto that take's own frames, the idea of
     :func:`~motionlab.signal.dtw.warp_to_reference`: every frame of the reference take receives
     the mean of the warped frames the path matched to it (for rotations the mean is taken in
     the tangent space at the first of those frames, since quaternions cannot be averaged
     component-wise). Consequence: ``alpha = 0`` with ``timing="low"`` reproduces the low take
     exactly on *every* frame, because all warped frames matched to one low frame carry that
     same low rotation; likewise ``alpha = 1`` with ``timing="high"``. Across (``alpha = 1`` on
     the low clock) a frame is reproduced exactly only where the path maps it one-to-one; where the
     other take advances while this one dwells, the frame gets their tangent-space average.
   * ``"blend"`` - frame durations are interpolated. A path step advancing the low take by
     ``a`` frames and the high take by ``b`` frames (``a, b ∈ {0, 1}``) lasts
     ``d_low = a dt_low`` on the low clock and ``d_high = b dt_high`` on the high one. For
     ``alpha ∈ [0, 1]`` the step lasts ``(1 - alpha) d_low + alpha d_high``, which is never
     negative. Beyond, the extrapolation continues from the nearer take with the *local* rate
     difference, ``d_high + (alpha - 1) S(d_high - d_low)`` for ``alpha > 1``
     (``d_low + alpha S(d_high - d_low)`` for ``alpha < 0``), where ``S`` is a moving average
     over ``2 * BLEND_SMOOTH_STEPS + 1`` path steps:
     single DTW steps alternate between "only low advances" and "only high advances", and
     extrapolating them one by one would clamp the negative ones and so lengthen the result
     even for two takes of equal tempo. The duration is clamped to stay positive: at least
     ``min_duration_fraction`` of the nearer take's own step (so an ``alpha = 2`` take plays at most
     ``1 / min_duration_fraction`` times faster than the high take, and never backwards).
     Steps that last zero (the nearer take dwells) collapse onto one frame by the tangent
     averaging above. The warped axis is then resampled uniformly (slerp between neighbours)
     at the interpolated frame time. ``alpha = 0`` and ``alpha = 1`` give the low and high clocks
     exactly.
   * ``"aligned"`` - no resampling: the warped axis itself (one frame per path step), on which
     ``alpha = 0`` and ``alpha = 1`` are the aligned inputs ``warp(low)``, ``warp(high)``.
5. **Feet** (``feet="contact"``, the default; :mod:`motionlab.contact`). Slerping the leg angles
   and extrapolating the hips' height are independent, so beyond ``[0, 1]`` feet float, sink
   and slide (12 cm above the floor at ``alpha = 2`` and 20 cm below it at ``-2`` on the Bandai
   Namco raise-up-both-hands pair; a walk's planted foot sliding at 70 cm/s). A foot is kept
   planted on the output frames where *both* inputs plant it (at the path step the frame
   stands for). Its goal there: the height ``(1 - a) h_low + a h_high`` with ``a`` the alpha
   clamped to ``[0, 1]`` (both takes stand on one floor, so no extrapolated height), and on the
   ground plane the output's own hip (its mean over the planted run) plus where the inputs
   stand relative to their hips, each turned from its own facing to the output's, blended
   with the same ``a`` (the output's own mean foot position inherits the extrapolated legs'
   error, and a world-frame offset would depend on which way each take faces). Two-bone IK
   puts the ankle there,
   lowering the body where a leg cannot reach. No ankle, planted or swinging, goes below the
   lowest ankle of either input (a tired vs active run's swing foot dipped 25 cm under it at
   ``alpha = -2``): the same IK lifts it there. No toe goes below the inputs' lowest toe
   either (extrapolated feet pitched the toes up to 4 cm through it on the Bandai Namco run
   and dash): the foot turns about its ankle until the toe is on it. Wherever the output
   already is an input (``alpha = 0`` or ``1`` on that take's clock, or ``"aligned"``) every
   goal is where the foot is, and the motion is returned untouched.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import contact, rotations
from motionlab.kinematics import Motion, forward_kinematics
from motionlab.signal import dtw as sdtw

__all__ = [
    "ALPHA_RANGE",
    "BLEND_SMOOTH_STEPS",
    "EXTRAPOLATION_SMOOTH_SECONDS",
    "FEET_MODES",
    "TIMINGS",
    "Alignment",
    "align_takes",
    "blend_durations",
    "check_compatible",
    "check_feet",
    "collapse",
    "extrapolate_below_low",
    "interpolate",
    "interpolate_aligned",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
Timing = Literal["low", "high", "blend", "aligned"]
Feet = Literal["contact", "free"]


#: What a generated take's feet do: planted where the inputs plant them, or left as computed.
FEET_MODES = ("contact", "free")
#: The output clocks of :func:`interpolate` (``"aligned"``: the common DTW axis, for surveys).
TIMINGS = ("low", "high", "blend", "aligned")


def check_feet(feet: str) -> None:
    """A ``feet`` argument is ``"contact"`` or ``"free"`` (ValueError otherwise)."""
    if feet not in FEET_MODES:
        raise ValueError(f"feet must be 'contact' or 'free'; got {feet!r}")


#: The range 7.5 explored, ``alpha = -2 ... 2``.
ALPHA_RANGE = (-2.0, 2.0)
#: Half width, in path steps, of the moving average of the rate difference in ``"blend"``.
BLEND_SMOOTH_STEPS = 7
#: Half width (seconds of the low take's frames) of the moving average of the pose difference
#: that the extrapolation below the low take continues (module docstring, step 2): 15 path
#: steps at 30 fps, a one-second window.
EXTRAPOLATION_SMOOTH_SECONDS = 0.5


def check_compatible(a: Motion, b: Motion, names: tuple[str, str] = ("low", "high")) -> None:
    """Raise ``ValueError`` unless ``a`` and ``b`` are Motions on the same joint hierarchy.

    Joint names and parents must match; rest offsets may differ slightly between captures and
    are carried by the translations anyway.
    """
    for m, name in zip((a, b), names, strict=True):
        if not isinstance(m, Motion):
            raise ValueError(f"{name} must be a Motion; got {type(m).__name__}")
    sa, sb = a.skeleton, b.skeleton
    if sa.names != sb.names or not np.array_equal(sa.parents, sb.parents):
        raise ValueError(
            f"{names[0]} and {names[1]} must share a skeleton (same joint names and parents); "
            f"got {sa.n_joints} joints {sa.names[:3]}... and {sb.n_joints} joints "
            f"{sb.names[:3]}...; reduce both to the standard skeleton first"
        )


@dataclass(frozen=True, eq=False)
class Alignment:
    """The DTW alignment of a low and a high take, as :func:`align_takes` returns it.

    ``path[h] = (i, j)`` pairs low frame ``i`` with high frame ``j`` on warped frame ``h``.
    """

    low: Motion
    high: Motion
    path: IntArray
    distance: float

    @property
    def n_steps(self) -> int:
        """Frames of the common warped axis (path length)."""
        return int(self.path.shape[0])

    @property
    def one_to_one(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Masks over low and high frames that the path matches to exactly one warped frame."""
        n, m = self.low.n_frames, self.high.n_frames
        return (
            np.bincount(self.path[:, 0], minlength=n) == 1,
            np.bincount(self.path[:, 1], minlength=m) == 1,
        )

    def summary(self) -> dict[str, float | int]:
        """JSON-ready figures for job reports: lengths, path length, cost, stretch."""
        steps = np.diff(self.path, axis=0)
        diag = int(np.sum(steps.sum(axis=1) == 2))
        return {
            "low_frames": self.low.n_frames,
            "high_frames": self.high.n_frames,
            "path_length": self.n_steps,
            "distance": self.distance,
            "mean_cost_per_step": self.distance / self.n_steps,
            "diagonal_fraction": diag / max(len(steps), 1),
        }


def align_takes(
    low: Motion,
    high: Motion,
    window: int | None = None,
    step_pattern: sdtw.StepPattern = "symmetric",
) -> Alignment:
    """DTW-align two takes of one phrase on their local rotations (7.3, 7.5).

    The cost is the geodesic angle summed over all joints (6.1.1); ``window`` is a Sakoe-Chiba
    radius in frames and ``step_pattern`` either unit or 7.3 weights (``motionlab.signal.dtw``).
    Raises ``ValueError`` if the skeletons differ.
    """
    check_compatible(low, high)
    distance, path = sdtw.dtw(
        low.rotations, high.rotations, metric="geodesic", window=window, step_pattern=step_pattern
    )
    return Alignment(low=low, high=high, path=path, distance=float(distance))


def _check_alphas(alphas: ArrayLike) -> FloatArray:
    a = np.atleast_1d(np.asarray(alphas, dtype=np.float64))
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"alphas must be a number or a 1-d sequence; got shape {a.shape}")
    lo, hi = ALPHA_RANGE
    if not np.isfinite(a).all() or (a < lo).any() or (a > hi).any():
        raise ValueError(f"alphas must lie in [{lo}, {hi}] (7.5); got {a.tolist()}")
    return a


def interpolate_aligned(alignment: Alignment, alpha: float) -> tuple[FloatArray, FloatArray]:
    """Rotations ``(p, J, 4)`` and translations ``(p, J, 3)`` at ``alpha`` on the warped axis.

    Rotations are slerped per joint (below ``alpha = 0``: :func:`extrapolate_below_low`);
    translations follow the start-anchored rule of the module docstring (step 3).
    """
    a = float(_check_alphas(alpha)[0])
    p = alignment.path
    ql = alignment.low.rotations[p[:, 0]]
    qh = alignment.high.rotations[p[:, 1]]
    if a < 0.0:
        half = max(1, round(EXTRAPOLATION_SMOOTH_SECONDS / alignment.low.frame_time))
        q = extrapolate_below_low(ql, qh, a, half)
    else:
        q = rotations.normalize(rotations.slerp(ql, qh, a))
    tl = alignment.low.translations[p[:, 0]]
    th = alignment.high.translations[p[:, 1]]
    start = tl[0] + min(max(a, 0.0), 1.0) * (th[0] - tl[0])
    t = start + (1.0 - a) * (tl - tl[0]) + a * (th - th[0])
    return q, t


def collapse(quats: FloatArray, trans: FloatArray, keys: IntArray) -> tuple[FloatArray, FloatArray]:
    """Merge consecutive frames sharing a key: tangent-space mean of rotations, mean translation.

    ``keys`` (p,) is non-decreasing, starting at 0 and rising by 0 or 1 per frame (a DTW path
    column). Each group's rotations are averaged in the tangent space at the group's first
    frame, so a group of identical rotations returns that rotation exactly. The averaging itself
    is :func:`~motionlab.signal.dtw.warp_to_reference` along the path (warped frame, key).
    """
    k = np.asarray(keys, dtype=np.intp)
    n_groups = int(k[-1]) + 1
    first = np.searchsorted(k, np.arange(n_groups))
    ref = quats[first]
    v = rotations.log_at(ref[k], quats)
    walk = np.column_stack([np.arange(k.shape[0]), k])
    v_mean = sdtw.warp_to_reference(v, walk, side=0)
    t_mean = sdtw.warp_to_reference(trans, walk, side=0)
    q = rotations.normalize(rotations.multiply(ref, rotations.exp(v_mean)))
    return q, t_mean


def extrapolate_below_low(
    q_low: FloatArray, q_high: FloatArray, alpha: float, half: int
) -> FloatArray:
    """``q_low exp(alpha S(ln(q_low* q_high)))`` for ``alpha <= 0`` (module docstring, step 2).

    ``q_low`` and ``q_high`` are ``(p, J, 4)``, the two takes on the warped axis; the
    difference of each pair (a tangent vector at ``q_low``, the high pose seen from the low
    one, as slerp uses it) is averaged over ``2 * half + 1`` path steps, fewer at the ends
    (the in-range mean). ``alpha = 0`` returns ``q_low``; with ``half = 0`` this is
    ``slerp(q_low, q_high, alpha)``.
    """
    if alpha > 0.0:
        raise ValueError(f"extrapolate_below_low needs alpha <= 0; got {alpha}")
    if half < 0:
        raise ValueError(f"half must be >= 0 path steps; got {half}")
    d = rotations.log_at(q_low, q_high)
    if half > 0 and d.shape[0] > 1:
        d = _moving_average_rows(d, half)
    return rotations.normalize(rotations.multiply(q_low, rotations.exp(alpha * d)))


def _moving_average_rows(x: FloatArray, half: int) -> FloatArray:
    """Centred moving average along axis 0 over ``2 * half + 1`` rows, divided by the rows in
    range (as :func:`_moving_average`, for arrays of any trailing shape)."""
    n = x.shape[0]
    c = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
    rows = np.arange(n)
    lo, hi = np.maximum(rows - half, 0), np.minimum(rows + half + 1, n)
    count = (hi - lo).astype(np.float64).reshape(-1, *([1] * (x.ndim - 1)))
    return np.asarray((c[hi] - c[lo]) / count, dtype=np.float64)


def _moving_average(x: FloatArray, half: int) -> FloatArray:
    kernel = np.ones(2 * half + 1)
    # Dividing by the in-range count keeps the ends unbiased (no zero padding leaks in).
    return np.convolve(x, kernel, mode="same") / np.convolve(np.ones_like(x), kernel, mode="same")


def blend_durations(
    path: IntArray, dt_low: float, dt_high: float, alpha: float, min_duration_fraction: float
) -> FloatArray:
    """Per-step durations (p - 1,) of the ``"blend"`` clock (module docstring, step 4)."""
    steps = np.diff(path, axis=0).astype(np.float64)
    d_low, d_high = steps[:, 0] * dt_low, steps[:, 1] * dt_high
    if 0.0 <= alpha <= 1.0:
        return (1.0 - alpha) * d_low + alpha * d_high
    diff = _moving_average(d_high - d_low, BLEND_SMOOTH_STEPS)
    if alpha > 1.0:
        return np.maximum(d_high + (alpha - 1.0) * diff, min_duration_fraction * d_high)
    return np.maximum(d_low + alpha * diff, min_duration_fraction * d_low)


def _resample_blend(
    q: FloatArray,
    t: FloatArray,
    path: IntArray,
    dt_low: float,
    dt_high: float,
    alpha: float,
    min_duration_fraction: float,
) -> tuple[FloatArray, FloatArray, float, IntArray]:
    """The ``"blend"`` clock's frames, and per frame the path step it stands for (the
    first step of the nearest merged group)."""
    durations = blend_durations(path, dt_low, dt_high, alpha, min_duration_fraction)
    keys = np.concatenate([[0], np.cumsum(durations > 0)])
    times = np.concatenate([[0.0], np.cumsum(durations)])
    first = np.searchsorted(keys, np.arange(int(keys[-1]) + 1))
    qg, tg = collapse(q, t, keys)
    times_g = times[first]
    frame_time = max((1.0 - alpha) * dt_low + alpha * dt_high, 0.1 * min(dt_low, dt_high))
    if qg.shape[0] == 1:
        return qg, tg, frame_time, first
    n_out = max(int(np.floor(times_g[-1] / frame_time + 1e-6)) + 1, 2)
    pos = np.interp(np.arange(n_out) * frame_time, times_g, np.arange(times_g.shape[0]))
    g0 = np.minimum(np.floor(pos).astype(np.intp), qg.shape[0] - 2)
    f = pos - g0
    q_out = rotations.slerp(qg[g0], qg[g0 + 1], f[:, None])
    t_out = tg[g0] + f[:, None, None] * (tg[g0 + 1] - tg[g0])
    return rotations.normalize(q_out), t_out, frame_time, first[np.rint(pos).astype(np.intp)]


@dataclass(frozen=True, eq=False)
class _Feet:
    """The inputs' legs, planted feet and ankle positions, computed once per call."""

    legs: list[contact.Leg]
    planted_low: NDArray[np.bool_]
    planted_high: NDArray[np.bool_]
    ankles_low: FloatArray
    ankles_high: FloatArray
    hips_low: FloatArray
    hips_high: FloatArray
    #: The lowest toe of either input: no generated toe goes below it.
    toe_floor: float | None = None

    @property
    def floor(self) -> float | None:
        """The lowest ankle height of either input: no generated ankle goes below it."""
        if not self.legs:
            return None
        return float(
            min(self.ankles_low[..., contact.UP].min(), self.ankles_high[..., contact.UP].min())
        )

    @classmethod
    def of(cls, low: Motion, high: Motion) -> _Feet:
        legs = contact.find_legs(low.skeleton)
        ankles = [g.ankle for g in legs]
        wl, wh = (forward_kinematics(m.skeleton.parents, m.rotations, m.translations)
                  for m in (low, high))  # fmt: skip
        pl, ph = wl[0], wh[0]
        hips = [g.hip for g in legs]
        return cls(
            legs,
            contact.detect_contacts(low, legs, positions=pl),
            contact.detect_contacts(high, legs, positions=ph),
            pl[:, ankles],
            ph[:, ankles],
            pl[:, hips],
            ph[:, hips],
            contact.toe_floor([wl, wh], legs),
        )


def _plant_feet(
    motion: Motion, feet: _Feet, path: IntArray, steps: IntArray, alpha: float
) -> tuple[Motion, dict[str, float | int]]:
    """Keep the feet both inputs plant where the inputs plant them (step 5)."""
    lo, hi = path[steps, 0], path[steps, 1]
    planted = contact.clean_legs(feet.planted_low[lo] & feet.planted_high[hi], motion.frame_time)
    world = forward_kinematics(motion.skeleton.parents, motion.rotations, motion.translations)
    ankles = world[0][:, [g.ankle for g in feet.legs]]
    hips = world[0][:, [g.hip for g in feet.legs]]
    a = min(max(alpha, 0.0), 1.0)
    goals = np.zeros_like(ankles)
    for k in range(len(feet.legs)):
        # An output clock may skip frames of one input, so one planted run of the output can
        # span two footfalls of that input: each piece gets its own goal.
        step_low = np.cumsum(np.diff(feet.planted_low[:, k], prepend=False))[lo]
        step_high = np.cumsum(np.diff(feet.planted_high[:, k], prepend=False))[hi]
        pieces = []
        for s, e in contact.runs(planted[:, k]):
            cut = (
                np.flatnonzero((np.diff(step_low[s:e]) != 0) | (np.diff(step_high[s:e]) != 0))
                + s
                + 1
            )
            bounds = [s, *cut.tolist(), e]
            pieces += list(itertools.pairwise(bounds))
        for s, e in pieces:
            pl, ph = feet.ankles_low[lo[s:e], k], feet.ankles_high[hi[s:e], k]
            hl, hh = feet.hips_low[lo[s:e], k], feet.hips_high[hi[s:e], k]
            # Where the inputs stand relative to the hip, turned from each input's facing to
            # the output's (an extrapolated output may face elsewhere), about the output's hip.
            out_yaw = _facing(hips[s:e])
            rel_low = _turn(pl - hl.mean(0), out_yaw - _facing(feet.hips_low[lo[s:e]]))
            rel_high = _turn(ph - hh.mean(0), out_yaw - _facing(feet.hips_high[hi[s:e]]))
            g = hips[s:e, k].mean(axis=0) + (1 - a) * rel_low + a * rel_high
            g[:, contact.UP] = (1 - a) * pl[:, contact.UP] + a * ph[:, contact.UP]
            goals[s:e, k] = g
    blend = contact.frames_for(contact.BLEND_SECONDS, motion.frame_time)
    return contact.lock_feet(
        motion,
        feet.legs,
        planted,
        goals,
        blend_frames=blend,
        world=world,
        floor=feet.floor,
        toe_floor=feet.toe_floor,
    )


def _facing(hips: FloatArray) -> float:
    """The mean heading (radians about the vertical) of the line between the two hip joints
    over some frames ``(n, 2, 3)``; 0 without two legs. Measured as ``atan2(z, x)`` of the
    left-to-right hip line, so turning a vector by the difference of two headings carries
    it from one body's facing to the other's."""
    if hips.shape[1] < 2:
        return 0.0
    line = hips[:, 0] - hips[:, 1]
    return float(np.arctan2(line[:, 2].mean(), line[:, 0].mean()))


def _turn(v: FloatArray, angle: float) -> FloatArray:
    """Vectors ``(..., 3)`` turned by ``angle`` about the vertical, raising ``atan2(z, x)``."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.array(v, dtype=np.float64, copy=True)
    out[..., 0] = c * v[..., 0] - s * v[..., 2]
    out[..., 2] = s * v[..., 0] + c * v[..., 2]
    return out


def _travel_joints(low: Motion, high: Motion) -> list[int]:
    """The joints that carry the travel: the shallowest whose translation varies in either
    take, below ancestors that hold still in both (a root, or the Hips under a fixed
    ``joint_Root`` as in Bandai Namco files)."""
    parents = low.skeleton.parents
    still = np.ones(low.skeleton.n_joints, dtype=bool)
    out: list[int] = []
    for j in range(low.skeleton.n_joints):  # parents come before their children
        p = int(parents[j])
        if p >= 0 and not still[p]:
            still[j] = False
            continue
        moves = any(np.ptp(m.translations[:, j], axis=0).max() > 1e-9 for m in (low, high))
        if moves:
            out.append(j)
            still[j] = False
        else:
            turns = any(rotations.distance(m.rotations[:, j], m.rotations[:1, j]).max() > 1e-9
                        for m in (low, high))  # fmt: skip
            still[j] = not turns
    return out


def _travel_on_clock(
    alignment: Alignment,
    t: FloatArray,
    alpha: float,
    timing: Timing,
    min_duration_fraction: float,
) -> FloatArray:
    """Root travel on the warped axis as blended *velocity* times the output clock's time.

    Step 3's displacement rule is exact on the warped axis, but an output clock merges the
    warped frames where the other take runs on while the clock's take dwells (a longer
    walk's extra steps), and extrapolating those merged displacements made the root jump
    (up to 2 m in one frame at alpha = -2 on two real walks). Here each path step moves the
    roots' ground-plane position (x, z; y is up) by its duration on the output clock times
    ``(1 - alpha) v_low + alpha v_high``, each take's own velocity at its frame on the path:
    a step that takes no time moves nothing, so no merge can jump, and speeds stay within
    ``|1 - alpha| + |alpha|`` times the takes'. Exact where it must be: on the low clock
    at ``alpha = 0`` every low step lasts one low frame and moves by the low take's own
    displacement (likewise high; ``"blend"`` at 0 and 1 runs on those clocks). Height and
    other joints keep step 3.

    Beyond ``[0, 1]`` the ``"blend"`` clock stretches or squeezes the whole take (an
    exhausted raise-up-both-hands at ``alpha = -2`` lasts 2.2 times as long as itself and 5
    times as long as the active take), and charging each frame's velocity for all the output
    time spent on it multiplied a standing figure's sway by both the speed and the stretch:
    it wandered 25-141 cm on the ten Bandai Namco pairs, where the pose-wise extrapolation of
    step 3 reaches 9-35 cm. There each take's frame is charged at most its own duration in
    all (the time is shared out in proportion), so a frame moves the output by at most its
    own displacement times its weight: the travel follows the phase as the rotations do
    (those pairs: 11-35 cm, within 2 cm of step 3's) and nothing can jump. The Bandai Namco
    walk pair covers the distance it did at ``alpha = -2`` (10.1 m) with a lower peak speed
    (2.1 against 2.9 m/s); their tired vs active run, which the plain rule all but stopped
    there (0.6 m/s over 8.5 s), runs on at 1.3 m/s. At ``alpha = 0`` and ``1`` no frame is charged
    more than its duration, so the rule is continuous in ``alpha``. The own clocks keep the
    plain rule: there the other take's phase runs ahead or lags, and its charged speed is
    what keeps a walk walking.
    """
    path = alignment.path
    low, high = alignment.low, alignment.high
    if path.shape[0] < 2:
        return t
    steps = np.diff(path, axis=0).astype(np.float64)
    if timing == "low":
        durations = steps[:, 0] * low.frame_time
    elif timing == "high":
        durations = steps[:, 1] * high.frame_time
    else:
        durations = blend_durations(
            path, low.frame_time, high.frame_time, alpha, min_duration_fraction
        )
    roots = _travel_joints(low, high)
    if not roots:
        return t
    ground = [0, 2]

    def velocity(m: Motion, frames: IntArray) -> FloatArray:
        x = m.translations[:, roots][:, :, ground]
        if m.n_frames < 2:
            return np.zeros((frames.shape[0], *x.shape[1:]))
        v = np.diff(x, axis=0) / m.frame_time  # forward difference: exact on advancing steps
        return v[np.minimum(frames, m.n_frames - 2)]

    def charge(m: Motion, frames: IntArray) -> FloatArray:
        """Each step's output time on this take's frame; beyond [0, 1] on the blend clock
        no frame is charged more than its own duration in all (docstring above)."""
        if timing != "blend" or 0.0 <= alpha <= 1.0:
            return durations
        total = np.bincount(frames, weights=durations, minlength=m.n_frames)
        return durations * np.minimum(1.0, m.frame_time / np.maximum(total, 1e-300))[frames]

    lo, hi = path[:-1, 0], path[:-1, 1]
    moved = np.cumsum(
        (1.0 - alpha) * charge(low, lo)[:, None, None] * velocity(low, lo)
        + alpha * charge(high, hi)[:, None, None] * velocity(high, hi),
        axis=0,
    )
    out = t.copy()
    for k, j in enumerate(roots):
        for g, axis in enumerate(ground):
            out[1:, j, axis] = t[0, j, axis] + moved[:, k, g]
    return out


def _travel_aligned(alignment: Alignment, t: FloatArray, alpha: float) -> FloatArray:
    """Root travel on the ``"aligned"`` axis beyond ``[0, 1]``, without step 3's lurch.

    Step 3's per-step ground displacement is ``d_near + (alpha - a) (d_high - d_low)`` with
    ``a`` the alpha clamped to ``[0, 1]`` and ``d_near`` the nearer warped take's. Where one
    take dwells, ``d_high - d_low`` is a whole frame's displacement of the other with a sign,
    alternating from step to step, so at ``alpha = -2`` the root lurched forwards at 3x and
    backwards at 2x the takes' speed on alternate frames (up to 5 m/s on two walks). Here the
    difference is the moving average ``S`` of ``"blend"`` (``BLEND_SMOOTH_STEPS``), and
    ``d_near`` eases into ``S(d_near)`` over the first half unit of alpha beyond ``[0, 1]``:
    continuous in alpha (``alpha = 1`` is the warped high take, as inside), the same travel
    as step 3 up to the average's end effects, and even steps. Heights keep step 3.

    Still positions, not speeds: where one take runs on alone for many steps, the
    extrapolation moves against it (a walk at ``alpha = 2`` glides back while only the
    low take walks on). The velocity rule of the output clocks avoids that but, charging
    every dwelling step a frame of that take's own motion, drifted a standing take 52 cm at
    ``alpha = -2`` (19 cm here) and jumped in travel between ``alpha = 1`` and ``1.001``.
    Travelling takes extrapolate better on the ``"blend"`` clock.
    """
    path = alignment.path
    low, high = alignment.low, alignment.high
    roots = _travel_joints(low, high)
    if path.shape[0] < 2 or not roots:
        return t
    near = min(max(alpha, 0.0), 1.0)
    over = alpha - near
    ease = min(1.0, abs(over) / 0.5)
    ground = [0, 2]

    def smooth(x: FloatArray) -> FloatArray:
        return np.column_stack([_moving_average(x[:, c], BLEND_SMOOTH_STEPS) for c in range(2)])

    out = t.copy()
    for j in roots:
        d_low = np.diff(low.translations[path[:, 0], j][:, ground], axis=0)
        d_high = np.diff(high.translations[path[:, 1], j][:, ground], axis=0)
        d_near = d_low if near == 0.0 else d_high
        d = d_near + ease * (smooth(d_near) - d_near) + over * smooth(d_high - d_low)
        out[1:, j, ground] = t[0, j, ground] + np.cumsum(d, axis=0)
    return out


def interpolate(
    low: Motion,
    high: Motion,
    alphas: float | Sequence[float] | ArrayLike,
    timing: Timing = "low",
    window: int | None = None,
    alignment: Alignment | None = None,
    min_duration_fraction: float = 0.25,
    feet: Feet = "contact",
    feet_report: list[dict[str, float | int]] | None = None,
) -> list[Motion]:
    """Motions between (and beyond) a low and a high take, one per ``alpha`` (7.5).

    Parameters
    ----------
    low, high : Motion
        Two takes of one phrase on the same skeleton (else ``ValueError``).
    alphas : float or sequence of floats in ``[-2, 2]``
        ``0`` is ``low``, ``1`` is ``high``; outside ``[0, 1]`` extrapolates (7.5).
    timing : "low", "high", "blend" or "aligned"
        Output clock, see the module docstring (step 4).
    window : int, optional
        Sakoe-Chiba radius for the DTW, in frames.
    alignment : Alignment, optional
        A precomputed :func:`align_takes` result for these two takes (reuse it across calls;
        report it with :meth:`Alignment.summary`).
    min_duration_fraction : float in (0, 1]
        ``"blend"`` only: the clamp that keeps extrapolated frame durations positive.
    feet : "contact" or "free"
        ``"contact"`` (step 5) keeps feet that both takes plant on the ground; ``"free"`` is
        the plain slerp of steps 1-4. A skeleton without recognisable legs is left free.
    feet_report : list, optional
        Receives one :func:`motionlab.contact.lock_feet` report per alpha (``frames``,
        ``max_correction``, ``max_drop``, ``max_residual``; all zero when free).

    Returns
    -------
    list of Motion, in the order of ``alphas``, on ``low``'s skeleton.
    """
    a = _check_alphas(alphas)
    if not 0.0 < min_duration_fraction <= 1.0:
        raise ValueError(f"min_duration_fraction must be in (0, 1]; got {min_duration_fraction}")
    if timing not in TIMINGS:
        raise ValueError(f"timing must be 'low', 'high', 'blend' or 'aligned'; got {timing!r}")
    check_feet(feet)
    if alignment is None:
        alignment = align_takes(low, high, window=window)
    elif alignment.low is not low or alignment.high is not high:
        raise ValueError("alignment was computed for other takes; pass the same low and high")
    path = alignment.path
    out: list[Motion] = []
    planted: _Feet | None = None
    for alpha in a:
        q, t = interpolate_aligned(alignment, float(alpha))
        if timing != "aligned":
            t = _travel_on_clock(alignment, t, float(alpha), timing, min_duration_fraction)
        elif not 0.0 <= alpha <= 1.0:
            t = _travel_aligned(alignment, t, float(alpha))
        frame_time = low.frame_time
        steps = np.arange(path.shape[0])  # per output frame, the path step it stands for
        if timing == "low":
            q, t = collapse(q, t, path[:, 0])
            steps = np.searchsorted(path[:, 0], np.arange(q.shape[0]))
        elif timing == "high":
            q, t = collapse(q, t, path[:, 1])
            steps = np.searchsorted(path[:, 1], np.arange(q.shape[0]))
            frame_time = high.frame_time
        elif timing == "blend":
            q, t, frame_time, steps = _resample_blend(
                q, t, path, low.frame_time, high.frame_time, float(alpha), min_duration_fraction
            )
        motion = Motion(low.skeleton, frame_time, q, t)
        report = contact.no_correction()
        if feet == "contact":
            if planted is None:
                planted = _Feet.of(alignment.low, alignment.high)
            if planted.legs:
                motion, report = _plant_feet(motion, planted, path, steps, float(alpha))
        if feet_report is not None:
            feet_report.append(report)
        out.append(motion)
    return out
