"""The spine data representation of dissertation 8.1.2 and the rigid-skeleton input vectors.

Output (the deformable chain). Control points ``p_0 .. p_{K-1}`` form a tree (``parents``)
rooted at the pelvis centre ``p_0``; segment ``i`` (``i = 1..K-1``) runs from ``p_parent(i)`` to
``p_i``. Every segment carries a frame ``G_i`` built down the tree exactly as 8.1.2 writes it::

    G_i(t) = G_parent(i)(t) ∘ R_i(0) ∘ R_i(t),      G_0(t) = pelvis orientation ∘ C*
    p_i(t) = p_parent(i)(t) + L_i · l_i(t) · rotate(G_i(t), +Y)

with ``C`` the rig's choice of pelvis axes (:func:`pelvis_convention`; identity for upright
rigs and C3D fits), ``R_i(0)`` the base (rest) rotation, ``L_i`` the rest length, ``l_i(t)``
the length ratio ``|p_i - p_parent(i)| / L_i`` and ``R_i(t)`` the incremental rotation from
the base. A point has only a direction, so ``R_i(t)`` is taken as the *swing* (minimal
rotation, no twist) that turns the base direction into the current one in the parent
segment's frame; that makes :func:`encode` and :func:`decode` exact inverses (test). The base
(the dissertation's T-pose) is fitted per take/subject by :func:`fit_base` - the median
direction and length of each segment - since raw captures carry no T-pose; a frame index can be
given instead.

Velocities and accelerations (of the ratios and, as angular velocity/acceleration in the parent
frame, of the rotations) use central differences with the ends held, in SI units (1/s, 1/s²,
rad/s, rad/s²). With these definitions ``l(t) = l(t-1) + v(t-1)·dt + ½·a(t-1)·dt²`` holds
exactly, which is what the exaggeration recursion of 8.3 builds on (:mod:`.exaggeration`).

Input (the rigid skeleton, 8.1.2). The root is removed and the body turned to face +Z with
:func:`motionlab.kinematics.normalize_root`; the pelvis keeps its tilt. The features per frame
are the root velocity and acceleration (in the heading frame), then for every joint the log map
of its (heading-free) local quaternion, its angular velocity and angular acceleration, in the
body's axes so that rigs with other joint frames give the same vectors (:func:`rigid_features`).

Feature scaling: learners see vectors, so units must be commensurate. Dynamic quantities are
multiplied by a horizon ``tau`` (0.1 s by default): a velocity enters as the change it makes in
``tau`` and an acceleration as ``tau²·a``, so a typical 0.1 s change weighs like a pose change
of the same size (log maps are half-angles in radians, ratios are dimensionless).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import rotations as rot
from motionlab.io.c3d import MarkerData
from motionlab.kinematics import (
    Motion,
    RootTransform,
    forward_kinematics,
    normalize_root,
    reduce_to_standard,
)

from .markersets import (
    MarkerSet,
    detect_marker_set,
    fit_rigid_skeleton,
    mirror_markers,
    spine_chain,
)

__all__ = [
    "BVH_SPINE_JOINTS",
    "OutputLayout",
    "SpineAnchors",
    "SpineBase",
    "SpineDataset",
    "SpineRepresentation",
    "SpineTake",
    "SpineTemplate",
    "decode",
    "encode",
    "fit_base",
    "make_dataset",
    "pelvis_convention",
    "rebase",
    "rigid_features",
    "spine_frame",
    "spine_from_bvh",
    "take_from_bvh",
    "take_from_markers",
    "trunk_frame",
    "trunk_line",
    "trunk_scale",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_Y = np.array([0.0, 1.0, 0.0])
DEFAULT_TAU = 0.1

#: Spine joints (root first) of the BVH rigs whose multi-joint spine serves as the chain.
BVH_SPINE_JOINTS: dict[str, tuple[str, ...]] = {
    "cmu": ("Hips", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"),
    "character-creator": (
        "CC_Base_Pelvis",
        "CC_Base_Waist",
        "CC_Base_Spine01",
        "CC_Base_Spine02",
        "CC_Base_NeckTwist01",
        "CC_Base_NeckTwist02",
        "CC_Base_Head",
    ),
}


# ------------------------------------------------------------------------------ dynamics


def _linear_dynamics(x: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """Central velocity and second-difference acceleration along axis 0, ends held."""
    xp = np.concatenate([x[:1], x, x[-1:]], axis=0)
    v = (xp[2:] - xp[:-2]) / (2.0 * dt)
    a = (xp[2:] - 2.0 * xp[1:-1] + xp[:-2]) / (dt * dt)
    return v, a


def _rotation_dynamics(q: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """Angular velocity / acceleration (rad/s, rad/s², parent frame), central, ends held (6.3)."""
    if q.shape[0] < 2:
        z = np.zeros((*q.shape[:-1], 3))
        return z, z.copy()
    qp = np.concatenate([q[:1], q, q[-1:]], axis=0)
    wf = rot.angular_velocity(qp, dt)  # (T+1, ..., 3), entry k between padded frames k, k+1
    return 0.5 * (wf[:-1] + wf[1:]), (wf[1:] - wf[:-1]) / dt


def _swing(a: FloatArray, b: FloatArray) -> FloatArray:
    """Minimal rotation taking unit vectors ``a`` to ``b`` (no twist about either)."""
    d = np.sum(a * b, axis=-1, keepdims=True)
    q = np.concatenate([1.0 + d, np.cross(a, b)], axis=-1)
    return rot.normalize(q)


def _unit(v: FloatArray) -> FloatArray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n < 1e-12):
        raise ValueError("two consecutive control points coincide; a segment has zero length")
    return v / n


# ------------------------------------------------------------------------- representation


@dataclass(frozen=True, eq=False)
class SpineBase:
    """The base (rest) spine of 8.1.2: tree, rest lengths ``L_i`` and base rotations ``R_i(0)``.

    Arrays are per segment ``s = i - 1`` for control point ``i = 1..K-1``.
    """

    parents: IntArray
    rest_lengths: FloatArray
    rest_rotations: FloatArray
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        p = np.asarray(self.parents, dtype=np.int64)
        K = p.shape[0]
        if p.ndim != 1 or K < 2 or p[0] != -1 or any(not 0 <= p[i] < i for i in range(1, K)):
            raise ValueError(f"parents must be (K,), K >= 2, -1 then earlier indices; got {p}")
        L = np.asarray(self.rest_lengths, dtype=np.float64)
        B = np.asarray(self.rest_rotations, dtype=np.float64)
        if L.shape != (K - 1,) or np.any(L <= 0):
            raise ValueError(f"rest_lengths must be positive with shape ({K - 1},); got {L.shape}")
        if B.shape != (K - 1, 4):
            raise ValueError(f"rest_rotations must have shape ({K - 1}, 4); got {B.shape}")
        object.__setattr__(self, "parents", p)
        object.__setattr__(self, "rest_lengths", L)
        object.__setattr__(self, "rest_rotations", rot.normalize(B))
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def n_points(self) -> int:
        return int(self.parents.shape[0])

    @property
    def n_segments(self) -> int:
        return self.n_points - 1


@dataclass(frozen=True, eq=False)
class SpineRepresentation:
    """Per-frame spine state of 8.1.2: ratios, incremental rotations and their dynamics.

    ``lengths`` (T, S) ratios ``l_i``; ``rotations`` (T, S, 4) ``R_i(t)``; ``length_velocity``
    and ``length_acceleration`` (T, S) in 1/s and 1/s²; ``angular_velocity`` and
    ``angular_acceleration`` (T, S, 3) in rad/s and rad/s² (parent frame); ``frame_time`` s.
    """

    lengths: FloatArray
    rotations: FloatArray
    length_velocity: FloatArray
    length_acceleration: FloatArray
    angular_velocity: FloatArray
    angular_acceleration: FloatArray
    frame_time: float

    @classmethod
    def from_parts(
        cls, lengths: ArrayLike, rotations: ArrayLike, frame_time: float
    ) -> SpineRepresentation:
        """Build the representation from ratios and rotations, deriving the dynamics."""
        L = np.asarray(lengths, dtype=np.float64)
        R = np.asarray(rotations, dtype=np.float64)
        if L.ndim != 2 or R.shape != (*L.shape, 4):
            raise ValueError(
                f"lengths must be (T, S) and rotations (T, S, 4); got {L.shape} and {R.shape}"
            )
        if not (np.isfinite(frame_time) and frame_time > 0):
            raise ValueError(f"frame_time must be positive; got {frame_time}")
        R = rot.normalize(R)
        v, a = _linear_dynamics(L, frame_time)
        w, wd = _rotation_dynamics(R, frame_time)
        return cls(L, R, v, a, w, wd, float(frame_time))

    @property
    def n_frames(self) -> int:
        return int(self.lengths.shape[0])

    @property
    def n_segments(self) -> int:
        return int(self.lengths.shape[1])

    def output_vectors(self, tau: float = DEFAULT_TAU, dynamics: bool = True) -> FloatArray:
        """The 8.1.2 output vector per frame, grouped by quantity (see :class:`OutputLayout`)."""
        parts = [self.lengths, rot.log(rot.canonicalize(self.rotations)).reshape(self.n_frames, -1)]
        if dynamics:
            T = self.n_frames
            parts += [
                tau * self.length_velocity,
                tau * tau * self.length_acceleration,
                tau * self.angular_velocity.reshape(T, -1),
                tau * tau * self.angular_acceleration.reshape(T, -1),
            ]
        return np.concatenate(parts, axis=1)

    @classmethod
    def from_output_vectors(
        cls, Y: ArrayLike, n_segments: int, frame_time: float, tau: float = DEFAULT_TAU
    ) -> SpineRepresentation:
        """Inverse of :meth:`output_vectors`; predicted dynamics are kept if present."""
        Y = np.asarray(Y, dtype=np.float64)
        lay = OutputLayout(n_segments, dynamics=Y.ndim == 2 and Y.shape[1] > 4 * n_segments)
        if Y.ndim != 2 or Y.shape[1] != lay.n_features:
            raise ValueError(f"Y must have shape (T, {lay.n_features}); got {Y.shape}")
        T, S = Y.shape[0], n_segments
        L = Y[:, lay.lengths]
        R = rot.exp(Y[:, lay.rotations].reshape(T, S, 3))
        if not lay.dynamics:
            return cls.from_parts(L, R, frame_time)
        return cls(
            L,
            R,
            Y[:, lay.length_velocity] / tau,
            Y[:, lay.length_acceleration] / tau**2,
            Y[:, lay.angular_velocity].reshape(T, S, 3) / tau,
            Y[:, lay.angular_acceleration].reshape(T, S, 3) / tau**2,
            float(frame_time),
        )


@dataclass(frozen=True)
class OutputLayout:
    """Column slices of the output vector: ``[l, ln R, τ v_l, τ² a_l, τ ω, τ² ω̇]``.

    8.1.2 interleaves the quantities per control point; grouping them by quantity carries the
    same numbers and lets learners find the quaternion (log-map) blocks by slicing.
    """

    n_segments: int
    dynamics: bool = True

    @property
    def lengths(self) -> slice:
        return slice(0, self.n_segments)

    @property
    def rotations(self) -> slice:
        return slice(self.n_segments, 4 * self.n_segments)

    @property
    def length_velocity(self) -> slice:
        return slice(4 * self.n_segments, 5 * self.n_segments)

    @property
    def length_acceleration(self) -> slice:
        return slice(5 * self.n_segments, 6 * self.n_segments)

    @property
    def angular_velocity(self) -> slice:
        return slice(6 * self.n_segments, 9 * self.n_segments)

    @property
    def angular_acceleration(self) -> slice:
        return slice(9 * self.n_segments, 12 * self.n_segments)

    @property
    def n_features(self) -> int:
        return (12 if self.dynamics else 4) * self.n_segments

    @property
    def quaternion_blocks(self) -> tuple[int, ...]:
        """Start columns of the log-map triples that are quaternions (for 8.2.1's PCA)."""
        return tuple(self.n_segments + 3 * s for s in range(self.n_segments))


def _check_points(points: ArrayLike, root_rotations: ArrayLike, K: int | None = None) -> tuple:
    P = np.asarray(points, dtype=np.float64)
    Q = np.asarray(root_rotations, dtype=np.float64)
    if P.ndim != 3 or P.shape[-1] != 3 or (K is not None and P.shape[1] != K):
        want = f"(T, {K}, 3)" if K is not None else "(T, K, 3)"
        raise ValueError(f"points must have shape {want}; got {P.shape}")
    if Q.shape != (P.shape[0], 4):
        raise ValueError(f"root_rotations must have shape ({P.shape[0]}, 4); got {Q.shape}")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(Q))):
        raise ValueError("points and root_rotations must be finite")
    return P, rot.normalize(Q)


