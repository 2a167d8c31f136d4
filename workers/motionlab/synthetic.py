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


# ------------------------------------------------ a rig with a deforming multi-joint spine

_POS = ("Xposition", "Yposition", "Zposition")
_ROT = ("Zrotation", "Xrotation", "Yrotation")

# name, parent name, offset (cm), has position channels
_RIG: tuple[tuple[str, str | None, tuple[float, float, float], bool], ...] = (
    ("Hips", None, (0.0, 95.0, 0.0), True),
    ("LHipJoint", "Hips", (0.0, 0.0, 0.0), False),
    ("LeftUpLeg", "LHipJoint", (9.0, -4.0, 0.0), False),
    ("LeftLeg", "LeftUpLeg", (0.0, -43.0, 0.0), False),
    ("LeftFoot", "LeftLeg", (0.0, -42.0, 0.0), False),
    ("LeftToeBase", "LeftFoot", (0.0, -6.0, 13.0), False),
    ("RHipJoint", "Hips", (0.0, 0.0, 0.0), False),
    ("RightUpLeg", "RHipJoint", (-9.0, -4.0, 0.0), False),
    ("RightLeg", "RightUpLeg", (0.0, -43.0, 0.0), False),
    ("RightFoot", "RightLeg", (0.0, -42.0, 0.0), False),
    ("RightToeBase", "RightFoot", (0.0, -6.0, 13.0), False),
    ("LowerBack", "Hips", (0.0, 0.0, 0.0), False),
    ("Spine", "LowerBack", (0.0, 11.0, 0.0), True),
    ("Spine1", "Spine", (0.0, 12.0, 0.0), True),
    ("Neck", "Spine1", (0.0, 14.0, 0.0), True),
    ("Neck1", "Neck", (0.0, 5.0, 0.0), False),
    ("Head", "Neck1", (0.0, 5.0, 0.0), False),
    ("LeftShoulder", "Spine1", (3.0, 11.0, 0.0), False),
    ("LeftArm", "LeftShoulder", (14.0, 0.0, 0.0), False),
    ("LeftForeArm", "LeftArm", (27.0, 0.0, 0.0), False),
    ("LeftHand", "LeftForeArm", (24.0, 0.0, 0.0), False),
    ("LeftFingerBase", "LeftHand", (5.0, 0.0, 0.0), False),
    ("RightShoulder", "Spine1", (-3.0, 11.0, 0.0), False),
    ("RightArm", "RightShoulder", (-14.0, 0.0, 0.0), False),
    ("RightForeArm", "RightArm", (-27.0, 0.0, 0.0), False),
    ("RightHand", "RightForeArm", (-24.0, 0.0, 0.0), False),
    ("RightFingerBase", "RightHand", (-5.0, 0.0, 0.0), False),
)


def spine_rig_skeleton() -> Skeleton:
    """The skeleton of :func:`spine_rig`: CMU joint names, a five-joint spine."""
    names = [r[0] for r in _RIG]
    return Skeleton(
        names=tuple(names),
        parents=np.array([-1 if r[1] is None else names.index(r[1]) for r in _RIG]),
        offsets=np.array([r[2] for r in _RIG]),
        channels=tuple((*_POS, *_ROT) if r[3] else _ROT for r in _RIG),
        end_sites=np.array([[0.0, 12.0, 0.0], [4.0, 0.0, 0.0], [-4.0, 0.0, 0.0]]),
        end_site_parents=np.array(
            [names.index(n) for n in ("Head", "LeftFingerBase", "RightFingerBase")]
        ),
    )


def spine_rig(seconds: float = 2.0, fps: float = 60.0, seed: int = 0, style: float = 1.0) -> Motion:
    """SYNTHETIC: a walking, bending, breathing CMU-named rig (centimetres, Y up, faces +Z).

    ``style`` scales the trunk motion so takes of different "performers" differ; ``seed`` adds
    a small reproducible jitter and a phase.
    """
    sk = spine_rig_skeleton()
    rng = np.random.default_rng(seed)
    T = max(round(seconds * fps), 4)
    t = np.arange(T) / fps
    J = sk.n_joints
    idx = {n: i for i, n in enumerate(sk.names)}
    euler = np.zeros((T, J, 3))  # degrees, Z X Y
    ph = rng.uniform(0, 2 * np.pi)
    w = 2 * np.pi * 0.9
    for side, s in (("Left", 1.0), ("Right", -1.0)):
        euler[:, idx[f"{side}UpLeg"], 1] = 25 * s * np.sin(w * t + ph)
        euler[:, idx[f"{side}Leg"], 1] = -20 * (1 + np.sin(w * t + ph + s * np.pi / 2))
        euler[:, idx[f"{side}Arm"], 0] = -70 * s + 10 * np.sin(w * t + ph)
        euler[:, idx[f"{side}Arm"], 1] = -20 * s * np.sin(w * t + ph)
        euler[:, idx[f"{side}ForeArm"], 1] = 15 + 10 * np.sin(2 * w * t)
    # The trunk: a forward bend, a side sway and a twist, spread over the spine joints.
    bend = style * (12 * np.sin(0.5 * w * t + ph) + 4 * np.sin(1.7 * w * t))
    sway = style * 6 * np.sin(w * t + 0.3)
    twist = style * 8 * np.sin(w * t + ph + 1.0)
    for name, share in (("Spine", 0.4), ("Spine1", 0.35), ("Neck", 0.25)):
        euler[:, idx[name], 1] = share * bend
        euler[:, idx[name], 0] = share * sway
        euler[:, idx[name], 2] = share * twist
    euler[:, idx["Head"], 1] = -0.5 * bend
    euler[:, idx["Hips"], 2] = 5 * np.sin(w * t)
    euler += rng.normal(scale=0.3, size=euler.shape)
    q = rot.from_euler(euler, "ZXY", degrees=True)
    tr = np.broadcast_to(sk.offsets, (T, J, 3)).copy()
    tr[:, 0, 2] = 60.0 * t
    tr[:, 0, 1] += 2.0 * np.abs(np.sin(w * t))
    # Squash and stretch of the spine segments (a real capture's skin markers do this): the
    # front of the trunk shortens as it bends forward, plus a small breathing term.
    for name, amp in (("Spine", 0.06), ("Spine1", 0.05), ("Neck", 0.04)):
        j = idx[name]
        stretch = 1 - amp * bend / 16 + 0.005 * np.sin(2 * np.pi * 0.3 * t + j)
        tr[:, j] = sk.offsets[j] * stretch[:, None]
    return Motion(sk, 1.0 / fps, q, tr)
