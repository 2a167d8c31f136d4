"""High-level glue of the deformable skeleton (dissertation 8.1-8.3): data, training, use.

Pure engine (numpy/scikit-learn; no Django). The platform's jobs call these functions:

* :class:`SpineData` is the deformable spine of one take in that take's *world* coordinates and
  units: the control-point tree, the base (rest) spine, the neutral 8.1.2 representation
  (length ratios and incremental rotations), the pelvis frame it hangs from and the rigid
  17-joint body. It is built from a C3D capture (:func:`spine_data_from_markers`), from a BVH
  rig with a multi-joint spine (:func:`spine_data_from_bvh`) or by a learned model
  (:func:`reconstruct`), is exaggerated with one knob (:meth:`SpineData.representation`) and
  stored as plain arrays (:meth:`SpineData.to_arrays`, no pickle).
* :func:`train_spine` fits the learners of :func:`~.learners.default_learners`, tunes each by
  blocked cross-validation with a time gap (grouped by take when there are enough takes), picks
  the best (or the requested one) and reports train/test errors, jitter and the 8.1-8.4 tables.
* :func:`save_model` / :func:`load_model` turn a fitted :class:`SpineModel` into a JSON spec and
  named numpy arrays (an ``.npz``) and back: learned attributes only, classes from an allow-list
  (scikit-learn and :mod:`motionlab.spine`), never pickle.
* :func:`deformable_motion` is the playable result: the rigid 17-joint body whose spine is the
  control points as joints with per-frame translations (6 BVH channels), thorax and head
  re-attached to the reconstructed spine so the body stays connected.

The knob ``c`` (:data:`NEUTRAL_C` = 1/2 neutral) means the same for both variants: ``c > 1/2``
widens the range of ratios and angles, ``c < 1/2`` narrows it. ``"recursion"`` is the literal
8.3 recursion (:func:`~.exaggeration.exaggerate`); ``"stable"`` (default) scales the deviation
from a zero-phase low-pass by ``gain = 2c`` (:func:`~.exaggeration.exaggerate_deviation`).
"""

from __future__ import annotations

import importlib
import io
import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator, clone

from motionlab import rotations as rot
from motionlab.io.c3d import MarkerData
from motionlab.kinematics import (
    RIG_MAPPINGS,
    STANDARD_END_PARENTS,
    STANDARD_ENDS,
    STANDARD_JOINTS,
    Motion,
    RigMapping,
    Skeleton,
    detect_rig,
    forward_kinematics,
    reduce_to_standard,
    rest_positions,
    standard_skeleton,
)

from . import exaggeration as ex
from . import learners as ln
from .markersets import detect_marker_set, fit_rigid_skeleton, spine_chain
from .representation import (
    BVH_SPINE_JOINTS,
    DEFAULT_TAU,
    OutputLayout,
    SpineAnchors,
    SpineBase,
    SpineRepresentation,
    SpineTake,
    SpineTemplate,
    decode,
    encode,
    fit_base,
    make_dataset,
    rebase,
    rigid_features,
    spine_frame,
    spine_from_bvh,
    take_from_bvh,
    take_from_markers,
    trunk_line,
)
from .ukf import filter_spine, jitter, smooth_spine

__all__ = [
    "C_RANGE",
    "FILTERS",
    "NEUTRAL_C",
    "VARIANTS",
    "SpineData",
    "SpineModel",
    "bvh_spine_names",
    "canonical_name",
    "deformable_motion",
    "deformable_on_rig",
    "has_bvh_spine",
    "learner_param_defaults",
    "learner_param_names",
    "load_model",
    "reconstruct",
    "reconstruct_with_jitter",
    "save_model",
    "spine_data_from_bvh",
    "spine_data_from_markers",
    "spine_take",
    "to_standard",
    "train_spine",
    "trunk_size",
]

FloatArray = NDArray[np.float64]

NEUTRAL_C = 0.5
#: Accepted range of the knob: beyond it the recursion amplifies noise by more than 4x a frame's
#: change and the stable variant's gain exceeds 8, neither of which is a usable animation.
C_RANGE = (-2.0, 4.0)
VARIANTS = ("stable", "recursion")
FILTERS = ("ukf", "smoother", "none")
SPINE_PREFIX = "SPINE_"
#: Standard joints the knob may carry over to (clavicles, arms, legs): not pelvis/thorax/head.
LIMB_JOINTS = tuple(range(3, 17))


# ---------------------------------------------------------------------------- rigid bodies


def _standard_mapping() -> RigMapping:
    """Maps a skeleton that already carries the 17 standard names (a deformable take)."""
    ends = {
        e: f"{STANDARD_JOINTS[p]}#end"
        for e, p in zip(STANDARD_ENDS, STANDARD_END_PARENTS, strict=True)
    }
    return RigMapping("standard-superset", {j: j for j in STANDARD_JOINTS}, ends)