def _walk(
    P: FloatArray, Q: FloatArray, parents: IntArray, B: FloatArray | None
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Directions ``u`` of each segment in its parent frame, and ``R`` / ``B`` down the tree.

    With ``B`` None the base rotations are fitted on the way (median direction per segment).
    """
    T, K = P.shape[:2]
    G = np.empty((T, K, 4))
    G[:, 0] = Q
    R = np.empty((T, K - 1, 4))
    Bout = np.empty((K - 1, 4))
    lengths = np.empty((T, K - 1))
    for i in range(1, K):
        s = i - 1
        seg = P[:, i] - P[:, parents[i]]
        lengths[:, s] = np.linalg.norm(seg, axis=-1)
        u = rot.rotate(rot.conjugate(G[:, parents[i]]), _unit(seg))
        if B is None:
            Bout[s] = _swing(_Y, _unit(np.median(u, axis=0)))
        else:
            Bout[s] = B[s]
        R[:, s] = _swing(_Y, rot.rotate(rot.conjugate(Bout[s]), u))
        G[:, i] = rot.multiply(rot.multiply(G[:, parents[i]], Bout[s]), R[:, s])
    return lengths, R, Bout


def fit_base(
    points: ArrayLike,
    root_rotations: ArrayLike,
    parents: Sequence[int],
    names: Sequence[str] = (),
    frame: int | None = None,
) -> SpineBase:
    """The base spine (8.1.2) of a take: median segment lengths and directions, or one frame's.

    ``points`` (T, K, 3) are the control points and ``root_rotations`` (T, 4) the pelvis frame
    ``G_0``. The dissertation's base is the T-pose; a raw trunk capture has none, so the median
    posture (or the given ``frame``) stands in for it, per subject.
    """
    par = np.asarray(parents, dtype=np.int64)
    P, Q = _check_points(points, root_rotations, par.shape[0])
    if frame is not None:
        if not -P.shape[0] <= frame < P.shape[0]:
            raise ValueError(f"frame {frame} out of range for {P.shape[0]} frames")
        P, Q = P[[frame]], Q[[frame]]
    lengths, _, B = _walk(P, Q, par, None)
    return SpineBase(par, np.median(lengths, axis=0), B, tuple(names))


def encode(
    points: ArrayLike, root_rotations: ArrayLike, base: SpineBase, frame_time: float
) -> SpineRepresentation:
    """Control points (T, K, 3) and pelvis frames (T, 4) -> :class:`SpineRepresentation` (8.1.2)."""
    P, Q = _check_points(points, root_rotations, base.n_points)
    lengths, R, _ = _walk(P, Q, base.parents, base.rest_rotations)
    return SpineRepresentation.from_parts(lengths / base.rest_lengths, R, frame_time)


def decode(
    rep: SpineRepresentation | tuple[ArrayLike, ArrayLike],
    base: SpineBase,
    root_positions: ArrayLike,
    root_rotations: ArrayLike,
) -> FloatArray:
    """Control-point positions (T, K, 3) from ratios and rotations, hung from the pelvis (8.3.6).

    ``rep`` is a :class:`SpineRepresentation` or a pair ``(lengths (T, S), rotations (T, S, 4))``;
    ``root_positions`` (T, 3) and ``root_rotations`` (T, 4) place the pelvis (point 0).
    """
    if isinstance(rep, SpineRepresentation):
        L, R = rep.lengths, rep.rotations
    else:
        L, R = (np.asarray(a, dtype=np.float64) for a in rep)
    S = base.n_segments
    if L.ndim != 2 or L.shape[1] != S or R.shape != (*L.shape, 4):
        raise ValueError(
            f"lengths must be (T, {S}) and rotations (T, {S}, 4); got {L.shape} and {R.shape}"
        )
    T = L.shape[0]
    X = np.asarray(root_positions, dtype=np.float64)
    if X.shape != (T, 3):
        raise ValueError(f"root_positions must have shape ({T}, 3); got {X.shape}")
    Q = np.asarray(root_rotations, dtype=np.float64)
    if Q.shape != (T, 4):
        raise ValueError(f"root_rotations must have shape ({T}, 4); got {Q.shape}")
    K = base.n_points
    G = np.empty((T, K, 4))
    G[:, 0] = rot.normalize(Q)
    out = np.empty((T, K, 3))
    out[:, 0] = X
    Rn = rot.normalize(R)
    for i in range(1, K):
        s, p = i - 1, base.parents[i]
        G[:, i] = rot.multiply(rot.multiply(G[:, p], base.rest_rotations[s]), Rn[:, s])
        step = rot.rotate(G[:, i], _Y) * (base.rest_lengths[s] * L[:, s])[:, None]
        out[:, i] = out[:, p] + step
    return out


# --------------------------------------------------------------------------------- inputs


def _heading_quat(yaw: FloatArray) -> FloatArray:
    return rot.from_axis_angle(_Y, yaw)


def rigid_features(
    motion: Motion, tau: float = DEFAULT_TAU, dynamics: bool = True, calibrate: bool = True
) -> tuple[FloatArray, Motion, RootTransform]:
    """Input vectors (T, F) of a rigid 17-joint take (8.1.2), its normalised motion and root.

    Columns: ``τ v`` and ``τ² a`` of the root (heading frame, 6), then per joint the log map of
    its local quaternion (the root's with the heading removed), and with ``dynamics`` its
    ``τ ω`` and ``τ² ω̇`` (parent frame). F = 6 + 17·9 = 159 with dynamics, 57 without.

    ``calibrate`` (default) expresses every joint's rotation relative to the take's own mean
    pose, ``ln(M_j* ∘ q_j(t))`` with ``M_j`` the eigen mean over the take, the way a BVH
    rotation is relative to the rig's rest pose. A C3D fit has no rest pose: its joint frames
    come from marker triads, so where a subject's markers sit shifts every frame by a constant
    rotation (measured: thorax log maps averaging 0.08 for one subject and 0.38 for another),
    and a learner trained on other subjects then reads the offset as a posture. Calibrating
    removes offsets of the parent's frame exactly; it costs the take's mean posture, which the
    spine base carries instead. It uses only the rigid take itself, never its spine.

    Calibrated columns are also *rig-independent*: each log map is expressed in the body's
    axes (rotated by the joint's mean world orientation in the root-normalised frame), and each
    ``ω``/``ω̇`` by its parent's. Rigs choose their joint frames freely (Bandai Namco's bones
    run along their local X, CMU's and a C3D fit's are upright); a constant change of joint
    frames ``q_j -> C_p* q_j C_j`` rotates the raw log map by ``C_j*`` and ``ω`` by ``C_p*``,
    which these rotations undo exactly, so a model trained on one rig reads another's motion
    as the same movement (tested with random frame changes). Without ``calibrate`` the raw log
    maps are kept, in the rig's own frames.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    if motion.n_joints != 17:
        motion = reduce_to_standard(motion)
    norm, removed = normalize_root(motion)
    assert isinstance(norm, Motion)
    dt = motion.frame_time
    T = motion.n_frames
    heading = _heading_quat(removed.yaw)
    v, a = _linear_dynamics(removed.translation, dt)
    hc = rot.conjugate(heading)
    parts = [tau * rot.rotate(hc, v), tau * tau * rot.rotate(hc, a)]
    q = rot.canonicalize(norm.rotations)
    if calibrate:
        M = np.stack([rot.mean(q[:, j]) for j in range(q.shape[1])])
        rel = rot.canonicalize(rot.multiply(rot.conjugate(M)[None], q))
        joint_axes, parent_axes = _mean_world_frames(norm)
        parts.append(rot.rotate(joint_axes[None], rot.log(rel)).reshape(T, -1))
    else:
        parts.append(rot.log(q).reshape(T, -1))
    if dynamics:
        w, wd = _rotation_dynamics(q, dt)
        if calibrate:
            w, wd = rot.rotate(parent_axes[None], w), rot.rotate(parent_axes[None], wd)
        parts += [tau * w.reshape(T, -1), tau * tau * wd.reshape(T, -1)]
    return np.concatenate(parts, axis=1), norm, removed


def _mean_world_frames(norm: Motion) -> tuple[FloatArray, FloatArray]:
    """Eigen-mean world rotation (J, 4) of every joint of a root-normalised take, and of its
    parent (identity for a root): the axes :func:`rigid_features` expresses its columns in."""
    _, W = forward_kinematics(norm.skeleton.parents, norm.rotations, norm.translations)
    joint = np.stack([rot.mean(W[:, j]) for j in range(W.shape[1])])
    ident = np.array([1.0, 0.0, 0.0, 0.0])
    parent = np.stack([joint[p] if p >= 0 else ident for p in norm.skeleton.parents])
    return joint, parent


def _quarter_turns() -> FloatArray:
    """The 24 rotations (24, 4) that map coordinate axes onto signed coordinate axes."""
    mats = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            m[range(3), perm] = signs
            if np.linalg.det(m) > 0:
                mats.append(m)
    return rot.from_matrix(np.stack(mats))


_QUARTER_TURNS = _quarter_turns()


def pelvis_convention(motion: Motion) -> FloatArray:
    """The rig's choice of pelvis axes (4,): the quarter turn nearest the anatomical frame.

    ``motion`` has the 17-joint standard skeleton. The anatomical pelvis frame (X left, Y up,
    Z forward, as the root-normalised body faces +Z) is read from the skeleton's *offsets*,
    which do not depend on the posture: up along the thorax offset, left from the right to the
    left femur. A C3D fit and the CMU and Character Creator rigs keep it upright (identity);
    Bandai Namco's pelvis has its local X up. The spine hangs from ``Q ∘ C*``
    (:func:`spine_frame`), so its base means the same on every rig. Only whole quarter turns
    are removed: a fit's tilt of the thorax offset (up to 13 degrees on the CMU captures)
    stays in the data.
    """
    off = np.asarray(motion.skeleton.offsets, dtype=np.float64)
    up = off[1]
    left = off[11] - off[14]
    if np.linalg.norm(up) < 1e-12 or np.linalg.norm(left) < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    up = up / np.linalg.norm(up)
    left = left - up * float(left @ up)
    if np.linalg.norm(left) < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    left = left / np.linalg.norm(left)
    # Columns: the anatomical axes in pelvis-local coordinates; its inverse maps local to
    # anatomical, which is what the pelvis's world rotation does for an upright body.
    frame = rot.conjugate(rot.from_matrix(np.column_stack([left, up, np.cross(left, up)])))
    return np.asarray(_QUARTER_TURNS[int(np.argmax(np.abs(_QUARTER_TURNS @ frame)))])


def spine_frame(motion: Motion, root_rotations: ArrayLike) -> FloatArray:
    """Pelvis frames ``G_0`` (T, 4) the spine hangs from: ``root_rotations`` with the rig's
    pelvis convention (:func:`pelvis_convention` of ``motion``'s skeleton) removed."""
    c = rot.conjugate(pelvis_convention(motion))
    return rot.normalize(rot.multiply(np.asarray(root_rotations, dtype=np.float64), c[None]))


def spine_from_bvh(
    motion: Motion, joints: Sequence[str] | None = None
) -> tuple[Motion, FloatArray, tuple[int, ...]]:
    """Rigid 17-joint input and the rig's spine joints as the deformable chain (8.1.2, BVH path).

    Joints that coincide with the previous one at rest are skipped. Returns
    ``(reduce_to_standard(motion), points (T, K, 3), parents)``; the chain is a simple path
    from the pelvis joint to the head (:data:`BVH_SPINE_JOINTS` for known rigs). A BVH rig has
    fixed bone lengths, so its ratios stay 1 and only the bend is learned.
    """
    from motionlab.kinematics import detect_rig

    if joints is None:
        key = detect_rig(motion.skeleton)
        if key not in BVH_SPINE_JOINTS:
            raise ValueError(f"no spine joints known for rig {key!r}; pass joints=")
        joints = BVH_SPINE_JOINTS[key]
    from motionlab.kinematics import rest_positions

    sk = motion.skeleton
    rest = rest_positions(sk)
    idx: list[int] = []
    for j in (sk.index(n) for n in joints):
        # A joint sitting on its predecessor (CMU's LowerBack on Hips) adds no segment.
        if not idx or np.linalg.norm(rest[j] - rest[idx[-1]]) > 1e-6:
            idx.append(j)
    pos, _ = forward_kinematics(sk.parents, motion.rotations, motion.translations)
    parents = (-1, *range(len(idx) - 1))
    return reduce_to_standard(motion), pos[:, idx], parents


# ------------------------------------------------------------------------------- templates


def trunk_scale(motion: Motion) -> float:
    """Trunk size of a rigid 17-joint skeleton in metres: ``|PELVIS->THORAX| + |THORAX->HEAD|``.

    The rest offsets of the rigid fit are fixed bone lengths, so this is one number per take
    that any rigid skeleton (C3D fit, CMU or Bandai BVH after reduction) provides.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    sk = motion.skeleton if motion.n_joints == 17 else reduce_to_standard(motion).skeleton
    off = np.asarray(sk.offsets, dtype=np.float64)
    s = float(np.linalg.norm(off[1]) + np.linalg.norm(off[2]))
    if not np.isfinite(s) or s <= 0:
        raise ValueError("the skeleton's trunk (PELVIS->THORAX->HEAD) has zero length")
    return s


# ------------------------------------------------------------------- rigid-trunk anchoring


def trunk_line(motion: Motion, positions: ArrayLike | None = None) -> FloatArray:
    """The rigid trunk line (T, 3): THORAX minus PELVIS position, in ``motion``'s axes.

    ``motion`` is a rigid body with the 17 standard joints (others are reduced first); the line
    comes from its own forward kinematics, never from a spine capture. ``positions`` are those
    world positions (T, 17, 3) when the caller has already computed them.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    if positions is None:
        if motion.n_joints != 17:
            motion = reduce_to_standard(motion)
        sk = motion.skeleton
        positions, _ = forward_kinematics(sk.parents, motion.rotations, motion.translations)
    pos = np.asarray(positions, dtype=np.float64)
    if pos.shape != (motion.n_frames, 17, 3):
        raise ValueError(f"positions must have shape ({motion.n_frames}, 17, 3); got {pos.shape}")
    return pos[:, 1] - pos[:, 0]


def trunk_frame(line: ArrayLike, root_rotations: ArrayLike) -> FloatArray:
    """Axes (T, 3, 3) of the trunk frame, as matrix columns: Y along the rigid trunk line
    (:func:`trunk_line`), X the spine frame's X (``root_rotations``, :func:`spine_frame`) made
    perpendicular to it, Z = X x Y."""
    u = np.asarray(line, dtype=np.float64)
    Q = np.asarray(root_rotations, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 3 or Q.shape != (u.shape[0], 4):
        raise ValueError(
            f"line must be (T, 3) and root_rotations (T, 4); got {u.shape} and {Q.shape}"
        )
    if np.any(np.linalg.norm(u, axis=-1) < 1e-12):
        raise ValueError("the rigid thorax sits on the pelvis: the trunk line has zero length")
    y = _unit(u)
    x = rot.rotate(Q, np.array([1.0, 0.0, 0.0]))
    x = x - np.sum(x * y, axis=-1, keepdims=True) * y
    if np.any(np.linalg.norm(x, axis=-1) < 1e-9):
        raise ValueError("the rigid trunk line lies along the pelvis's left-right axis")
    x = _unit(x)
    return np.stack([x, y, np.cross(x, y)], axis=-1)


@dataclass(frozen=True, eq=False)
class SpineAnchors:
    """The spine template turned onto each body's own rigid trunk line (8.3 step 6).

    ``coords`` (K, 3) place every control point in the trunk frame (:func:`trunk_frame`:
    pelvis at the origin, Y along the rigid pelvis -> thorax line) in units of the body's
    :func:`trunk_scale`. For a target, the points are placed on *its* trunk line frame by frame
    and the base is fitted to them (:meth:`base_for`), so the base follows how that body
    carries its trunk while nothing of its spine is used; only the trunk line's direction and
    the trunk size enter, both of which every rig provides (joint axes differ between rigs,
    and where a rig puts its thorax joint along the back differs too). The thorax hangs from
    the pelvis by a fixed offset, so in the spine frame the trunk line is constant: the base is
    the template turned onto the direction of the body's pelvis -> thorax offset (for a C3D
    fit, the median over the take of where the thorax sits on the pelvis, which carries the
    subject's posture and marker placement).

    Why: :func:`rigid_features` describes a take relative to its own mean pose, so a base that
    is the same for every take leaves a take's mean spine posture unexplained. On the CMU
    captures the mean C7 position in the pelvis frame spreads over 17 % of the trunk size
    between takes; placed on the trunk line, the final method's error on held-out subjects fell
    by about a quarter (see ``BENCHMARKS.md``). A richer variant anchoring the upper
    points on a thorax -> head frame did no better and moved with where a rig's thorax and
    head joints sit, which BVH rigs and C3D fits place differently.
    """

    parents: IntArray
    coords: FloatArray
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        p = np.asarray(self.parents, dtype=np.int64)
        c = np.asarray(self.coords, dtype=np.float64)
        if c.shape != (p.shape[0], 3) or not np.all(np.isfinite(c)):
            raise ValueError(f"coords must be finite with shape ({p.shape[0]}, 3)")
        object.__setattr__(self, "parents", p)
        object.__setattr__(self, "coords", c)
        object.__setattr__(self, "names", tuple(self.names))

    @classmethod
    def fit(cls, takes: Sequence[SpineTake]) -> SpineAnchors:
        """Mean trunk-frame coordinates of every point: per take over frames, then per
        subject, subjects weighing equally."""
        if not takes or any(t.trunk_line is None for t in takes):
            raise ValueError("anchoring needs takes with their rigid trunk line")
        by_subject: dict[str, list[FloatArray]] = {}
        for t in takes:
            A = trunk_frame(t.trunk_line, t.root_rotations)  # type: ignore[arg-type]
            c = np.einsum("tji,tkj->tki", A, t.points - t.points[:, :1]) / t.trunk_scale
            by_subject.setdefault(t.subject or t.name, []).append(c.mean(axis=0))
        coords = np.mean([np.mean(v, axis=0) for v in by_subject.values()], axis=0)
        coords[0] = 0.0
        return cls(takes[0].base.parents, coords, takes[0].base.names)

    def points(self, line: ArrayLike, root_rotations: ArrayLike, scale: float) -> FloatArray:
        """Template control points (T, K, 3) on a trunk line, pelvis at the origin."""
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"trunk scale must be positive; got {scale}")
        A = trunk_frame(line, root_rotations)
        return np.einsum("tij,kj->tki", A, self.coords) * scale

    def base_for(self, line: ArrayLike, root_rotations: ArrayLike, scale: float) -> SpineBase:
        """The base (:func:`fit_base`: median lengths and directions) of the placed points."""
        Q = np.asarray(root_rotations, dtype=np.float64)
        P = self.points(line, Q, scale)
        return fit_base(P, Q, self.parents.tolist(), self.names)


@dataclass(frozen=True, eq=False)
class SpineTemplate:
    """A rest-pose template of the deformable spine (8.3 step 6).

    8.3 reconstructs the spine by forward kinematics "from a rest-pose template of the target
    skeleton". A take reconstructed from a rigid skeleton has no spine markers, so its base
    cannot be fitted to itself. The template keeps the training subjects' spine in two forms:

    * ``anchors`` (:class:`SpineAnchors`, the default whenever the takes carry their rigid
      trunk line): each control point's place in the frame of the rigid trunk line;
      :meth:`base_for` a take or a motion fits the base to the points placed on *its* trunk
      line, so the base follows how the target carries its trunk;
    * the average base with rest lengths divided by each subject's :func:`trunk_scale`
      (``unit_lengths``) and the eigen mean of their base rotations, scaled to a trunk size:
      what :meth:`base_for` gives for a bare number, or when there are no anchors.

    Fitting the base per take to its own spine instead (the old default) leaks the test take's
    median spine into its decoding and gives every take a different origin for its ratios and
    rotations, so the same rigid pose maps to different outputs in different takes.
    """

    parents: IntArray
    unit_lengths: FloatArray
    rest_rotations: FloatArray
    names: tuple[str, ...] = ()
    anchors: SpineAnchors | None = None

    def __post_init__(self) -> None:
        # Validate through SpineBase (same rules).
        SpineBase(self.parents, self.unit_lengths, self.rest_rotations, self.names)
        object.__setattr__(self, "parents", np.asarray(self.parents, dtype=np.int64))
        object.__setattr__(self, "unit_lengths", np.asarray(self.unit_lengths, dtype=float))
        object.__setattr__(self, "rest_rotations", rot.normalize(self.rest_rotations))
        if self.anchors is not None and not np.array_equal(self.anchors.parents, self.parents):
            raise ValueError("the anchors must have the template's chain (parents)")

    @classmethod
    def fit(cls, takes: Sequence[SpineTake], anchored: bool = True) -> SpineTemplate:
        """Average the takes' own bases (per take, subject-scaled); subjects weigh equally.

        With ``anchored`` (default) and every take carrying its trunk line, also fit the
        :class:`SpineAnchors` that :meth:`base_for` then uses for takes and motions.
        """
        if not takes:
            raise ValueError("takes must not be empty")
        par = takes[0].base.parents
        if any(not np.array_equal(t.base.parents, par) for t in takes):
            raise ValueError("all takes must have the same chain (parents)")
        by_subject: dict[str, list[SpineTake]] = {}
        for t in takes:
            by_subject.setdefault(t.subject or t.name, []).append(t)
        L, B = [], []
        for group in by_subject.values():
            L.append(np.mean([t.base.rest_lengths / t.trunk_scale for t in group], axis=0))
            B.append(np.stack([rot.mean(np.stack([t.base.rest_rotations[s] for t in group]))
                               for s in range(par.shape[0] - 1)]))  # fmt: skip
        Bs = np.stack(B)
        mean_rot = np.stack([rot.mean(Bs[:, s]) for s in range(Bs.shape[1])])
        anchors = None
        if anchored and all(t.trunk_line is not None for t in takes):
            anchors = SpineAnchors.fit(takes)
        return cls(par, np.mean(L, axis=0), mean_rot, takes[0].base.names, anchors)

    def base_for(self, scale: float | SpineTake | Motion) -> SpineBase:
        """The base of a target: a take or a motion (anchored when possible) or a trunk size."""
        if self.anchors is not None:
            if isinstance(scale, SpineTake) and scale.trunk_line is not None:
                return self.anchors.base_for(
                    scale.trunk_line, scale.root_rotations, scale.trunk_scale
                )
            if isinstance(scale, Motion):
                rigid = scale if scale.n_joints == 17 else reduce_to_standard(scale)
                pos, W = forward_kinematics(
                    rigid.skeleton.parents, rigid.rotations, rigid.translations
                )
                Q = spine_frame(rigid, W[:, 0])
                return self.anchors.base_for(trunk_line(rigid, pos), Q, trunk_scale(rigid))
        if isinstance(scale, SpineTake):
            s = scale.trunk_scale
        elif isinstance(scale, Motion):
            s = trunk_scale(scale)
        else:
            s = float(scale)
        if not (np.isfinite(s) and s > 0):
            raise ValueError(f"trunk scale must be positive; got {s}")
        return SpineBase(self.parents, self.unit_lengths * s, self.rest_rotations, self.names)


def rebase(take: SpineTake, base: SpineBase | SpineTemplate) -> SpineTake:
    """The take re-encoded against another base (a :class:`SpineTemplate` is scaled to it)."""
    b = base.base_for(take) if isinstance(base, SpineTemplate) else base
    if not isinstance(b, SpineBase) or b.n_points != take.base.n_points:
        raise ValueError("base must be a SpineBase or SpineTemplate of the take's chain")
    rep = encode(take.points, take.root_rotations, b, take.rep.frame_time)
    return SpineTake(
        take.name, take.subject, take.X, rep, b, take.points, take.root_rotations, take.removed,
        take.trunk_scale, take.mirrored, take.trunk_line,
    )  # fmt: skip


# ------------------------------------------------------------------------------- datasets


@dataclass(frozen=True, eq=False)
class SpineTake:
    """One take ready for learning: inputs, spine outputs and what decoding needs.

    ``points`` are the true control points and ``root_rotations`` the pelvis frames, both in
    the normalised (root-removed, facing +Z) coordinates, so the pelvis sits at the origin.
    ``trunk_scale`` is the rigid skeleton's trunk size in metres (:func:`trunk_scale`), the
    only body measure a take without spine markers offers for scaling a template base.
    ``mirrored`` marks a left/right mirrored copy made for training (:func:`take_from_markers`
    with ``mirror=True``): train on it, never test on it. ``trunk_line`` (T, 3) is the rigid
    body's :func:`trunk_line` in the same coordinates as ``points``, on which a template is
    placed (:class:`SpineAnchors`); None for takes built without it.
    """

    name: str
    subject: str
    X: FloatArray
    rep: SpineRepresentation
    base: SpineBase
    points: FloatArray
    root_rotations: FloatArray
    removed: RootTransform
    trunk_scale: float = 1.0
    mirrored: bool = False
    trunk_line: FloatArray | None = None

    @property
    def n_frames(self) -> int:
        return int(self.X.shape[0])


def _make_take(
    name: str, subject: str, rigid: Motion, points: FloatArray, parents: Sequence[int],
    names: Sequence[str], tau: float, base: SpineBase | None, mirrored: bool = False,
) -> SpineTake:  # fmt: skip
    X, norm, removed = rigid_features(rigid, tau)
    heading = _heading_quat(removed.yaw)[:, None]
    P = rot.rotate(rot.conjugate(heading), points - removed.translation[:, None])
    Q = spine_frame(norm, norm.rotations[:, 0])  # root local rotation = its world rotation
    b = base or fit_base(P, Q, parents, names)
    rep = encode(P, Q, b, rigid.frame_time)
    line = trunk_line(norm)
    return SpineTake(name, subject, X, rep, b, P, Q, removed, trunk_scale(norm), mirrored, line)


def take_from_markers(
    markers: MarkerData,
    markerset: MarkerSet | None = None,
    name: str = "",
    subject: str = "",
    tau: float = DEFAULT_TAU,
    base: SpineBase | None = None,
    mirror: bool = False,
) -> SpineTake:
    """A :class:`SpineTake` from a raw capture: rigid fit for the input, trunk markers as output.

    With ``mirror`` the take is built from the left/right mirrored capture
    (:func:`~.markersets.mirror_markers`): training data of the same movement done with the
    other side, marked ``mirrored``. The rigid skeleton is refitted to the mirrored markers, so
    its joint frames follow the marker set's own conventions.
    """
    ms = markerset or detect_marker_set(markers.labels)
    if mirror:
        markers = mirror_markers(markers, ms)
    rigid = fit_rigid_skeleton(markers, ms)
    pts = spine_chain(markers, ms)
    return _make_take(
        name, subject, rigid, pts, ms.chain_parents, ms.chain_names, tau, base, mirror
    )


def take_from_bvh(
    motion: Motion, name: str = "", subject: str = "", tau: float = DEFAULT_TAU
) -> SpineTake:
    """A :class:`SpineTake` from a BVH rig with a multi-joint spine (:func:`spine_from_bvh`)."""
    rigid, pts, parents = spine_from_bvh(motion)
    return _make_take(name, subject, rigid, pts, parents, (), tau, None)


@dataclass(frozen=True, eq=False)
class SpineDataset:
    """Frames of several takes stacked for learning: ``X`` (N, F), ``Y`` (N, D).

    ``take_index`` / ``frame_index`` (N,) say where each row came from, so predictions can be
    decoded with their take's base and pelvis frames; ``subjects`` (N,) allow subject-wise
    splits.
    """

    X: FloatArray
    Y: FloatArray
    take_index: IntArray
    frame_index: IntArray
    takes: tuple[SpineTake, ...]
    layout: OutputLayout
    tau: float = DEFAULT_TAU

    @property
    def subjects(self) -> NDArray[np.str_]:
        return np.array([self.takes[t].subject for t in self.take_index])

    def subset(self, rows: ArrayLike) -> SpineDataset:
        r = np.asarray(rows)
        return SpineDataset(
            self.X[r], self.Y[r], self.take_index[r], self.frame_index[r], self.takes,
            self.layout, self.tau,
        )  # fmt: skip

    def decode(self, Y: ArrayLike | None = None) -> FloatArray:
        """Control points (N, K, 3) of output rows ``Y`` (default the true ones), pelvis at 0."""
        Y = self.Y if Y is None else np.asarray(Y, dtype=np.float64)
        if Y.shape[0] != self.X.shape[0] or Y.shape[1] < 4 * self.layout.n_segments:
            raise ValueError(
                f"Y must have shape ({self.X.shape[0]}, >= {4 * self.layout.n_segments})"
            )
        S = self.layout.n_segments
        out = np.empty((Y.shape[0], S + 1, 3))
        L = Y[:, self.layout.lengths]
        R = rot.exp(Y[:, self.layout.rotations].reshape(-1, S, 3))
        for t in np.unique(self.take_index):
            rows = np.flatnonzero(self.take_index == t)
            take = self.takes[t]
            Q = take.root_rotations[self.frame_index[rows]]
            out[rows] = decode((L[rows], R[rows]), take.base, np.zeros((rows.size, 3)), Q)
        return out


def make_dataset(
    takes: Sequence[SpineTake],
    step: int = 1,
    dynamics: bool = True,
    template: SpineTemplate | None = None,
) -> SpineDataset:
    """Stack takes into a :class:`SpineDataset`, keeping every ``step``-th frame.

    The dynamics are computed on the full-rate take first, so subsampling only thins the rows.
    With ``template`` every take is first :func:`rebase`-d on the template scaled to its trunk,
    so all takes share one origin for ratios and rotations and test takes are decoded without
    their own spine (the honest set-up for unseen subjects).
    """
    if not takes:
        raise ValueError("takes must not be empty")
    if step < 1:
        raise ValueError(f"step must be >= 1; got {step}")
    if template is not None:
        takes = [rebase(t, template) for t in takes]
    S = takes[0].rep.n_segments
    if any(t.rep.n_segments != S or t.X.shape[1] != takes[0].X.shape[1] for t in takes):
        raise ValueError("all takes must have the same chain and input layout")
    Xs, Ys, ti, fi = [], [], [], []
    for k, t in enumerate(takes):
        rows = np.arange(0, t.n_frames, step)
        Xs.append(t.X[rows])
        Ys.append(t.rep.output_vectors(dynamics=dynamics)[rows])
        ti.append(np.full(rows.size, k))
        fi.append(rows)
    return SpineDataset(
        np.concatenate(Xs), np.concatenate(Ys), np.concatenate(ti), np.concatenate(fi),
        tuple(takes), OutputLayout(S, dynamics),
    )  # fmt: skip
