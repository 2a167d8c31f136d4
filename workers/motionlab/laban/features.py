"""Per-frame feature sets for Laban intensity analysis (dissertation 6.3, 7.4).

Every feature function takes a :class:`~motionlab.kinematics.Motion` and returns
``(X, frame_index)``: ``X`` is a float array ``(T', D)`` and ``frame_index`` an int array ``(T',)``
naming the frame of the input motion that row ``i`` describes, so rows of different feature sets
(and per-frame labels) can be joined on frame numbers. Inputs that are not yet the 17-joint
standard skeleton (5.2) are reduced with :func:`~motionlab.kinematics.reduce_to_standard` first;
the project's synthetic humanoid is reduced with :data:`SYNTHETIC_HUMANOID`.

Feature sets
------------
``arm_metric`` (7.4, exactly as written)
    "Assuming all rotations are in a kinematic chain and represented as local angles off of the
    parent and using the Euclidean distance metric for quaternions" (6.1.1), per arm and frame
    ``Dist_m(t) = [|R_clav(t) - R_hum(t)|², |R_hum(t) - R_rad(t)|², |R_rad(t) - R_hand(t)|²]``
    plus the same three values at ``t - 1``: 6 values per arm. ``R`` are the **local**
    quaternions of the standard skeleton. A unit quaternion and its negative are the same
    rotation, so the sign-invariant chordal distance of 6.1.1 is used:
    ``min(|p - q|², |p + q|²) = 2 - 2|p · q|`` (:func:`motionlab.rotations.chordal_distance`,
    squared). Rows describe frames ``1 .. T-1`` (frame 0 has no ``t - 1``). Columns: for each arm
    in ``sides`` order, the three distances at ``t`` then the three at ``t - 1``.
``speed`` (6.3, 6.3.1)
    Log angular speed ``log(|ω| + ω0)`` and log angular acceleration ``log(|ω̇| + a0)`` of the
    clavicle, humerus, radius and hand of each arm and of the trunk (THORAX, HEAD, local to their
    parents) plus the PELVIS in the world frame. ``ω`` is
    :func:`motionlab.rotations.angular_velocity` of the local quaternions (the joint's rotation
    relative to its parent), averaged over the two intervals around frame ``t``; ``ω̇`` is
    :func:`motionlab.rotations.angular_acceleration`, centred on ``t``. Rows describe frames
    ``1 .. T-2``. The log makes the speeds of very different movements comparable (a speed ratio
    becomes a difference) and keeps the heavy tail of accelerations from dominating the
    discriminant; ``ω0`` and ``a0`` stop rest frames from reaching ``-inf``.
``arm_metric+speed``
    Both, on the frames they share (``1 .. T-2``).
``arm_speed``
    ``speed`` without the trunk columns.
``posture``
    Trunk posture: the log maps ``ln(q) = θ/2 · n`` (5.3.4) of the THORAX and HEAD local
    quaternions, taken in the ``w >= 0`` hemisphere so ``q`` and ``-q`` give the same row; 6
    values, rows for every frame ``0 .. T-1``. A slumped chest and a dropped head are the
    visible signs of a low-intensity ("exhausted", "tired") rendition that the arms alone miss.
``speed+posture``, ``arm_speed+posture``
    The speed sets joined with ``posture`` on frames ``1 .. T-2``. ``speed+posture`` is the
    default of :class:`motionlab.laban.intensity.IntensityClassifier`: of these sets it is the
    one that transferred best from one movement to six others (see that module).

:func:`moving_mask` marks the frames whose mean arm angular speed exceeds a threshold: 7.4 notes
that "as the movement lulls to more normal and static phases, the classification, as expected,
converges", so rest frames count as neither high nor low.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from motionlab import rotations as rot
from motionlab.kinematics import (
    STANDARD_JOINTS,
    Motion,
    RigMapping,
    detect_rig,
    reduce_to_standard,
)

__all__ = [
    "ARM_CHAIN",
    "DEFAULT_FEATURES",
    "DEFAULT_MOVING_THRESHOLD",
    "FEATURE_SETS",
    "SYNTHETIC_HUMANOID",
    "arm_metric",
    "arm_speed",
    "arm_speed_features",
    "compute_features",
    "moving_mask",
    "posture_features",
    "speed_features",
    "to_standard",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Side = Literal["right", "left", "both"]
FeatureFunction = Callable[..., tuple[FloatArray, IntArray]]

#: The arm's kinematic chain from the shoulder girdle to the hand (5.2, 7.4).
ARM_CHAIN: tuple[str, ...] = ("CLAVICLE", "HUMERUS", "RADIUS", "HAND")
#: Trunk joints whose local angular speed joins the ``speed`` features.
TRUNK_JOINTS: tuple[str, ...] = ("THORAX", "HEAD")
#: Mean arm angular speed (rad/s) above which a frame counts as moving. In the Bandai Namco
#: captures held poses stay mostly below 0.15 rad/s while arm movements run at 1-3 rad/s.
DEFAULT_MOVING_THRESHOLD = 0.5
#: Offsets inside the logs of :func:`speed_features` (rad/s and rad/s²).
SPEED_FLOOR = 0.1
ACCELERATION_FLOOR = 1.0

_INDEX = {name: i for i, name in enumerate(STANDARD_JOINTS)}

#: The 20-joint figure of :mod:`motionlab.synthetic` (Hips, Spine, Chest, Neck, Head, ...);
#: ``detect_rig`` knows no rig with its names, so the mapping lives here.
SYNTHETIC_HUMANOID = RigMapping(
    name="synthetic-humanoid",
    joints={
        "PELVIS": "Hips",
        "THORAX": "Chest",
        "HEAD": "Head",
        **{
            f"{std}_{part}": f"{src}{name}"
            for std, src in (("LEFT", "Left"), ("RIGHT", "Right"))
            for part, name in (
                ("CLAVICLE", "Shoulder"),
                ("HUMERUS", "Arm"),
                ("RADIUS", "ForeArm"),
                ("HAND", "Hand"),
                ("FEMUR", "UpLeg"),
                ("TIBIA", "Leg"),
                ("FOOT", "Foot"),
            )
        },
    },
    ends={
        "headend": "Head#end",
        "lefthandend": "LeftHand#end",
        "righthandend": "RightHand#end",
        "leftfootend": "LeftToe",
        "rightfootend": "RightFoot#end",
    },
)


def to_standard(motion: Motion) -> Motion:
    """``motion`` on the 17-joint standard skeleton (5.2), reducing it if needed."""
    if not isinstance(motion, Motion):
        raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
    if motion.skeleton.names == STANDARD_JOINTS:
        return motion
    if detect_rig(motion.skeleton) is None:
        needed = set(SYNTHETIC_HUMANOID.joints.values())
        if needed <= set(motion.skeleton.names):
            return reduce_to_standard(motion, SYNTHETIC_HUMANOID)
    return reduce_to_standard(motion)


def _sides(side: str) -> tuple[str, ...]:
    if side == "both":
        return ("LEFT", "RIGHT")
    if side in ("left", "right"):
        return (side.upper(),)
    raise ValueError(f"side must be 'right', 'left' or 'both'; got {side!r}")


def _arm_joints(side: str) -> list[int]:
    return [_INDEX[f"{s}_{part}"] for s in _sides(side) for part in ARM_CHAIN]


def _check_frames(motion: Motion, minimum: int) -> None:
    if motion.n_frames < minimum:
        raise ValueError(f"motion needs at least {minimum} frames; got {motion.n_frames}")


def arm_metric(motion: Motion, side: Side = "both") -> tuple[FloatArray, IntArray]:
    """The 7.4 arm metric: squared chordal distances along each arm chain at ``t`` and ``t - 1``.

    Returns ``X`` (T - 1, 6 · arms) for frames ``1 .. T-1`` (see the module docstring for the
    exact columns and the sign convention).
    """
    std = to_standard(motion)
    _check_frames(std, 2)
    columns = []
    for s in _sides(side):
        chain = std.rotations[:, [_INDEX[f"{s}_{part}"] for part in ARM_CHAIN]]
        d = rot.chordal_distance(chain[:, :-1], chain[:, 1:]) ** 2  # (T, 3)
        columns.append(np.concatenate([d[1:], d[:-1]], axis=1))
    X = np.concatenate(columns, axis=1)
    return X, np.arange(1, std.n_frames, dtype=np.int64)


def _centred_speed(quats: FloatArray, dt: float) -> FloatArray:
    """|ω| at frames 1 .. T-2 as the norm of the mean of the two adjacent interval velocities."""
    w = rot.angular_velocity(quats, dt)
    return np.linalg.norm(0.5 * (w[1:] + w[:-1]), axis=-1)


def speed_features(
    motion: Motion, side: Side = "both", *, trunk: bool = True
) -> tuple[FloatArray, IntArray]:
    """Log angular speeds and accelerations (6.3, 6.3.1) of the arm (and trunk) joints.

    Columns: ``log(|ω| + ω0)`` for each arm joint (``sides`` order, chain order), then the trunk
    (THORAX, HEAD local, PELVIS world) if ``trunk``; then ``log(|ω̇| + a0)`` in the same order.
    Rows describe frames ``1 .. T-2``.
    """
    std = to_standard(motion)
    _check_frames(std, 3)
    dt = std.frame_time
    local = std.rotations[:, _arm_joints(side)]
    if trunk:
        trunk_q = std.rotations[:, [_INDEX[j] for j in TRUNK_JOINTS]]
        local = np.concatenate([local, trunk_q, std.rotations[:, :1]], axis=1)  # PELVIS: world
    speed = _centred_speed(local, dt)
    accel = np.linalg.norm(rot.angular_acceleration(local, dt), axis=-1)
    X = np.concatenate([np.log(speed + SPEED_FLOOR), np.log(accel + ACCELERATION_FLOOR)], axis=1)
    return X, np.arange(1, std.n_frames - 1, dtype=np.int64)


def arm_speed_features(motion: Motion, side: Side = "both") -> tuple[FloatArray, IntArray]:
    """:func:`speed_features` of the arm joints only (no trunk)."""
    return speed_features(motion, side, trunk=False)


def posture_features(motion: Motion, side: Side = "both") -> tuple[FloatArray, IntArray]:
    """Trunk posture: log maps of the THORAX and HEAD local quaternions, frames ``0 .. T-1``.

    ``side`` is accepted for a uniform signature and does not change the columns.
    """
    _sides(side)
    std = to_standard(motion)
    q = std.rotations[:, [_INDEX[j] for j in TRUNK_JOINTS]]
    X = rot.log(rot.canonicalize(q)).reshape(std.n_frames, -1)
    return X, np.arange(std.n_frames, dtype=np.int64)


def _joined(*parts: FeatureFunction) -> FeatureFunction:
    """A feature function that concatenates ``parts`` on the frames they all describe."""

    def features(motion: Motion, side: Side = "both") -> tuple[FloatArray, IntArray]:
        std = to_standard(motion)
        blocks = [part(std, side) for part in parts]
        common = blocks[0][1]
        for _, index in blocks[1:]:
            common = np.intersect1d(common, index)
        X = np.concatenate([B[np.isin(index, common)] for B, index in blocks], axis=1)
        return X, common.astype(np.int64)

    features.__doc__ = " + ".join(p.__name__ for p in parts) + " on their common frames."
    return features


#: Named feature sets: ``name -> f(motion, side) -> (X, frame_index)``.
FEATURE_SETS: dict[str, FeatureFunction] = {
    "arm_metric": arm_metric,
    "speed": speed_features,
    "arm_speed": arm_speed_features,
    "arm_metric+speed": _joined(arm_metric, speed_features),
    "posture": posture_features,
    "speed+posture": _joined(speed_features, posture_features),
    "arm_speed+posture": _joined(arm_speed_features, posture_features),
}
#: The feature set :class:`~motionlab.laban.intensity.IntensityClassifier` uses by default.
DEFAULT_FEATURES = "speed+posture"


def compute_features(
    motion: Motion, features: str = DEFAULT_FEATURES, side: Side = "both"
) -> tuple[FloatArray, IntArray]:
    """The feature set called ``features`` (a key of :data:`FEATURE_SETS`) of ``motion``."""
    if features not in FEATURE_SETS:
        raise ValueError(f"unknown feature set {features!r}; known: {sorted(FEATURE_SETS)}")
    return FEATURE_SETS[features](motion, side)


def arm_speed(motion: Motion, side: Side = "both") -> FloatArray:
    """Mean local angular speed (rad/s, 6.3) of the arm joints at every frame, shape ``(T,)``.

    Frame ``t`` takes the mean of the interval speeds on either side (one at the ends), so the
    value is defined for all frames. This is also the mean-speed baseline's only feature.
    """
    std = to_standard(motion)
    _check_frames(std, 2)
    interval = np.linalg.norm(
        rot.angular_velocity(std.rotations[:, _arm_joints(side)], std.frame_time), axis=-1
    ).mean(axis=1)
    per_frame = np.empty(std.n_frames)
    per_frame[0] = interval[0]
    per_frame[-1] = interval[-1]
    per_frame[1:-1] = 0.5 * (interval[1:] + interval[:-1])
    return per_frame


def moving_mask(
    motion: Motion, side: Side = "both", threshold: float = DEFAULT_MOVING_THRESHOLD
) -> NDArray[np.bool_]:
    """Frames ``(T,)`` whose mean arm angular speed (:func:`arm_speed`) exceeds ``threshold``.

    7.4: the high and low classes separate "during periods of action" and converge when the
    movement lulls, so the classifier scores only these frames.
    """
    if not (np.isfinite(threshold) and threshold >= 0):
        raise ValueError(f"threshold must be a non-negative finite speed; got {threshold!r}")
    return arm_speed(motion, side) > threshold