def to_standard(motion: Motion) -> Motion:
    """The rigid 17-joint body of a take (Bandai, CMU, Character Creator, standard, deformable).

    Raises ``ValueError`` when the skeleton does not map to the 17 standard joints.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    names = motion.skeleton.names
    if tuple(names) == STANDARD_JOINTS:
        return motion
    key = detect_rig(motion.skeleton)
    if key is None:
        raise ValueError(
            "this skeleton does not map to the 17 standard joints (known rigs: Bandai Namco, "
            "CMU, Character Creator, or the standard names)"
        )
    if key == "standard":
        return reduce_to_standard(motion, _standard_mapping())
    return reduce_to_standard(motion, key)


def maps_to_standard(skeleton: Skeleton) -> bool:
    return tuple(skeleton.names) == STANDARD_JOINTS or detect_rig(skeleton) is not None


def trunk_size(motion: Motion) -> float:
    """Rest distance pelvis -> thorax -> head of the 17-joint body (its units)."""
    off = np.asarray(motion.skeleton.offsets)
    size = float(np.linalg.norm(off[1]) + np.linalg.norm(off[2]))
    if not size > 0:
        raise ValueError("the skeleton's trunk has zero length")
    return size


def _world(motion: Motion) -> tuple[FloatArray, FloatArray]:
    return forward_kinematics(motion.skeleton.parents, motion.rotations, motion.translations)


# ---------------------------------------------------------------------------- spine sources


def bvh_spine_names(skeleton: Skeleton) -> tuple[str, ...] | None:
    """The spine joints (coincident ones skipped, as :func:`spine_from_bvh` does), or None."""
    key = detect_rig(skeleton)
    if key not in BVH_SPINE_JOINTS:
        return None
    rest = rest_positions(skeleton)
    out: list[str] = []
    last = None
    for n in BVH_SPINE_JOINTS[key]:
        j = skeleton.index(n)
        if last is None or np.linalg.norm(rest[j] - rest[last]) > 1e-6:
            out.append(n)
            last = j
    return tuple(out)


def has_bvh_spine(skeleton: Skeleton) -> bool:
    names = bvh_spine_names(skeleton)
    return names is not None and len(names) >= 3


def source_trunk(source: MarkerData | Motion) -> float:
    """Trunk size (:func:`trunk_size`) of the rigid 17-joint body of a capture or a rig."""
    if isinstance(source, MarkerData):
        return trunk_size(fit_rigid_skeleton(source))
    return trunk_size(to_standard(source))


def spine_take(
    source: MarkerData | Motion, name: str = "", subject: str = "", mirror: bool = False
) -> SpineTake:
    """A :class:`~.representation.SpineTake` for learning from a C3D capture or a BVH rig.

    With ``mirror`` it is the capture's left/right mirrored copy (training-data augmentation,
    :func:`~.markersets.mirror_markers`; C3D captures only), named ``name + "~"``.
    """
    if isinstance(source, MarkerData):
        return take_from_markers(
            source, name=name + ("~" if mirror else ""), subject=subject, mirror=mirror
        )
    if mirror:
        raise ValueError("mirrored copies are made from C3D captures only, not BVH rigs")
    if isinstance(source, Motion):
        names = bvh_spine_names(source.skeleton)
        if names is None or len(names) < 3:
            raise ValueError(
                "this BVH rig has no known multi-joint spine (CMU or Character Creator)"
            )
        tk = take_from_bvh(source, name=name, subject=subject)
        b = tk.base
        if len(names) != b.n_points:
            return tk
        return replace(tk, base=SpineBase(b.parents, b.rest_lengths, b.rest_rotations, names))
    raise ValueError(f"source must be MarkerData or Motion; got {type(source).__name__}")


@dataclass(eq=False)
class SpineData:
    """The deformable spine of one take in world coordinates (see the module docstring).

    ``lengths`` (T, S) and ``rotations`` (T, S, 4) are the *neutral* representation; ``c`` and
    ``variant`` say which exaggeration the take shows (``c = 1/2``: none). ``root_positions``
    (T, 3) / ``root_rotations`` (T, 4) place control point 0 (the pelvis) and its frame ``G_0``.
    ``rigid`` is the 17-joint body in the same coordinates. ``meta`` is free JSON (ids, filter).
    """

    base: SpineBase
    lengths: FloatArray
    rotations: FloatArray
    root_positions: FloatArray
    root_rotations: FloatArray
    rigid: Motion
    c: float = NEUTRAL_C
    variant: str = "stable"
    limbs: bool = False
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        T, S = self.lengths.shape
        if self.base.n_segments != S or self.rotations.shape != (T, S, 4):
            raise ValueError("lengths/rotations do not match the base spine")
        if self.root_positions.shape != (T, 3) or self.root_rotations.shape != (T, 4):
            raise ValueError("root positions/rotations must be (T, 3) and (T, 4)")
        if self.rigid.n_frames != T or tuple(self.rigid.skeleton.names) != STANDARD_JOINTS:
            raise ValueError("rigid must be the 17-joint body with the same frames")
        check_knob(self.c, self.variant)

    # -- geometry
    @property
    def names(self) -> tuple[str, ...]:
        K = self.base.n_points
        names = tuple(self.base.names)
        return names if len(names) == K else tuple(f"p{i}" for i in range(K))

    @property
    def parents(self) -> list[int]:
        return [int(p) for p in self.base.parents]

    @property
    def segments(self) -> list[str]:
        n = self.names
        return [f"{n[int(self.base.parents[i])]}-{n[i]}" for i in range(1, len(n))]

    @property
    def frame_time(self) -> float:
        return self.rigid.frame_time

    @property
    def n_frames(self) -> int:
        return int(self.lengths.shape[0])

    def neutral(self) -> SpineRepresentation:
        return SpineRepresentation.from_parts(self.lengths, self.rotations, self.frame_time)

    def representation(
        self, c: float | None = None, variant: str | None = None
    ) -> SpineRepresentation:
        """The spine exaggerated with ``c`` (default the take's own) by ``variant``."""
        c = self.c if c is None else float(c)
        variant = self.variant if variant is None else variant
        return exaggerate_spine(self.neutral(), c, variant)

    def positions(self, rep: SpineRepresentation | None = None) -> FloatArray:
        rep = self.representation() if rep is None else rep
        return decode(rep, self.base, self.root_positions, self.root_rotations)

    def with_knob(self, c: float, variant: str, limbs: bool = False) -> SpineData:
        check_knob(c, variant)
        return SpineData(
            self.base, self.lengths, self.rotations, self.root_positions, self.root_rotations,
            self.rigid, float(c), variant, bool(limbs), dict(self.meta),
        )  # fmt: skip

    def limb_weights(self) -> dict[str, float]:
        """How much each limb joint's movement coincides with the spine's (0..1)."""
        w = ex.limb_weights(self.rigid.rotations, self.frame_time, self.neutral(), LIMB_JOINTS)
        return {STANDARD_JOINTS[j]: float(v) for j, v in zip(LIMB_JOINTS, w, strict=True)}

    def body(self) -> Motion:
        """The rigid body, its limbs exaggerated with the spine's knob when ``limbs`` is set."""
        r = self.rigid
        if not self.limbs:
            return r
        q, _ = ex.exaggerate_limbs(
            r.rotations, self.frame_time, self.neutral(), self.c, LIMB_JOINTS, self.variant
        )
        return Motion(r.skeleton, r.frame_time, q, r.translations)

    def ranges(self, rep: SpineRepresentation | None = None) -> dict[str, Any]:
        rep = self.representation() if rep is None else rep
        ang = ex.spine_angles(rep)
        axes = ex.spine_axis_angles(rep)  # (T, S, 3)
        return {
            "length_ratios": np.stack([rep.lengths.min(0), rep.lengths.max(0)], 1).tolist(),
            "angles": np.stack([ang.min(0), ang.max(0)], 1).tolist(),
            # per segment, per axis of its frame (x, y, z): [min, max] of the bend, radians
            "axis_angles": np.stack([axes.min(0), axes.max(0)], -1).tolist(),
        }

    def summary(self, c: float | None = None, variant: str | None = None) -> dict[str, Any]:
        """The viewer's JSON body (without the platform ids), exaggerated on the fly if asked."""
        c = self.c if c is None else float(c)
        variant = self.variant if variant is None else variant
        check_knob(c, variant)
        rep = self.representation(c, variant)
        P = self.positions(rep)
        ang = ex.spine_angles(rep)
        return {
            "frame_time": float(self.frame_time),
            "frame_count": self.n_frames,
            "c": float(c),
            "variant": variant,
            "neutral_c": NEUTRAL_C,
            "points": {"names": list(self.names), "parents": self.parents},
            "positions": np.round(P, 6).tolist(),
            "segments": self.segments,
            "length_ratios": np.round(rep.lengths, 6).tolist(),
            "angles": np.round(ang, 6).tolist(),
            "ranges": self.ranges(rep),
        }

    # -- storage
    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays for an ``.npz`` (strings as unicode arrays, ``meta`` as JSON)."""
        r = self.rigid
        sk = r.skeleton
        info = {"c": self.c, "variant": self.variant, "limbs": self.limbs, "meta": self.meta}
        return {
            "names": np.array(self.names, dtype=np.str_),
            "parents": np.asarray(self.base.parents, dtype=np.int64),
            "rest_lengths": self.base.rest_lengths,
            "rest_rotations": self.base.rest_rotations,
            "lengths": self.lengths,
            "rotations": self.rotations,
            "root_positions": self.root_positions,
            "root_rotations": self.root_rotations,
            "rigid_rotations": r.rotations,
            "rigid_translations": r.translations,
            "rigid_offsets": np.asarray(sk.offsets),
            "rigid_end_sites": np.asarray(sk.end_sites),
            "frame_time": np.array(r.frame_time),
            "info": np.array(json.dumps(info)),
        }

    @classmethod
    def from_arrays(cls, a: dict[str, np.ndarray]) -> SpineData:
        info = json.loads(str(a["info"]))
        names = tuple(str(n) for n in a["names"])
        base = SpineBase(a["parents"], a["rest_lengths"], a["rest_rotations"], names)
        rigid = Motion(
            standard_skeleton(a["rigid_offsets"], a["rigid_end_sites"]),
            float(a["frame_time"]),
            a["rigid_rotations"],
            a["rigid_translations"],
        )
        return cls(
            base, a["lengths"], a["rotations"], a["root_positions"], a["root_rotations"], rigid,
            float(info["c"]), str(info["variant"]), bool(info.get("limbs")), info.get("meta") or {},
        )  # fmt: skip


def check_knob(c: float, variant: str) -> None:
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}; got {variant!r}")
    if not (isinstance(c, int | float) and math.isfinite(c)):
        raise ValueError(f"c must be a finite number; got {c!r}")
    if not C_RANGE[0] <= c <= C_RANGE[1]:
        raise ValueError(f"c must lie within [{C_RANGE[0]:g}, {C_RANGE[1]:g}]; got {c:g}")


def exaggerate_spine(
    rep: SpineRepresentation, c: float, variant: str = "stable"
) -> SpineRepresentation:
    """Apply the knob: ``c = 1/2`` returns ``rep`` (up to round-off), ``c > 1/2`` widens."""
    check_knob(c, variant)
    if variant == "recursion":
        return ex.exaggerate(rep, c)
    return ex.exaggerate_deviation(rep, 2.0 * c)


def _from_points(
    points: FloatArray, rigid: Motion, parents: Sequence[int], names: Sequence[str],
    base: SpineBase | None = None,
) -> SpineData:  # fmt: skip
    _, wrot = _world(rigid)
    Q = spine_frame(rigid, wrot[:, 0])
    b = base or fit_base(points, Q, parents, names)
    rep = encode(points, Q, b, rigid.frame_time)
    return SpineData(b, rep.lengths, rep.rotations, points[:, 0].copy(), Q, rigid)


def spine_data_from_markers(markers: MarkerData) -> SpineData:
    """The captured spine of a C3D take (trunk markers), metres, Y up, with its rigid fit."""
    ms = detect_marker_set(markers.labels)
    rigid = fit_rigid_skeleton(markers, ms)
    pts = spine_chain(markers, ms)
    return _from_points(pts, rigid, ms.chain_parents, ms.chain_names)


def spine_data_from_bvh(motion: Motion) -> SpineData:
    """The spine of a CMU / Character Creator BVH rig: its spine joints as control points."""
    names = bvh_spine_names(motion.skeleton)
    if names is None or len(names) < 3:
        raise ValueError("this BVH rig has no known multi-joint spine (CMU or Character Creator)")
    rigid, pts, parents = spine_from_bvh(motion)
    return _from_points(pts, rigid, parents, names)


# ---------------------------------------------------------------------------- deformable motion


#: Control points that *are* the rig's thorax / head joint (a BVH spine): no offset to keep.
_THORAX_POINTS = ("Spine1", "CC_Base_Spine02")
_HEAD_POINTS = ("Head", "CC_Base_Head")


def _attach_point(data: SpineData, joint: int, prefer: Sequence[str]) -> int:
    """Control point a rigid joint hangs from: a preferred name, else the nearest point."""
    names = data.names
    for n in prefer:
        if n in names[1:]:
            return names.index(n)
    pos, _ = _world(data.rigid)
    P = data.positions(data.neutral())
    d = np.median(np.linalg.norm(P[:, 1:] - pos[:, joint, None], axis=-1), axis=0)
    return int(np.argmin(d)) + 1


def deformable_motion(data: SpineData, rep: SpineRepresentation | None = None) -> Motion:
    """The playable deformable body: rigid 17 joints with the spine points as joints (6 channels).

    Joints: ``PELVIS`` (root), one ``SPINE_<name>`` joint per control point 1..K-1 hanging from
    its chain parent, each with the segment frame ``G_i`` of 8.1.2 as rotation and the point as
    per-frame translation; ``THORAX`` re-attached below the spine point nearest to it (C7 /
    the rig's thorax joint) and ``HEAD`` below the head point, keeping their rigid world
    orientations and constant offsets measured on the neutral spine, so arms and head follow
    the deformed spine and the body stays connected; legs and arms keep their rigid rotations.
    """
    rep = data.representation() if rep is None else rep
    rigid = data.body()
    T = rigid.n_frames
    base = data.base
    K = base.n_points
    pos, wrot = _world(rigid)
    P = decode(rep, base, data.root_positions, data.root_rotations)
    P0 = data.positions(data.neutral())
    # Segment frames G_i down the tree (as in decode).
    G = np.empty((T, K, 4))
    G[:, 0] = rot.normalize(data.root_rotations)
    Rn = rot.normalize(rep.rotations)
    for i in range(1, K):
        p = int(base.parents[i])
        G[:, i] = rot.multiply(rot.multiply(G[:, p], base.rest_rotations[i - 1]), Rn[:, i - 1])
    thorax_at = _attach_point(data, 1, (*_THORAX_POINTS, "C7"))
    head_at = _attach_point(data, 2, (*_HEAD_POINTS, "head"))
    if head_at == thorax_at or head_at == 0:
        head_at = -1  # no distinct head point: the head stays on the thorax

    def offset(joint: int, point: int) -> FloatArray:
        if data.names[point] in (_THORAX_POINTS if joint == 1 else _HEAD_POINTS):
            return np.zeros(3)
        rel = rot.rotate(rot.conjugate(wrot[:, joint]), pos[:, joint] - P0[:, point])
        return np.median(rel, axis=0)

    # New skeleton: PELVIS, spine joints, then the other 16 standard joints.
    names: list[str] = ["PELVIS"] + [SPINE_PREFIX + n for n in data.names[1:]]
    parents: list[int] = [-1] + [int(base.parents[i]) for i in range(1, K)]
    std_index = {0: 0}
    for j in range(1, 17):
        std_index[j] = len(names)
        names.append(STANDARD_JOINTS[j])
        sp = int(rigid.skeleton.parents[j])
        if j == 1:
            parents.append(thorax_at)
        elif j == 2 and head_at > 0:
            parents.append(head_at)
        else:
            parents.append(std_index[sp])
    J = len(names)
    world_r = np.empty((T, J, 4))
    world_p = np.empty((T, J, 3))
    world_r[:, :K] = G
    world_p[:, :K] = P
    world_r[:, 0] = wrot[:, 0]
    world_p[:, 0] = pos[:, 0]
    for j in range(1, 17):
        world_r[:, std_index[j]] = wrot[:, j]
    # Positions: thorax/head from their attach points; the rest by rigid local offsets.
    world_p[:, std_index[1]] = P[:, thorax_at] + rot.rotate(wrot[:, 1], offset(1, thorax_at))
    local_rot = np.empty((T, J, 4))
    trans = np.empty((T, J, 3))
    for j in range(J):
        p = parents[j]
        if j >= K:
            s = STANDARD_JOINTS.index(names[j])
            if s == 2 and head_at > 0:
                world_p[:, j] = P[:, head_at] + rot.rotate(wrot[:, 2], offset(2, head_at))
            elif s > 1:
                world_p[:, j] = world_p[:, p] + rot.rotate(world_r[:, p], rigid.translations[:, s])
        if p < 0:
            local_rot[:, j] = world_r[:, j]
            trans[:, j] = world_p[:, j]
        else:
            local_rot[:, j] = rot.multiply(rot.conjugate(world_r[:, p]), world_r[:, j])
            trans[:, j] = rot.rotate(rot.conjugate(world_r[:, p]), world_p[:, j] - world_p[:, p])
    sk0 = rigid.skeleton
    moving = set(range(K)) | {std_index[1]} | ({std_index[2]} if head_at > 0 else set())
    pos_ch = ("Xposition", "Yposition", "Zposition")
    rot_ch = ("Zrotation", "Xrotation", "Yrotation")
    offsets = np.median(trans, axis=0)
    for j in range(J):
        if j >= K and j not in moving:
            offsets[j] = sk0.offsets[STANDARD_JOINTS.index(names[j])]
    skeleton = Skeleton(
        names=tuple(names),
        parents=np.array(parents, dtype=np.int64),
        offsets=offsets,
        channels=tuple((*pos_ch, *rot_ch) if j in moving else rot_ch for j in range(J)),
        end_sites=np.asarray(sk0.end_sites),
        end_site_parents=np.array(
            [std_index[int(p)] for p in sk0.end_site_parents], dtype=np.int64
        ),
    )
    for j in range(J):
        if j not in moving:
            trans[:, j] = offsets[j]
    return Motion(skeleton, rigid.frame_time, rot.normalize(local_rot), trans)


def _ancestors(parents: NDArray[np.int64], j: int) -> list[int]:
    out = []
    while j >= 0:
        out.append(j)
        j = int(parents[j])
    return out


def _chain(parents: NDArray[np.int64], top: int, bottom: int) -> tuple[int, list[int]]:
    """The joints from ``bottom``'s branch point down to ``top``: ``(base, chain)``.

    ``base`` is the nearest joint above both (``bottom`` itself when ``top`` hangs below it;
    ``CC_Base_Hip`` for Character Creator, whose waist hangs from the hip beside the pelvis)
    and ``chain`` the joints after it up to and including ``top``, root side first.
    """
    below = set(_ancestors(parents, bottom))
    path: list[int] = []
    for j in _ancestors(parents, top):
        if j in below:
            return j, path[::-1]
        path.append(j)
    raise ValueError("the thorax and head joints share no ancestor with the pelvis")


def deformable_on_rig(data: SpineData, source: Motion) -> Motion:
    """The deformable spine carried by the source take's own rig (for animators' exports).

    :func:`deformable_motion` plays the spine on the 17 standard joints plus one joint per
    control point. Here the source's own skeleton is kept (its fingers, twist bones, toes and
    names), every joint keeps its local rotation, and the deformation moves the trunk: the
    thorax joint (``Chest``, ``Spine1``, ``CC_Base_Spine02``) by ``d_thorax(t)``, the
    deformable body's thorax position less the source's own, and the head by ``d_head(t)``
    likewise: both land where :func:`deformable_motion` puts them (so the neutral knob on a
    BVH's own spine returns the source). The joints between the pelvis and the thorax move
    by ``f d_thorax``, ``f`` their share of the rest chain's length from the joint the chain
    branches from; the neck joints between thorax and head by
    ``d_thorax + f (d_head - d_thorax)``. Those spine and neck joints get position
    channels (BVH allows them on any joint), so their segments lengthen and shorten; arms and
    head hang from them with their own rotations. With limb exaggeration (``data.limbs``)
    each limb joint the standard body maps to (clavicles to feet) turns in the world as the
    standard limb does, ``G'[m] = D_j G[m]`` with ``D_j = G_exaggerated[j] G_rigid[j]*`` (the
    standard body takes its joints' world rotations from the rig, so ``D_j`` is the turn the
    knob gave that segment), and the joints between them (twist bones, fingers, toes) keep
    their local rotations and follow.
    """
    if source.n_frames != data.n_frames:
        raise ValueError(f"the source has {source.n_frames} frames, the spine {data.n_frames}")
    sk = source.skeleton
    key = detect_rig(sk)
    if key is None:
        raise ValueError("the source skeleton is not a known rig (Bandai Namco, CMU, Character "
                         "Creator or the standard names)")  # fmt: skip
    table = {j: j for j in STANDARD_JOINTS} if key == "standard" else RIG_MAPPINGS[key].joints
    pelvis, thorax, head = (sk.index(table[n]) for n in ("PELVIS", "THORAX", "HEAD"))
    deformed = deformable_motion(data)
    dpos, _ = _world(deformed)
    spos, wrot = _world(source)
    d_thorax = dpos[:, deformed.skeleton.index("THORAX")] - spos[:, thorax]
    d_head = dpos[:, deformed.skeleton.index("HEAD")] - spos[:, head]
    base, spine = _chain(sk.parents, thorax, pelvis)
    neck_base, neck = _chain(sk.parents, head, thorax)
    if neck_base != thorax:
        raise ValueError("the head joint does not hang below the thorax joint")
    rest = rest_positions(sk)

    def shares(chain: list[int], start: int) -> FloatArray:
        pts = rest[[start, *chain]]
        cum = np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=-1))
        return cum / cum[-1] if cum[-1] > 0 else np.linspace(1 / len(chain), 1, len(chain))

    new = spos.copy()
    for j, f in zip(spine, shares(spine, base), strict=True):
        new[:, j] += f * d_thorax
    for j, f in zip(neck, shares(neck, thorax), strict=True):
        new[:, j] += d_thorax + f * (d_head - d_thorax)
    trans = source.translations.copy()
    moving = set(spine) | set(neck)
    for j in sorted(moving):
        p = int(sk.parents[j])
        trans[:, j] = rot.rotate(rot.conjugate(wrot[:, p]), new[:, j] - new[:, p])
    pos_ch = ("Xposition", "Yposition", "Zposition")
    channels = tuple(
        (*pos_ch, *(c for c in ch if c not in pos_ch)) if j in moving else ch
        for j, ch in enumerate(sk.channels)
    )
    skeleton = Skeleton(
        names=sk.names, parents=sk.parents, offsets=sk.offsets, channels=channels,
        end_sites=sk.end_sites, end_site_parents=sk.end_site_parents,
    )  # fmt: skip
    local = _limbs_on_rig(data, source, table, wrot) if data.limbs else source.rotations
    return Motion(skeleton, source.frame_time, local, trans)


def _limbs_on_rig(
    data: SpineData, source: Motion, table: dict[str, str], world: FloatArray
) -> FloatArray:
    """The source's local rotations with its limbs turned as the exaggerated standard limbs
    (:func:`deformable_on_rig`); ``world`` holds the source's world rotations."""
    _, w_rigid = _world(data.rigid)
    _, w_exag = _world(data.body())
    sk = source.skeleton
    turns = {
        sk.index(table[STANDARD_JOINTS[j]]):
            rot.multiply(w_exag[:, j], rot.conjugate(w_rigid[:, j]))
        for j in LIMB_JOINTS
    }  # fmt: skip
    new_world = world.copy()
    local = source.rotations.copy()
    for j in range(sk.n_joints):  # parents come before their children
        p = int(sk.parents[j])
        if j in turns:  # a limb joint: its world turn, as a local rotation under its parent
            new_world[:, j] = rot.multiply(turns[j], world[:, j])
            parent = new_world[:, p] if p >= 0 else rot.IDENTITY
            local[:, j] = rot.multiply(rot.conjugate(parent), new_world[:, j])
        elif p >= 0:  # any other joint keeps its local rotation and follows its parent
            new_world[:, j] = rot.multiply(new_world[:, p], source.rotations[:, j])
    return rot.normalize(local)


