"""Job lifecycle: submit, start, progress, finish, cancel, retry.

State changes are single conditional UPDATEs, so a worker and a user cancelling at the same
moment cannot both win: whoever's WHERE clause still matches does.
"""

from __future__ import annotations

import functools
import json
import logging
import traceback
from typing import Any

from django.db import transaction
from django.db.models import F
from django.utils import timezone

from common.errors import ServiceError, ServiceUnavailable
from common.roles import ADMIN, role_names
from motions import services as motion_services
from motions import storage
from motions.models import Take
from motions.storage import STAGED_UPLOAD

from . import queue

# The trained-model store, re-exported for the handlers that store models through this module.
from .artifacts import create_trained_model as create_trained_model
from .artifacts import load_model_artifact as load_model_artifact
from .artifacts import remove_artifact
from .job_types import validate_params
from .models import Job, TrainedModel

log = logging.getLogger(__name__)


class JobCancelled(Exception):
    """Raised inside a running handler when its job was cancelled."""


def submit_job(
    *,
    job_type: str,
    params: dict[str, Any],
    user: Any = None,
    internal: bool = False,
    on_commit: bool = False,
) -> Job:
    """Validate, store and enqueue a job. If the broker is unreachable nothing is kept (503).

    ``internal``: the server's own submission (see :func:`~.job_types.validate_params`).
    ``on_commit``: the caller's transaction stores other rows with the job (a survey campaign
    and its generation job); the job is published once that transaction commits.
    """
    clean = validate_params(job_type, params, internal=internal)
    if on_commit:
        if not transaction.get_connection().in_atomic_block:
            raise RuntimeError("submit_job(on_commit=True) belongs inside the caller's transaction")
        job = Job.objects.create(type=job_type, params=clean, created_by=user)
        queue.enqueue_on_commit(job)
        return job
    with transaction.atomic():
        job = Job.objects.create(type=job_type, params=clean, created_by=user)
    try:
        queue.publish(job)
    except Exception as exc:  # kombu raises many connection error types
        log.warning("broker unavailable, job %s withdrawn: %s", job.pk, exc)
        job.delete()
        raise ServiceUnavailable(
            "The job queue is unavailable right now; nothing was submitted. Try again shortly."
        ) from exc
    job.refresh_from_db()
    return job


def start_job(job_id: int, *, worker: str = "") -> Job | None:
    """Mark a queued (or re-delivered running) job as running on ``worker`` (the Celery
    node's name); None if it should not run."""
    now = timezone.now()
    updated = Job.objects.filter(pk=job_id, state__in=[Job.State.QUEUED, Job.State.RUNNING]).update(
        state=Job.State.RUNNING,
        started_at=now,
        worker=worker[:255],  # the field's max_length
        message="started",
        error="",
        attempts=F("attempts") + 1,
    )
    if not updated:
        return None
    job = Job.objects.get(pk=job_id)
    if job.attempts > 1:
        discard_outputs(job_id)  # a redelivery: what a killed attempt stored is not a result
    return job


def discard_outputs(job_id: int) -> int:
    """Delete the models and generated takes an unfinished attempt of a job left behind.

    Handlers store each output in one transaction, but a worker can die between storing an
    output and recording success. Such leftovers belong to no result, so a redelivered or
    failed job removes them; a take that a survey already uses is kept. Returns how many
    rows went.
    """
    removed = 0
    for model in TrainedModel.objects.filter(job_id=job_id):
        artifact = model.artifact_path
        model.delete()
        if artifact:
            transaction.on_commit(functools.partial(remove_artifact, artifact))
        removed += 1
    for take in Take.objects.filter(source_job_id=job_id, source=Take.Source.GENERATED):
        try:
            motion_services.delete_take(take=take)
        except ServiceError:  # a 409: a survey uses it
            continue
        removed += 1
    if removed:
        log.warning("job %s: discarded %d outputs of an unfinished attempt", job_id, removed)
    return removed


def set_progress(job_id: int, fraction: float, message: str = "") -> None:
    fraction = min(max(float(fraction), 0.0), 1.0)
    updated = Job.objects.filter(pk=job_id, state=Job.State.RUNNING).update(
        progress=fraction, message=message[:500]
    )
    if not updated:
        raise JobCancelled(f"job {job_id} is no longer running")


