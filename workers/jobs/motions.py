"""Handlers of the ``motions`` family: import motion files, precompute viewer positions.

Params in ``learning/job_types/motions.py``; the engine (``motionlab.io``, forward
kinematics) is reached through ``motions.services``.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath
from typing import Any

from learning.models import Job
from motions import services as motion_services
from motions import storage
from motions.models import Take
from motions.storage import STAGED_UPLOAD

from .context import JobContext


def handle_import(job: Job, ctx: JobContext) -> dict[str, Any]:
    params = job.params
    meta_fields = params.get("meta") or {}
    if params.get("upload"):
        if not STAGED_UPLOAD.fullmatch(params["upload"]):  # validated at submit; never delete
            raise ValueError(f"{params['upload']!r} is not a staged upload")  # another file
        staged = storage.media_name(params["upload"])
        try:
            ctx.progress(0.1, "parsing")
            take = motion_services.import_motion_bytes(
                data=storage.read_bytes(staged),
                filename=params.get("filename") or PurePosixPath(staged).name,
                meta=motion_services.TakeMeta(**meta_fields),
                created_by=job.created_by,
                allow_duplicate=bool(params.get("allow_duplicate")),
            )
        finally:
            storage.delete(staged)
        Take.objects.filter(pk=take.pk).update(source_job=job)
        warnings = list((take.provenance or {}).get("import_warnings", []))
        return {"takes": [take.pk], "imported": 1, "failed": [], "warnings": warnings}
    report = motion_services.import_folder(
        root=Path(params["path"]),
        meta=motion_services.TakeMeta(**meta_fields),
        created_by=job.created_by,
        progress=ctx.progress,
        allow_duplicate=bool(params.get("allow_duplicate")),
    )
    return report


def handle_positions(job: Job, ctx: JobContext) -> dict[str, Any]:
    take = Take.objects.get(pk=job.params["take"])
    ctx.progress(0.2, "forward kinematics")
    name = motion_services.ensure_frames(take=take, force=bool(job.params["force"]))
    return {"take": take.pk, "frames": take.frame_count, "bytes": storage.size(name)}


HANDLERS = {"import": handle_import, "positions": handle_positions}
