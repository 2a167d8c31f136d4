"""Thin Celery tasks: take an id, run the job's handler, record the outcome.

A worker (``celery -A config.celery_app worker``) imports this module once Celery's Django
fix-up has set Django up (``config.celery_app`` discovers it).
"""

from __future__ import annotations

from celery import Task
from celery.exceptions import SoftTimeLimitExceeded

from config.celery_app import app
from learning import services
from learning.queue import RUN_JOB

from .context import JobContext
from .handlers import HANDLERS


@app.task(bind=True, name=RUN_JOB, acks_late=True, reject_on_worker_lost=True)
def run_job(self: Task, job_id: int) -> None:
    # The worker's node name (celery@host); a direct call in-process has none.
    job = services.start_job(job_id, worker=self.request.hostname or "")
    if job is None:
        return  # cancelled, finished or deleted before a worker got to it

    ctx = JobContext(job_id)
    try:
        result = HANDLERS[job.type](job, ctx)
    except services.JobCancelled:
        services.discard_outputs(job_id)
        return
    except SoftTimeLimitExceeded:
        services.discard_outputs(job_id)
        services.fail_job(job_id, error="the job ran past its time limit and was stopped")
        return
    except Exception as exc:
        message, detail = services.describe_exception(exc)
        services.discard_outputs(job_id)
        services.fail_job(job_id, error=message, detail=detail)
        return
    if not services.succeed_job(job_id, result, plots=ctx.plots):
        services.discard_outputs(job_id)  # cancelled while finishing: its outputs are no result
