"""Skeletons, motions and forward kinematics along kinematic chains (dissertation 5.2, 8.1.2).

Quaternions follow :mod:`motionlab.rotations`: ``(..., 4)`` arrays in w, x, y, z order.

A :class:`Skeleton` is a joint hierarchy in topological order (every parent precedes its
children), with the rest offsets and BVH channel names as read from the file. A :class:`Motion`
is a skeleton plus per-frame *local* rotations ``(T, J, 4)`` and local translations
``(T, J, 3)``. Forward kinematics composes them down each chain (5.2)::

    world_rot[j] = world_rot[parent] ∘ local_rot[j]
    world_pos[j] = world_pos[parent] + rotate(world_rot[parent], translation[j])

and a root takes its translation as its world position.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import rotations as rot

__all__ = [
    "Motion",
    "Skeleton",
    "forward_kinematics",
    "global_to_local",
    "infer_length_unit",
    "local_to_global",
    "motion_world_positions",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def _check_parents(parents: ArrayLike, name: str = "parents") -> IntArray:
    p = np.asarray(parents)
    if p.ndim != 1:
        raise ValueError(f"{name} must have shape (J,); got {p.shape}")
    if p.size and not np.issubdtype(p.dtype, np.integer):
        raise ValueError(f"{name} must be integers; got dtype {p.dtype}")
    p = p.astype(np.int64)
    idx = np.arange(p.shape[0])
    bad = (p != -1) & ((p < 0) | (p >= idx))
    if np.any(bad):
        j = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name} must be -1 (root) or an earlier joint index (topological order); "
            f"joint {j} has parent {int(p[j])}"
        )
    return p


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy as in a BVH HIERARCHY section (5.1.3, 5.2).

    Arrays are copied and made read-only so a skeleton can be shared between motions safely.
    """

    names: tuple[str, ...]
    parents: IntArray
    offsets: FloatArray
    channels: tuple[tuple[str, ...], ...]
    end_sites: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    end_site_parents: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.names)
        J = len(names)
        if len(set(names)) != J:
            dupes = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"joint names must be unique; repeated: {dupes}")
        parents = _check_parents(self.parents)
        if parents.shape != (J,):
            raise ValueError(f"parents must have shape ({J},) to match names; got {parents.shape}")
        offsets = np.asarray(self.offsets, dtype=np.float64)
        if offsets.shape != (J, 3):
            raise ValueError(f"offsets must have shape ({J}, 3); got {offsets.shape}")
        if not np.all(np.isfinite(offsets)):
            raise ValueError("offsets must be finite")
        channels = tuple(tuple(str(c) for c in ch) for ch in self.channels)
        if len(channels) != J:
            raise ValueError(f"channels must have one entry per joint ({J}); got {len(channels)}")
        known = set(POSITION_CHANNELS) | set(ROTATION_CHANNELS)
        for j, ch in enumerate(channels):
            unknown = [c for c in ch if c not in known]
            if unknown or len(set(ch)) != len(ch):
                raise ValueError(f"joint {names[j]!r} has invalid channels {ch}")
        end_sites = np.asarray(self.end_sites, dtype=np.float64).reshape(-1, 3)
        esp = np.asarray(self.end_site_parents)
        if esp.size == 0:
            esp = np.zeros(0, dtype=np.int64)
        if esp.ndim != 1 or esp.shape[0] != end_sites.shape[0]:
            raise ValueError(
                f"end_site_parents must have shape ({end_sites.shape[0]},); got {esp.shape}"
            )
        esp = esp.astype(np.int64)
        if np.any((esp < 0) | (esp >= J)):
            raise ValueError("end_site_parents must be valid joint indices")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "parents", _readonly(parents))
        object.__setattr__(self, "offsets", _readonly(offsets))
        object.__setattr__(self, "channels", channels)
        object.__setattr__(self, "end_sites", _readonly(end_sites))
        object.__setattr__(self, "end_site_parents", _readonly(esp))

    @property
    def n_joints(self) -> int:
        return len(self.names)

    @property
    def roots(self) -> tuple[int, ...]:
        """Indices of the joints without a parent."""
        return tuple(int(j) for j in np.flatnonzero(self.parents == -1))

    def children(self, j: int) -> tuple[int, ...]:
        """Indices of the direct children of joint ``j``."""
        if not 0 <= j < self.n_joints:
            raise ValueError(f"joint index {j} out of range 0..{self.n_joints - 1}")
        return tuple(int(c) for c in np.flatnonzero(self.parents == j))

    def index(self, name: str) -> int:
        """Index of the joint called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"no joint named {name!r} in this skeleton") from None

    def has_position_channels(self, j: int) -> bool:
        return any(c in POSITION_CHANNELS for c in self.channels[j])


@dataclass(eq=False)
class Motion:
    """A take: a skeleton and its per-frame local rotations and translations (5.2).

    ``translations[:, j]`` is joint ``j``'s origin in its parent's frame: the position channel
    values for joints that have them (they *replace* the offset, the usual BVH reading), else
    the rest offset repeated, so forward kinematics needs nothing else.
    """

    skeleton: Skeleton
    frame_time: float
    rotations: FloatArray
    translations: FloatArray

    def __post_init__(self) -> None:
        if not isinstance(self.skeleton, Skeleton):
            raise ValueError(f"skeleton must be a Skeleton; got {type(self.skeleton).__name__}")
        ft = float(self.frame_time)
        if not (np.isfinite(ft) and ft > 0):
            raise ValueError(f"frame_time must be a positive number of seconds; got {ft}")
        J = self.skeleton.n_joints
        r = np.asarray(self.rotations, dtype=np.float64)
        if r.ndim != 3 or r.shape[1:] != (J, 4):
            raise ValueError(f"rotations must have shape (T, {J}, 4); got {r.shape}")
        t = np.asarray(self.translations, dtype=np.float64)
        if t.shape != (r.shape[0], J, 3):
            raise ValueError(f"translations must have shape ({r.shape[0]}, {J}, 3); got {t.shape}")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(t))):
            raise ValueError("rotations and translations must be finite")
        norms = np.sqrt(np.einsum("tjk,tjk->tj", r, r))
        if r.size and np.max(np.abs(norms - 1.0)) > 1e-6:
            raise ValueError(
                f"rotations must be unit quaternions; largest |norm - 1| is "
                f"{np.max(np.abs(norms - 1.0)):.3g}"
            )
        self.frame_time = ft
        self.rotations = r
        self.translations = t

    @property
    def n_frames(self) -> int:
        return int(self.rotations.shape[0])

    @property
    def n_joints(self) -> int:
        return self.skeleton.n_joints

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        """Seconds covered by the frames, ``n_frames * frame_time``."""
        return self.n_frames * self.frame_time


# --------------------------------------------------------------------------- kinematic chains


def _check_fk_inputs(
    parents: ArrayLike, rotations: ArrayLike, translations: ArrayLike
) -> tuple[IntArray, FloatArray, FloatArray]:
    p = _check_parents(parents)
    r = np.asarray(rotations, dtype=np.float64)
    t = np.asarray(translations, dtype=np.float64)
    J = p.shape[0]
    if r.ndim < 2 or r.shape[-2:] != (J, 4):
        raise ValueError(f"rotations must have shape (..., {J}, 4); got {r.shape}")
    if t.ndim < 2 or t.shape[-2:] != (J, 3):
        raise ValueError(f"translations must have shape (..., {J}, 3); got {t.shape}")
    return p, r, t


# Frames per block in forward kinematics: large enough to amortise Python overhead, small
# enough that a block's working set (J x 7 rows) stays in cache. Measured best at 2k-8k.
_FK_BLOCK = 4096


def _qmul_into(a: FloatArray, b: FloatArray, out: FloatArray, tmp: FloatArray) -> None:
    """``out = a ∘ b`` for component-major (4, n) rows, without temporaries."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    o0, o1, o2, o3 = out
    mul, add, sub = np.multiply, np.add, np.subtract
    mul(aw, bw, o0), mul(ax, bx, tmp), sub(o0, tmp, o0), mul(ay, by, tmp), sub(o0, tmp, o0)
    mul(az, bz, tmp), sub(o0, tmp, o0)
    mul(aw, bx, o1), mul(ax, bw, tmp), add(o1, tmp, o1), mul(ay, bz, tmp), add(o1, tmp, o1)
    mul(az, by, tmp), sub(o1, tmp, o1)
    mul(aw, by, o2), mul(ax, bz, tmp), sub(o2, tmp, o2), mul(ay, bw, tmp), add(o2, tmp, o2)
    mul(az, bx, tmp), add(o2, tmp, o2)
    mul(aw, bz, o3), mul(ax, by, tmp), add(o3, tmp, o3), mul(ay, bx, tmp), sub(o3, tmp, o3)
    mul(az, bw, tmp), add(o3, tmp, o3)


