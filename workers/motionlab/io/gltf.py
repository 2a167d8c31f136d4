"""Binary glTF 2.0 (GLB) export: the rig as a skin, a procedural body mesh, takes as animations.

Written from the glTF 2.0 specification (Khronos), with numpy and :mod:`struct` only:

- GLB container: a 12-byte header (magic ``glTF``, version 2, total length), a JSON chunk
  padded with spaces and a BIN chunk padded with zeros, each to a multiple of 4 bytes.
- Every buffer view starts at a multiple of 4 bytes within the one buffer, one accessor per
  view, so no ``byteStride`` is needed; every accessor declares ``min`` and ``max`` (the spec
  requires them for ``POSITION`` and animation inputs; the others get them for checking).
- The skeleton: one node per joint (the skin's ``joints``, in the skeleton's order) whose rest
  local transform is the rig offset (translation) and no rotation, the BVH rest pose. The
  inverse bind matrices are the inverses of those rest world matrices (column-major MAT4).
  Joint nodes hang under one ``Armature`` node, the skin's common root (a rig may have
  several roots).
- The body: capsules along every bone (parent joint to child joint, joint to End Site) in the
  rest pose, sized from the bone lengths, each rigidly weighted (weight 1) to the bone's
  parent joint. The mesh node sits at the scene root, as the spec asks of skinned meshes.
- Each take is one animation: a rotation channel per joint (unit quaternions x, y, z, w,
  consecutive keys in one hemisphere so linear slerp takes the short way), and a translation
  channel for the roots and for any joint whose translation leaves its rest offset (Bandai's
  ``Hips`` walks under a fixed ``joint_Root``). Key ``i`` is at ``i * frame_time`` seconds,
  so the file plays at the take's frame rate; ``extras`` carry ``fps`` and ``frames``.

Units: glTF is metres and Y up. Engine skeletons are Y up already (the BVH convention, as
the viewer draws them); lengths are multiplied by ``metres_per_unit``. For a take whose unit
is unknown (CMU's cgspeed BVH stand about 27 units tall) :func:`metres_per_unit` scales the
rest pose to :data:`FITTED_HEIGHT_M` and says so.

Quaternions inside the engine are w, x, y, z (:mod:`motionlab.rotations`); the reorder to
glTF's x, y, z, w happens only when the arrays are packed.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab.kinematics import Motion, Skeleton, motion_world_positions, rest_positions

__all__ = [
    "FITTED_HEIGHT_M",
    "GLB_CONTENT_TYPE",
    "METRES_PER_UNIT",
    "RigMismatch",
    "body_mesh",
    "metres_per_unit",
    "write_glb",
]

FloatArray = NDArray[np.float64]

GLB_CONTENT_TYPE = "model/gltf-binary"

_GLB_MAGIC = b"glTF"
_GLB_VERSION = 2
_CHUNK_JSON = 0x4E4F534A  # "JSON" little-endian
_CHUNK_BIN = 0x004E4942  # "BIN\0"

_FLOAT = 5126
_UNSIGNED_BYTE = 5121
_UNSIGNED_SHORT = 5123
_UNSIGNED_INT = 5125
_ARRAY_BUFFER = 34962
_ELEMENT_ARRAY_BUFFER = 34963

_TYPES = {1: "SCALAR", 3: "VEC3", 4: "VEC4", 16: "MAT4"}

#: Metres per unit for the length units takes record (``provenance["units"]``).
METRES_PER_UNIT: dict[str, float] = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "dm": 0.1,
    "in": 0.0254,
    "inch": 0.0254,
    "ft": 0.3048,
}

#: Standing height (rest pose, lowest to highest point) a take of unknown unit is scaled to.
FITTED_HEIGHT_M = 1.7

#: A bone's translation counts as animated when it leaves the rest offset by more than this
#: (metres). Bandai files repeat each offset in six channels with up to 7e-8 m of print
#: noise; dropping that keeps a joint within 1e-7 m per bone, below the 1e-6 m checked.
_MOVES_M = 1e-7

#: Capsule tessellation: points around, and rings per hemispherical cap.
_AROUND = 10
_CAP_RINGS = 3


# ------------------------------------------------------------------------------------ units


def metres_per_unit(motion: Motion, unit: str | None) -> tuple[float, bool]:
    """``(metres per file unit, fitted)`` for a take recorded in ``unit``.

    A known unit (:data:`METRES_PER_UNIT`) gives its factor and ``fitted`` False. An unknown
    one gives the factor that makes the take's standing height :data:`FITTED_HEIGHT_M`
    (``fitted`` True: the size is borrowed, not measured), the height measured as
    :func:`motionlab.kinematics.infer_length_unit` does (95th percentile over frames of the
    vertical extent, joints and End Sites), or 1 for a take with no height at all.
    """
    key = str(unit or "").strip().lower()
    if key in METRES_PER_UNIT:
        return METRES_PER_UNIT[key], False
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    frames = np.unique(np.linspace(0, max(motion.n_frames - 1, 0), 240).astype(int))
    sub = Motion(
        motion.skeleton, motion.frame_time, motion.rotations[frames], motion.translations[frames]
    )
    y = motion_world_positions(sub, include_end_sites=True)[..., 1]
    height = float(np.percentile(np.ptp(y, axis=1), 95))
    if not height > 0:
        return 1.0, True
    return FITTED_HEIGHT_M / height, True


# ------------------------------------------------------------------------------------- body


def _animated_translations(motion: Motion, rest: FloatArray, scale: float) -> NDArray[np.bool_]:
    """Per joint: does its translation leave ``rest`` (metres) anywhere in the take?"""
    t = motion.translations * scale
    if t.shape[0] == 0:
        return np.zeros(motion.n_joints, dtype=bool)
    return np.asarray(np.abs(t - rest).max(axis=(0, 2)) > _MOVES_M)


def _capsule(a: FloatArray, b: FloatArray, radius: float) -> tuple[FloatArray, FloatArray, list]:
    """Vertices, normals and triangles of a capsule around segment ``a``-``b``."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    u = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = np.cross(u, helper)
    v /= np.linalg.norm(v)
    w = np.cross(u, v)
    # The profile: (distance along the axis, distance from it, normal's two components),
    # a hemisphere around a, the cylinder, a hemisphere around b; the poles come apart.
    phis = np.linspace(-np.pi / 2, 0.0, _CAP_RINGS + 1)[1:]
    profile = [(radius * np.sin(p), radius * np.cos(p), np.sin(p), np.cos(p)) for p in phis]
    profile += [(length + radius * np.sin(-p), radius * np.cos(p), -np.sin(p), np.cos(p))
                for p in phis[::-1]]  # fmt: skip
    theta = np.linspace(0.0, 2 * np.pi, _AROUND, endpoint=False)
    ring_dir = np.cos(theta)[:, None] * v + np.sin(theta)[:, None] * w  # (A, 3)
    verts = [a - radius * u]
    norms = [-u]
    for z, rho, nz, nrho in profile:
        verts.extend(a + z * u + rho * ring_dir)
        norms.extend(nz * u + nrho * ring_dir)
    verts.append(b + radius * u)
    norms.append(u)
    n_rings = len(profile)
    top = 1 + n_rings * _AROUND
    tris: list[tuple[int, int, int]] = []
    for k in range(_AROUND):
        k1 = (k + 1) % _AROUND
        tris.append((0, 1 + k1, 1 + k))
        for r in range(n_rings - 1):
            p0, p1 = 1 + r * _AROUND, 1 + (r + 1) * _AROUND
            tris.append((p0 + k, p0 + k1, p1 + k1))
            tris.append((p0 + k, p1 + k1, p1 + k))
        last = 1 + (n_rings - 1) * _AROUND
        tris.append((last + k, last + k1, top))
    return np.asarray(verts), np.asarray(norms), tris


