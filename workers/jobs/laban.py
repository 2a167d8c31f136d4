"""Handlers of the Laban pipelines (dissertation 7.3-7.6)."""

from __future__ import annotations

from typing import Any

import numpy as np

from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab.laban import features as lf
from motionlab.laban import intensity as li
from motions import services as motion_services
from motions.models import Take

from . import plots
from .context import JobContext

CLASS_COLORS = {"high": "#e4572e", "low": "#2e86ab"}


def load_takes(ids: list[int]) -> list[tuple[Take, Any]]:
    takes = {t.pk: t for t in Take.objects.filter(pk__in=ids).select_related("skeleton")}
    missing = [i for i in ids if i not in takes]
    if missing:
        raise ValueError(f"takes {missing} no longer exist")
    return [(takes[i], motion_services.load_motion(takes[i])) for i in ids]


def _without_predictions(report: dict[str, Any]) -> dict[str, Any]:
    return {
        k: (_without_predictions(v) if isinstance(v, dict) else v)
        for k, v in report.items()
        if k not in ("predictions", "model")
    }


def _projection_plot(model: li.IntensityClassifier, items: list[tuple[Take, Any, str]]) -> dict:
    lines = []
    for take, motion, label in items:
        proj = li.projection(model, motion)
        lines.append(
            plots.series(
                f"{take.name} ({label})",
                proj["time"],
                proj["projection"],
                color=CLASS_COLORS.get(label),
            )
        )
    return plots.plot(
        "projection",
        "Per-frame projection onto the discriminant (fig. 7.17)",
        "line",
        "time (s)",
        "w · x (above the threshold: high)",
        lines,
        note=f"threshold {float(model.threshold_):.3g}",
    )


def _embedding_plot(model: li.IntensityClassifier, motions: list[Any], labels: list[str]) -> dict:
    rows, classes = [], []
    for motion, label in zip(motions, labels, strict=True):
        standard = lf.to_standard(motion)
        X, index = lf.compute_features(standard, model.features, model.side)
        moving = lf.moving_mask(standard, model.side, model.moving_threshold)[index]
        rows.append(X[moving])
        classes.extend([label] * int(moving.sum()))
    Y, sub_labels, _ = li.lle_embedding(np.vstack(rows), np.asarray(classes))
    series = [
        plots.series(c, Y[sub_labels == c, 0], Y[sub_labels == c, 1], color=CLASS_COLORS.get(c))
        for c in ("high", "low")
    ]
    return plots.plot(
        "lle",
        "LLE embedding of moving frames, by class (7.4)",
        "scatter",
        "component 1",
        "component 2",
        series,
    )


def handle_intensity_train(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    high = load_takes(p["high_takes"])
    low = load_takes(p["low_takes"])
    motions = [m for _, m in high] + [m for _, m in low]
    labels = ["high"] * len(high) + ["low"] * len(low)
    groups = [t.pk for t, _ in high] + [t.pk for t, _ in low]
    clf = li.IntensityClassifier(
        features=p.get("features") or lf.DEFAULT_FEATURES,
        side=p.get("side", "both"),
        discriminant=p.get("discriminant", "lda"),
    )
    ctx.progress(0.15, "grouped cross-validation by take")
    report = li.evaluate(motions, labels, groups, classifier=clf, n_splits=min(5, len(set(groups))))
    ctx.progress(0.6, "fitting the final model on all takes")
    clf.fit(motions, labels)
    metrics = _without_predictions(report)
    ctx.progress(0.75, "plots")
    items = [(t, m, "high") for t, m in high] + [(t, m, "low") for t, m in low]
    ctx.plots.append(_projection_plot(clf, items))
    ctx.plots.append(_embedding_plot(clf, motions, labels))
    ctx.plots.append(
        plots.heatmap(
            "confusion",
            "Take confusion (grouped CV)",
            report["confusion"],
            ["high", "low"],
            ["high", "low"],
            "predicted",
            "true",
        )
    )
    model = job_services.create_trained_model(
        algorithm="intensity",
        name=f"intensity ({clf.features}, {clf.side})",
        artifact={"kind": "IntensityClassifier", "classifier": clf.to_dict()},
        params={k: p.get(k) for k in ("side", "features", "discriminant")},
        metrics=metrics,
        training_takes=[t for t, _ in high + low],
        job=job,
        user=job.created_by,
    )
    return {
        "model": model.pk,
        "cv_accuracy": report["cv_accuracy"],
        "take_accuracy": report["take_accuracy"],
        "fisher_ratio": report["fisher_ratio"],
        "confusion": report["confusion"],
        "baseline": _without_predictions(report["baseline"]),
        "classes": ["high", "low"],
        "features": clf.features,
        "side": clf.side,
    }


def handle_intensity_classify(job: Job, ctx: JobContext) -> dict[str, Any]:
    model_row = TrainedModel.objects.get(pk=job.params["model"])
    clf = li.IntensityClassifier.from_dict(
        job_services.load_model_artifact(model_row)["classifier"]
    )
    out, lines = [], []
    items = load_takes(job.params["takes"])
    for i, (take, motion) in enumerate(items):
        ctx.progress(0.1 + 0.8 * i / len(items), f"classifying {take.name}")
        verdict = clf.classify_take(motion)
        frames = clf.predict_frames(motion)
        out.append(
            {
                "take": take.pk,
                "label": verdict["label"],
                "high_fraction": float(verdict["high_fraction"]),
            }
        )
        score = np.where(frames["moving"], frames["score"], np.nan)
        lines.append(
            plots.series(
                f"{take.name} → {verdict['label']}",
                np.asarray(frames["frame_index"]) * motion.frame_time,
                score,
                color=CLASS_COLORS.get(verdict["label"]),
            )
        )
    ctx.plots.append(
        plots.plot(
            "scores",
            "Per-frame intensity score (positive: high; gaps: little arm motion)",
            "line",
            "time (s)",
            "score",
            lines,
        )
    )
    return {"model": model_row.pk, "takes": out}


HANDLERS = {
    "intensity_train": handle_intensity_train,
    "intensity_classify": handle_intensity_classify,
}