def succeed_job(
    job_id: int, result: dict[str, Any], plots: list[dict[str, Any]] | None = None
) -> bool:
    """Record success; plots are written first and removed again if the job was cancelled."""
    if plots:
        write_plots(job_id, plots)
    done = bool(
        Job.objects.filter(pk=job_id, state=Job.State.RUNNING).update(
            state=Job.State.SUCCEEDED,
            progress=1.0,
            message="done",
            result=result,
            finished_at=timezone.now(),
        )
    )
    if not done and plots:
        storage.delete(plots_name(job_id))
    return done


def plots_name(job_id: int) -> str:
    return f"jobs/{job_id}/plots.json"


def write_plots(job_id: int, plots: list[dict[str, Any]]) -> None:
    payload = json.dumps({"plots": plots}, allow_nan=False).encode()
    storage.atomic_write(storage.key(plots_name(job_id)), payload)


def read_plots(job: Job) -> dict[str, Any]:
    if job.state != Job.State.SUCCEEDED:
        return {"plots": []}
    try:
        return json.loads(storage.read_bytes(plots_name(job.pk)))
    except FileNotFoundError:
        return {"plots": []}


# The stored error text is the one-line message for everyone, then (after this marker) the
# worker's traceback for the admin; the API shows the part after it only to admins.
ERROR_DETAIL_MARKER = "\n\n--- worker traceback (shown to admins only) ---\n"
# Errors stored before the marker existed put the traceback after a blank line.
_LEGACY_DETAIL_STARTS = ("\n\nTraceback (", "\n\n  + Exception Group Traceback (")


def fail_job(job_id: int, *, error: str, detail: str = "") -> None:
    text = error if not detail else f"{error}{ERROR_DETAIL_MARKER}{detail}"
    Job.objects.filter(pk=job_id).exclude(state__in=Job.FINISHED).update(
        state=Job.State.FAILED, error=text[:20000], message="failed", finished_at=timezone.now()
    )


def public_error(text: str) -> str:
    """A job's stored error without the admin-only detail (the worker traceback)."""
    cut = len(text)
    for marker in (ERROR_DETAIL_MARKER, *_LEGACY_DETAIL_STARTS):
        at = text.find(marker)
        if at != -1:
            cut = min(cut, at)
    return text[:cut]


def describe_exception(exc: BaseException) -> tuple[str, str]:
    """A one-line error for the user, and the traceback for the admin."""
    message = str(exc) or exc.__class__.__name__
    if not isinstance(exc, ValueError | ServiceError):
        message = f"{exc.__class__.__name__}: {message}"
    return message, "".join(traceback.format_exception(exc))


def cancel_job(*, job: Job, user: Any = None) -> Job:
    """Cancel a job that has not finished. ``user`` (when given) must be the one who
    submitted it or an admin: one researcher's work is not another's to stop."""
    if user is not None and job.created_by_id != user.pk and ADMIN not in role_names(user):
        owner = job.created_by.username if job.created_by else "someone else"
        raise ServiceError(
            f"job {job.pk} was submitted by {owner}; only they or an admin may cancel it",
            code="permission_denied",
            status_code=403,
        )
    updated = (
        Job.objects.filter(pk=job.pk)
        .exclude(state__in=Job.FINISHED)
        .update(state=Job.State.CANCELLED, message="cancelled", finished_at=timezone.now())
    )
    if not updated:
        raise ServiceError(
            f"job {job.pk} has already {job.state}", code="conflict", status_code=409
        )
    discard_staged_upload(job)
    if job.celery_task_id:
        queue.revoke(job.celery_task_id)  # the state change above already stops the handler
    job.refresh_from_db()
    return job


def discard_staged_upload(job: Job) -> None:
    """Remove the staged file of a large upload's ``import`` job that will not run (cancelled
    before a worker took it: the import handler, which removes it after reading, never
    starts). A file still being read is already in the worker's memory."""
    upload = job.params.get("upload") if job.type == "import" else None
    if not (isinstance(upload, str) and STAGED_UPLOAD.fullmatch(upload)):
        return  # not a staged upload: never delete anything else
    try:
        storage.delete(storage.media_name(upload))
    except storage.StorageError as exc:
        log.warning("job %s: could not remove the staged upload %s: %s", job.pk, upload, exc)


def retry_job(*, job: Job, user: Any = None) -> Job:
    if job.state not in (Job.State.FAILED, Job.State.CANCELLED):
        raise ServiceError(
            "only failed or cancelled jobs can be retried", code="conflict", status_code=409
        )
    if job.type == "import" and job.params.get("upload"):
        raise ServiceError(
            "an uploaded file is not kept after its import ran; upload it again",
            code="conflict",
            status_code=409,
        )
    return submit_job(job_type=job.type, params=job.params, user=user or job.created_by)
