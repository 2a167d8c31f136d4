"""Computable Effort descriptors, per frame (a centred window) and per take.

The literature descriptors follow Larboulette and Gibet (2015), "A review of computable
expressive descriptors of human motion" (MOCO '15), which gathers the Effort formulas of
Hachimura et al., Nakata et al. and Samadani et al.: Weight from the kinetic energy of the body
segments, Time from their acceleration, Space from the directness of end-effector paths and the
alignment of body parts, Flow from jerk. Every descriptor here is signed so that a **larger value
means the factor's +1 pole** (Direct, Strong, Sudden, Bound), as the project's conventions have
them (``backend/laban/models.py``).

Units. Positions are divided by the body's stature proxy ``H`` (:mod:`._regions`), so every
length is in body heights and every descriptor is the same whether the rig is in centimetres,
metres or an unknown unit. Time stays in seconds. Masses are Winter's (2009) segment fractions,
renormalised to sum to 1 over the region, so energies are per unit mass of the region.

With ``x_i`` a segment's centre of mass (:data:`._regions.SEGMENTS`), ``m_i`` its mass fraction,
``v, a, j`` its first three time derivatives (central differences) and ``<.>`` the mean over a
window (per frame) or the take (per take; the three frames at each end, where the third
derivative is not a central difference, are left out):

Literature forms (world coordinates, Larboulette and Gibet 2015)
    ``weight_kinetic``  max over the window of ``E(t) = 1/2 Σ m_i |v_i|²``; Strong is high
    (their Weight Effort, after Hachimura et al. 2005).
    ``time_acceleration``  ``< Σ m_i |a_i| >``; Sudden is high (their Time Effort).
    ``flow_jerk``  ``< Σ m_i |j_i| >``; high jerk is Bound, a smooth (low-jerk) movement Free
    (their Flow Effort, after Samadani et al. 2013).
    ``space_directness``  ``Σ_e |p_e(t+h) - p_e(t-h)| / Σ_e path length of p_e on [t-h, t+h]``
    over the region's end effectors ``e`` (wrists, ankles, ...); 1 for a straight path, near 0
    for a path that turns back or wanders. Direct is high. Larboulette and Gibet write it as the
    inverse ratio (path over displacement, high meaning Indirect); the ratio is inverted here so
    that every descriptor shares the +1-pole-is-high sign. Its window is :data:`SPACE_WINDOW`
    (a shorter one than the others: over a whole back-and-forth a straight punch has no chord).
    ``space_alignment``  ``|Σ m_i v_i| / Σ m_i |v_i|`` (windowed numerator over windowed
    denominator): 1 when all parts move the same way (one focus), lower when they move in
    different directions (the multi-focus of Indirect). Direct is high.

Decorrelated forms (body-centred: positions relative to the PELVIS, world axes)
    On real takes the three literature dynamics descriptors are nearly one quantity (all grow
    with speed), so the descriptor prior uses forms in which amplitude and tempo separate. For a
    segment moving as ``A sin(ω t)``, ``|v| = Aω``, ``|a| = Aω²``, ``|j| = Aω³``; hence

    ``weight_energy = ln(1/2 <V2> + εE)``, ``V2 = Σ m_i |v_i|²``: log kinetic energy, Strong is
    high (grows with amplitude and tempo);
    ``time_rate = 1/2 ln((<A2> + εA) / (<V2> + εV))``: the log of a characteristic frequency
    (acceleration over speed), Sudden is high; a uniform speed-up by ``r`` adds exactly ``ln r``
    and a change of amplitude adds nothing;
    ``flow_jerk_ratio = 1/2 ln((<J2> + εJ)(<V2> + εV) / (<A2> + εA)²)`` (jerk times speed over
    acceleration squared): dimensionless, 0 for a pure sinusoid at any amplitude and tempo,
    larger when the motion carries more high-frequency detail than its tempo explains. Bound is
    high;
    ``space_path``: ``space_directness`` of the body-centred end-effector paths (the body's
    travel is not a choice of path). Direct is high. Over a fixed 0.5 s window it reads the
    take's tempo as much as its paths (a faster take puts more turning points in a window).
    ``space_movement``: the directness of the same body-centred paths *movement by movement*:
    each path is cut where its speed has a clear minimum (the hand stopping or turning back;
    :func:`._ik.movement_bounds`, the same cuts the Space edit straightens between), and
    ``Σ |p(b) - p(a)| / Σ path length`` runs over every movement ``[a, b]`` of every end
    effector (each movement weighted by its path length; per frame, over the movements the
    window overlaps). 1 when every movement is a straight line, ``sin(θ)/θ`` for a limb that
    swings back and forth through ``2θ``, at any tempo and any amplitude of the same arc.
    Direct is high.
    ``time_tempo = 1/2 ln((<As2> + εA) / (<Vs2> + εV))``: ``time_rate`` of the joints'
    *movement*, their angular velocity smoothed by a Gaussian of :data:`DETAIL_SIGMA` seconds
    (``Vs2``, ``As2`` as ``V2``, ``A2``). A sinusoid keeps its frequency under the smoothing,
    so a uniform speed-up by ``r`` still adds ``ln r``; frame-to-frame detail (capture noise, a
    tremor, the high bands), which dominates the raw acceleration of real and synthetic takes
    alike, no longer does: the raw ``time_rate`` reads a jittery rendition that is faster as
    *slower* (its speed grows with the tempo, its jitter's acceleration does not). Sudden is
    high.
    ``flow_detail = 1/2 ln((<Vd2> + εD) / (<Vs2> + εV))``, ``Vd2`` the energy of the detail
    (angular velocity minus its smoothed movement): the share of the motion that is
    frame-to-frame detail rather than movement, ``ln((1 - g) / g)`` for a sinusoid of angular
    frequency ``ω`` (``g = exp(-(ω s)² / 2)`` the smoothing's gain, ``s`` =
    :data:`DETAIL_SIGMA`). More detail reads Bound (the jerk of Samadani et al., relative to
    the movement it rides on).

    The floors ``εV, εA = εV ω0², εJ = εV ω0⁴`` (``ω0`` one cycle per second) make a still body
    read as a neutral 1 Hz sinusoid instead of dividing zero by zero; ``εD = εV / 100``.

Band energies (dissertation 7.3)
    ``band_L0 .. band_L4``: ``log10`` of the windowed mean, over the region's joints, of the
    squared log-map band ``|L_k|²`` of the Bruderlin-Williams pyramid
    (:func:`motionlab.laban.style.band_decompose`). ``L0`` is the highest band (3.9-15 Hz at
    30 fps). A take too short for a band (``2^k`` frames) gets ``log10`` of the floor there.
    Not signed: they feed the learned model, which finds their signs.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d, maximum_filter1d, uniform_filter1d

from motionlab import rotations as rot
from motionlab.kinematics import Motion, forward_kinematics
from motionlab.laban.style import band_decompose

from ._ik import movement_bounds
from ._regions import (
    END_EFFECTORS,
    FACTORS,
    POINTS,
    SEGMENTS,
    BodyMap,
    body_map,
    check_region,
    point_index,
)

__all__ = [
    "BAND_DESCRIPTORS",
    "DECORRELATED_DESCRIPTORS",
    "DEFAULT_WINDOW",
    "DESCRIPTORS",
    "DESCRIPTOR_SIGNS",
    "DETAIL_SIGMA",
    "FACTOR_DESCRIPTORS",
    "LITERATURE_DESCRIPTORS",
    "SPACE_WINDOW",
    "EffortDescriptors",
    "body_points",
    "descriptor_table",
    "effort_descriptors",
    "kinetic_energy",
]

FloatArray = NDArray[np.float64]

#: Seconds of the centred window of the per-frame descriptors.
DEFAULT_WINDOW = 1.0
#: Seconds of the window of the directness descriptors (module docstring).
SPACE_WINDOW = 0.5
#: Seconds (Gaussian SD) of the smoothing that splits joint motion into its movement and its
#: detail (``time_tempo``, ``flow_detail``; module docstring).
DETAIL_SIGMA = 0.083
#: Number of band-pass bands whose energies are descriptors.
N_BANDS = 5

LITERATURE_DESCRIPTORS: tuple[str, ...] = (
    "space_directness",
    "space_alignment",
    "weight_kinetic",
    "time_acceleration",
    "flow_jerk",
)
DECORRELATED_DESCRIPTORS: tuple[str, ...] = (
    "space_path",
    "weight_energy",
    "time_rate",
    "flow_jerk_ratio",
    "space_movement",
    "time_tempo",
    "flow_detail",
)
BAND_DESCRIPTORS: tuple[str, ...] = tuple(f"band_L{k}" for k in range(N_BANDS))
#: Every descriptor, in the column order of :attr:`EffortDescriptors.frames`.
DESCRIPTORS: tuple[str, ...] = LITERATURE_DESCRIPTORS + DECORRELATED_DESCRIPTORS + BAND_DESCRIPTORS
#: ``descriptor -> (factor, sign)``: ``sign = +1`` means a larger value is the factor's +1 pole.
DESCRIPTOR_SIGNS: dict[str, tuple[str, int]] = {
    "space_directness": ("space", 1),
    "space_alignment": ("space", 1),
    "weight_kinetic": ("weight", 1),
    "time_acceleration": ("time", 1),
    "flow_jerk": ("flow", 1),
    "space_path": ("space", 1),
    "weight_energy": ("weight", 1),
    "time_rate": ("time", 1),
    "flow_jerk_ratio": ("flow", 1),
    "space_movement": ("space", 1),
    "time_tempo": ("time", 1),
    "flow_detail": ("flow", 1),
}
#: The descriptor of each factor that the descriptor prior uses (the decorrelated forms).
#: Measured as the prior's Space on the 51 unseen Bandai Namco takes of
#: ``tests/engine/test_laban_effort_real.py``, ``space_movement`` (nearly uncorrelated with the
#: other three over the reference takes, |r| <= 0.26 against 0.68-0.75 for ``space_path``) held
#: the other factors far better when Space is turned (0.55 -> 0.82 of takes) but Weight's and
#: Time's worse (0.84 -> 0.69, 0.92 -> 0.86): a take whose hands barely move (a bow) has one to
#: three movements, and an edit that adds or removes a cut swings it. ``time_tempo`` and
#: ``flow_detail`` as the prior's Time and Flow cost Time's figures more (a subset of 17 takes:
#: monotonic 1.0 -> 0.76, held 0.88 -> 0.53). All three are features of the learned model.
FACTOR_DESCRIPTORS: dict[str, str] = {
    "space": "space_path",
    "weight": "weight_energy",
    "time": "time_rate",
    "flow": "flow_jerk_ratio",
}
#: The literature descriptor of each factor.
RAW_FACTOR_DESCRIPTORS: dict[str, str] = {
    "space": "space_directness",
    "weight": "weight_kinetic",
    "time": "time_acceleration",
    "flow": "flow_jerk",
}

_OMEGA0 = 2.0 * np.pi  # rad/s: the floors' neutral frequency
_EPS_V = 1e-4  # (body heights / s)²: a speed of 1 cm/s on a 1 m stature proxy
_EPS_A = _EPS_V * _OMEGA0**2
_EPS_J = _EPS_V * _OMEGA0**4
_EPS_E = 0.5 * _EPS_V
_EPS_D = 0.01 * _EPS_V
#: Body heights of path under which ``space_movement`` is shrunk towards 1 (a take whose
#: hands barely move has few, tiny movements, and one cut more or less would swing it).
MOVEMENT_FLOOR = 0.005
_EPS_L = 0.005  # body heights: the path length under which a window's directness is shrunk
_EPS_BAND = 1e-10


@dataclass(frozen=True, eq=False)
class EffortDescriptors:
    """Descriptors of one region of a take.

    Attributes
    ----------
    region : str
        One of :data:`~._regions.REGIONS`.
    window : float
        Seconds of the centred window of the per-frame values.
    frame_time : float
        Seconds per frame of the take.
    names : tuple of str
        Column names (:data:`DESCRIPTORS`, or its first nine without band energies).
    frames : (T, D) array
        Per-frame values, each over the window centred on the frame.
    take : (D,) array
        Take-level values, over the whole take.
    """

    region: str
    window: float
    frame_time: float
    names: tuple[str, ...]
    frames: FloatArray
    take: FloatArray

    def column(self, name: str) -> FloatArray:
        """Per-frame values ``(T,)`` of descriptor ``name``."""
        return self.frames[:, self._index(name)]

    def take_value(self, name: str) -> float:
        """Take-level value of descriptor ``name``."""
        return float(self.take[self._index(name)])

    def take_dict(self) -> dict[str, float]:
        """``{name: take-level value}``, JSON-ready."""
        return {n: float(v) for n, v in zip(self.names, self.take, strict=True)}

    def _index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"no descriptor {name!r}; known: {', '.join(self.names)}") from None


def _check_motion(motion: object) -> Motion:
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    if motion.n_frames < 4:
        raise ValueError(f"Effort descriptors need at least 4 frames; got {motion.n_frames}")
    return motion


def _check_window(window: float) -> float:
    w = float(window)
    if not (np.isfinite(w) and w > 0):
        raise ValueError(f"window must be a positive number of seconds; got {window!r}")
    return w


def body_points(
    motion: Motion,
    bmap: BodyMap | None = None,
    world: FloatArray | None = None,
    world_rotations: FloatArray | None = None,
) -> FloatArray:
    """World positions ``(T, 22, 3)`` of :data:`~._regions.POINTS`, in body heights.

    ``world`` are the take's joint positions (T, J, 3) if already computed, ``world_rotations``
    (T, J, 4) its world rotations (End Sites are added from them; from forward kinematics when
    they are not given).
    """
    m = _check_motion(motion)
    bm = body_map(m.skeleton) if bmap is None else bmap
    sk = m.skeleton
    wrot: FloatArray | None = world_rotations
    if world is None:
        world, wrot = forward_kinematics(sk.parents, m.rotations, m.translations)
    src = bm.point_source
    J = sk.n_joints
    out = np.empty((m.n_frames, len(POINTS), 3))
    joint_rows = src < J
    out[:, joint_rows] = world[:, src[joint_rows]]
    if not joint_rows.all():
        if wrot is None:
            _, wrot = forward_kinematics(sk.parents, m.rotations, m.translations)
        for i in np.flatnonzero(~joint_rows):
            e = int(src[i]) - J
            p = int(sk.end_site_parents[e])
            out[:, i] = world[:, p] + rot.rotate(wrot[:, p], sk.end_sites[e])
    return out / bm.height


def _segments(region: str) -> list[tuple[int, int, float, float]]:
    rows = [s for s in SEGMENTS if region == "whole_body" or s[5] == region]
    total = sum(s[3] for s in rows)
    return [(point_index(a), point_index(b), m / total, c) for _, a, b, m, c, _ in rows]


def segment_centres(points: FloatArray, region: str) -> tuple[FloatArray, FloatArray]:
    """Centres of mass ``(T, S, 3)`` of the region's segments and their masses ``(S,)``."""
    seg = _segments(check_region(region))
    a = np.array([s[0] for s in seg])
    b = np.array([s[1] for s in seg])
    c = np.array([s[3] for s in seg])[None, :, None]
    return points[:, a] + c * (points[:, b] - points[:, a]), np.array([s[2] for s in seg])


