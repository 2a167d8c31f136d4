"""Frequency-band style editing of takes (dissertation 7.3).

7.3 hypothesised "that the high frequencies of the motion data revealed information about the high
intensity application of Laban parameters". Its experiments, on Motions here:

* :func:`band_decompose` - every joint's local rotations in log-map form about the joint's mean
  (5.3.4, 6.2.1), split into the Laplacian pyramid of Bruderlin and Williams (3.1):
  ``[L_0 (highest), ..., L_{n-1}, G_n]`` with ``2^n <= frames < 2^{n+1}``
  (:func:`motionlab.signal.bands.quaternion_pyramid`). The root translation gets a pyramid of
  its own, for plots; the editing functions leave the root's travel alone.
* :func:`band_mix` - "mapping the high frequency signals from the high intensity performance onto
  the low intensity performance": DTW-align two takes, decompose both about one common tangent
  point per joint so that their bands live in the same space, and mix band by band with
  ``G_0 = G_fb + Σ δ_k L_k^a + (1 - δ_k) L_k^b`` (:func:`~motionlab.signal.bands.mix_bands`).
* :func:`band_gain` - Bruderlin and Williams' equaliser, "amplifying or diminishing the
  contributions of the high frequency signals", on every selected joint.
* :func:`band_table` - plot data like figures 7.11-7.13 (per joint, per band, per frame).
* :func:`group_time_normalize` - 7.3's averaging across performers: clip each take to its
  movement, keep 7 Fourier harmonics, resample to 1000 frames, then mean and spread per group.
* :func:`band_regression` - 7.3's last experiment: "least squared optimization to find a set of
  coefficients that would map the frequency bands of the high to the low intensity", per joint
  and per performer, with residuals, to test the dissertation's finding that "this mapping was
  not universal among performers" and "different for different joints".

Log-map units are the engine's: ``θ/2`` radians along the rotation axis
(:func:`motionlab.rotations.log`).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import contact, rotations
from motionlab.kinematics import Motion, Skeleton
from motionlab.laban.interpolation import Feet, check_compatible, check_feet, collapse
from motionlab.signal import bands as sbands
from motionlab.signal import dtw as sdtw
from motionlab.signal import timenorm

__all__ = [
    "BandRegression",
    "BandTable",
    "GroupTimeNormalization",
    "MotionBands",
    "align",
    "band_decompose",
    "band_gain",
    "band_labels",
    "band_mix",
    "band_regression",
    "band_table",
    "group_time_normalize",
    "joint_indices",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
Joints = Sequence[str | int] | None


def joint_indices(skeleton: Skeleton, joints: Joints) -> IntArray:
    """Indices of ``joints`` (names or indices) in ``skeleton``; ``None`` means every joint."""
    if joints is None:
        return np.arange(skeleton.n_joints, dtype=np.intp)
    if isinstance(joints, str | int):
        raise ValueError(f"joints must be a sequence of names or indices; got {joints!r}")
    out = []
    for j in joints:
        if isinstance(j, str):
            out.append(skeleton.index(j))
        elif int(j) == j and 0 <= int(j) < skeleton.n_joints:
            out.append(int(j))
        else:
            raise ValueError(f"joint index {j!r} out of range 0..{skeleton.n_joints - 1}")
    if not out or len(set(out)) != len(out):
        raise ValueError(f"joints must be a non-empty list without repeats; got {list(joints)}")
    return np.asarray(out, dtype=np.intp)


def band_labels(n_bands: int) -> tuple[str, ...]:
    """``("L0", ..., "L{n-1}", "G{n}")`` for a pyramid with ``n`` band-pass bands."""
    return (*(f"L{k}" for k in range(n_bands)), f"G{n_bands}")


@dataclass(frozen=True, eq=False)
class MotionBands:
    """A take's log-map frequency bands, as :func:`band_decompose` returns them."""

    #: Names of the decomposed joints, in the order of the bands' joint axis.
    joint_names: tuple[str, ...]
    #: Their indices in the take's skeleton.
    joint_indices: IntArray
    #: ``bands[k]`` is ``(T, len(joints), 3)``; ``mean`` ``(len(joints), 4)`` the tangent points.
    pyramid: sbands.QuaternionPyramid
    #: Laplacian pyramid of the first root's translation, each ``(T, 3)``.
    root_bands: list[FloatArray]
    frame_time: float

    @property
    def n_bands(self) -> int:
        """Band-pass bands ``n`` (the pyramid holds ``n + 1`` arrays)."""
        return len(self.pyramid.bands) - 1

    @property
    def labels(self) -> tuple[str, ...]:
        return band_labels(self.n_bands)


