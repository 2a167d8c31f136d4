"""Unit-quaternion rotation algebra (dissertation 5.3 and chapter 6).

**Convention, stated once:** a quaternion is a float array of shape ``(..., 4)`` in **w, x, y, z**
order (scalar first), exactly as the dissertation writes ``q = [q_w, q_x, q_y, q_z]`` (5.3.3).
scipy's ``Rotation`` uses x, y, z, w and three.js uses x, y, z, w; convert only at those edges
(:func:`to_scipy_order` / :func:`from_scipy_order`).

Every function is vectorised over the leading axes (numpy broadcasting between arguments),
validates its inputs with ``np.asarray`` and raises ``ValueError`` naming the offending shape or
value. Quaternions multiply as Hamilton products and act on column vectors: ``rotate(q, v)`` is
``q ∘ v ∘ q*`` (5.3.3), so ``to_matrix(multiply(p, q)) == to_matrix(p) @ to_matrix(q)``.

Euler angles use a 3-letter ``order`` of upper-case axes, e.g. ``"ZXY"``, meaning *intrinsic*
rotations as BVH channels use them: the channels ``Zrotation Xrotation Yrotation`` give
``q = qZ ∘ qX ∘ qY``, i.e. ``R = Rz @ Rx @ Ry`` (scipy's upper-case, intrinsic convention).

Tangent-space conventions (5.3.4, 6.1): for ``q = (cos(θ/2), sin(θ/2) n)``, :func:`log` returns
``θ/2 · n`` (half the rotation vector) and :func:`exp` is its inverse. :func:`to_rotvec` returns the
full rotation vector ``θ · n``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "IDENTITY",
    "align_hemisphere",
    "angular_acceleration",
    "angular_velocity",
    "canonicalize",
    "chordal_distance",
    "conjugate",
    "continuous_euler",
    "distance",
    "exp",
    "from_axis_angle",
    "from_euler",
    "from_matrix",
    "from_rotvec",
    "from_scipy_order",
    "gaussian_density",
    "identity",
    "inverse",
    "log",
    "log_at",
    "mahalanobis",
    "mean",
    "multiply",
    "normalize",
    "rotate",
    "slerp",
    "slime",
    "tangent_covariance",
    "to_axis_angle",
    "to_euler",
    "to_matrix",
    "to_rotvec",
    "to_scipy_order",
]

FloatArray = NDArray[np.float64]

#: The identity rotation, ``[1, 0, 0, 0]`` in w, x, y, z order.
IDENTITY: FloatArray = np.array([1.0, 0.0, 0.0, 0.0])
IDENTITY.setflags(write=False)

_AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}


# ----------------------------------------------------------------------------------- validation


def _as_quat(q: ArrayLike, name: str = "q") -> FloatArray:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 4:
        raise ValueError(f"{name} must have shape (..., 4) in w, x, y, z order; got {arr.shape}")
    return arr


def _as_vec3(v: ArrayLike, name: str = "v") -> FloatArray:
    arr = np.asarray(v, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3); got {arr.shape}")
    return arr


def _check_order(order: str) -> tuple[int, int, int]:
    if not isinstance(order, str) or len(order) != 3 or any(c not in _AXIS_INDEX for c in order):
        raise ValueError(
            f"order must be 3 upper-case axes from 'XYZ' (intrinsic, as in BVH), e.g. 'ZXY'; "
            f"got {order!r}"
        )
    a, b, c = (_AXIS_INDEX[ch] for ch in order)
    if a == b or b == c:
        raise ValueError(f"order {order!r} repeats an axis in consecutive positions")
    return a, b, c


# ------------------------------------------------------------------------------- group algebra


def identity(shape: int | tuple[int, ...] = ()) -> FloatArray:
    """Identity quaternions of the given leading ``shape`` (result ``shape + (4,)``)."""
    shape_t = (shape,) if isinstance(shape, int) else tuple(shape)
    out = np.zeros((*shape_t, 4))
    out[..., 0] = 1.0
    return out


def multiply(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Hamilton product ``p ∘ q`` (6.1): apply ``q`` first, then ``p`` (column-vector convention).

    ``w = w1 w2 - v1·v2``, ``v = w1 v2 + w2 v1 + v1 x v2``. Broadcasts over leading axes.
    """
    p = _as_quat(p, "p")
    q = _as_quat(q, "q")
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(np.broadcast_shapes(p.shape, q.shape))
    out[..., 0] = pw * qw - px * qx - py * qy - pz * qz
    out[..., 1] = pw * qx + px * qw + py * qz - pz * qy
    out[..., 2] = pw * qy - px * qz + py * qw + pz * qx
    out[..., 3] = pw * qz + px * qy - py * qx + pz * qw
    return out


def conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``q* = (w, -v)``; for unit quaternions this is the inverse (5.3.3)."""
    q = _as_quat(q)
    out = -q
    out[..., 0] = q[..., 0]
    return out


def inverse(q: ArrayLike) -> FloatArray:
    """Inverse ``q* / |q|²``, valid for non-unit quaternions too."""
    q = _as_quat(q)
    n2 = np.sum(q * q, axis=-1, keepdims=True)
    if np.any(n2 == 0.0):
        raise ValueError("cannot invert a zero quaternion")
    return conjugate(q) / n2


def normalize(q: ArrayLike) -> FloatArray:
    """Scale to unit length, pushing drifted quaternions back onto S(3) (5.3.3).

    Raises ``ValueError`` for zero-length (or non-finite) input rather than returning NaN.
    """
    q = _as_quat(q)
    n = np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
    if not np.all(np.isfinite(n)) or np.any(n == 0.0):
        raise ValueError("cannot normalize a zero-length or non-finite quaternion")
    return q / n


def canonicalize(q: ArrayLike) -> FloatArray:
    """Pick the representative with ``w >= 0`` of each antipodal pair ``±q`` (same rotation)."""
    q = _as_quat(q)
    return np.where(q[..., :1] < 0.0, -q, q)


def align_hemisphere(q: ArrayLike, reference: ArrayLike) -> FloatArray:
    """Flip each ``q`` to the hemisphere of ``reference`` (``q · reference >= 0``, 6.1.2).

    Needed before slerp, blending and averaging so that the short geodesic is used.
    """
    q = _as_quat(q)
    reference = _as_quat(reference, "reference")
    dot = np.sum(q * reference, axis=-1, keepdims=True)
    return np.where(dot < 0.0, -q, q)


def rotate(q: ArrayLike, v: ArrayLike) -> FloatArray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4): ``q ∘ v ∘ q*`` (5.3.3).

    Uses the expansion ``v + w t + u x t`` with ``t = 2 u x v`` (about half the flops of two
    Hamilton products). Broadcasts ``q`` against ``v``.
    """
    q = _as_quat(q)
    v = _as_vec3(v)
    w, ux, uy, uz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    out = np.empty((*np.broadcast_shapes(q.shape[:-1], v.shape[:-1]), 3))
    out[..., 0] = vx + w * tx + (uy * tz - uz * ty)
    out[..., 1] = vy + w * ty + (uz * tx - ux * tz)
    out[..., 2] = vz + w * tz + (ux * ty - uy * tx)
    return out


# ------------------------------------------------------------------------------ conversions


