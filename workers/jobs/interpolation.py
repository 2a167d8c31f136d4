"""Handler of the ``interpolation`` family (7.5): params in
``learning/job_types/interpolation.py``, engine ``motionlab.laban.interpolation``."""

from __future__ import annotations

from typing import Any

import numpy as np

from learning.models import Job
from motionlab.laban import interpolation
from motions import services as motion_services

from . import plots
from .context import JobContext
from .feet import feet_mode, feet_numbers
from .takes import load_takes, save_generated


def handle_interpolate(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    (low_take, low), (high_take, high) = load_takes([p["low_take"], p["high_take"]])
    ctx.progress(0.1, "DTW alignment")
    alignment = interpolation.align_takes(low, high)
    feet = p["feet"]
    ctx.progress(
        0.4, f"slerp at {len(p['alphas'])} alphas" + (", planting feet" * (feet == "contact"))
    )
    reports: list[dict[str, Any]] = []
    motions = interpolation.interpolate(
        low,
        high,
        p["alphas"],
        timing=p["timing"],
        alignment=alignment,
        feet=feet,
        feet_report=reports,
    )
    ids = []
    ctx.progress(0.6, f"storing {len(motions)} generated takes")
    # One transaction for the family: a worker killed half-way leaves no partial family, and
    # a family rolled back leaves no files either.
    with motion_services.atomic_takes():
        for alpha, motion in zip(p["alphas"], motions, strict=True):
            take = save_generated(
                job,
                motion,
                f"{low_take.name} → {high_take.name} α={alpha:g}",
                [low_take, high_take],
                alpha=alpha,
                timing=p["timing"],
                feet=feet,
            )
            ids.append(take.pk)
    path = np.asarray(alignment.path)
    ctx.plots.append(
        plots.plot(
            "dtw-path",
            "DTW alignment path",
            "line",
            f"{low_take.name} frame",
            f"{high_take.name} frame",
            [plots.series("path", path[:, 0], path[:, 1])],
        )
    )
    return {
        "takes": ids,
        "alphas": list(p["alphas"]),
        "low_take": low_take.pk,
        "high_take": high_take.pk,
        "timing": p["timing"],
        "alignment": alignment.summary(),
        "feet": _feet_summary(
            feet, low, p["alphas"], reports, motion_services.inherited_units([low_take, high_take])
        ),
    }


def _feet_summary(
    feet: str, low: Any, alphas: list[float], reports: list[dict[str, Any]], units: dict[str, str]
) -> dict[str, Any]:
    """What planting the feet did, per alpha, in the takes' length units."""
    return {
        **feet_mode(feet, low, units),
        "per_alpha": [
            {"alpha": a, **feet_numbers(r)} for a, r in zip(alphas, reports, strict=True)
        ],
    }


HANDLERS = {"interpolate": handle_interpolate}
