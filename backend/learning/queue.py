"""Putting jobs on the broker's queue, and taking them off: the enqueueing side of Celery.

Services call :func:`publish` once a job's row is stored (or :func:`enqueue_on_commit` inside
their own transaction); the worker side (``jobs.tasks``) runs ``RUN_JOB``.
"""

from __future__ import annotations

import logging
from typing import Any

from django.db import transaction

from config import celery_app

from .models import Job

log = logging.getLogger(__name__)

#: The one task the workers run: ``jobs.tasks.run_job(job_id)``.
RUN_JOB = "jobs.run_job"


def publish(job: Job) -> None:
    """Send ``job`` to the broker and remember its task id; raises if the broker is down."""
    result = celery_app.app.send_task(RUN_JOB, args=[job.pk], retry=True)
    Job.objects.filter(pk=job.pk).update(celery_task_id=result.id or "")


def enqueue_on_commit(job: Job) -> None:
    """For services that create a job inside their own transaction: publish once it commits."""
    transaction.on_commit(lambda: publish(job))


def revoke(task_id: str) -> None:
    """Ask the workers to drop a task (best effort: a cancelled job also stops by its state)."""
    try:
        celery_app.app.control.revoke(task_id)
    except Exception as exc:  # kombu raises many connection error types
        log.info("could not revoke task %s: %s", task_id, exc)


def ping(timeout: float = 1.0) -> list[dict[str, Any]]:
    """The workers that answer a ping (raises if the broker is unreachable)."""
    return celery_app.app.control.ping(timeout=timeout) or []


def check_broker(timeout: float = 2.0) -> None:
    """Raise unless the broker accepts a connection."""
    with celery_app.app.connection_for_write() as conn:
        conn.ensure_connection(max_retries=1, timeout=timeout)
