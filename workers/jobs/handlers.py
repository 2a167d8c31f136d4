"""The registry of job handlers: one module per job family, named like its params module.

A handler receives the job and a :class:`~jobs.context.JobContext` (``ctx.progress(fraction,
message)`` raises ``JobCancelled`` once the job was cancelled; ``ctx.plots`` collects plot data
for the job's result page) and returns the JSON result. It reads ``job.params`` as
``learning.job_types`` validated them, defaults filled in. Anything it writes goes through
services that are atomic, so a failure leaves earlier results intact.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from learning.models import Job

from . import (
    effort,
    intensity,
    interpolation,
    markers,
    motions,
    personality,
    spine,
    style,
    surveys,
)
from .context import JobContext

Handler = Callable[[Job, JobContext], dict[str, Any]]

HANDLERS: dict[str, Handler] = {
    **motions.HANDLERS,
    **intensity.HANDLERS,
    **style.HANDLERS,
    **interpolation.HANDLERS,
    **personality.HANDLERS,
    **surveys.HANDLERS,
    **spine.HANDLERS,
    **effort.HANDLERS,
    **markers.HANDLERS,
}
