"""Body regions, body segments and where a rig keeps them (the anatomy of the Effort package).

Every Effort computation works on the 17 standard joints of 5.2 and their chain ends, found on
the take's own rig (Bandai Namco, CMU, Character Creator, the project's synthetic humanoid, or
the standard skeleton itself), so that an edit can change the take's own rotations and keep its
own bones.

Segments and masses
-------------------
Segment mass fractions and centre-of-mass positions are those of Dempster's cadaver study as
tabulated by Winter (2009), *Biomechanics and Motor Control of Human Movement*, 4th ed.,
Table 4.1 (fraction of body mass; centre of mass as a fraction of the segment from its proximal
end): hand 0.006 (0.506), forearm 0.016 (0.430), upper arm 0.028 (0.436), foot 0.0145 (0.50),
leg (shank) 0.0465 (0.433), thigh 0.100 (0.433), head and neck 0.081, trunk 0.497 (0.50). They
sum to 1. The head-and-neck centre is put halfway between the HEAD joint and the head's chain end
(Winter puts it at the ear canal, which a skeleton does not mark).

Body height
-----------
BVH has no unit. Lengths are made unit-free by dividing by the body's *stature proxy* ``H``: the
rest-pose lengths thigh + shank + pelvis-to-thorax + thorax-to-head + head-to-head-end of the
mapped joints (straight lines between them, averaged over the two legs). It is about 0.75-0.9
of standing height and, unlike the rest pose's bounding box, does not depend on how the rig's
rest pose is oriented or where its root offset puts the body.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from motionlab.kinematics import (
    RIG_MAPPINGS,
    STANDARD_END_PARENTS,
    STANDARD_ENDS,
    STANDARD_JOINTS,
    RigMapping,
    Skeleton,
    detect_rig,
    rest_positions,
)

__all__ = [
    "FACTORS",
    "POLES",
    "REGIONS",
    "SEGMENTS",
    "BodyMap",
    "Region",
    "body_map",
    "check_region",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: The four Effort factors, in the order of every ``(..., 4)`` array of this package.
FACTORS: tuple[str, ...] = ("space", "weight", "time", "flow")
#: ``factor -> (pole at -1, pole at +1)`` (``backend/laban/models.py`` conventions).
POLES: dict[str, tuple[str, str]] = {
    "space": ("Indirect", "Direct"),
    "weight": ("Light", "Strong"),
    "time": ("Sustained", "Sudden"),
    "flow": ("Free", "Bound"),
}
Region = Literal["whole_body", "torso", "head", "left_arm", "right_arm", "left_leg", "right_leg"]
#: The annotation body regions.
REGIONS: tuple[str, ...] = (
    "whole_body",
    "torso",
    "head",
    "left_arm",
    "right_arm",
    "left_leg",
    "right_leg",
)

#: ``(name, proximal point, distal point, mass fraction, centre-of-mass fraction, region)``;
#: points are standard joints or chain ends (Winter 2009, Table 4.1; module docstring).
SEGMENTS: tuple[tuple[str, str, str, float, float, str], ...] = (
    ("trunk", "PELVIS", "THORAX", 0.497, 0.50, "torso"),
    ("head_neck", "HEAD", "headend", 0.081, 0.50, "head"),
    *(
        (
            f"{s.lower()}_{seg}",
            f"{s}_{a}",
            b if b.islower() else f"{s}_{b}",
            m,
            c,
            f"{s.lower()}_{r}",
        )
        for s in ("LEFT", "RIGHT")
        for seg, a, b, m, c, r in (
            ("upper_arm", "HUMERUS", "RADIUS", 0.028, 0.436, "arm"),
            ("forearm", "RADIUS", "HAND", 0.016, 0.430, "arm"),
            ("hand", "HAND", f"{s.lower()}handend", 0.006, 0.506, "arm"),
            ("thigh", "FEMUR", "TIBIA", 0.100, 0.433, "leg"),
            ("shank", "TIBIA", "FOOT", 0.0465, 0.433, "leg"),
            ("foot", "FOOT", f"{s.lower()}footend", 0.0145, 0.50, "leg"),
        )
    ),
)

#: The point whose path measures each region's Space (directness): the wrists for the arms
#: (and, both together, the whole body), the ankles for the legs.
END_EFFECTORS: dict[str, tuple[str, ...]] = {
    "whole_body": ("LEFT_HAND", "RIGHT_HAND"),
    "torso": ("THORAX",),
    "head": ("headend",),
    "left_arm": ("LEFT_HAND",),
    "right_arm": ("RIGHT_HAND",),
    "left_leg": ("LEFT_FOOT",),
    "right_leg": ("RIGHT_FOOT",),
}

#: Every named point: the 17 standard joints then the 5 chain ends.
POINTS: tuple[str, ...] = (*STANDARD_JOINTS, *STANDARD_ENDS)
_POINT_INDEX = {name: i for i, name in enumerate(POINTS)}


def check_region(region: str) -> str:
    """``region`` if it is one of :data:`REGIONS` (ValueError otherwise)."""
    if region not in REGIONS:
        raise ValueError(f"region must be one of {', '.join(REGIONS)}; got {region!r}")
    return region


def point_index(name: str) -> int:
    """Index of a standard joint or chain end in :data:`POINTS`."""
    return _POINT_INDEX[name]


def _synthetic_mapping() -> RigMapping:
    from motionlab.laban.features import SYNTHETIC_HUMANOID

    return SYNTHETIC_HUMANOID


def _mapping_for(skeleton: Skeleton) -> RigMapping | None:
    """The rig mapping of ``skeleton``; ``None`` for the standard skeleton itself."""
    if skeleton.names == STANDARD_JOINTS:
        return None
    key = detect_rig(skeleton)
    if key == "standard":
        return None
    if key in RIG_MAPPINGS:
        return RIG_MAPPINGS[key]
    synthetic = _synthetic_mapping()
    needed = set(synthetic.joints.values()) | {e.split("#")[0] for e in synthetic.ends.values()}
    if needed <= set(skeleton.names):
        return synthetic
    raise ValueError(
        "the Effort descriptors need a humanoid rig they can map to the 17 standard joints "
        f"(Bandai Namco, CMU, Character Creator, synthetic, standard); joints "
        f"{list(skeleton.names[:6])}... are none of them"
    )


@dataclass(frozen=True, eq=False)
class BodyMap:
    """Where a rig keeps the standard points, and which of its joints belongs to which region.

    ``point_source[i]`` indexes the array of :func:`motionlab.kinematics.motion_world_positions`
    with ``include_end_sites=True`` (joints first, then End Sites) for point ``POINTS[i]``.
    ``joint_region[j]`` is the region of rig joint ``j`` (its nearest mapped ancestor's).
    ``height`` is the stature proxy (module docstring) in the rig's length unit.
    """

    skeleton: Skeleton
    point_source: IntArray
    joint_index: dict[str, int]
    joint_region: tuple[str, ...]
    height: float
    inertia: FloatArray

    def region_rotors(self, region: str) -> IntArray:
        """Rig joints of ``region`` that carry body mass (``inertia > 0``): the joints whose
        rotations the joint-space descriptors read."""
        joints = self.region_joints(region)
        return joints[self.inertia[joints] > 0]

    def region_joints(self, region: str) -> IntArray:
        """Rig joints of ``region`` (every joint for ``whole_body``)."""
        check_region(region)
        if region == "whole_body":
            return np.arange(self.skeleton.n_joints, dtype=np.intp)
        return np.array([j for j, r in enumerate(self.joint_region) if r == region], dtype=np.intp)


_ARM_PARTS = ("CLAVICLE", "HUMERUS", "RADIUS", "HAND")
_STANDARD_REGION = {
    "PELVIS": "torso",
    "THORAX": "torso",
    "HEAD": "head",
    **{
        f"{s}_{p}": f"{s.lower()}_{'arm' if p in _ARM_PARTS else 'leg'}"
        for s in ("LEFT", "RIGHT")
        for p in ("CLAVICLE", "HUMERUS", "RADIUS", "HAND", "FEMUR", "TIBIA", "FOOT")
    },
}


def body_map(skeleton: Skeleton) -> BodyMap:
    """The :class:`BodyMap` of a humanoid rig (ValueError for a rig it cannot map)."""
    if not isinstance(skeleton, Skeleton):
        raise ValueError(f"skeleton must be a Skeleton; got {type(skeleton).__name__}")
    mapping = _mapping_for(skeleton)
    J = skeleton.n_joints
    joints = {n: n for n in STANDARD_JOINTS} if mapping is None else dict(mapping.joints)
    index = {std: skeleton.index(src) for std, src in joints.items()}
    source = np.empty(len(POINTS), dtype=np.intp)
    for i, std in enumerate(STANDARD_JOINTS):
        source[i] = index[std]
    for k, (end, parent) in enumerate(zip(STANDARD_ENDS, STANDARD_END_PARENTS, strict=True)):
        spec = f"{STANDARD_JOINTS[parent]}#end" if mapping is None else mapping.ends[end]
        joint, _, site = spec.partition("#")
        j = index[joint] if mapping is None else skeleton.index(joint)
        if site:
            sites = np.flatnonzero(skeleton.end_site_parents == j)
            # A missing End Site falls back to its joint: the segment then ends there.
            source[len(STANDARD_JOINTS) + k] = J + int(sites[0]) if sites.size else j
        else:
            source[len(STANDARD_JOINTS) + k] = j
    owner = {j: _STANDARD_REGION[std] for std, j in index.items()}
    regions = []
    for j in range(J):
        k = j
        while k >= 0 and k not in owner:
            k = int(skeleton.parents[k])
        regions.append(owner.get(k, "torso"))
    rest = rest_positions(skeleton, include_end_sites=True)[source]

    def dist(a: str, b: str) -> float:
        return float(np.linalg.norm(rest[point_index(a)] - rest[point_index(b)]))

    legs = np.mean(
        [
            dist(f"{s}_FEMUR", f"{s}_TIBIA") + dist(f"{s}_TIBIA", f"{s}_FOOT")
            for s in ("LEFT", "RIGHT")
        ]
    )
    height = float(
        legs + dist("PELVIS", "THORAX") + dist("THORAX", "HEAD") + dist("HEAD", "headend")
    )
    if not (np.isfinite(height) and height > 0):
        raise ValueError(f"the rig's rest pose gives a body height of {height}; cannot normalise")
    return BodyMap(
        skeleton, source, index, tuple(regions), height, _inertia(skeleton, index, rest, height)
    )


def _inertia(
    skeleton: Skeleton, index: dict[str, int], rest: FloatArray, height: float
) -> FloatArray:
    """Point-mass moment of inertia (J,) of the segments each rig joint turns, in body-mass
    fractions x body heights²: ``I_j = Σ m_s |c_s - p_j|²`` over the segments whose proximal
    joint is ``j`` or below it, at rest. The PELVIS and the joints above it get 0 (their
    rotation turns the whole body in the world, which is travel, not gesture)."""
    J = skeleton.n_joints
    joint_rest = rest_positions(skeleton)
    parents = skeleton.parents
    below = np.eye(J, dtype=bool)  # below[j, k]: k is j or a descendant of j
    for k in range(J):
        p = int(parents[k])
        while p >= 0:
            below[p, k] = True
            p = int(parents[p])
    out = np.zeros(J)
    for _, a, b, m, c, _ in SEGMENTS:
        pa, pb = rest[point_index(a)], rest[point_index(b)]
        centre = (pa + c * (pb - pa)) / height
        owner = index.get(a)
        if owner is None:
            continue
        for j in np.flatnonzero(below[:, owner]):
            out[j] += m * float(np.sum((centre - joint_rest[j] / height) ** 2))
    pelvis = index["PELVIS"]
    out[pelvis] = 0.0
    p = int(parents[pelvis])
    while p >= 0:
        out[p] = 0.0
        p = int(parents[p])
    return out
