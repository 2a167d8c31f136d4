"""Procedural motion the project generates itself: demo data and test fixtures.

Everything here is **synthetic** and must be labelled so wherever it is shown. The figure is a
20-joint humanoid (Y up, +Z forward, centimetres) whose phrases are sums of sinusoids per joint
angle. ``intensity`` scales amplitude and tempo the way the dissertation's performers varied
"low" and "high" intensity renditions of one phrase (7.2), so low/high pairs of the same phrase
exist for the Laban pipelines without any third-party data.
"""

from __future__ import annotations

import numpy as np

from . import rotations as rot
from .kinematics import Motion, Skeleton

# name, parent, offset (cm)
_JOINTS: tuple[tuple[str, int, tuple[float, float, float]], ...] = (
    ("Hips", -1, (0.0, 95.0, 0.0)),
    ("Spine", 0, (0.0, 10.0, 0.0)),
    ("Chest", 1, (0.0, 15.0, 0.0)),
    ("Neck", 2, (0.0, 22.0, 0.0)),
    ("Head", 3, (0.0, 9.0, 0.0)),
    ("LeftShoulder", 2, (4.0, 18.0, 0.0)),
    ("LeftArm", 5, (14.0, 0.0, 0.0)),
    ("LeftForeArm", 6, (27.0, 0.0, 0.0)),
    ("LeftHand", 7, (24.0, 0.0, 0.0)),
    ("RightShoulder", 2, (-4.0, 18.0, 0.0)),
    ("RightArm", 9, (-14.0, 0.0, 0.0)),
    ("RightForeArm", 10, (-27.0, 0.0, 0.0)),
    ("RightHand", 11, (-24.0, 0.0, 0.0)),
    ("LeftUpLeg", 0, (9.0, -4.0, 0.0)),
    ("LeftLeg", 13, (0.0, -43.0, 0.0)),
    ("LeftFoot", 14, (0.0, -42.0, 0.0)),
    ("LeftToe", 15, (0.0, -6.0, 13.0)),
    ("RightUpLeg", 0, (-9.0, -4.0, 0.0)),
    ("RightLeg", 17, (0.0, -43.0, 0.0)),
    ("RightFoot", 18, (0.0, -42.0, 0.0)),
)
_END_SITES = (
    (4, (0.0, 12.0, 0.0)),
    (8, (9.0, 0.0, 0.0)),
    (12, (-9.0, 0.0, 0.0)),
    (16, (0.0, 0.0, 5.0)),
    (19, (0.0, -6.0, 13.0)),
)
_ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
_JOINT_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")
ORDER = "ZXY"

PHRASES = ("walk", "wave", "reach", "punch")


def humanoid() -> Skeleton:
    """The synthetic 20-joint figure."""
    return Skeleton(
        names=tuple(j[0] for j in _JOINTS),
        parents=np.array([j[1] for j in _JOINTS], dtype=np.int64),
        offsets=np.array([j[2] for j in _JOINTS], dtype=np.float64),
        channels=tuple(_ROOT_CHANNELS if j[1] == -1 else _JOINT_CHANNELS for j in _JOINTS),
        end_sites=np.array([e[1] for e in _END_SITES], dtype=np.float64),
        end_site_parents=np.array([e[0] for e in _END_SITES], dtype=np.int64),
    )


def phrase(
    name: str = "walk",
    *,
    intensity: float = 1.0,
    seconds: float = 4.0,
    fps: float = 30.0,
    seed: int = 0,
) -> Motion:
    """One synthetic phrase. ``intensity`` 0.5 is a "low", 1.5 a "high" rendition.

    A seeded, small per-joint jitter keeps two renditions from being exact copies, as two real
    performances never are.
    """
    if name not in PHRASES:
        raise ValueError(f"unknown phrase {name!r}; one of {', '.join(PHRASES)}")
    if not (intensity > 0 and seconds > 0 and fps > 0):
        raise ValueError("intensity, seconds and fps must be positive")
    skel = humanoid()
    T = max(round(seconds * fps), 2)
    t = np.arange(T) / fps
    rng = np.random.default_rng(seed)
    J = skel.n_joints
    euler = np.zeros((T, J, 3))  # degrees, channel order Z, X, Y
    tempo = 0.6 + 0.4 * intensity
    w = 2 * np.pi * tempo * (1.0 if name == "walk" else 0.5)
    amp = intensity
    idx = {n: i for i, n in enumerate(skel.names)}

    def add(joint: str, axis: int, a: float, phase: float = 0.0, harmonic: float = 1.0) -> None:
        euler[:, idx[joint], axis] += amp * a * np.sin(harmonic * w * t + phase)

    root = np.tile(skel.offsets[0], (T, 1))
    if name == "walk":
        for side, sign in (("Left", 1.0), ("Right", -1.0)):
            add(f"{side}UpLeg", 1, 28 * sign)
            add(f"{side}Leg", 1, -22, phase=np.pi / 2 * sign + np.pi / 2)
            add(f"{side}Arm", 1, -20 * sign)
            euler[:, idx[f"{side}Arm"], 0] += -70 * sign  # arms down by the sides
            add(f"{side}ForeArm", 1, 12, phase=np.pi / 3)
        add("Spine", 2, 6)
        add("Chest", 2, -8)
        root[:, 1] += amp * 2.5 * np.abs(np.sin(w * t))
        root[:, 2] += 70.0 * tempo * t  # walks forward
    else:
        for side, sign in (("Left", 1.0), ("Right", -1.0)):
            euler[:, idx[f"{side}Arm"], 0] += -70 * sign
        if name == "wave":
            euler[:, idx["RightArm"], 0] += 150
            add("RightForeArm", 1, 35, harmonic=3.0)
            add("RightHand", 0, 20, harmonic=3.0)
            add("Head", 2, 10)
        elif name == "reach":
            add("RightArm", 1, -60)
            add("RightForeArm", 1, -40, phase=0.4)
            add("Chest", 1, 18)
            add("Spine", 1, 10)
        elif name == "punch":
            euler[:, idx["RightArm"], 1] -= 60
            add("RightForeArm", 1, -70, harmonic=2.0)
            add("Chest", 2, 20, harmonic=2.0)
            add("LeftArm", 1, 30, harmonic=2.0, phase=np.pi)
    euler += rng.normal(scale=0.6, size=euler.shape) * amp
    quats = rot.from_euler(euler, ORDER, degrees=True)
    translations = np.broadcast_to(skel.offsets, (T, J, 3)).copy()
    translations[:, 0] = root
    return Motion(skeleton=skel, frame_time=1.0 / fps, rotations=quats, translations=translations)