# ---------------------------------------------------------------------------- learners


_CANONICAL = (
    (r"^mean", "mean"),
    (r"^nearest", "nearest_neighbour"),
    (r"^global pca", "global_pca"),
    (r"^ridge", "ridge"),
    (r"^mlp", "mlp"),
    (r"^mixture", "mixture_of_gaussians"),
    (r"^local linear", "local_linear_pca"),
    (r"^final", "final"),
)


def canonical_name(name: str) -> str:
    """Stable key of a :func:`~.learners.default_learners` entry (``"final 8.3 (k=32)"``: final)."""
    low = name.strip().lower()
    for pat, key in _CANONICAL:
        if re.match(pat, low):
            return key
    return re.sub(r"[^a-z0-9]+", "_", low).strip("_")


def learners_by_key(layout: OutputLayout) -> dict[str, Any]:
    return {canonical_name(n): est for n, est in ln.default_learners(layout).items()}


def learner_param_defaults(algorithm: str) -> dict[str, Any]:
    """The default hyper-parameters of a learner key (``get_params``, nested names too);
    ``ValueError`` for an unknown key."""
    found = learners_by_key(OutputLayout(6))
    if algorithm not in found:
        raise ValueError(f"unknown algorithm {algorithm!r}; one of {', '.join(sorted(found))}")
    return dict(found[algorithm].get_params(deep=True))


