"""Deformable-spine test data the project makes itself (SYNTHETIC; no third-party files).

* :func:`synthetic_cmu_motion` - a CMU-named BVH rig (Hips, LowerBack, Spine, Spine1, Neck,
  Neck1, Head, arms, legs) whose spine joints carry position channels that breathe and bend, so
  its spine has varying length ratios and angles and maps to the 17 standard joints;
* :func:`make_rigid_cmu_take` - that motion stored as a take (source ``synthetic``);
* :func:`make_deformable_take` - a deformable take made through the real job path
  (``spine_exaggerate`` on the synthetic rig take, run by the real task function), so
  ``GET /api/takes/{id}/spine/`` has stored spine data to serve.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from motionlab import rotations as rot
from motionlab.kinematics import Motion, Skeleton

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


def synthetic_cmu_skeleton() -> Skeleton:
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


def synthetic_cmu_motion(
    seconds: float = 2.0, fps: float = 60.0, seed: int = 0, style: float = 1.0
) -> Motion:
    """SYNTHETIC: a walking, bending, breathing CMU-named rig (centimetres, Y up, faces +Z).

    ``style`` scales the trunk motion so takes of different "performers" differ; ``seed`` adds
    a small reproducible jitter and a phase.
    """
    sk = synthetic_cmu_skeleton()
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


def make_rigid_cmu_take(
    user: Any = None, seconds: float = 2.0, fps: float = 60.0, seed: int = 0, style: float = 1.0,
    name: str | None = None,
) -> Any:  # fmt: skip
    """The synthetic CMU rig stored as a take (it maps to the 17 joints and has a spine)."""
    from motions import services as motion_services
    from motions.models import Take

    return motion_services.create_take_from_motion(
        motion=synthetic_cmu_motion(seconds, fps, seed, style),
        meta=motion_services.TakeMeta(
            name=name or f"synthetic CMU rig {seed}",
            content="synthetic",
            performer=f"synth-{seed % 3}",
        ),
        source=Take.Source.SYNTHETIC,
        created_by=user,
    )


def run_job_now(job_type: str, params: dict[str, Any], user: Any = None) -> Any:
    """Validate ``params`` as POST /api/jobs/ would, then run the real task body here."""
    from jobs.tasks import run_job
    from learning.job_types import validate_params
    from learning.models import Job

    job = Job.objects.create(
        type=job_type, params=validate_params(job_type, params), created_by=user
    )
    run_job(job.pk)
    job.refresh_from_db()
    return job


def make_deformable_take(user: Any = None, c: float = 0.5, variant: str = "stable") -> Any:
    """A small deformable take (with stored spine data) made by the real ``spine_exaggerate``.

    SYNTHETIC: the source is :func:`make_rigid_cmu_take` (2 s at 60 Hz). Takes well under 5 s.
    """
    from motions.models import Take

    source = make_rigid_cmu_take(user)
    job = run_job_now("spine_exaggerate", {"take": source.pk, "c": c, "variant": variant}, user)
    if job.state != "succeeded":
        raise RuntimeError(f"spine_exaggerate failed: {job.error}")
    return Take.objects.get(pk=job.result["take"])