def _rotate_add_into(
    q: FloatArray, v: FloatArray, base: FloatArray, out: FloatArray, t: FloatArray, tmp: FloatArray
) -> None:
    """``out = base + rotate(q, v)`` on component-major rows, as in :func:`rotations.rotate`."""
    aw, ax, ay, az = q
    vx, vy, vz = v
    tx, ty, tz = t
    mul, add, sub = np.multiply, np.add, np.subtract
    mul(ay, vz, tx), mul(az, vy, tmp), sub(tx, tmp, tx)
    mul(az, vx, ty), mul(ax, vz, tmp), sub(ty, tmp, ty)
    mul(ax, vy, tz), mul(ay, vx, tmp), sub(tz, tmp, tz)
    t *= 2.0
    for k, (vk, tk, c1, t1, c2, t2) in enumerate(
        ((vx, tx, ay, tz, az, ty), (vy, ty, az, tx, ax, tz), (vz, tz, ax, ty, ay, tx))
    ):
        ok = out[k]
        add(base[k], vk, ok), mul(aw, tk, tmp), add(ok, tmp, ok)
        mul(c1, t1, tmp), add(ok, tmp, ok), mul(c2, t2, tmp), sub(ok, tmp, ok)


def forward_kinematics(
    parents: ArrayLike, rotations: ArrayLike, translations: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """World positions and rotations of every joint along the kinematic chains (5.2).

    ``parents`` (J,) in topological order, ``rotations`` (..., J, 4) local unit quaternions,
    ``translations`` (..., J, 3) local (leading axes broadcast, typically one frame axis T).
    Returns ``(world_positions (..., J, 3), world_rotations (..., J, 4))`` with
    ``world_rot[j] = world_rot[p] ∘ local_rot[j]`` and
    ``world_pos[j] = world_pos[p] + rotate(world_rot[p], translation[j])``; roots take their
    translation as world position and their local rotation as world rotation.

    A joint needs its parent's world transform, so joints are looped in topological order while
    each step works on a block of frames at once. Blocks are transposed to component-major
    rows (contiguous, cache-resident) and the arithmetic is done in place, which is several
    times faster than strided (T, J, C) slices on long takes.
    """
    p, r, t = _check_fk_inputs(parents, rotations, translations)
    lead = np.broadcast_shapes(r.shape[:-2], t.shape[:-2])
    J = p.shape[0]
    r = np.broadcast_to(r, (*lead, J, 4)).reshape(-1, J, 4)
    t = np.broadcast_to(t, (*lead, J, 3)).reshape(-1, J, 3)
    N = r.shape[0]
    world_rot = np.empty((N, J, 4))
    world_pos = np.empty((N, J, 3))
    for s in range(0, N, _FK_BLOCK):
        e = min(N, s + _FK_BLOCK)
        R = np.ascontiguousarray(r[s:e].transpose(1, 2, 0))  # (J, 4, n)
        Tr = np.ascontiguousarray(t[s:e].transpose(1, 2, 0))  # (J, 3, n)
        WR = np.empty_like(R)
        WP = np.empty_like(Tr)
        tmp = np.empty(e - s)
        scratch = np.empty((3, e - s))
        for j in range(J):
            pj = p[j]
            if pj < 0:
                WR[j] = R[j]
                WP[j] = Tr[j]
            else:
                _qmul_into(WR[pj], R[j], WR[j], tmp)
                _rotate_add_into(WR[pj], Tr[j], WP[pj], WP[j], scratch, tmp)
        world_rot[s:e] = WR.transpose(2, 0, 1)
        world_pos[s:e] = WP.transpose(2, 0, 1)
    return world_pos.reshape(*lead, J, 3), world_rot.reshape(*lead, J, 4)


def motion_world_positions(motion: Motion, include_end_sites: bool = False) -> FloatArray:
    """World joint positions (T, J, 3) of a motion, plus its End Sites (T, J + E, 3) if asked.

    End Sites are the chain terminations of 5.2 (``headend``, ``lefthandend``...): they have no
    rotation, only an offset from their joint.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    sk = motion.skeleton
    pos, wrot = forward_kinematics(sk.parents, motion.rotations, motion.translations)
    if not include_end_sites or sk.end_sites.shape[0] == 0:
        return pos
    ep = sk.end_site_parents
    ends = pos[:, ep] + rot.rotate(wrot[:, ep], sk.end_sites)
    return np.concatenate([pos, ends], axis=1)


def local_to_global(parents: ArrayLike, local_rotations: ArrayLike) -> FloatArray:
    """World rotations ``G[j] = G[parent] ∘ L[j]`` from local ones (..., J, 4) (5.2)."""
    p = _check_parents(parents)
    L = np.asarray(local_rotations, dtype=np.float64)
    if L.ndim < 2 or L.shape[-2:] != (p.shape[0], 4):
        raise ValueError(f"local_rotations must have shape (..., {p.shape[0]}, 4); got {L.shape}")
    G = np.empty_like(L)
    for j, pj in enumerate(p):
        G[..., j, :] = L[..., j, :] if pj < 0 else rot.multiply(G[..., pj, :], L[..., j, :])
    return G


def global_to_local(parents: ArrayLike, global_rotations: ArrayLike) -> FloatArray:
    """Local rotations ``L[j] = G[parent]* ∘ G[j]`` from world ones (..., J, 4) (5.2).

    This is how the dissertation derives chain-local rotations from the skeletal model's
    global ones; it removes the redundancy between parent and child before learning.
    """
    p = _check_parents(parents)
    G = np.asarray(global_rotations, dtype=np.float64)
    if G.ndim < 2 or G.shape[-2:] != (p.shape[0], 4):
        raise ValueError(f"global_rotations must have shape (..., {p.shape[0]}, 4); got {G.shape}")
    L = G.copy()
    has_parent = p >= 0
    if np.any(has_parent):
        L[..., has_parent, :] = rot.multiply(
            rot.conjugate(G[..., p[has_parent], :]), G[..., has_parent, :]
        )
    return L


# ------------------------------------------------------------- the 17-joint standard skeleton

#: The 17 core joints of the standard VICON skeleton (5.2, Figure 5.4; m = 17 in 8.1.2), in
#: topological order. 5.2 prints the arm chains as clavicle, radius, hand; the humerus is
#: included because the arm metric of 7.4 uses clavicle, humerus, radius and hand, and only with
#: it do the joints number 17.
STANDARD_JOINTS: tuple[str, ...] = (
    "PELVIS",
    "THORAX",
    "HEAD",
    "LEFT_CLAVICLE",
    "LEFT_HUMERUS",
    "LEFT_RADIUS",
    "LEFT_HAND",
    "RIGHT_CLAVICLE",
    "RIGHT_HUMERUS",
    "RIGHT_RADIUS",
    "RIGHT_HAND",
    "LEFT_FEMUR",
    "LEFT_TIBIA",
    "LEFT_FOOT",
    "RIGHT_FEMUR",
    "RIGHT_TIBIA",
    "RIGHT_FOOT",
)
#: Parent index of each standard joint (-1 for the PELVIS root).
STANDARD_PARENTS: tuple[int, ...] = (-1, 0, 1, 1, 3, 4, 5, 1, 7, 8, 9, 0, 11, 12, 0, 14, 15)
#: Chain terminations (lower-case in 5.2): they have no rotation, only a position.
STANDARD_ENDS: tuple[str, ...] = (
    "headend",
    "lefthandend",
    "righthandend",
    "leftfootend",
    "rightfootend",
)
STANDARD_END_PARENTS: tuple[int, ...] = (2, 6, 10, 13, 16)
#: The five kinematic chains of 5.2, each read from the root to its termination.
STANDARD_CHAINS: tuple[tuple[str, ...], ...] = (
    ("PELVIS", "THORAX", "HEAD", "headend"),
    (
        "PELVIS",
        "THORAX",
        "LEFT_CLAVICLE",
        "LEFT_HUMERUS",
        "LEFT_RADIUS",
        "LEFT_HAND",
        "lefthandend",
    ),
    (
        "PELVIS",
        "THORAX",
        "RIGHT_CLAVICLE",
        "RIGHT_HUMERUS",
        "RIGHT_RADIUS",
        "RIGHT_HAND",
        "righthandend",
    ),
    ("PELVIS", "LEFT_FEMUR", "LEFT_TIBIA", "LEFT_FOOT", "leftfootend"),
    ("PELVIS", "RIGHT_FEMUR", "RIGHT_TIBIA", "RIGHT_FOOT", "rightfootend"),
)


@dataclass(frozen=True)
class RigMapping:
    """Which joint of a source rig plays each standard joint (and chain termination).

    ``joints`` maps every name of :data:`STANDARD_JOINTS` to a source joint name. ``ends`` maps
    each name of :data:`STANDARD_ENDS` to a source joint whose rest position marks the
    termination, or to ``"<joint>#end"`` for the (first) End Site hanging from that joint.
    """

    name: str
    joints: dict[str, str]
    ends: dict[str, str]

    def __post_init__(self) -> None:
        missing = [j for j in STANDARD_JOINTS if j not in self.joints]
        if missing:
            raise ValueError(f"mapping {self.name!r} lacks standard joints {missing}")
        missing_ends = [e for e in STANDARD_ENDS if e not in self.ends]
        if missing_ends:
            raise ValueError(f"mapping {self.name!r} lacks chain ends {missing_ends}")


def _sided(template: dict[str, str], left: str, right: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for std, src in template.items():
        if std.startswith("SIDE_"):
            out["LEFT_" + std[5:]] = src.format(s=left)
            out["RIGHT_" + std[5:]] = src.format(s=right)
        else:
            out[std] = src
    return out


#: Bandai Namco Research motion dataset rig (joint_Root, Hips, Spine, Chest, ..., Toes_R).
BANDAI_NAMCO = RigMapping(
    name="bandai-namco",
    joints=_sided(
        {
            "PELVIS": "Hips",
            "THORAX": "Chest",
            "HEAD": "Head",
            "SIDE_CLAVICLE": "Shoulder_{s}",
            "SIDE_HUMERUS": "UpperArm_{s}",
            "SIDE_RADIUS": "LowerArm_{s}",
            "SIDE_HAND": "Hand_{s}",
            "SIDE_FEMUR": "UpperLeg_{s}",
            "SIDE_TIBIA": "LowerLeg_{s}",
            "SIDE_FOOT": "Foot_{s}",
        },
        "L",
        "R",
    ),
    ends={
        "headend": "Head#end",
        "lefthandend": "Hand_L#end",
        "righthandend": "Hand_R#end",
        "leftfootend": "Toes_L",
        "rightfootend": "Toes_R",
    },
)

#: CMU motion capture database, native skeleton as converted by cgspeed (Hips, LHipJoint, ...).
CMU = RigMapping(
    name="cmu",
    joints=_sided(
        {
            "PELVIS": "Hips",
            "THORAX": "Spine1",
            "HEAD": "Head",
            "SIDE_CLAVICLE": "{s}Shoulder",
            "SIDE_HUMERUS": "{s}Arm",
            "SIDE_RADIUS": "{s}ForeArm",
            "SIDE_HAND": "{s}Hand",
            "SIDE_FEMUR": "{s}UpLeg",
            "SIDE_TIBIA": "{s}Leg",
            "SIDE_FOOT": "{s}Foot",
        },
        "Left",
        "Right",
    ),
    ends={
        "headend": "Head#end",
        "lefthandend": "LeftFingerBase",
        "righthandend": "RightFingerBase",
        "leftfootend": "LeftToeBase",
        "rightfootend": "RightToeBase",
    },
)

#: Reallusion Character Creator rig (CC_Base_Hip, CC_Base_Pelvis, CC_Base_Waist, ...).
CHARACTER_CREATOR = RigMapping(
    name="character-creator",
    joints=_sided(
        {
            "PELVIS": "CC_Base_Pelvis",
            "THORAX": "CC_Base_Spine02",
            "HEAD": "CC_Base_Head",
            "SIDE_CLAVICLE": "CC_Base_{s}_Clavicle",
            "SIDE_HUMERUS": "CC_Base_{s}_Upperarm",
            "SIDE_RADIUS": "CC_Base_{s}_Forearm",
            "SIDE_HAND": "CC_Base_{s}_Hand",
            "SIDE_FEMUR": "CC_Base_{s}_Thigh",
            "SIDE_TIBIA": "CC_Base_{s}_Calf",
            "SIDE_FOOT": "CC_Base_{s}_Foot",
        },
        "L",
        "R",
    ),
    ends={
        "headend": "CC_Base_FacialBone",
        "lefthandend": "CC_Base_L_Mid1",
        "righthandend": "CC_Base_R_Mid1",
        "leftfootend": "CC_Base_L_ToeBase",
        "rightfootend": "CC_Base_R_ToeBase",
    },
)

#: Known rigs by the name :func:`detect_rig` returns.
RIG_MAPPINGS: dict[str, RigMapping] = {m.name: m for m in (BANDAI_NAMCO, CMU, CHARACTER_CREATOR)}


def standard_skeleton(
    offsets: ArrayLike | None = None, end_offsets: ArrayLike | None = None
) -> Skeleton:
    """The 17-joint standard skeleton (5.2) with the given rest offsets (zeros if omitted)."""
    off = np.zeros((17, 3)) if offsets is None else np.asarray(offsets, dtype=np.float64)
    ends = np.zeros((5, 3)) if end_offsets is None else np.asarray(end_offsets, dtype=np.float64)
    rot_ch = ("Zrotation", "Xrotation", "Yrotation")
    return Skeleton(
        names=STANDARD_JOINTS,
        parents=np.array(STANDARD_PARENTS, dtype=np.int64),
        offsets=off,
        channels=((*POSITION_CHANNELS, *rot_ch),) + (rot_ch,) * 16,
        end_sites=ends,
        end_site_parents=np.array(STANDARD_END_PARENTS, dtype=np.int64),
    )


def detect_rig(skeleton: Skeleton) -> str | None:
    """Name of the known rig whose joints all appear in ``skeleton``, else ``None``."""
    names = set(skeleton.names)
    for key, mapping in RIG_MAPPINGS.items():
        needed = set(mapping.joints.values()) | {e.split("#")[0] for e in mapping.ends.values()}
        if needed <= names:
            return key
    if set(STANDARD_JOINTS) <= names:
        return "standard"
    return None


def rest_positions(skeleton: Skeleton, include_end_sites: bool = False) -> FloatArray:
    """World joint positions (J[+E], 3) of the rest pose: identity rotations, rest offsets."""
    J = skeleton.n_joints
    pos, _ = forward_kinematics(skeleton.parents, rot.identity(J), skeleton.offsets)
    if include_end_sites and skeleton.end_sites.shape[0]:
        pos = np.concatenate([pos, pos[skeleton.end_site_parents] + skeleton.end_sites])
    return pos


def reduce_to_standard(motion: Motion, mapping: RigMapping | str | None = None) -> Motion:
    """The rigid 17-joint standard motion (5.2) of a take recorded on a richer rig.

    Each standard joint takes the *world* rotation of its mapped source joint; those are turned
    into local rotations of the standard hierarchy (``L[j] = G[parent]* ∘ G[j]``). Offsets are
    differences of the mapped joints' rest-pose world positions, and the PELVIS translation is
    the mapped joint's world position per frame. Joints the standard skeleton skips (extra spine
    and neck segments, twist bones, fingers) are thereby folded into their standard parent, so
    positions of joints below a skipped, bending segment are approximate; that rigidity is
    exactly what the deformable spine of chapter 8 later restores.

    ``mapping`` is a :class:`RigMapping`, a key of :data:`RIG_MAPPINGS`, or ``None`` to
    :func:`detect_rig`.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    sk = motion.skeleton
    if mapping is None or isinstance(mapping, str):
        key = detect_rig(sk) if mapping is None else mapping
        if key == "standard":
            return motion
        if key not in RIG_MAPPINGS:
            raise ValueError(f"unknown rig {key!r}; known: {sorted(RIG_MAPPINGS)}")
        mapping = RIG_MAPPINGS[key]
    src = np.array([sk.index(mapping.joints[n]) for n in STANDARD_JOINTS])
    rest = rest_positions(sk)
    parents = np.array(STANDARD_PARENTS)
    std_rest = rest[src]
    offsets = std_rest - np.where(parents[:, None] >= 0, std_rest[np.maximum(parents, 0)], 0.0)
    end_offsets = np.empty((5, 3))
    for k, (end, parent) in enumerate(zip(STANDARD_ENDS, STANDARD_END_PARENTS, strict=True)):
        spec = mapping.ends[end]
        joint, _, site = spec.partition("#")
        if site:
            j = sk.index(joint)
            sites = np.flatnonzero(sk.end_site_parents == j)
            if sites.size == 0:
                raise ValueError(f"joint {joint!r} has no End Site for {end!r}")
            point = rest[j] + sk.end_sites[sites[0]]
        else:
            point = rest[sk.index(joint)]
        end_offsets[k] = point - std_rest[parent]
    world_pos, world_rot = forward_kinematics(sk.parents, motion.rotations, motion.translations)
    local = global_to_local(parents, world_rot[:, src])
    translations = np.broadcast_to(offsets, (motion.n_frames, 17, 3)).copy()
    translations[:, 0] = world_pos[:, src[0]]
    return Motion(
        skeleton=standard_skeleton(offsets, end_offsets),
        frame_time=motion.frame_time,
        rotations=rot.normalize(local),
        translations=translations,
    )