def _span(points: FloatArray, edges: list[tuple[int, int]]) -> float:
    """The longest path between two points along ``edges`` (a forest): the body's span,
    fingertip to fingertip or head to toe, whatever pose the rest pose is in."""
    n = len(points)
    links: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for a, b in edges:
        d = float(np.linalg.norm(points[a] - points[b]))
        links[a].append((b, d))
        links[b].append((a, d))

    def farthest(start: int) -> tuple[int, float, set[int]]:
        dist = {start: 0.0}
        todo = [start]
        while todo:
            i = todo.pop()
            for k, d in links[i]:
                if k not in dist:
                    dist[k] = dist[i] + d
                    todo.append(k)
        far = max(dist, key=dist.__getitem__)
        return far, dist[far], set(dist)

    best, seen = 0.0, set()
    for i in range(n):
        if i not in seen:
            end, _, part = farthest(i)
            seen |= part
            best = max(best, farthest(end)[1])
    return best


def body_mesh(
    skeleton: Skeleton, *, metres_per_unit: float = 1.0, free: ArrayLike | None = None
) -> dict[str, np.ndarray]:
    """The procedural body in the rest pose, in metres: limb capsules along the bones.

    Every bone (parent to child, and joint to End Site) longer than 0.5 % of the body's span
    gets a capsule weighted to the parent joint, except bones to ``free`` joints (children
    whose translation is animated, so their link is no fixed bone). Sizes are fractions of
    the span ``S`` (the longest path along the bones, about a person's height; rest poses
    need not stand up, Bandai's lie along X): trunk bones (to a joint carrying a third or
    more of the rig below it) 7 % of ``S`` in radius, the bones from a branching trunk joint
    to a limb chain of 3 or more joints (pelvis, shoulders; not the neck) 5 %, limbs 18 % of
    their length within 1.2-4.5 % of ``S``, and the first joint named like a head gets a
    skull (6 %) along its neck. A rig with no bone at all gets a ball per joint.

    Returns ``positions`` (V, 3), ``normals`` (V, 3), ``joints`` (V,) the weighted joint
    index, and ``indices`` (F, 3).
    """
    if not isinstance(skeleton, Skeleton):
        raise ValueError(f"skeleton must be a Skeleton; got {type(skeleton).__name__}")
    scale = float(metres_per_unit)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"metres_per_unit must be a positive number; got {metres_per_unit}")
    J = skeleton.n_joints
    parents = skeleton.parents
    free_flags = np.zeros(J, dtype=bool) if free is None else np.asarray(free, dtype=bool)
    if free_flags.shape != (J,):
        raise ValueError(f"free must have one flag per joint ({J}); got {free_flags.shape}")
    rest = rest_positions(skeleton) * scale
    ends = rest[skeleton.end_site_parents] + skeleton.end_sites * scale
    links = [(int(parents[j]), j) for j in range(J) if parents[j] >= 0 and not free_flags[j]]
    links += [(int(q), J + e) for e, q in enumerate(skeleton.end_site_parents)]
    every = np.concatenate([rest, ends]) if len(ends) else rest
    size = _span(every, links) or 1.0
    below = np.ones(J, dtype=np.int64)  # joints in each subtree, the joint included
    for j in range(J - 1, -1, -1):
        if parents[j] >= 0:
            below[parents[j]] += below[j]
    trunk = (below * 3 >= J) & (below > 1)
    branch = trunk & (np.bincount(parents[parents >= 0], minlength=J) >= 3)
    heads = [j for j in range(J) if "head" in skeleton.names[j].lower()]
    bones: list[tuple[int, FloatArray, FloatArray, float]] = []
    for p, k in links:
        b = rest[k] if k < J else ends[k - J]
        length = float(np.linalg.norm(b - rest[p]))
        radius = float(np.clip(0.18 * length, 0.012 * size, 0.045 * size))
        if k < J and trunk[k]:
            radius = 0.07 * size
        elif (
            branch[p]
            and k < J
            and below[k] >= 3
            and not any(h == k or _descends(parents, h, k) for h in heads)
        ):
            radius = 0.05 * size  # the root of a limb chain: pelvis, shoulder
        bones.append((p, rest[p], b, radius))
    bones = [b for b in bones if np.linalg.norm(b[2] - b[1]) > 0.005 * size]
    if heads:
        h = heads[0]
        up = rest[h] - rest[parents[h]] if parents[h] >= 0 else np.zeros(3)
        up = up / np.linalg.norm(up) if np.linalg.norm(up) > 0 else np.array([0.0, 1.0, 0.0])
        bones.append((h, rest[h] + 0.03 * size * up, rest[h] + 0.08 * size * up, 0.06 * size))
    if not bones:  # no bone to wrap: a ball at every joint keeps the rig visible
        r = 0.05
        bones = [(j, rest[j] - [0, r / 2, 0], rest[j] + [0, r / 2, 0], r) for j in range(J)]
    positions, normals, joints, indices = [], [], [], []
    base = 0
    for owner, a, b, radius in bones:
        v, n, tris = _capsule(np.asarray(a, float), np.asarray(b, float), float(radius))
        positions.append(v)
        normals.append(n)
        joints.append(np.full(len(v), owner, dtype=np.int64))
        indices.append(np.asarray(tris, dtype=np.int64) + base)
        base += len(v)
    return {
        "positions": np.concatenate(positions),
        "normals": np.concatenate(normals),
        "joints": np.concatenate(joints),
        "indices": np.concatenate(indices),
    }