def learner_param_names(algorithm: str) -> set[str]:
    """Hyper-parameter names of a learner key; ``ValueError`` for an unknown key."""
    return set(learner_param_defaults(algorithm))


def algorithms() -> list[str]:
    return sorted(learners_by_key(OutputLayout(6)))


#: Small grids searched by blocked CV for each learner family (only names the learner has).
#: Fewest training rows (after thinning) for cross-validated selection to mean anything.
MIN_TRAIN_ROWS = 100

_FINAL_READOUTS: list[dict[str, Any]] = [
    {"n_components": 9, "ridge": None},
    *({"n_components": None, "ridge": r} for r in (0.03, 0.1, 0.3)),
]

GRIDS: dict[str, list[dict[str, Any]]] = {
    "nearest_neighbour": [{"n_neighbors": 1}, {"n_neighbors": 10}, {"n_neighbors": 25}],
    "global_pca": [{"n_components": 8}, {"n_components": 16}],
    "ridge": [{"alpha": 1.0}, {"alpha": 10.0}, {"alpha": 100.0}],
    "mixture_of_gaussians": [{"n_clusters": 8}, {"n_clusters": 16}],
    "local_linear_pca": [
        {"n_neighbors": 25, "n_components": 3},
        {"n_neighbors": 75, "n_components": 9},
    ],
    # The dissertation's read-out (d=9, plain least squares) beside the regularised one (all
    # components, ridge-regularised PCA weights; see FinalSpineModel), for 2, 4 and 8 clusters.
    "final": [{"n_clusters": k, **dr} for k in (2, 4, 8) for dr in _FINAL_READOUTS],
    # The network's weight decay (make_mlp: TransformedTargetRegressor -> pipeline -> MLP).
    "mlp": [{"regressor__mlpregressor__alpha": a} for a in (0.01, 1.0)],
}