def _check_motion(m: object, name: str = "motion") -> Motion:
    if not isinstance(m, Motion):
        raise ValueError(f"{name} must be a Motion; got {type(m).__name__}")
    return m


def band_decompose(
    motion: Motion,
    joints: Joints = None,
    levels: int | None = None,
    mean: ArrayLike | None = None,
) -> MotionBands:
    """Log-map Laplacian pyramid of the selected joints' local rotations (3.1, 5.3.4, 7.3).

    ``levels`` defaults to ``band_count(frames)`` (7 bands for the Neutral Phrase); ``mean``
    ``(len(joints), 4)`` fixes the tangent points (default: each joint's mean rotation), which
    two takes must share to be mixed band by band.
    """
    m = _check_motion(motion)
    idx = joint_indices(m.skeleton, joints)
    pyr = sbands.quaternion_pyramid(m.rotations[:, idx], levels=levels, mean=mean)
    root = m.skeleton.roots[0]
    root_bands = sbands.laplacian_pyramid(m.translations[:, root], levels=len(pyr.bands) - 1)
    return MotionBands(
        joint_names=tuple(m.skeleton.names[i] for i in idx),
        joint_indices=idx,
        pyramid=pyr,
        root_bands=root_bands,
        frame_time=m.frame_time,
    )


def _pad_per_band(values: ArrayLike, n_bands: int, name: str) -> list[FloatArray]:
    """Accept ``n`` or ``n + 1`` entries; fewer than ``n`` are padded with 1 (bands untouched).

    Callers choosing gains for "the high bands" cannot know ``n``, which depends on the take's
    length, so a short list edits the highest bands and leaves the rest alone.
    """
    items = [np.asarray(x, dtype=np.float64) for x in values]  # type: ignore[union-attr]
    if not items or len(items) > n_bands + 1:
        raise ValueError(
            f"{name} must have 1 to {n_bands + 1} entries ({n_bands} band-pass bands plus the "
            f"low-pass band of this take); got {len(items)}"
        )
    while len(items) < n_bands:
        items.append(np.asarray(1.0))
    return items


def band_gain(
    motion: Motion,
    gains: ArrayLike,
    joints: Joints = None,
    levels: int | None = None,
    feet: Feet = "contact",
    feet_report: list[dict[str, float | int]] | None = None,
) -> Motion:
    """Equalise a take: scale each log-map band of every selected joint (3.1, 7.3).

    ``gains`` are in pyramid order ``[g_0 (L_0, highest), ..., g_{n-1}, g_n (G_n)]``; with
    ``n`` entries the low-pass band keeps gain 1, with fewer the remaining (lower) band-pass
    bands keep gain 1 too. Entries may be arrays broadcasting against ``(T, len(joints), 3)``,
    e.g. shape ``(len(joints), 1)`` for per-joint gains. All gains 1 give back the take. The
    root translation is not changed.

    ``feet="contact"`` (default) puts the feet the take plants back where it plants them
    (:func:`motionlab.contact.plant_like`): gained leg bands on a body that travels as before
    would otherwise skate (a walk's planted feet at 50 cm/s with gains 1, 3, 3, against the
    take's 2.4). ``"free"`` leaves the equalised angles alone. ``feet_report`` receives the
    planting's report (:func:`motionlab.contact.lock_feet`).
    """
    check_feet(feet)
    m = _check_motion(motion)
    mb = band_decompose(m, joints, levels)
    g = _pad_per_band(gains, mb.n_bands, "gains")
    v = sbands.apply_gains(mb.pyramid.bands, g)
    q = m.rotations.copy()
    q[:, mb.joint_indices] = rotations.normalize(
        sbands.quaternion_reconstruct([v], mb.pyramid.mean)
    )
    out = Motion(m.skeleton, m.frame_time, q, m.translations.copy())
    return _feet(out, m, None, feet, feet_report)


def _feet(
    out: Motion,
    reference: Motion,
    planted: NDArray[np.bool_] | None,
    feet: Feet,
    report: list[dict[str, float | int]] | None,
) -> Motion:
    """``out`` with its feet planted like ``reference``'s (``feet="contact"``), and the report."""
    summary = contact.no_correction()
    if feet == "contact":
        out, summary = contact.plant_like(out, reference, planted)
    if report is not None:
        report.append(summary)
    return out


