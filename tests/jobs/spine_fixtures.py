"""Deformable-spine test data the project makes itself (SYNTHETIC; no third-party files).

* :func:`synthetic_cmu_motion` - :func:`motionlab.synthetic.spine_rig`, a CMU-named BVH rig
  whose spine joints carry position channels that breathe and bend, so its spine has varying
  length ratios and angles and maps to the 17 standard joints;
* :func:`make_rigid_cmu_take` - that motion stored as a take (source ``synthetic``);
* :func:`make_deformable_take` - a deformable take made through the real job path
  (``spine_exaggerate`` on the synthetic rig take, run by the real task function), so
  ``GET /api/takes/{id}/spine/`` has stored spine data to serve.
"""

from __future__ import annotations

from typing import Any

from motionlab import synthetic

synthetic_cmu_skeleton = synthetic.spine_rig_skeleton
synthetic_cmu_motion = synthetic.spine_rig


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