@dataclass(eq=False)
class SpineModel:
    """A fitted spine learner with what reconstruction needs (template base, units, tau).

    ``anchors`` (when the training takes carried their trunk line, as every take built here
    does) place the rest-pose template on the target's own rigid trunk line; ``template`` is the
    training base scaled to the median training trunk, used without anchors.
    """

    estimator: Any
    algorithm: str
    params: dict[str, Any]
    layout: OutputLayout
    template: SpineBase
    trunk: float
    tau: float = DEFAULT_TAU
    anchors: SpineAnchors | None = None

    def predict(self, X: FloatArray, frame_time: float) -> SpineRepresentation:
        Y = np.asarray(self.estimator.predict(X), dtype=np.float64)
        return SpineRepresentation.from_output_vectors(
            Y, self.layout.n_segments, frame_time, self.tau
        )


def _twins(ds: Any) -> dict[int, list[int]]:
    """Each original take's index with its mirrored copies' indices.

    A copy (name plus ``~``) belongs to the nearest original before it with the same subject
    and name, so takes that share a name keep their own copies.
    """
    takes = ds.takes
    out: dict[int, list[int]] = {i: [] for i, t in enumerate(takes) if not t.mirrored}
    for i, t in enumerate(takes):
        if not t.mirrored:
            continue
        key = (t.subject, t.name.removesuffix("~"))
        twin = next(
            (j for j in range(i - 1, -1, -1)
             if not takes[j].mirrored and (takes[j].subject, takes[j].name) == key),
            None,
        )  # fmt: skip
        if twin is None:
            raise ValueError(f"mirrored take {t.name!r} has no original before it")
        out[twin].append(i)
    return out