def align(a: Motion, b: Motion, window: int | None = None) -> IntArray:
    """The DTW path :func:`band_mix` aligns ``a`` and ``b`` on (geodesic cost, all joints)."""
    return sdtw.dtw(a.rotations, b.rotations, metric="geodesic", window=window)[1]


def band_mix(
    a: Motion,
    b: Motion,
    deltas: ArrayLike,
    window: int | None = None,
    joints: Joints = None,
    levels: int | None = None,
    timing: Literal["aligned", "a"] = "aligned",
    path: ArrayLike | None = None,
    feet: Feet = "free",
    feet_report: list[dict[str, float | int]] | None = None,
) -> Motion:
    """Mix two takes band by band after aligning them with DTW (7.3).

    ``a`` plays the dissertation's *low* take and ``b`` its *high* one:
    ``G_0 = G_fb + Σ_k δ_k L_k^a + (1 - δ_k) L_k^b``, ``δ_k = 1`` taking band ``k`` from ``a``.
    ``deltas`` has ``fb`` entries (``G_fb`` from ``a``), ``fb + 1`` (the last mixes ``G_fb``
    too) or fewer (the remaining band-pass bands from ``a``); fractional values blend.

    The takes are aligned with geodesic DTW on all joints' local rotations (``window`` a
    Sakoe-Chiba radius) and both decomposed about one tangent point per joint, the mean of the
    two aligned takes together, so that equal bands mean the same thing. Unselected joints and
    the root translation come from ``a``. ``timing="aligned"`` returns the common warped axis
    (so all deltas 1 give ``warp(a)``, all 0 with ``fb + 1`` entries ``warp(b)``);
    ``timing="a"`` resamples it onto ``a``'s frames as :func:`interpolation.interpolate` does.
    ``path`` is a precomputed alignment (:func:`align`) to reuse.

    ``feet="contact"`` plants the feet where both takes plant them, on ``a``'s footprints (the
    root is ``a``'s, so ``a``'s feet are where the travelling body stands):
    :func:`motionlab.contact.plant_like`. Leg bands taken from ``b`` on ``a``'s root path
    otherwise skate wherever the two strides differ. The default ``"free"`` keeps the 7.3
    formula as it is, so that every band from ``b`` gives ``b``'s angles exactly; with
    ``"contact"`` only every band from ``a`` is still exact.
    """
    check_feet(feet)
    check_compatible(_check_motion(a, "a"), _check_motion(b, "b"), ("a", "b"))
    if timing not in ("aligned", "a"):
        raise ValueError(f"timing must be 'aligned' or 'a'; got {timing!r}")
    path = align(a, b, window) if path is None else np.asarray(path, dtype=np.intp)
    idx = joint_indices(a.skeleton, joints)
    qa = a.rotations[path[:, 0]]
    qb = b.rotations[path[:, 1]]
    both = np.concatenate([qa[:, idx], qb[:, idx]])
    mu = np.stack([rotations.mean(both[:, k]) for k in range(idx.shape[0])])
    pa = sbands.quaternion_pyramid(qa[:, idx], levels=levels, mean=mu)
    pb = sbands.quaternion_pyramid(qb[:, idx], levels=levels, mean=mu)
    n = len(pa.bands) - 1
    d = np.asarray(deltas, dtype=np.float64)
    if d.ndim == 0 or d.shape[0] > n + 1:
        raise ValueError(
            f"deltas must have at most {n + 1} entries for {path.shape[0]} aligned frames "
            f"({n} band-pass bands + G_{n}); got shape {d.shape}"
        )
    if d.shape[0] < n:
        d = np.concatenate([d, np.ones((n - d.shape[0], *d.shape[1:]))])
    v = sbands.mix_bands(pa.bands, pb.bands, d)
    q = qa.copy()
    q[:, idx] = sbands.quaternion_reconstruct([v], mu)
    q = rotations.normalize(q)
    t = a.translations[path[:, 0]]
    if timing == "a":
        q, t = collapse(q, t, path[:, 0])
    out = Motion(a.skeleton, a.frame_time, q, t)
    if feet == "free":
        return _feet(out, a, None, feet, feet_report)
    legs = contact.find_legs(a.skeleton)
    both = (
        contact.detect_contacts(a, legs)[path[:, 0]] & contact.detect_contacts(b, legs)[path[:, 1]]
    )
    if timing == "a":
        # An a frame DTW matched to several b frames is planted if b plants at the first.
        first = np.searchsorted(path[:, 0], np.arange(a.n_frames))
        both, reference = both[first], a
    else:
        reference = Motion(a.skeleton, a.frame_time, a.rotations[path[:, 0]], t)
    return _feet(out, reference, contact.clean_legs(both, a.frame_time), feet, feet_report)