def _derivatives(x: FloatArray, dt: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    v = np.gradient(x, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    return v, a, np.gradient(a, dt, axis=0)


def kinetic_energy(motion: Motion, region: str = "whole_body") -> FloatArray:
    """Per-frame kinetic energy ``1/2 Σ m_i |v_i|²`` ``(T,)`` of a region's segments.

    Per unit mass of the region, in (body heights / s)², world coordinates (Larboulette and
    Gibet 2015, after Hachimura et al. 2005; segment masses from Winter 2009, Table 4.1).
    """
    m = _check_motion(motion)
    x, mass = segment_centres(body_points(m), region)
    v = np.gradient(x, m.frame_time, axis=0)
    return 0.5 * np.einsum("s,tsk,tsk->t", mass, v, v)


def _frames(size_seconds: float, dt: float, T: int) -> int:
    n = max(round(size_seconds / dt), 1)
    n = min(n, T)
    return n if n % 2 else max(n - 1, 1)


def _window_mean(x: FloatArray, n: int) -> FloatArray:
    return uniform_filter1d(x, size=n, axis=0, mode="nearest") if n > 1 else x


def _directness(paths: FloatArray, dt: float, frames: bool) -> tuple[FloatArray | None, float]:
    """Directness of end-effector paths ``(T, E, 3)``: per frame (windowed) and per take."""
    T = paths.shape[0]
    h = max(_frames(SPACE_WINDOW, dt, T) // 2, 1)
    steps = np.linalg.norm(np.diff(paths, axis=0), axis=-1)  # (T-1, E)
    S = np.concatenate([np.zeros((1, steps.shape[1])), np.cumsum(steps, axis=0)])
    lo = np.clip(np.arange(T) - h, 0, T - 1)
    hi = np.clip(np.arange(T) + h, 0, T - 1)
    chord = np.linalg.norm(paths[hi] - paths[lo], axis=-1).sum(axis=1)
    path = (S[hi] - S[lo]).sum(axis=1)
    take = float((chord.sum() + _EPS_L) / (path.sum() + _EPS_L))
    if not frames:
        return None, take
    # A still window says nothing about directness: it is shrunk towards the take's value.
    return (chord + _EPS_L * take) / (path + _EPS_L), take


def _movement_directness(
    paths: FloatArray, dt: float, n: int, frames: bool
) -> tuple[FloatArray | None, float]:
    """``space_movement`` of end-effector paths ``(T, E, 3)``: per frame and per take.

    Each path is cut into movements at the clear minima of its speed
    (:func:`._ik.movement_bounds`, the cuts the Space edit straightens between). A movement
    from ``a`` to ``b`` has chord ``|p(b) - p(a)|`` and path length ``arc``; each spreads evenly
    over the movement's frames, so that a window's value is the arc-weighted directness of the
    movements it overlaps, and the take's is ``Σ chord / Σ arc`` over every movement of every
    effector."""
    T, E = paths.shape[:2]
    chord = np.zeros(T)
    arc = np.zeros(T)
    for e in range(E):
        p = paths[:, e]
        bounds = movement_bounds(p, dt)
        steps = np.linalg.norm(np.diff(p, axis=0), axis=-1)
        S = np.concatenate([[0.0], np.cumsum(steps)])
        for k, (a, b) in enumerate(itertools.pairwise(bounds)):
            stop = b + 1 if k == len(bounds) - 2 else b  # frames a .. b - 1 (the last: .. b)
            width = max(stop - a, 1)
            chord[a:stop] += np.linalg.norm(p[b] - p[a]) / width
            arc[a:stop] += (S[b] - S[a]) / width
    eps = MOVEMENT_FLOOR
    take = float((chord.sum() + eps) / (arc.sum() + eps))
    if not frames:
        return None, take
    scale = float(n)  # window sums, not means: the floor is a path length, as the take's
    return (
        (_window_mean(chord, n) * scale + eps * take) / (_window_mean(arc, n) * scale + eps),
        take,
    )


def _inner(T: int) -> slice:
    """Frames whose third derivative is a central difference (take-level means skip the two
    frames at each end, where ``np.gradient`` falls back to one-sided differences)."""
    return slice(3, T - 3) if T > 12 else slice(0, T)


def _literature(
    points: FloatArray, dt: float, region: str, n: int, frames: bool
) -> tuple[FloatArray | None, FloatArray]:
    """The literature descriptors, ``space_path`` and ``space_movement`` (module docstring),
    frames and take."""
    x, mass = segment_centres(points, region)
    v, a, j = _derivatives(x, dt)
    speed = np.linalg.norm(v, axis=-1)
    E = 0.5 * (mass * speed**2).sum(axis=1)
    acc = (mass * np.linalg.norm(a, axis=-1)).sum(axis=1)
    jerk = (mass * np.linalg.norm(j, axis=-1)).sum(axis=1)
    momentum = np.linalg.norm(np.einsum("s,tsk->tk", mass, v), axis=-1)
    mv = (mass * speed).sum(axis=1)
    pelvis = points[:, point_index("PELVIS")][:, None]
    effectors = [point_index(p) for p in END_EFFECTORS[region]]
    dir_f, dir_t = _directness(points[:, effectors], dt, frames)
    body_f, body_t = _directness(points[:, effectors] - pelvis, dt, frames)
    move_f, move_t = _movement_directness(points[:, effectors] - pelvis, dt, n, frames)
    inner = _inner(points.shape[0])
    take = np.array(
        [
            dir_t,
            (momentum[inner].sum() + 1e-12) / (mv[inner].sum() + 1e-12),
            E[inner].max(),
            acc[inner].mean(),
            jerk[inner].mean(),
            body_t,
            move_t,
        ]
    )
    if not frames:
        return None, take
    assert dir_f is not None and body_f is not None and move_f is not None
    per_frame = np.column_stack(
        [
            dir_f,
            (_window_mean(momentum, n) + 1e-12) / (_window_mean(mv, n) + 1e-12),
            maximum_filter1d(E, size=n, mode="nearest"),
            _window_mean(acc, n),
            _window_mean(jerk, n),
            body_f,
            move_f,
        ]
    )
    return per_frame, take


def _joint_space(
    motion: Motion, bmap: BodyMap, region: str, n: int, frames: bool
) -> tuple[FloatArray | None, FloatArray]:
    """``weight_energy``, ``time_rate``, ``flow_jerk_ratio``, ``time_tempo`` and
    ``flow_detail`` from the joints' rotations."""
    joints = bmap.region_rotors(region)
    dt = motion.frame_time
    if joints.size == 0:
        zero = np.zeros(motion.n_frames)
        V2 = A2 = J2 = Vs2 = As2 = Vd2 = zero
    else:
        inertia = bmap.inertia[joints]
        inertia = inertia / inertia.sum()
        w = rot.angular_velocity(motion.rotations[:, joints], dt)  # (T - 1, J', 3)
        omega = np.concatenate([w[:1], 0.5 * (w[1:] + w[:-1]), w[-1:]])
        dw = np.gradient(omega, dt, axis=0)
        ddw = np.gradient(dw, dt, axis=0)
        smooth = gaussian_filter1d(omega, DETAIL_SIGMA / dt, axis=0, mode="nearest")
        dws = np.gradient(smooth, dt, axis=0)
        detail = omega - smooth

        def energy(x: FloatArray) -> FloatArray:
            return np.asarray(np.einsum("j,tjk,tjk->t", inertia, x, x), dtype=np.float64)

        V2, A2, J2 = energy(omega), energy(dw), energy(ddw)
        Vs2, As2, Vd2 = energy(smooth), energy(dws), energy(detail)

    def forms(
        V: FloatArray, A: FloatArray, Jk: FloatArray, Vs: FloatArray, As: FloatArray, Vd: FloatArray
    ) -> list[FloatArray]:
        Vf, Af, Jf = V + _EPS_V, A + _EPS_A, Jk + _EPS_J
        Vsf = Vs + _EPS_V
        return [
            np.log(0.5 * V + _EPS_E),
            0.5 * np.log(Af / Vf),
            0.5 * np.log(Jf * Vf / Af**2),
            0.5 * np.log((As + _EPS_A) / Vsf),
            0.5 * np.log((Vd + _EPS_D) / Vsf),
        ]

    qs = (V2, A2, J2, Vs2, As2, Vd2)
    inner = _inner(motion.n_frames)
    take = np.array([float(x) for x in forms(*(np.asarray(q[inner].mean()) for q in qs))])
    if not frames:
        return None, take
    return np.column_stack(forms(*(_window_mean(q, n) for q in qs))), take


def _bands(
    motion: Motion, bmap: BodyMap, region: str, n: int, frames: bool
) -> tuple[FloatArray | None, FloatArray]:
    joints = bmap.region_joints(region)
    mb = band_decompose(motion, joints=list(joints))
    T = motion.n_frames
    energy = np.full((T, N_BANDS), _EPS_BAND)
    for k in range(min(N_BANDS, mb.n_bands)):
        band = mb.pyramid.bands[k]
        energy[:, k] = np.einsum("tjc,tjc->t", band, band) / band.shape[1] + _EPS_BAND
    take = np.log10(energy.mean(axis=0))
    if not frames:
        return None, take
    return np.log10(_window_mean(energy, n)), take


def effort_descriptors(
    motion: Motion,
    region: str = "whole_body",
    window: float = DEFAULT_WINDOW,
    *,
    bands: bool = True,
    frames: bool = True,
    bmap: BodyMap | None = None,
    points: FloatArray | None = None,
) -> EffortDescriptors:
    """The Effort descriptors of one region of a take, per frame and per take.

    Parameters
    ----------
    motion : Motion
        A humanoid take on any rig :func:`~._regions.body_map` knows (at least 4 frames).
    region : str
        One of :data:`~._regions.REGIONS`.
    window : float
        Seconds of the centred window of the per-frame values (the directness descriptors use
        :data:`SPACE_WINDOW`).
    bands : bool
        Include the band energies (they need the band decomposition, the slow part).
    frames : bool
        Compute the per-frame values (``frames`` is then ``(T, D)``; else ``(0, D)``).
    bmap, points : optional
        The rig's :class:`~._regions.BodyMap` and :func:`body_points`, if already computed.

    Returns
    -------
    EffortDescriptors
        Columns :data:`DESCRIPTORS` (without the band energies if ``bands`` is false); signs
        and sources in the module docstring.
    """
    m = _check_motion(motion)
    check_region(region)
    w = _check_window(window)
    bm = body_map(m.skeleton) if bmap is None else bmap
    pts = body_points(m, bm) if points is None else points
    if pts.shape != (m.n_frames, len(POINTS), 3):
        raise ValueError(
            f"points must have shape ({m.n_frames}, {len(POINTS)}, 3); got {pts.shape}"
        )
    n = _frames(w, m.frame_time, m.n_frames)
    lit_f, lit_t = _literature(pts, m.frame_time, region, n, frames)
    js_f, js_t = _joint_space(m, bm, region, n, frames)
    # Columns in DESCRIPTORS order: the literature forms and space_path, the first three
    # joint-space forms, space_movement, then time_tempo and flow_detail.
    take = np.concatenate([lit_t[:6], js_t[:3], lit_t[6:], js_t[3:]])
    per_frame = (
        None
        if lit_f is None or js_f is None
        else np.concatenate([lit_f[:, :6], js_f[:, :3], lit_f[:, 6:], js_f[:, 3:]], axis=1)
    )
    names = LITERATURE_DESCRIPTORS + DECORRELATED_DESCRIPTORS
    if bands:
        bf, bt = _bands(m, bm, region, n, frames)
        take = np.concatenate([take, bt])
        if per_frame is not None:
            assert bf is not None
            per_frame = np.concatenate([per_frame, bf], axis=1)
        names = DESCRIPTORS
    if per_frame is None:
        per_frame = np.zeros((0, len(names)))
    return EffortDescriptors(region, w, m.frame_time, names, per_frame, take)


def descriptor_table(
    motion: Motion,
    regions: tuple[str, ...] | None = None,
    window: float = DEFAULT_WINDOW,
    *,
    bands: bool = True,
) -> dict[str, EffortDescriptors]:
    """:func:`effort_descriptors` of every region in ``regions`` (default all), sharing the
    forward kinematics."""
    from ._regions import REGIONS

    m = _check_motion(motion)
    bm = body_map(m.skeleton)
    pts = body_points(m, bm)
    return {
        r: effort_descriptors(m, r, window, bands=bands, bmap=bm, points=pts)
        for r in (REGIONS if regions is None else regions)
    }


def factor_columns(names: tuple[str, ...], which: dict[str, str] = FACTOR_DESCRIPTORS) -> list[int]:
    """Column of each factor's descriptor (in :data:`FACTORS` order) among ``names``."""
    return [names.index(which[f]) for f in FACTORS]