def _descends(parents: np.ndarray, j: int, ancestor: int) -> bool:
    """Is joint ``j`` below ``ancestor`` in the hierarchy?"""
    while j >= 0:
        j = int(parents[j])
        if j == ancestor:
            return True
    return False


# ----------------------------------------------------------------------------------- buffer


class _Buffer:
    """The one binary buffer, its views and accessors, each view 4-byte aligned."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[dict[str, Any]] = []
        self.accessors: list[dict[str, Any]] = []

    def add(
        self, data: np.ndarray, component: int, *, target: int | None = None, **extra: Any
    ) -> int:
        """Append ``data`` (N, k) or (N,) as one accessor; returns the accessor index."""
        arr = np.ascontiguousarray(data)
        width = 1 if arr.ndim == 1 else int(np.prod(arr.shape[1:]))
        flat = arr.reshape(arr.shape[0], width)
        self.blob.extend(b"\0" * (-len(self.blob) % 4))
        offset = len(self.blob)
        raw = flat.tobytes()
        self.blob.extend(raw)
        view: dict[str, Any] = {"buffer": 0, "byteOffset": offset, "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        if component == _FLOAT:
            lo = flat.min(axis=0).astype(np.float64).tolist()
            hi = flat.max(axis=0).astype(np.float64).tolist()
        else:
            lo = [int(x) for x in flat.min(axis=0)]
            hi = [int(x) for x in flat.max(axis=0)]
        self.accessors.append(
            {
                "bufferView": len(self.views) - 1,
                "componentType": component,
                "count": int(flat.shape[0]),
                "type": _TYPES[width],
                "min": lo,
                "max": hi,
                **extra,
            }
        )
        return len(self.accessors) - 1

    def floats(self, data: np.ndarray, **extra: Any) -> int:
        return self.add(np.asarray(data, dtype="<f4"), _FLOAT, **extra)


def _hemisphere_continuous(q: FloatArray) -> FloatArray:
    """Flip keys (T, J, 4) so each is within 90 degrees of the one before (q and -q agree)."""
    if q.shape[0] < 2:
        return q
    dots = np.einsum("tjk,tjk->tj", q[1:], q[:-1])
    signs = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
    out = q.copy()
    out[1:] *= signs[..., None]
    return out


def _column_major(m: FloatArray) -> FloatArray:
    """(N, 4, 4) row-major matrices as glTF's column-major (N, 16)."""
    return np.ascontiguousarray(np.swapaxes(m, -1, -2)).reshape(m.shape[0], 16)


