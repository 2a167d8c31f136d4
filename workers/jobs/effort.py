"""Handlers of the ``effort`` family (7.1, 7.5): params in ``learning/job_types/effort.py``,
engine ``motionlab.laban.effort``, models through ``learning.effort``."""

from __future__ import annotations

from typing import Any

import numpy as np

from laban import selectors as laban_selectors
from laban import services as laban_services
from laban.models import FACTORS, POLES
from learning import effort
from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab.laban import effort as le
from motions import services as motion_services
from motions.models import Take

from . import plots
from .context import JobContext
from .takes import load_takes, save_generated

FACTOR_COLORS = {"space": "#1b4965", "weight": "#e4572e", "time": "#4f8a1f", "flow": "#8e5572"}


def model_row(params: dict[str, Any], region: str, job: Job) -> TrainedModel:
    """The model a job names (an id or ``"prior"``), else the region's default."""
    return effort.resolve(params.get("model"), region, job=job, user=job.created_by)


def _describe(row: TrainedModel) -> dict[str, Any]:
    return {"id": row.pk, "name": row.name, "kind": (row.params or {}).get("kind")}


def handle_effort_train(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    region = p["region"]
    items = load_takes(p["takes"])
    takes = [t for t, _ in items]
    if p["algorithm"] == "prior":
        ctx.progress(0.2, f"scaling the descriptor prior on {len(takes)} takes")
        row = effort.store_prior(takes=takes, region=region, job=job, user=job.created_by)
        return {
            "model": row.pk,
            "kind": "prior",
            "region": region,
            "n_takes": len(takes),
            "prior": row.metrics["prior"],
        }
    ctx.progress(0.05, "per-frame targets from the annotations")
    targets = [
        laban_selectors.effort_targets(t, panel=p.get("panel"), region=region) for t in takes
    ]
    ctx.progress(0.15, "descriptors and grouped cross-validation by take")
    training = le.train_effort_model(
        [m for _, m in items], targets, [t.pk for t in takes], region=region
    )
    summary = training.to_dict()
    ctx.progress(0.85, "storing the model")
    row = job_services.create_trained_model(
        algorithm=effort.ALGORITHM,
        name=f"effort ({region}, ridge, {training.n_takes} takes)",
        artifact={"kind": "effort", "model": summary.pop("model")},
        params={"kind": "learned", "region": region, "algorithm": "ridge", "panel": p.get("panel")},
        metrics=summary,
        training_takes=takes,
        job=job,
        user=job.created_by,
    )
    ctx.plots.append(_cv_plot(training.cv, training.baseline))
    return {
        "model": row.pk,
        "kind": "learned",
        "region": region,
        "cv": training.cv,
        "baseline": training.baseline,
        "n_takes": training.n_takes,
        "n_annotated_frames": training.n_annotated_frames,
        "n_splits": training.n_splits,
        "prior": training.prior_report,
    }


def _cv_plot(cv: dict[str, Any], baseline: dict[str, Any]) -> dict[str, Any]:
    x = list(range(len(FACTORS)))

    def spearman(scores: dict[str, Any]) -> list[float]:
        return [float(scores[f]["spearman"]) for f in FACTORS]

    return plots.plot(
        "cv-spearman",
        "Grouped cross-validation by take: Spearman per factor",
        "bar",
        "factor",
        "Spearman rank correlation with the annotations",
        [
            plots.series("learned", x, spearman(cv), color="#1b4965"),
            plots.series("descriptor prior", x, spearman(baseline), color="#aaaaaa"),
        ],
        x_ticks=list(FACTORS),
        note="Out-of-fold frames pooled; no take has frames on both sides of a fold.",
    )


def handle_effort_predict(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    region = p["region"]
    ((take, motion),) = load_takes([p["take"]])
    row = model_row(p, region, job)
    model = effort.load(row)
    ctx.progress(0.3, f"reading Effort with {row.name}")
    curves = model.predict_frames(motion)
    values = model.predict_take(motion)
    suggestion = laban_services.store_effort_suggestion(
        take=take, curves=curves, values=values, model=row, model_name=row.name, job=job,
        region=region,
    )  # fmt: skip
    t = np.arange(motion.n_frames) * motion.frame_time
    ctx.plots.append(
        plots.plot(
            "effort-curves",
            f"{take.name}: Effort per frame, read by {row.name} (a machine suggestion)",
            "line",
            "time (s)",
            "factor value (-1 .. +1)",
            [
                plots.series(f"{f} (+ {POLES[f][1]})", t, curves[:, k], color=FACTOR_COLORS[f])
                for k, f in enumerate(FACTORS)
            ],
        )
    )
    return {
        "take": take.pk,
        "model": _describe(row),
        "suggestion": suggestion.pk,
        "region": region,
        "values": {f: round(float(v), 4) for f, v in values.items()},
        "frames": motion.n_frames,
    }


def handle_effort_edit(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    ((take, motion),) = load_takes([p["take"]])
    region = p.get("region")
    row = model_row(p, effort.region_of_edit(region), job)
    model = effort.load(row)
    knobs = {f: float(p[f]) for f in FACTORS}
    family = p.get("family")
    ctx.progress(0.1, "preparing the edit (band decomposition, sensitivities)")
    editor = le.prepare(motion, model, region=region, feet=p["feet"])
    settings = [knobs] if not family else [{**knobs, family["factor"]: v} for v in family["values"]]
    outputs = []
    for i, asked in enumerate(settings):
        ctx.progress(0.2 + 0.6 * i / len(settings), _knob_text(asked))
        outputs.append((asked, *editor.solve(asked)))
    ctx.progress(0.85, "storing")
    made = []
    with motion_services.atomic_takes():
        for asked, out, report in outputs:
            new = save_generated(
                job, out, f"{take.name} · {_knob_text(asked)}", [take],
                model=row.pk, model_name=row.name, knobs=asked, region=region or "whole_body",
                feet=p["feet"], effort_family=family["factor"] if family else None,
            )  # fmt: skip
            made.append((asked, new, report))
    first_asked, first, report = made[0]
    result: dict[str, Any] = {
        "take": first.pk,
        "takes": [t.pk for _, t, _ in made],
        "source_take": take.pk,
        "model": _describe(row),
        "knobs": first_asked,
        "predicted": report["predicted"],
        "descriptors": report["descriptors"],
        "edit": report["edit"],
        "knob_unit": report["knob_unit"],
        "residual": report["residual"],
        "iterations": report["iterations"],
        "converged": report["converged"],
    }
    if family:
        result["family"] = {
            "factor": family["factor"],
            "members": [
                {
                    "value": asked[family["factor"]],
                    "take": t.pk,
                    "predicted": r["predicted"]["after"],
                    "converged": r["converged"],
                }
                for asked, t, r in made
            ],
        }
    ctx.plots.append(_predicted_plot(made))
    return result


def _knob_text(knobs: dict[str, float]) -> str:
    turned = [f"{f} {v:+g}" for f, v in knobs.items() if v]
    return "Effort " + (", ".join(turned) if turned else "unchanged")


def _predicted_plot(made: list[tuple[dict[str, float], Take, dict[str, Any]]]) -> dict[str, Any]:
    x = list(range(len(FACTORS)))
    before = made[0][2]["predicted"]["before"]
    series = [plots.series("before", x, [before[f] for f in FACTORS], color="#aaaaaa")]
    for asked, _, report in made:
        after = report["predicted"]["after"]
        series.append(plots.series(_knob_text(asked), x, [after[f] for f in FACTORS]))
    return plots.plot(
        "effort-predicted",
        "The model's reading of the take before and after the edit",
        "bar",
        "factor",
        "predicted value (-1 .. +1)",
        series,
        x_ticks=list(FACTORS),
    )


HANDLERS = {
    "effort_train": handle_effort_train,
    "effort_predict": handle_effort_predict,
    "effort_edit": handle_effort_edit,
}