# ------------------------------------------------------------------- root normalisation (8.1.2)


@dataclass(frozen=True, eq=False)
class RootTransform:
    """What :func:`normalize_root` removed: per-frame centre position and heading.

    ``translation`` (T, 3) is the world position of the centre joint; ``yaw`` (T,) is the
    heading in radians about the vertical Y axis (0 when the body faces +Z).
    """

    translation: FloatArray
    yaw: FloatArray

    @property
    def rotation(self) -> FloatArray:
        """The heading as quaternions (T, 4) about +Y."""
        return rot.from_axis_angle(np.array([0.0, 1.0, 0.0]), self.yaw)


def _joint_index(skeleton: Skeleton | None, j: int | str, n_joints: int) -> int:
    if isinstance(j, str):
        if skeleton is None:
            raise ValueError(f"joint name {j!r} needs a Motion (with names), not bare positions")
        return skeleton.index(j)
    if not -n_joints <= int(j) < n_joints:
        raise ValueError(f"joint index {j} out of range for {n_joints} joints")
    return int(j) % n_joints


def _heading(positions: FloatArray, left: int, right: int) -> FloatArray:
    # Facing = (left - right) x up, projected on the ground: a body with its left side towards +X
    # faces +Z (right-handed, Y up), which gives yaw 0.
    across = positions[:, left] - positions[:, right]
    return np.arctan2(-across[:, 2], across[:, 0])