def _cv_folds(
    ds: Any, step: int, frame_time: float, n_splits: int = 3
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Blocked time-series folds grouped by take, with a 1 s gap (:func:`blocked_time_splits`).

    Every take's rows (in time order) are cut into ``n_splits`` contiguous blocks; fold ``k``
    tests block ``k`` of every take and trains on the rest minus ``gap`` rows on each side
    *within that take*, so no test frame has a near copy among the training frames and the gap
    never reaches across a take boundary. Leave-one-out (8.2.5) would pick the adjacent frame.
    A mirrored copy of a take is cut like its original and leaves out the same block (it is the
    same movement, frame by frame); folds test original rows only.
    """
    gap = max(1, round(1.0 / (frame_time * step)))
    folds: list[tuple[list[np.ndarray], list[np.ndarray]]] = [([], []) for _ in range(n_splits)]
    for t, copies in _twins(ds).items():
        take_rows = np.flatnonzero(ds.take_index == t)
        copy_rows = [np.flatnonzero(ds.take_index == c) for c in copies]
        k = min(n_splits, take_rows.size)
        g = min(gap, max(0, take_rows.size // (4 * max(k, 1))))
        if k < 2:
            for train_parts, _ in folds:
                train_parts.extend([take_rows, *copy_rows])
            continue
        for f, (tr, te) in enumerate(ln.blocked_time_splits(take_rows.size, k, gap=g)):
            folds[f][0].extend([take_rows[tr], *(rows[tr] for rows in copy_rows)])
            folds[f][1].append(take_rows[te])
    out = [(np.concatenate(tr), np.concatenate(te)) for tr, te in folds if te]
    if not out:
        raise ValueError("too few training frames for cross-validation")
    return out


def _subject_folds(ds: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """Leave-one-subject-out folds when the training takes hold two or more subjects.

    What the model must do is generalise to people it has not seen; within-take time blocks
    reward fitting one performer's style (on CMU 01/85/02 they picked the mixture of Gaussians,
    which then lost to ridge on the held-out subject). Empty with fewer than two subjects.
    """
    subjects = ds.subjects
    names = [s for s in np.unique(subjects) if s]
    if len(names) < 2 or np.any(subjects == ""):
        return []
    original = ~_mirrored_rows(ds)  # a subject's mirrored copies train, never test
    return [
        (np.flatnonzero(subjects != s), np.flatnonzero((subjects == s) & original)) for s in names
    ]


def _mirrored_rows(ds: Any) -> NDArray[np.bool_]:
    return np.array([ds.takes[i].mirrored for i in ds.take_index], dtype=bool)


def _cv_error(est: Any, ds: Any, folds: list) -> float:
    errs = []
    for tr, te in folds:
        e = clone(est).fit(ds.X[tr], ds.Y[tr])
        sub = ds.subset(te)
        errs.append(ln.spine_position_mse(sub, e.predict(sub.X)))
    return float(np.mean(errs))


def train_spine(
    train_takes: Sequence[SpineTake],
    test_takes: Sequence[SpineTake],
    algorithm: str | None = None,
    params: dict[str, Any] | None = None,
    progress: Callable[[float, str], None] | None = None,
    step: int = 4,
    tables: bool = True,
    trunks: Sequence[float] | None = None,
) -> tuple[SpineModel, dict[str, Any]]:
    """Fit, tune, select and evaluate the spine learners; see the module docstring.

    ``train_takes`` / ``test_takes`` are :func:`spine_take` results with one chain layout;
    training takes may include mirrored copies (``spine_take(..., mirror=True)``) of training
    captures: they join every learner's training rows, while the template, the CV scores and
    ``train_mse`` use the original takes only;
    ``step`` thins the rows (dynamics are computed at full rate first); ``trunks`` are the
    training takes' rigid trunk sizes (:func:`trunk_size`), used to scale the template to a
    target skeleton; ``params`` are hyper-parameters of ``algorithm`` (``set_params`` names).
    Returns the model and ``metrics`` with ``train_mse``, ``test_mse``, ``selected``, ``jitter``,
    ``units``, ``tables`` and the cross-validation record ``cv``.
    """
    say = progress or (lambda f, m: None)
    if not train_takes or not test_takes:
        raise ValueError("train_takes and test_takes must both be non-empty")
    if step < 1:
        raise ValueError(f"step must be >= 1; got {step}")
    # One rest-pose template from the training subjects, placed on each take's trunk line:
    # every take's ratios and rotations share one origin, and a test take is decoded without
    # its own spine (a per-take base would leak its median spine and make "mean" look
    # unbeatable).
    if any(t.mirrored for t in test_takes):
        raise ValueError("test takes must be captures, not mirrored copies")
    tm = SpineTemplate.fit([t for t in train_takes if not t.mirrored] or list(train_takes))
    train_takes = [rebase(t, tm) for t in train_takes]
    test_takes = [rebase(t, tm) for t in test_takes]
    train = make_dataset(train_takes, step=step)
    test = make_dataset(test_takes, step=step)
    _twins(train)  # every mirrored copy needs its original
    original = ~_mirrored_rows(train)
    if train.X.shape[0] < MIN_TRAIN_ROWS:
        raise ValueError(
            f"spine training needs at least {MIN_TRAIN_ROWS} training frames after keeping every "
            f"{step}th; these takes give {train.X.shape[0]}: use longer takes or a smaller step"
        )
    if train.layout != test.layout or train.X.shape[1] != test.X.shape[1]:
        raise ValueError("test takes have another spine chain than the training takes")
    layout = train.layout
    fams = learners_by_key(layout)
    if algorithm is not None and algorithm not in fams:
        raise ValueError(f"unknown algorithm {algorithm!r}; one of {', '.join(sorted(fams))}")
    params = dict(params or {})
    if params and algorithm is None:
        raise ValueError("params need an algorithm to apply to")
    if params:
        unknown = set(params) - set(fams[algorithm].get_params(deep=True))  # type: ignore[index]
        if unknown:
            raise ValueError(f"{algorithm} has no parameters {sorted(unknown)}")
    dt = train_takes[0].rep.frame_time
    folds = _subject_folds(train)
    cv_scheme = f"leave one subject out ({len(folds)} subjects)" if folds else "time blocks"
    folds = folds or _cv_folds(train, step, dt)
    fold_rows = min(tr.size for tr, _ in folds)
    cv: dict[str, Any] = {}
    chosen: dict[str, Any] = {}
    names = list(fams)
    for i, key in enumerate(names):
        say(0.05 + 0.5 * i / len(names), f"cross-validating {key}")
        est = fams[key]
        if key == algorithm and params:
            grid = [params]
        else:
            have = set(est.get_params(deep=True))
            grid = [g for g in GRIDS.get(key, []) if set(g) <= have] or [{}]
            # Neighbour counts a fold cannot hold are left out (short takes), not crashed on.
            grid = [g for g in grid if g.get("n_neighbors", 0) < fold_rows] or grid[:1]
        rows: list[dict[str, Any]] = []
        for g in grid:
            cand = clone(est).set_params(**g)
            rows.append({"params": g, "cv_mse_cm2": _cv_error(cand, train, folds)})
        best = min(rows, key=lambda r: float(r["cv_mse_cm2"]))
        cv[key] = {"best": best["params"], "cv_mse_cm2": best["cv_mse_cm2"], "grid": rows}
        chosen[key] = clone(est).set_params(**best["params"])
    selected = algorithm or min(cv, key=lambda k: cv[k]["cv_mse_cm2"])
    train_mse: dict[str, float] = {}
    test_mse: dict[str, float] = {}
    jit: dict[str, dict[str, float]] = {}
    fitted: dict[str, Any] = {}
    for i, key in enumerate(names):
        say(0.55 + 0.3 * i / len(names), f"fitting {key} on all training frames")
        est = chosen[key].fit(train.X, train.Y)
        fitted[key] = est
        own = train.subset(np.flatnonzero(original))
        train_mse[key] = ln.spine_position_mse(own, est.predict(own.X))
        test_mse[key] = ln.spine_position_mse(test, est.predict(test.X))
        jit[key] = _jitter_on(est, test_takes, layout)
    filt = _filter_effect(fitted[selected], test_takes, layout)
    tabs: dict[str, Any] = {}
    if tables:
        say(0.88, "dissertation tables")
        tabs = ln.dissertation_tables(
            train, test, pca_components=(4, 8, 16), kmeans_clusters=(8, 16),
            local=((25, 3), (75, 9)), final_clusters=(8, 16, 32),
        )  # fmt: skip
    trunk = float(np.median(list(trunks))) if trunks else 0.0
    base = tm.base_for(
        trunk if trunk > 0 else float(np.median([t.trunk_scale for t in train_takes]))
    )
    model = SpineModel(
        fitted[selected], selected, dict(cv[selected]["best"]), layout, base, trunk, train.tau,
        tm.anchors,
    )  # fmt: skip
    metrics = {
        "train_mse": train_mse,
        "test_mse": test_mse,
        "selected": selected,
        "cv_scheme": cv_scheme,
        "jitter": jit,
        "filter": filt,
        "units": (
            "train_mse/test_mse: mean squared control-point position error after decoding, in "
            "cm² if the takes are in metres (C3D), else in squared take units x 10⁴ (pelvis "
            "excluded); jitter: mean squared second difference of the reconstructed control "
            "points per frame (mm²/frame² for metres), none = per-frame learner output, ukf = "
            "after the causal unscented Kalman filter, smoother = zero-phase low-pass"
        ),
        "tables": tabs,
        "cv": cv,
        "frames": {
            "train": int(original.sum()),
            "train_mirrored": int((~original).sum()),
            "test": int(test.X.shape[0]),
            "step": step,
            "jitter_window": JITTER_WINDOW,
        },
    }
    return model, _finite(metrics)


def _finite(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _reps(
    est: Any, take: SpineTake, layout: OutputLayout, n: int | None = None
) -> SpineRepresentation:
    Y = np.asarray(est.predict(take.X[:n]), dtype=np.float64)
    r = SpineRepresentation.from_output_vectors(Y, layout.n_segments, take.rep.frame_time)
    return SpineRepresentation.from_parts(r.lengths, r.rotations, r.frame_time)


def _decode_take(rep: SpineRepresentation, take: SpineTake) -> FloatArray:
    n = rep.n_frames
    return decode(rep, take.base, np.zeros((n, 3)), take.root_rotations[:n])


#: Frames (from the start of each test take, at full rate) over which every learner's jitter is
#: measured; the selected learner's filter effect uses whole takes.
JITTER_WINDOW = 1200


def _jitter_on(est: Any, takes: Sequence[SpineTake], layout: OutputLayout) -> dict[str, float]:
    out: dict[str, list[float]] = {"none": [], "ukf": []}
    for tk in takes:
        if tk.n_frames < 3:
            continue
        rep = _reps(est, tk, layout, JITTER_WINDOW)
        out["none"].append(jitter(_decode_take(rep, tk)))
        out["ukf"].append(jitter(_decode_take(filter_spine(rep), tk)))
    return {k: float(np.mean(v)) if v else float("nan") for k, v in out.items()}


def _err(P: FloatArray, T: FloatArray) -> float:
    return float(np.mean(np.sum((P[:, 1:] - T[:, 1:]) ** 2, -1)) * 1e4)


def _filter_effect(est: Any, takes: Sequence[SpineTake], layout: OutputLayout) -> dict[str, Any]:
    """Full-rate test error and jitter of the selected learner with each temporal filter."""
    acc: dict[str, dict[str, list[float]]] = {f: {"mse": [], "jitter": []} for f in FILTERS}
    truth = []
    for tk in takes:
        if tk.n_frames < 3:
            continue
        rep = _reps(est, tk, layout)
        for f, r in (("none", rep), ("ukf", filter_spine(rep)), ("smoother", smooth_spine(rep))):
            P = _decode_take(r, tk)
            acc[f]["mse"].append(_err(P, tk.points))
            acc[f]["jitter"].append(jitter(P))
        truth.append(jitter(tk.points))
    out: dict[str, Any] = {
        f: {k: float(np.mean(v)) if v else float("nan") for k, v in d.items()}
        for f, d in acc.items()
    }
    out["true_jitter"] = float(np.mean(truth)) if truth else float("nan")
    return out


# ---------------------------------------------------------------------------- reconstruction


def reconstruct(
    model: SpineModel, motion: Motion, filter: str = "ukf"
) -> tuple[SpineData, dict[str, float]]:
    """:func:`reconstruct_with_jitter` with the jitter in world coordinates only."""
    data, jit = reconstruct_with_jitter(model, motion, filter)
    return data, jit["world"]


def reconstruct_with_jitter(
    model: SpineModel, motion: Motion, filter: str = "ukf"
) -> tuple[SpineData, dict[str, dict[str, float]]]:
    """The deformable spine of any take mapping to the 17 joints (8.3 reconstruction).

    Inputs come from the rigid body with its translations scaled to the training units; the
    learner predicts each frame, the temporal ``filter`` (``"ukf"`` causal, ``"smoother"``
    zero-phase, ``"none"``) smooths it, and forward kinematics from the rest-pose template of the
    target (the model's anchors placed on the target's rigid trunk line, or for a model without
    them the training base scaled by the target's trunk size) places the points, hung from the
    target's pelvis. Returns the :class:`SpineData` and the jitter of each filter (in the
    training units, mm²/frame² when those are metres) in two frames: ``"world"``, what the
    viewer shows, where the body's own motion the spine hangs from often dominates, and
    ``"pelvis"``, the spine's own shape (:func:`~.ukf.jitter` with the pelvis frames), where
    the filters act.
    """
    if filter not in FILTERS:
        raise ValueError(f"filter must be one of {', '.join(FILTERS)}; got {filter!r}")
    rigid = to_standard(motion)
    if rigid.n_frames < 3:
        raise ValueError("the take needs at least 3 frames")
    # Target units -> training units (1 when the model kept no trunk size).
    scale = model.trunk / trunk_size(rigid) if model.trunk > 0 else 1.0
    scaled = Motion(rigid.skeleton, rigid.frame_time, rigid.rotations, rigid.translations * scale)
    X, _, _ = rigid_features(scaled, model.tau)
    raw = model.predict(X, rigid.frame_time)
    raw = SpineRepresentation.from_parts(raw.lengths, raw.rotations, raw.frame_time)
    reps = {"none": raw, "ukf": filter_spine(raw), "smoother": smooth_spine(raw)}
    pos, wrot = _world(rigid)
    Q = spine_frame(rigid, wrot[:, 0])  # the rig's pelvis axes, as in training
    if model.anchors is not None:  # the template placed on this body's own trunk line
        base = model.anchors.base_for(trunk_line(rigid, pos), Q, trunk_size(rigid))
    else:
        t = model.template
        base = SpineBase(t.parents, t.rest_lengths / scale, t.rest_rotations, t.names)
    points = {f: decode(r, base, pos[:, 0], Q) * scale for f, r in reps.items()}
    jit = {
        "world": {f: jitter(P) for f, P in points.items()},
        "pelvis": {f: jitter(P, Q) for f, P in points.items()},
    }
    chosen = reps[filter]
    data = SpineData(base, chosen.lengths, chosen.rotations, pos[:, 0].copy(), Q, rigid)
    return data, jit


def spine_to_bytes(data: SpineData) -> bytes:
    """The ``.npz`` bytes of a take's spine data (no pickle)."""
    buf = io.BytesIO()
    np.savez(buf, **data.to_arrays())  # type: ignore[arg-type]
    return buf.getvalue()