class RigMismatch(ValueError):
    """Takes of one file must share one rig (the skin): said in words, a client's 400."""


def _same_rig(first: Skeleton, other: Skeleton, name: str) -> None:
    if first.names != other.names or not np.array_equal(first.parents, other.parents):
        raise RigMismatch(
            f"take {name!r} is on a different rig (its joints or hierarchy differ from the "
            f"first take's); a glTF file holds one skeleton, so export it on its own"
        )


# ----------------------------------------------------------------------------------- writer


def write_glb(
    takes: Motion | Sequence[tuple[str, Motion]],
    *,
    metres_per_unit: float = 1.0,
    name: str = "take",
    extras: dict[str, Any] | None = None,
) -> bytes:
    """A binary glTF 2.0 file of one take, or of several on one rig as separate animations.

    ``takes`` is a :class:`Motion` (its animation is called ``name``) or a sequence of
    ``(name, motion)`` pairs whose skeletons share joint names and hierarchy (else
    ``ValueError``); offsets may differ between them, in which case the later takes animate
    the translations that differ from the first take's rest pose. ``metres_per_unit`` scales
    lengths to metres; ``extras`` (JSON-able) go into ``asset.extras``.
    """
    pairs = [(name, takes)] if isinstance(takes, Motion) else list(takes)
    if not pairs:
        raise ValueError("at least one take is needed")
    for label, motion in pairs:
        if not isinstance(motion, Motion):
            raise ValueError(f"take {label!r} must be a Motion; got {type(motion).__name__}")
        if motion.n_frames < 1:
            raise ValueError(f"take {label!r} has no frames")
    scale = float(metres_per_unit)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"metres_per_unit must be a positive number; got {metres_per_unit}")
    skel = pairs[0][1].skeleton
    for label, motion in pairs[1:]:
        _same_rig(skel, motion.skeleton, label)
    J = skel.n_joints
    rest_local = skel.offsets * scale
    rest_world = rest_positions(skel) * scale

    buf = _Buffer()
    nodes: list[dict[str, Any]] = []
    for j in range(J):
        node: dict[str, Any] = {"name": skel.names[j], "translation": rest_local[j].tolist()}
        kids = [int(c) for c in skel.children(j)]
        if kids:
            node["children"] = kids
        nodes.append(node)
    armature = J
    nodes.append({"name": "Armature", "children": [int(r) for r in skel.roots]})

    ibm = np.tile(np.eye(4), (J, 1, 1))
    ibm[:, :3, 3] = -rest_world  # rest rotations are identity: the inverse is a translation
    skin = {
        "name": "Armature",
        "joints": list(range(J)),
        "skeleton": armature,
        "inverseBindMatrices": buf.floats(_column_major(ibm)),
    }

    # Joints any take moves get a translation channel in every take: a player switching
    # animations would otherwise keep the last one's value on a joint the next one leaves still.
    moves = np.zeros(J, dtype=bool)
    for _, motion in pairs:
        moves |= _animated_translations(motion, rest_local, scale)
    free = moves & (skel.parents >= 0)
    moves |= skel.parents < 0
    body = body_mesh(skel, metres_per_unit=scale, free=free)
    joint_type = np.uint8 if J < 256 else np.uint16
    joints4 = np.zeros((len(body["joints"]), 4), dtype=joint_type)
    joints4[:, 0] = body["joints"]
    weights4 = np.zeros((len(body["joints"]), 4), dtype="<f4")
    weights4[:, 0] = 1.0
    n_verts = len(body["positions"])
    index_type, index_component = (
        (np.uint16, _UNSIGNED_SHORT) if n_verts < 65535 else (np.uint32, _UNSIGNED_INT)
    )
    attributes = {
        "POSITION": buf.floats(body["positions"], target=_ARRAY_BUFFER),
        "NORMAL": buf.floats(body["normals"], target=_ARRAY_BUFFER),
        "JOINTS_0": buf.add(
            joints4,
            _UNSIGNED_BYTE if joint_type is np.uint8 else _UNSIGNED_SHORT,
            target=_ARRAY_BUFFER,
        ),
        "WEIGHTS_0": buf.floats(weights4, target=_ARRAY_BUFFER),
    }
    indices = buf.add(
        body["indices"].reshape(-1).astype(index_type),
        index_component,
        target=_ELEMENT_ARRAY_BUFFER,
    )
    mesh = {
        "name": "Body",
        "primitives": [{"attributes": attributes, "indices": indices, "material": 0}],
    }
    body_node = len(nodes)
    nodes.append({"name": "Body", "mesh": 0, "skin": 0})

    animations = [_animation(buf, label, motion, moves, scale) for label, motion in pairs]
    asset: dict[str, Any] = {"version": "2.0", "generator": "Expressive Motion Studio motionlab"}
    if extras:
        asset["extras"] = extras
    document = {
        "asset": asset,
        "scene": 0,
        "scenes": [{"name": "Scene", "nodes": [armature, body_node]}],
        "nodes": nodes,
        "meshes": [mesh],
        "materials": [
            {
                "name": "Body",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0.72, 0.74, 0.78, 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 0.7,
                },
            }
        ],
        "skins": [skin],
        "animations": animations,
        "accessors": buf.accessors,
        "bufferViews": buf.views,
        "buffers": [{"byteLength": 0}],
    }
    return _pack(document, buf.blob)