def _yaw_quat(yaw: FloatArray) -> FloatArray:
    return rot.from_axis_angle(np.array([0.0, 1.0, 0.0]), yaw)


def normalize_root(
    data: Motion | ArrayLike,
    across: tuple[int | str, int | str] = ("LEFT_FEMUR", "RIGHT_FEMUR"),
    center: int | str | None = None,
) -> tuple[Motion | FloatArray, RootTransform]:
    """Move each frame to the centre and turn it to face +Z, as the spine learner needs (8.1.2).

    The dissertation translates every skeleton to a centre coordinate system and rotates it about
    the vertical axis (its z; Y here, the BVH up axis) "so that each body was facing in the same
    direction", storing what it removed to put the body back after learning.

    ``data`` is a :class:`Motion` or world positions (T, J, 3). The heading comes from the
    ``across`` pair of joints (left, right; hips by default): the body faces
    ``(left - right) x Y``. This works on any rig, whatever its rest-pose axes. ``center``
    (default: the first root) is the joint moved to the origin. Returns the normalised data of
    the same kind and the :class:`RootTransform`; :func:`denormalize_root` inverts it exactly.
    For a motion, only the root joints change (their rotation is pre-multiplied by the inverse
    heading), so all local rotations below the root are untouched.
    """
    if isinstance(data, Motion):
        sk = data.skeleton
        pos, _ = forward_kinematics(sk.parents, data.rotations, data.translations)
    else:
        sk = None
        pos = np.asarray(data, dtype=np.float64)
        if pos.ndim != 3 or pos.shape[-1] != 3:
            raise ValueError(f"positions must have shape (T, J, 3); got {pos.shape}")
    J = pos.shape[1]
    left, right = (_joint_index(sk, a, J) for a in across)
    c = (sk.roots[0] if sk is not None else 0) if center is None else _joint_index(sk, center, J)
    removed = RootTransform(translation=pos[:, c].copy(), yaw=_heading(pos, left, right))
    if sk is None:
        return _apply_root(pos, removed, inverse=True), removed
    assert isinstance(data, Motion)
    return _apply_root_motion(data, removed, inverse=True), removed