def spine_from_bytes(payload: bytes) -> SpineData:
    with np.load(io.BytesIO(payload), allow_pickle=False) as z:
        return SpineData.from_arrays({k: z[k] for k in z.files})


def arrays_to_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


def arrays_from_bytes(payload: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(payload), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


# ---------------------------------------------------------------------------- model artifacts

_ALLOWED_MODULES = ("sklearn.", "motionlab.spine.")


class _Encoder:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}

    def array(self, a: np.ndarray) -> dict[str, Any]:
        if a.dtype == object:
            raise ValueError("object arrays cannot be stored")
        key = f"a{len(self.arrays)}"
        self.arrays[key] = a
        return {"__array__": key}

    def value(self, v: Any, private: bool = False) -> Any:
        if v is None or isinstance(v, bool | str):
            return v
        if isinstance(v, int | float):
            return {"__float__": repr(v)} if isinstance(v, float) and not math.isfinite(v) else v
        if isinstance(v, np.generic):
            return self.value(v.item())
        if isinstance(v, np.ndarray):
            return self.array(v)
        if isinstance(v, tuple):
            return {"__tuple__": [self.value(x) for x in v]}
        if isinstance(v, list):
            return [self.value(x) for x in v]
        if isinstance(v, dict) and all(isinstance(k, str) for k in v):
            return {"__dict__": {k: self.value(x) for k, x in v.items()}}
        if isinstance(v, OutputLayout):
            return {"__layout__": [v.n_segments, v.dynamics]}
        if isinstance(v, BaseEstimator):
            return self.estimator(v)
        raise ValueError(f"cannot store a {type(v).__name__}")

    def estimator(self, est: BaseEstimator) -> dict[str, Any]:
        cls = type(est)
        path = f"{cls.__module__}.{cls.__qualname__}"
        if not path.startswith(_ALLOWED_MODULES):
            raise ValueError(f"estimator class {path} is not allowed in an artifact")
        from sklearn.neighbors import NearestNeighbors

        if isinstance(est, NearestNeighbors) and hasattr(est, "_fit_X"):
            # The tree is a compiled object: store the data and rebuild it on load.
            return {
                "__estimator__": path,
                "params": self.value(est.get_params(deep=False)),
                "refit": self.array(np.asarray(est._fit_X)),
            }
        state: dict[str, Any] = {}
        for k, v in vars(est).items():
            try:
                state[k] = self.value(v)
            except ValueError:
                if k.startswith("_"):
                    continue  # optimiser state and random generators; prediction needs neither
                raise
        return {"__estimator__": path, "state": state}


