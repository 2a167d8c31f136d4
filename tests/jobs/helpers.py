"""Takes and job runs that the handler tests share (SYNTHETIC motion, made here)."""

from __future__ import annotations

import numpy as np

from learning.models import Job
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take


def synthetic_take(phrase: str, level: str, seed: int) -> Take:
    motion = synthetic.phrase(
        phrase, intensity=0.5 if level == "low" else 1.5, seconds=3.0, seed=seed
    )
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"synthetic {phrase} {level} {seed}", content=phrase, intensity=level
        ),
        source=Take.Source.SYNTHETIC,
    )


def run(job_id: int) -> Job:
    from jobs.tasks import run_job

    run_job(job_id)
    return Job.objects.get(pk=job_id)


def submit(client, job_type: str, **params) -> Job:
    response = client.post("/api/jobs/", {"type": job_type, "params": params})
    assert response.status_code == 202, response.json()
    return run(response.json()["job"])


def max_angle(a, b) -> float:
    from motionlab import rotations

    return float(np.max(rotations.distance(a, b)))


def styled_take(phrase: str, level: str, seed: int, style: str = "", content: str = "") -> Take:
    intensity = {"low": 0.5, "neutral": 1.0, "high": 1.5}[level]
    motion = synthetic.phrase(phrase, intensity=intensity, seconds=3.0, seed=seed)
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"synthetic {phrase} {level} {seed}",
            content=content or phrase,
            style=style,
            intensity=level if level != "neutral" else "neutral",
        ),
        source=Take.Source.SYNTHETIC,
    )


def take_with_end_sites(phrase: str, level: str, seed: int, end_site: float) -> Take:
    """A synthetic take whose End Site offsets are ``end_site`` along x: a second Skeleton row
    of the same rig, as Bandai Namco's "normal" takes make beside their other styles."""
    import dataclasses

    motion = synthetic.phrase(
        phrase, intensity=0.5 if level == "low" else 1.5, seconds=2.0, seed=seed
    )
    skel = motion.skeleton
    ends = np.zeros_like(skel.end_sites)
    ends[:, 0] = end_site
    motion = dataclasses.replace(motion, skeleton=dataclasses.replace(skel, end_sites=ends))
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"synthetic {phrase} {level} {seed}", content=phrase, intensity=level,
            style="normal" if level == "low" else "active",
        ),
        source=Take.Source.SYNTHETIC,
    )  # fmt: skip