@dataclass(frozen=True, eq=False)
class BandTable:
    """Plot-ready bands of chosen joints, like figures 7.11-7.13.

    ``values[name]`` is ``(n_bands + 1, T, 3)`` log-map components per band (``magnitude=False``)
    or ``(n_bands + 1, T)`` their lengths; ``signal[name]`` is the undecomposed log-map signal
    in the same form (the sum of the bands).
    """

    joint_names: tuple[str, ...]
    band_labels: tuple[str, ...]
    time: FloatArray
    values: dict[str, FloatArray]
    signal: dict[str, FloatArray]
    magnitude: bool
    units: str = "log-map (theta/2, radians)"

    def to_dict(self, decimals: int = 5) -> dict[str, Any]:
        """JSON-ready nested lists (rounded), for a job's stored plot data."""
        return {
            "joints": list(self.joint_names),
            "bands": list(self.band_labels),
            "time": np.round(self.time, decimals).tolist(),
            "magnitude": self.magnitude,
            "units": self.units,
            "values": {k: np.round(v, decimals).tolist() for k, v in self.values.items()},
            "signal": {k: np.round(v, decimals).tolist() for k, v in self.signal.items()},
        }


def band_table(
    motion: Motion,
    joints: Joints,
    magnitude: bool = False,
    levels: int | None = None,
    mean: ArrayLike | None = None,
) -> BandTable:
    """Per joint and band, the per-frame log-map components or magnitudes (7.3, figs 7.11-7.13).

    To compare a high and a low take (figures 7.11 and 7.12) on the same axes, decompose both
    about the same tangent points: pass ``mean`` (e.g. ``band_decompose(high, joints)
    .pyramid.mean``) for the second.
    """
    if joints is None:
        raise ValueError("band_table needs the joints to plot, e.g. ['RIGHT_TIBIA']")
    mb = band_decompose(motion, joints, levels, mean)
    stack = np.stack(mb.pyramid.bands)  # (B, T, J, 3)
    total = sbands.reconstruct(mb.pyramid.bands)  # (T, J, 3)
    values: dict[str, FloatArray] = {}
    signal: dict[str, FloatArray] = {}
    for k, name in enumerate(mb.joint_names):
        vk, sk = stack[:, :, k], total[:, k]
        values[name] = np.linalg.norm(vk, axis=-1) if magnitude else vk
        signal[name] = np.linalg.norm(sk, axis=-1) if magnitude else sk
    return BandTable(
        joint_names=mb.joint_names,
        band_labels=mb.labels,
        time=np.arange(motion.n_frames, dtype=np.float64) * motion.frame_time,
        values=values,
        signal=signal,
        magnitude=magnitude,
    )


# --------------------------------------------------------------------- time normalisation (7.3)


@dataclass(frozen=True, eq=False)
class GroupTimeNormalization:
    """Time-normalised takes and their per-group mean and spread (7.3, figures 7.15-7.16)."""

    joint_names: tuple[str, ...]
    #: Group labels in order of first appearance; ``mean[g]`` belongs to ``labels[g]``.
    labels: tuple[Hashable, ...]
    #: ``(n_takes, length, J, 3)`` log-map curves about ``tangent``.
    curves: FloatArray
    #: ``(n_groups, length, J, 3)`` mean and standard deviation (ddof 0) per group.
    mean: FloatArray
    std: FloatArray
    #: Group of every take, and the inclusive movement bounds used to clip it.
    groups: tuple[Hashable, ...]
    bounds: tuple[tuple[int, int], ...]
    #: ``(J, 4)`` pooled mean rotation per joint, the tangent point of every curve.
    tangent: FloatArray
    counts: dict[Hashable, int] = field(default_factory=dict)