def _resolve(path: str) -> type:
    if not path.startswith(_ALLOWED_MODULES):
        raise ValueError(f"estimator class {path} is not allowed in an artifact")
    mod, _, name = path.rpartition(".")
    cls = getattr(importlib.import_module(mod), name)
    if not (isinstance(cls, type) and issubclass(cls, BaseEstimator)):
        raise ValueError(f"{path} is not an estimator")
    return cls


def _decode_value(v: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(v, list):
        return [_decode_value(x, arrays) for x in v]
    if not isinstance(v, dict):
        return v
    if "__array__" in v:
        return np.asarray(arrays[v["__array__"]])
    if "__float__" in v:
        return float(v["__float__"])
    if "__tuple__" in v:
        return tuple(_decode_value(x, arrays) for x in v["__tuple__"])
    if "__dict__" in v:
        return {k: _decode_value(x, arrays) for k, x in v["__dict__"].items()}
    if "__layout__" in v:
        return OutputLayout(int(v["__layout__"][0]), bool(v["__layout__"][1]))
    if "__estimator__" in v:
        cls = _resolve(v["__estimator__"])
        if "refit" in v:
            est = cls(**_decode_value(v["params"], arrays))
            return est.fit(np.asarray(arrays[v["refit"]["__array__"]]))
        obj: Any = object.__new__(cls)
        obj.__dict__.update({k: _decode_value(x, arrays) for k, x in v["state"].items()})
        return obj
    raise ValueError(f"unknown artifact entry {sorted(v)}")


#: Version 2: rigid inputs in body axes and the spine hung from the rig-independent pelvis
#: frame (:func:`~.representation.rigid_features`, :func:`~.representation.spine_frame`).
#: Version 3 adds the template's anchors on the rigid trunk line (:class:`SpineAnchors`); a
#: version-2 model still loads and reconstructs with its scaled template.
MODEL_FORMAT = "motionlab.spine/3"
_READABLE_FORMATS = ("motionlab.spine/2", MODEL_FORMAT)


def save_model(model: SpineModel) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A JSON spec and named arrays for an ``.npz``: everything :func:`load_model` needs."""
    enc = _Encoder()
    t = model.template
    spec = {
        "format": MODEL_FORMAT,
        "algorithm": model.algorithm,
        "params": _finite(model.params),
        "layout": [model.layout.n_segments, model.layout.dynamics],
        "tau": model.tau,
        "trunk": model.trunk,
        "template": {
            "names": list(t.names),
            "parents": [int(p) for p in t.parents],
            "rest_lengths": np.asarray(t.rest_lengths).tolist(),
            "rest_rotations": np.asarray(t.rest_rotations).tolist(),
        },
        "anchors": None
        if model.anchors is None
        else {
            "coords": np.asarray(model.anchors.coords).tolist(),
        },
        "estimator": enc.estimator(model.estimator),
    }
    json.dumps(spec, allow_nan=False)
    return spec, enc.arrays


def load_model(spec: dict[str, Any], arrays: dict[str, np.ndarray]) -> SpineModel:
    if isinstance(spec, dict) and spec.get("format") == "motionlab.spine/1":
        raise ValueError(
            "this spine model predates rig-independent inputs (format motionlab.spine/1) and "
            "would misread other rigs; train it again"
        )
    if not isinstance(spec, dict) or spec.get("format") not in _READABLE_FORMATS:
        raise ValueError("not a spine model artifact")
    t = spec["template"]
    template = SpineBase(
        np.asarray(t["parents"], dtype=np.int64), np.asarray(t["rest_lengths"]),
        np.asarray(t["rest_rotations"]), tuple(t["names"]),
    )  # fmt: skip
    a = spec.get("anchors")
    anchors = None
    if a is not None:
        anchors = SpineAnchors(template.parents, np.asarray(a["coords"]), template.names)
    est = _decode_value(spec["estimator"], arrays)
    n, dyn = spec["layout"]
    return SpineModel(
        est, str(spec["algorithm"]), dict(spec.get("params") or {}),
        OutputLayout(int(n), bool(dyn)), template, float(spec["trunk"]), float(spec["tau"]),
        anchors,
    )  # fmt: skip
