"""Loading a job's takes and storing the takes it generates, for every job family."""

from __future__ import annotations

from typing import Any

from learning.models import Job
from motions import services as motion_services
from motions.models import Take


def load_takes(ids: list[int]) -> list[tuple[Take, Any]]:
    takes = {t.pk: t for t in Take.objects.filter(pk__in=ids).select_related("skeleton")}
    missing = [i for i in ids if i not in takes]
    if missing:
        raise ValueError(f"takes {missing} no longer exist")
    return [(takes[i], motion_services.load_motion(takes[i])) for i in ids]


def save_generated(
    job: Job, motion: Any, name: str, sources: list[Take], **provenance: Any
) -> Take:
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=name,
            content=sources[0].content if sources else "",
            performer=sources[0].performer.name if sources and sources[0].performer else None,
            intensity=provenance.pop("intensity", Take.Intensity.NEUTRAL),
        ),
        source=Take.Source.GENERATED,
        provenance={
            "job": job.pk,
            "type": job.type,
            "params": job.params,
            "source_takes": [t.pk for t in sources],
            **motion_services.inherited_units(sources),
            **provenance,
        },
        source_takes=sources,
        source_job=job,
        created_by=job.created_by,
    )