def group_time_normalize(
    motions: Sequence[Motion],
    groups: Sequence[Hashable],
    *,
    n_harmonics: int = 7,
    length: int = 1000,
    joints: Joints = None,
    threshold: float | None = None,
    threshold_fraction: float = 0.05,
) -> GroupTimeNormalization:
    """Time-normalise every take and average per group, as 7.3 did across dancers.

    7.3: "clipping the phrases by the points of initiation and conclusion of movement (determined
    by zero derivative for angular velocity). Each phrase was decomposed into the first 7 Fourier
    transform harmonics ... and reconstructed with a universal time of 1000 frames", then "the
    average time normalized signals for all dancers in the low and high intensity categories
    were analyzed".

    * Joint angles are log-map vectors of the local rotations about **one pooled mean per joint**
      over all takes, rather than Euler angles (which depend on an axis order and wrap) or a
      mean per group (which would put the groups' curves in different tangent spaces, so their
      means could not be compared, the point of figure 7.16).
    * Movement bounds: :func:`~motionlab.signal.timenorm.movement_bounds` on the non-root
      selected joints' rotations; the speed threshold is ``threshold`` rad/s, or by default
      ``threshold_fraction`` of the take's 95th-percentile speed (a relative "zero" that works
      for slow and fast performers alike). A take that never exceeds it is used whole.
    * Harmonics and resampling: :func:`~motionlab.signal.timenorm.time_normalize`.
    """
    ms = [_check_motion(m, f"motions[{i}]") for i, m in enumerate(motions)]
    if not ms:
        raise ValueError("motions must not be empty")
    if len(groups) != len(ms):
        raise ValueError(f"groups must have one label per motion ({len(ms)}); got {len(groups)}")
    for i, m in enumerate(ms[1:], 1):
        check_compatible(ms[0], m, ("motions[0]", f"motions[{i}]"))
    if not 0.0 <= threshold_fraction < 1.0:
        raise ValueError(f"threshold_fraction must be in [0, 1); got {threshold_fraction}")
    sk = ms[0].skeleton
    idx = joint_indices(sk, joints)
    moving = [k for k, j in enumerate(idx) if sk.parents[j] >= 0] or list(range(idx.shape[0]))
    pooled = np.concatenate([m.rotations[:, idx] for m in ms])
    tangent = np.stack([rotations.mean(pooled[:, k]) for k in range(idx.shape[0])])
    curves, bounds = [], []
    for m in ms:
        q = m.rotations[:, idx]
        speed = timenorm.angular_speed(q[:, moving], m.frame_time, kind="quaternion")
        thr = threshold if threshold is not None else threshold_fraction * np.percentile(speed, 95)
        try:
            b = timenorm.movement_bounds(q[:, moving], m.frame_time, thr, kind="quaternion")
        except ValueError:
            b = (0, m.n_frames - 1)
        v = rotations.log_at(tangent[None], q)
        curves.append(timenorm.time_normalize(v, n_harmonics=n_harmonics, length=length, bounds=b))
        bounds.append(b)
    cur = np.stack(curves)
    labels = tuple(dict.fromkeys(groups))
    lab = np.array([labels.index(g) for g in groups])
    mean = np.stack([cur[lab == g].mean(axis=0) for g in range(len(labels))])
    std = np.stack([cur[lab == g].std(axis=0) for g in range(len(labels))])
    return GroupTimeNormalization(
        joint_names=tuple(sk.names[i] for i in idx),
        labels=labels,
        curves=cur,
        mean=mean,
        std=std,
        groups=tuple(groups),
        bounds=tuple(bounds),
        tangent=tangent,
        counts={g: int(np.sum(lab == k)) for k, g in enumerate(labels)},
    )


# --------------------------------------------------------------------------- band regression


@dataclass(frozen=True, eq=False)
class BandRegression:
    """Least-squares band coefficients mapping high-intensity takes to low ones (7.3).

    For joint ``j`` the model is ``v_low(t) ≈ Σ_k c_{jk} B_k^high(t)`` over the pyramid
    ``B = [L_0, ..., L_{n-1}, G_n]`` of the aligned high take, i.e. an equaliser setting that
    turns high into low (apply it with :func:`band_gain`). Residuals are root-mean-square
    log-map errors; ``identity_rms`` is the error of ``c = 1`` (the high take unchanged), so
    ``residual_rms / identity_rms`` says how much of the difference the mapping explains.
    """

    joint_names: tuple[str, ...]
    band_labels: tuple[str, ...]
    #: ``(J, n_bands + 1)`` fitted on all pairs together.
    coefficients: FloatArray
    residual_rms: FloatArray
    identity_rms: FloatArray
    #: Per performer (when given): ``{performer: (coefficients, residual_rms, identity_rms)}``.
    per_performer: dict[Hashable, tuple[FloatArray, FloatArray, FloatArray]]
    #: Frames used per pair (aligned path lengths).
    n_frames: tuple[int, ...]

    @property
    def performer_spread(self) -> FloatArray | None:
        """``(J, n_bands + 1)`` std of the coefficients across performers (universality)."""
        if len(self.per_performer) < 2:
            return None
        return np.std(np.stack([c for c, _, _ in self.per_performer.values()]), axis=0)