def _animation(
    buf: _Buffer, label: str, motion: Motion, moves: NDArray[np.bool_], scale: float
) -> dict[str, Any]:
    """One take's channels: a rotation per joint, a translation per joint of ``moves``."""
    T, J = motion.n_frames, motion.n_joints
    times = np.arange(T, dtype=np.float64) * motion.frame_time
    time_accessor = buf.floats(times)
    quats = motion.rotations / np.linalg.norm(motion.rotations, axis=-1, keepdims=True)
    quats = _hemisphere_continuous(quats)[..., [1, 2, 3, 0]]  # w, x, y, z -> glTF x, y, z, w
    samplers: list[dict[str, Any]] = []
    channels: list[dict[str, Any]] = []

    def channel(node: int, path: str, values: np.ndarray) -> None:
        out = buf.floats(values)
        samplers.append({"input": time_accessor, "output": out, "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})

    for j in range(J):
        channel(j, "rotation", quats[:, j])
        if moves[j]:
            channel(j, "translation", motion.translations[:, j] * scale)
    return {
        "name": label,
        "samplers": samplers,
        "channels": channels,
        "extras": {"fps": float(motion.fps), "frames": T},
    }


def _pack(document: dict[str, Any], blob: bytearray) -> bytes:
    blob.extend(b"\0" * (-len(blob) % 4))
    document["buffers"][0]["byteLength"] = len(blob)
    text = json.dumps(document, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return b"".join(
        [
            _GLB_MAGIC + struct.pack("<II", _GLB_VERSION, total),
            struct.pack("<II", len(text), _CHUNK_JSON),
            text,
            struct.pack("<II", len(blob), _CHUNK_BIN),
            bytes(blob),
        ]
    )