def denormalize_root(data: Motion | ArrayLike, removed: RootTransform) -> Motion | FloatArray:
    """Put back the translation and heading that :func:`normalize_root` removed (8.1.2)."""
    if isinstance(data, Motion):
        return _apply_root_motion(data, removed, inverse=False)
    pos = np.asarray(data, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[-1] != 3:
        raise ValueError(f"positions must have shape (T, J, 3); got {pos.shape}")
    return _apply_root(pos, removed, inverse=False)


def _check_removed(removed: RootTransform, T: int) -> None:
    if removed.translation.shape != (T, 3) or removed.yaw.shape != (T,):
        raise ValueError(
            f"root transform is for shapes {removed.translation.shape}/{removed.yaw.shape}, "
            f"data has {T} frames"
        )


def _apply_root(pos: FloatArray, removed: RootTransform, inverse: bool) -> FloatArray:
    _check_removed(removed, pos.shape[0])
    q = _yaw_quat(removed.yaw)[:, None]
    if inverse:
        return rot.rotate(rot.conjugate(q), pos - removed.translation[:, None])
    return rot.rotate(q, pos) + removed.translation[:, None]


def _apply_root_motion(motion: Motion, removed: RootTransform, inverse: bool) -> Motion:
    _check_removed(removed, motion.n_frames)
    q = _yaw_quat(removed.yaw)
    rots = motion.rotations.copy()
    trans = motion.translations.copy()
    for r in motion.skeleton.roots:
        if inverse:
            trans[:, r] = rot.rotate(rot.conjugate(q), trans[:, r] - removed.translation)
            rots[:, r] = rot.multiply(rot.conjugate(q), rots[:, r])
        else:
            trans[:, r] = rot.rotate(q, trans[:, r]) + removed.translation
            rots[:, r] = rot.multiply(q, rots[:, r])
    return Motion(motion.skeleton, motion.frame_time, rots, trans)


# ------------------------------------------------------------------------------ length units

#: Standing heights (lowest to highest point) a person's take may span, per length unit.
HUMAN_HEIGHT_RANGES: dict[str, tuple[float, float]] = {
    "m": (0.9, 2.5),
    "cm": (90.0, 250.0),
    "mm": (900.0, 2500.0),
}


#: ASF/AMC takes may also be in inches: CMU's ASF files scale lengths by ``:units length
#: 0.45`` from inches, so the reader's lengths are inches (a person 35-89 in tall; from 90
#: up, centimetres).
AMC_HEIGHT_RANGES: dict[str, tuple[float, float]] = {**HUMAN_HEIGHT_RANGES, "in": (35.0, 89.9)}


def infer_length_unit(
    motion: Motion,
    max_frames: int = 240,
    ranges: dict[str, tuple[float, float]] = HUMAN_HEIGHT_RANGES,
) -> str | None:
    """The length unit of a humanoid take, from its size, or ``None`` when its size says none.

    BVH has no unit field. A person spans 0.9-2.5 m from feet to head; the take's height is
    the 95th percentile over frames of its vertical (Y) extent, joints and End Sites, so a
    crouch or a lying pose does not decide alone. Heights outside every range in
    ``ranges`` (default :data:`HUMAN_HEIGHT_RANGES`; CMU's cgspeed BVH conversions stand
    about 27 units tall, a non-metric scale) give ``None``, as do rigs of fewer than 10 joints
    (not a body).
    """
    if motion.n_joints < 10 or motion.n_frames < 1:
        return None
    frames = np.unique(
        np.linspace(0, motion.n_frames - 1, min(max_frames, motion.n_frames)).astype(int)
    )
    sub = Motion(
        motion.skeleton, motion.frame_time, motion.rotations[frames], motion.translations[frames]
    )
    y = motion_world_positions(sub, include_end_sites=True)[..., 1]
    height = float(np.percentile(np.ptp(y, axis=1), 95))
    for unit, (lo, hi) in ranges.items():
        if lo <= height <= hi:
            return unit
    return None