def _fit_bands(
    X: list[FloatArray], y: list[FloatArray]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per joint lstsq of ``y (T, J, 3)`` on band stacks ``X (B, T, J, 3)`` pooled over pairs."""
    Xc = np.concatenate(X, axis=1)  # (B, sumT, J, 3)
    yc = np.concatenate(y, axis=0)  # (sumT, J, 3)
    B, _, J, _ = Xc.shape
    coef = np.empty((J, B))
    resid = np.empty(J)
    ident = np.empty(J)
    for j in range(J):
        A = Xc[:, :, j].reshape(B, -1).T
        target = yc[:, j].ravel()
        c, *_ = np.linalg.lstsq(A, target, rcond=None)
        coef[j] = c
        resid[j] = np.sqrt(np.mean((A @ c - target) ** 2))
        ident[j] = np.sqrt(np.mean((A.sum(axis=1) - target) ** 2))
    return coef, resid, ident


def band_regression(
    high_motions: Sequence[Motion],
    low_motions: Sequence[Motion],
    joints: Joints = None,
    performers: Sequence[Hashable] | None = None,
    window: int | None = None,
    levels: int | None = None,
) -> BandRegression:
    """Fit band coefficients mapping high-intensity bands to the low-intensity signal (7.3).

    7.3: "When examining a single joint between performers (on varied performance of both high
    and low), it was possible to perform least squared optimization to find a set of
    coefficients that would map the frequency bands of the high to the low intensity. However,
    this mapping was not universal among performers. In addition, the mapping was different for
    different joints." So: pairs ``(high_motions[i], low_motions[i])`` are DTW-aligned (geodesic,
    all joints), both decomposed about their common mean per joint, and for every joint one
    coefficient per band (shared by the three log-map components) is fitted by least squares
    over all aligned frames, once over all pairs and once per performer when ``performers``
    (one label per pair) is given. ``levels`` defaults to the fewest bands any pair supports, so
    every pair has the same columns.
    """
    hs = [_check_motion(m, f"high_motions[{i}]") for i, m in enumerate(high_motions)]
    ls = [_check_motion(m, f"low_motions[{i}]") for i, m in enumerate(low_motions)]
    if not hs or len(hs) != len(ls):
        raise ValueError(
            f"need equally many high and low takes (pairs); got {len(hs)} and {len(ls)}"
        )
    if performers is not None and len(performers) != len(hs):
        raise ValueError(f"performers must have one label per pair ({len(hs)})")
    for i, (h, lo) in enumerate(zip(hs, ls, strict=True)):
        check_compatible(hs[0], h, ("high_motions[0]", f"high_motions[{i}]"))
        check_compatible(hs[0], lo, ("high_motions[0]", f"low_motions[{i}]"))
    idx = joint_indices(hs[0].skeleton, joints)
    aligned = []
    for h, lo in zip(hs, ls, strict=True):
        _, path = sdtw.dtw(h.rotations, lo.rotations, metric="geodesic", window=window)
        aligned.append((h.rotations[path[:, 0]][:, idx], lo.rotations[path[:, 1]][:, idx]))
    n_max = min(sbands.band_count(qh.shape[0]) for qh, _ in aligned)
    n = n_max if levels is None else int(levels)
    if not 0 <= n <= n_max:
        raise ValueError(f"levels must be in [0, {n_max}] for these pairs; got {levels}")
    X, y = [], []
    for qh, ql in aligned:
        both = np.concatenate([qh, ql])
        mu = np.stack([rotations.mean(both[:, k]) for k in range(idx.shape[0])])
        X.append(np.stack(sbands.quaternion_pyramid(qh, levels=n, mean=mu).bands))
        y.append(rotations.log_at(mu[None], ql))
    coef, resid, ident = _fit_bands(X, y)
    per: dict[Hashable, tuple[FloatArray, FloatArray, FloatArray]] = {}
    if performers is not None:
        for p in dict.fromkeys(performers):
            sel = [i for i, q in enumerate(performers) if q == p]
            per[p] = _fit_bands([X[i] for i in sel], [y[i] for i in sel])
    return BandRegression(
        joint_names=tuple(hs[0].skeleton.names[i] for i in idx),
        band_labels=band_labels(n),
        coefficients=coef,
        residual_rms=resid,
        identity_rms=ident,
        per_performer=per,
        n_frames=tuple(q.shape[0] for q, _ in aligned),
    )