def to_scipy_order(q: ArrayLike) -> FloatArray:
    """w, x, y, z -> x, y, z, w (scipy ``Rotation.from_quat``, three.js)."""
    q = _as_quat(q)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def from_scipy_order(q_xyzw: ArrayLike) -> FloatArray:
    """x, y, z, w (scipy ``Rotation.as_quat``, three.js) -> w, x, y, z."""
    q = _as_quat(q_xyzw, "q_xyzw")
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def from_axis_angle(axis: ArrayLike, angle: ArrayLike, degrees: bool = False) -> FloatArray:
    """Quaternion ``(cos(θ/2), sin(θ/2) n)`` for a rotation by ``angle`` about ``axis`` (5.3.4).

    ``axis`` (..., 3) need not be unit length (it is normalised; a zero axis raises);
    ``angle`` (...) broadcasts against the leading axes of ``axis``.
    """
    ax = _as_vec3(axis, "axis")
    ang = np.asarray(angle, dtype=np.float64)
    if degrees:
        ang = np.deg2rad(ang)
    n = np.linalg.norm(ax, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ValueError("axis must be non-zero")
    half = 0.5 * ang[..., None]
    shape = np.broadcast_shapes(ax.shape[:-1], ang.shape)
    out = np.empty((*shape, 4))
    out[..., :1] = np.cos(half)
    out[..., 1:] = np.sin(half) * ax / n
    return out


def to_axis_angle(q: ArrayLike, degrees: bool = False) -> tuple[FloatArray, FloatArray]:
    """Unit axis (..., 3) and angle (...) in ``[0, π]`` of each rotation.

    The antipodal representative with ``w >= 0`` is used, so the angle is the short one. For the
    identity (axis undefined) the axis returned is ``(1, 0, 0)``.
    """
    q = canonicalize(_as_quat(q))
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    safe = s > 0.0
    axis = np.where(safe[..., None], v / np.where(safe, s, 1.0)[..., None], [1.0, 0.0, 0.0])
    if degrees:
        angle = np.rad2deg(angle)
    return axis, angle


def from_rotvec(rotvec: ArrayLike) -> FloatArray:
    """Quaternion from a rotation vector ``θ n`` (full angle), i.e. ``exp(rotvec / 2)``."""
    return exp(0.5 * _as_vec3(rotvec, "rotvec"))


def to_rotvec(q: ArrayLike) -> FloatArray:
    """Rotation vector ``θ n`` with ``θ`` in ``[0, π]`` (shortest representative)."""
    return 2.0 * log(canonicalize(_as_quat(q)))


def to_matrix(q: ArrayLike) -> FloatArray:
    """3x3 rotation matrices (..., 3, 3) acting on column vectors; ``q`` is normalised first."""
    q = normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty((*q.shape[:-1], 3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y - w * z)
    out[..., 0, 2] = 2.0 * (x * z + w * y)
    out[..., 1, 0] = 2.0 * (x * y + w * z)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z - w * x)
    out[..., 2, 0] = 2.0 * (x * z - w * y)
    out[..., 2, 1] = 2.0 * (y * z + w * x)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def from_matrix(matrix: ArrayLike) -> FloatArray:
    """Unit quaternions (w >= 0) from rotation matrices (..., 3, 3).

    Shepperd's method: take the largest of ``4w², 4x², 4y², 4z²`` (read from the trace and the
    diagonal) as the pivot so the division is never by a small number, which keeps it exact
    near 180-degree rotations where the trace formula alone breaks down.
    """
    m = np.asarray(matrix, dtype=np.float64)
    if m.ndim < 2 or m.shape[-2:] != (3, 3):
        raise ValueError(f"matrix must have shape (..., 3, 3); got {m.shape}")
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    cands = np.stack(
        [
            1.0 + m00 + m11 + m22,
            1.0 + m00 - m11 - m22,
            1.0 - m00 + m11 - m22,
            1.0 - m00 - m11 + m22,
        ],
        axis=-1,
    )
    pivot = np.argmax(cands, axis=-1)
    big = np.sqrt(np.maximum(np.take_along_axis(cands, pivot[..., None], -1)[..., 0], 1e-300))
    # Each row: the quaternion scaled by 4 * (pivot component), written from off-diagonals.
    d21 = m[..., 2, 1] - m[..., 1, 2]
    d02 = m[..., 0, 2] - m[..., 2, 0]
    d10 = m[..., 1, 0] - m[..., 0, 1]
    s01 = m[..., 0, 1] + m[..., 1, 0]
    s02 = m[..., 0, 2] + m[..., 2, 0]
    s12 = m[..., 1, 2] + m[..., 2, 1]
    rows = np.stack(
        [
            np.stack([cands[..., 0], d21, d02, d10], axis=-1),
            np.stack([d21, cands[..., 1], s01, s02], axis=-1),
            np.stack([d02, s01, cands[..., 2], s12], axis=-1),
            np.stack([d10, s02, s12, cands[..., 3]], axis=-1),
        ],
        axis=-2,
    )
    q = (
        np.take_along_axis(rows, pivot[..., None, None], axis=-2)[..., 0, :]
        / (2.0 * big)[..., None]
    )
    return canonicalize(normalize(q))


def _axis_quat(axis: int, angle: FloatArray) -> FloatArray:
    out = np.zeros((*angle.shape, 4))
    out[..., 0] = np.cos(0.5 * angle)
    out[..., 1 + axis] = np.sin(0.5 * angle)
    return out


def from_euler(angles: ArrayLike, order: str, degrees: bool = False) -> FloatArray:
    """Quaternions from intrinsic Euler angles (5.3.2), as BVH channels define them.

    ``angles`` (..., 3) holds the angle for each letter of ``order`` in turn; ``order="ZXY"``
    gives ``q = qZ(a0) ∘ qX(a1) ∘ qY(a2)`` (``R = Rz Rx Ry``). All 12 orders (6 Tait-Bryan such
    as ``"XYZ"``, 6 proper Euler such as ``"ZXZ"``) are accepted.
    """
    a, b, c = _check_order(order)
    ang = _as_vec3(angles, "angles")
    if degrees:
        ang = np.deg2rad(ang)
    q = multiply(_axis_quat(a, ang[..., 0]), _axis_quat(b, ang[..., 1]))
    return multiply(q, _axis_quat(c, ang[..., 2]))


def to_euler(q: ArrayLike, order: str, degrees: bool = False) -> FloatArray:
    """Intrinsic Euler angles (..., 3) for ``order``, the inverse of :func:`from_euler`.

    Ranges match scipy: first and third angle in ``(-π, π]``; the middle one in ``[-π/2, π/2]``
    for Tait-Bryan orders and ``[0, π]`` for proper Euler orders. At gimbal lock (middle angle at
    its limit) the decomposition is not unique; the third angle is then set to 0, which is why
    Euler angles are unsafe for averaging or learning (chapter 6 introduction).
    """
    a, b, c = _check_order(order)
    R = to_matrix(q)
    proper = a == c
    if proper:
        c = 3 - a - b  # the axis not named, used to read the matrix
    # +1 for cyclic (X->Y->Z) axis sequences, -1 for anti-cyclic; the relabelled coordinate
    # frame of an anti-cyclic sequence is left-handed, which flips the signs of the angles.
    s = 1.0 if (b - a) % 3 == 1 else -1.0
    Raa, Rab, Rac = R[..., a, a], R[..., a, b], R[..., a, c]
    Rba, Rbb, Rbc = R[..., b, a], R[..., b, b], R[..., b, c]
    Rca, Rcb, Rcc = R[..., c, a], R[..., c, b], R[..., c, c]
    if proper:
        spread = np.hypot(Rab, Rac)  # |sin(middle)|
        mid = np.arctan2(spread, Raa)
        first = np.arctan2(Rba, -s * Rca)
        third = np.arctan2(Rab, s * Rac)
    else:
        spread = np.hypot(Raa, Rab)  # |cos(middle)|
        mid = np.arctan2(s * Rac, spread)
        first = np.arctan2(-s * Rbc, Rcc)
        third = np.arctan2(-s * Rab, Raa)
    locked = spread < 1e-9
    if np.any(locked):
        # Only the sum/difference of first and third is defined; set third = 0 and read first
        # from the middle axis column, which R_a(first) R_b(mid) leaves in the a-b plane.
        first = np.where(locked, np.arctan2(s * Rcb, Rbb), first)
        third = np.where(locked, 0.0, third)
    out = np.stack([first, mid, third], axis=-1)
    return np.rad2deg(out) if degrees else out


def continuous_euler(angles: ArrayLike, order: str, degrees: bool = False) -> FloatArray:
    """Euler angle curves ``(T, ..., 3)`` made continuous over the first axis (frames).

    :func:`to_euler` gives each frame its principal angles, so a curve that passes 180 degrees
    jumps by 360, and one whose middle angle passes its limit flips to the other of the two
    triples that give the same rotation. This "Euler filter" keeps every frame's rotation and
    picks, frame by frame, the equivalent triple nearest the previous frame's: first between
    the two branches, ``(a, b, c)`` and ``(a + pi, pi - b, c + pi)`` (``(a + pi, -b, c + pi)``
    for proper Euler orders), then by whole turns on each angle (``numpy.unwrap``). The first
    frame keeps its principal angles.
    """
    a0, _, c0 = _check_order(order)
    x = np.array(angles, dtype=np.float64)
    if x.ndim < 2 or x.shape[-1] != 3:
        raise ValueError(f"angles must have shape (T, ..., 3); got {x.shape}")
    half = 180.0 if degrees else np.pi
    turn = 2.0 * half
    if x.shape[0] < 2:
        return x
    other = np.empty_like(x)
    other[..., 0] = x[..., 0] + half
    other[..., 1] = (-x[..., 1]) if a0 == c0 else (half - x[..., 1])
    other[..., 2] = x[..., 2] + half

    def wrapped(d: FloatArray) -> FloatArray:
        return np.remainder(d + half, turn) - half  # by the nearest whole turn

    # Between consecutive frames, staying on a branch costs the same from either branch, and
    # so does crossing (the branch offsets cancel or recur in each angle's difference, up to
    # sign and whole turns). So the branch only changes at a step where crossing is nearer,
    # and each frame's branch is the parity of such steps so far.
    step = np.diff(x, axis=0)
    stay = np.sum(wrapped(step) ** 2, axis=-1)
    cross_step = other[1:] - x[:-1]
    cross = np.sum(wrapped(cross_step) ** 2, axis=-1)
    flips = np.cumsum(cross < stay, axis=0) % 2 == 1
    flipped = np.concatenate([np.zeros((1, *x.shape[1:-1]), dtype=bool), flips])
    chosen = np.where(flipped[..., None], other, x)
    # Whole turns: numpy.unwrap's rule, written out to skip its generality's cost.
    d = np.diff(chosen, axis=0)
    chosen[1:] += np.cumsum(wrapped(d) - d, axis=0)
    return chosen


# --------------------------------------------------------------------- exponential / log map


def exp(v: ArrayLike) -> FloatArray:
    """Exponential map ``e^v = (cos|v|, sin|v| v/|v|)`` from R(3) onto S(3) (5.3.4).

    ``v = θ/2 · n`` (the dissertation's convention), so ``exp`` of a vector of length ``θ/2``
    rotates by ``θ``. The ``sin|v|/|v|`` factor uses its Taylor series near 0, so ``exp(0)``
    is exactly the identity and there is no 0/0.
    """
    v = _as_vec3(v)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    small = n < 1e-4
    n_safe = np.where(small, 1.0, n)
    n2 = n * n
    sinc = np.where(small, 1.0 - n2 / 6.0 + n2 * n2 / 120.0, np.sin(n_safe) / n_safe)
    return np.concatenate([np.cos(n), sinc * v], axis=-1)


def log(q: ArrayLike) -> FloatArray:
    """Log map ``ln(q) = θ/2 · n`` for ``q = (cos(θ/2), sin(θ/2) n)`` (5.3.4, 6.1.1).

    The input is normalised; ``θ/2 = atan2(|v|, w)`` lies in ``[0, π]`` so ``|log q|`` can exceed
    ``π/2`` for ``w < 0`` (the long way round). Use :func:`log_at` / :func:`align_hemisphere`
    when the short representative is wanted. Stable at ``θ = 0`` (series) and ``θ = π``
    (``atan2`` rather than ``arccos``).
    """
    q = normalize(q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    w = q[..., :1]
    half = np.arctan2(s, w)
    # atan2(s, w) / s has no cancellation even for tiny s, so only s == 0 needs care: the
    # identity maps to 0, and -1 (a full turn, axis undefined) to pi along +x so exp inverts it.
    zero = s == 0.0
    out = np.where(zero, 0.0, half / np.where(zero, 1.0, s)) * v
    full_turn = zero[..., 0] & (w[..., 0] < 0.0)
    if np.any(full_turn):
        out[full_turn] = [np.pi, 0.0, 0.0]
    return out


def log_at(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Tangent vector of ``q`` at ``p``: ``ln(p* ∘ q)`` (chapter 6 introduction, 6.1.1).

    ``q`` is first moved to ``p``'s hemisphere so the result is the short one (``|·| <= π/2``).
    """
    p = _as_quat(p, "p")
    q = align_hemisphere(_as_quat(q), p)
    return log(multiply(conjugate(p), q))


# ------------------------------------------------------------------------------ distances


def distance(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Geodesic rotation angle between ``p`` and ``q``: ``2 arccos|p · q|`` in ``[0, π]`` (6.1.1).

    Evaluated as ``2 |ln(p* ∘ q)|`` via ``atan2`` so it stays accurate for nearly equal
    rotations, where ``arccos`` of a number close to 1 loses half the digits.
    """
    p = normalize(_as_quat(p, "p"))
    q = normalize(_as_quat(q))
    d = multiply(conjugate(p), q)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def chordal_distance(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Euclidean distance ``min(|p - q|, |p + q|)`` in R(4) (6.1.1), sign-invariant."""
    p = _as_quat(p, "p")
    q = _as_quat(q)
    return np.minimum(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))


# ---------------------------------------------------------------------------- interpolation


def slerp(q0: ArrayLike, q1: ArrayLike, alpha: ArrayLike) -> FloatArray:
    """Spherical linear interpolation ``q0 ∘ (q0* ∘ q1)^alpha`` (6.1.2).

    Evaluated as ``q0 ∘ exp(alpha ln(q0* ∘ q1))``.

    ``q1`` is moved to ``q0``'s hemisphere first (the short arc). ``alpha`` may lie outside
    ``[0, 1]``: values in ``[-2, 2]`` extrapolate along the same geodesic at constant angular
    speed, which is how the dissertation exaggerates (7.5). ``alpha`` broadcasts against the
    leading axes of ``q0``/``q1``.
    """
    q0 = normalize(_as_quat(q0, "q0"))
    q1 = normalize(_as_quat(q1, "q1"))
    alpha = np.asarray(alpha, dtype=np.float64)
    return multiply(q0, exp(alpha[..., None] * log_at(q0, q1)))


def slime(weights: ArrayLike, reference: ArrayLike, quats: ArrayLike) -> FloatArray:
    """Multi-quaternion blend ``p ∘ exp(Σ a_i ln(p* ∘ Q_i))`` in the tangent space at ``p`` (6.1.2).

    ``quats`` is (N, ..., 4) and ``weights`` (N,) or (N, ...) broadcasting against ``quats``'s
    leading axes; ``reference`` (..., 4) is ``p``. Weights need not sum to one, so the blend can
    extrapolate. Each ``Q_i`` is aligned with ``p``'s hemisphere; the map is singular only for
    quaternions orthogonal to ``p`` (rotations 180 degrees away), which human joints never reach.
    """
    quats = normalize(_as_quat(quats, "quats"))
    if quats.ndim < 2:
        raise ValueError(f"quats must have shape (N, ..., 4); got {quats.shape}")
    reference = normalize(_as_quat(reference, "reference"))
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim == 0 or w.shape[0] != quats.shape[0]:
        raise ValueError(
            f"weights must have shape (N, ...) with N = {quats.shape[0]}; got {w.shape}"
        )
    w = w.reshape(w.shape + (1,) * (quats.ndim - 1 - w.ndim))
    tangent = log_at(reference, quats)  # (N, ..., 3)
    return multiply(reference, exp(np.sum(w[..., None] * tangent, axis=0)))


# ------------------------------------------------------------------------------- statistics


def mean(
    quats: ArrayLike,
    weights: ArrayLike | None = None,
    method: Literal["eigen", "riemannian"] = "eigen",
    tol: float = 1e-12,
    max_iter: int = 100,
) -> FloatArray:
    """Mean rotation of ``quats`` (N, 4) (6.2.1); returns (4,) with ``w >= 0``.

    ``method="eigen"``: the closed form, the principal eigenvector of ``S = Σ w_i q_i q_iᵀ``
    (maximises ``Σ w_i (p · q_i)²``, i.e. minimises the summed ``1 - cos`` of the half angles).
    It is invariant to the sign of every ``q_i`` and needs no hemisphere alignment; the
    dissertation chose it for speed.

    ``method="riemannian"``: the Karcher mean minimising ``Σ w_i dist(p, q_i)²`` with the geodesic
    distance, by the fixed-point iteration ``p <- p ∘ exp(Σ w_i ln(p* ∘ q_i) / Σ w_i)`` started at
    the eigen mean (the dissertation's iteration, with the tangent space re-centred each step so
    that it converges for spread data too). Stops when the step is below ``tol`` (radians of
    ``θ/2``) or after ``max_iter`` steps.
    """
    q = _as_quat(quats, "quats")
    if q.ndim != 2 or q.shape[0] == 0:
        raise ValueError(f"quats must have shape (N, 4) with N >= 1; got {q.shape}")
    if weights is None:
        S = q.T @ q
        wsum = float(q.shape[0])
        w = None
    else:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (q.shape[0],):
            raise ValueError(f"weights must have shape ({q.shape[0]},); got {w.shape}")
        if np.any(w < 0) or not np.any(w > 0):
            raise ValueError("weights must be non-negative with a positive sum")
        S = (q * w[:, None]).T @ q
        wsum = float(w.sum())
    _, vecs = np.linalg.eigh(S)
    p = vecs[:, -1]
    p = p / np.linalg.norm(p)
    if method == "eigen":
        return canonicalize(p)
    if method != "riemannian":
        raise ValueError(f"method must be 'eigen' or 'riemannian'; got {method!r}")
    qn = normalize(q)
    for _ in range(max_iter):
        t = log_at(p, qn)
        step = (t.sum(axis=0) if w is None else w @ t) / wsum
        p = normalize(multiply(p, exp(step)))
        if np.linalg.norm(step) < tol:
            break
    return canonicalize(p)


def tangent_covariance(quats: ArrayLike, mean_q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Principal frame ``R`` and variances ``V`` of a cluster around its mean (6.2.2, Johnson).

    Each ``q_i`` is aligned to the mean's hemisphere and mapped to the tangent space at the mean,
    ``w_i = ln(M* ∘ q_i)`` (half rotation vectors); ``K = W Wᵀ / (N - 1)`` is their 3x3
    covariance and ``K = U diag(s) Uᵀ`` its eigen-decomposition (svd of a symmetric PSD matrix).

    Returns ``(R, V)``:

    * ``R`` (3, 3): the orthonormal principal axes, as *columns* (``R = U``, forced to det +1 so
      it is a rotation). The dissertation stores them as a quaternion ``r``; use
      ``from_matrix(R)``. Its Johnson covariance ``C = Rᵀ V R`` is written for row vectors; here
      ``K = R diag(V) Rᵀ`` and the whitened coordinates of a tangent vector ``x`` are ``Rᵀ x``,
      which equals ``ln(r* ∘ (M* ∘ q) ∘ r)`` because conjugating by ``r`` rotates the tangent.
    * ``V`` (3,): the variances along those axes (eigenvalues, descending), in units of
      ``(θ/2)²``. A zero entry reveals a joint with fewer than 3 degrees of freedom.
    """
    q = _as_quat(quats, "quats")
    if q.ndim != 2 or q.shape[0] < 2:
        raise ValueError(f"quats must have shape (N, 4) with N >= 2; got {q.shape}")
    m = normalize(_as_quat(mean_q, "mean"))
    if m.shape != (4,):
        raise ValueError(f"mean must have shape (4,); got {m.shape}")
    W = log_at(m, normalize(q))  # (N, 3)
    K = W.T @ W / (q.shape[0] - 1)
    vals, vecs = np.linalg.eigh(K)
    order = np.argsort(vals)[::-1]
    V = np.maximum(vals[order], 0.0)
    R = vecs[:, order]
    if np.linalg.det(R) < 0:
        R[:, 2] = -R[:, 2]
    return R, V


def _whitened(q: ArrayLike, mean_q: ArrayLike, R: ArrayLike, V: ArrayLike) -> FloatArray:
    R = np.asarray(R, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64)
    if R.shape != (3, 3):
        raise ValueError(f"R must have shape (3, 3); got {R.shape}")
    if V.shape != (3,):
        raise ValueError(f"V must have shape (3,); got {V.shape}")
    if np.any(V <= 0.0):
        raise ValueError(
            "V must be strictly positive; a zero variance means the joint has fewer degrees of "
            "freedom (6.2.2), model it in Euler angles instead"
        )
    x = log_at(mean_q, q) @ R  # coordinates in the principal frame, (..., 3)
    return x / np.sqrt(V)


def mahalanobis(q: ArrayLike, mean_q: ArrayLike, R: ArrayLike, V: ArrayLike) -> FloatArray:
    """Mahalanobis distance of ``q`` from the cluster ``(mean, R, V)`` (6.2.2), shape (...).

    ``sqrt(xᵀ V⁻¹ x)`` with ``x`` the tangent vector ``ln(M* ∘ q)`` in the principal frame ``R``.
    The dissertation prints ``‖V^{1/2} x‖``; ``V^{-1/2}`` is what makes the squared distance the
    Gaussian's exponent, which the same section states, so that is used.
    """
    return np.linalg.norm(_whitened(q, mean_q, R, V), axis=-1)


def gaussian_density(
    q: ArrayLike, mean_q: ArrayLike, R: ArrayLike, V: ArrayLike, rho: float = np.inf
) -> FloatArray:
    """Quaternion Gaussian density ``c · exp(-d²/2)`` (6.2.2), zero where ``d > rho``.

    ``d`` is :func:`mahalanobis`; ``c = 1 / ((2π)^{3/2} sqrt(det V))`` normalises over the tangent
    space R(3). ``rho`` is the cut-off, normally the largest Mahalanobis distance of any training
    quaternion, which keeps the density from claiming rotations far outside the cluster.
    """
    d = np.linalg.norm(_whitened(q, mean_q, R, V), axis=-1)
    c = 1.0 / ((2.0 * np.pi) ** 1.5 * np.sqrt(np.prod(np.asarray(V, dtype=np.float64))))
    return np.where(d <= rho, c * np.exp(-0.5 * d * d), 0.0)


# ---------------------------------------------------------------------------- time derivatives


def angular_velocity(quats: ArrayLike, dt: float) -> FloatArray:
    """Average angular velocity between successive frames along axis 0 (6.3).

    ``ω(t) = 2 ln(q_{t+1} ∘ q_t*) / dt`` in radians per second, expressed in the *world* (parent)
    frame, for ``quats`` of shape (T, ..., 4); returns (T - 1, ..., 3), entry ``t`` being the
    average over ``[t, t+1]``. Successive frames are hemisphere-aligned, so a sign flip in the
    data is not mistaken for a full turn.
    """
    q = normalize(_as_quat(quats, "quats"))
    if q.ndim < 2 or q.shape[0] < 2:
        raise ValueError(f"quats must have shape (T, ..., 4) with T >= 2; got {q.shape}")
    if not dt > 0:
        raise ValueError(f"dt must be positive; got {dt}")
    d = multiply(q[1:], conjugate(q[:-1]))
    return 2.0 * log(canonicalize(d)) / dt


def angular_acceleration(quats: ArrayLike, dt: float) -> FloatArray:
    """Angular acceleration as the difference of successive angular velocities (6.3.1).

    ``ω̇(t) = (ω(t+1) - ω(t)) / dt`` with :func:`angular_velocity`'s ``ω``, in rad/s² and the world
    frame; for ``quats`` (T, ..., 4) returns (T - 2, ..., 3), entry ``t`` centred on frame
    ``t + 1``. The dissertation also writes it as ``2 ln(q2 q1* q0 q1*)``, which equals this only
    to first order; the difference of logs is used because it is exact for the definition.
    """
    q = _as_quat(quats, "quats")
    if q.ndim < 2 or q.shape[0] < 3:
        raise ValueError(f"quats must have shape (T, ..., 4) with T >= 3; got {q.shape}")
    w = angular_velocity(q, dt)
    return (w[1:] - w[:-1]) / dt
