"""The context a running job handler gets."""

from __future__ import annotations

from typing import Any

from learning import services as job_services


class JobContext:
    """What a running handler may do besides computing: report progress, attach plots."""

    def __init__(self, job_id: int) -> None:
        self.job_id = job_id
        self.plots: list[dict[str, Any]] = []

    def progress(self, fraction: float, message: str = "") -> None:
        job_services.set_progress(self.job_id, fraction, message)
