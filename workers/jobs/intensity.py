"""Handlers of the ``intensity`` family (7.4): params in ``learning/job_types/intensity.py``,
engine ``motionlab.laban.intensity``."""

from __future__ import annotations

from typing import Any

import numpy as np

from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab.laban import features as lf
from motionlab.laban import intensity as li
from motions import services as motion_services
from motions.models import Take
from motions.selectors import neutral_reference_takes

from . import plots
from .context import JobContext
from .takes import load_takes

CLASS_COLORS = {"high": "#e4572e", "low": "#2e86ab"}


def neutral_references(
    takes: list[Take], explicit: list[tuple[Take, Any]] | None
) -> list[list[Any]]:
    """For each take, the neutral takes of its movement (``reference="neutral"`` models).

    With ``explicit`` (the job's ``neutral_takes``) a take gets those of its own content, or all
    of them when none shares it. Otherwise the database is asked for captured or synthetic
    takes of the same content whose style is ``normal`` or ``neutral``, preferring the same
    performer (:func:`motions.selectors.neutral_reference_takes`). A take with no reference
    is a clear error, not a silent fallback.
    """
    out: list[list[Any]] = []
    cache: dict[int, Any] = {}
    for take in takes:
        if explicit is not None:
            same = [m for t, m in explicit if t.content == take.content]
            out.append(same or [m for _, m in explicit])
            continue
        refs = neutral_reference_takes(take)
        for t in refs:
            if t.pk not in cache:
                cache[t.pk] = motion_services.load_motion(t)
        out.append([cache[t.pk] for t in refs])
    return out


def _without_predictions(report: dict[str, Any]) -> dict[str, Any]:
    return {
        k: (_without_predictions(v) if isinstance(v, dict) else v)
        for k, v in report.items()
        if k not in ("predictions", "model")
    }


def _projection_plot(
    model: li.IntensityClassifier,
    items: list[tuple[Take, Any, str]],
    references: list[list[Any]] | None = None,
) -> dict:
    lines = []
    for i, (take, motion, label) in enumerate(items):
        proj = li.projection(model, motion, references[i] if references else None)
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
        note=f"threshold {float(model.threshold_):.3g}. The model fitted on all these takes "
        "(in-sample): a clean split here does not say it generalises; the cross-validated "
        "accuracies in the result do",
        threshold=float(model.threshold_),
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
    reference = p["reference"]
    if reference == "neutral":
        defaults = dict(li.NEUTRAL_REFERENCE_MODEL)
        defaults.update({k: p[k] for k in ("features", "aggregate", "window") if p.get(k)})
    else:
        defaults = {"features": p.get("features") or lf.DEFAULT_FEATURES}
        defaults.update({k: p[k] for k in ("aggregate", "window") if p.get(k) is not None})
    defaults.pop("reference", None)
    clf = li.IntensityClassifier(
        side=p["side"],
        discriminant=p["discriminant"],
        reference=reference,
        **defaults,
    )
    refs = None
    if reference == "neutral":
        ctx.progress(0.05, "finding each take's neutral reference")
        explicit = load_takes(p["neutral_takes"]) if p.get("neutral_takes") else None
        refs = neutral_references([t for t, _ in high + low], explicit)
    ctx.progress(0.15, "grouped cross-validation by take")
    report = li.evaluate(
        motions, labels, groups, classifier=clf, n_splits=min(5, len(set(groups))),
        references=refs,
    )  # fmt: skip
    ctx.progress(0.6, "fitting the final model on all takes")
    clf.fit(motions, labels, references=refs)
    metrics = _without_predictions(report)
    ctx.progress(0.75, "plots")
    items = [(t, m, "high") for t, m in high] + [(t, m, "low") for t, m in low]
    ctx.plots.append(_projection_plot(clf, items, refs))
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
        params={
            "side": clf.side,
            "features": clf.features,
            "discriminant": clf.discriminant,
            "reference": clf.reference,
            "aggregate": clf.aggregate,
            "window": clf.window,
        },
        metrics=metrics,
        training_takes=[t for t, _ in high + low],
        job=job,
        user=job.created_by,
    )
    warnings = []
    base = report["baseline"]
    if report["take_accuracy"] < base["take_accuracy"]:
        warnings.append(
            f"cross-validated take accuracy {report['take_accuracy']:.2f} is below the "
            f"mean-speed baseline's {base['take_accuracy']:.2f}: with these takes the feature "
            "set does not generalise across takes; try reference 'neutral' with neutral takes "
            "of the movement, or more takes"
        )
    return {
        "model": model.pk,
        "cv_accuracy": report["cv_accuracy"],
        "take_accuracy": report["take_accuracy"],
        **({"warnings": warnings} if warnings else {}),
        "fisher_ratio": report["fisher_ratio"],
        "confusion": report["confusion"],
        "baseline": _without_predictions(report["baseline"]),
        "classes": ["high", "low"],
        "features": clf.features,
        "side": clf.side,
        "reference": clf.reference,
        "reference_note": _reference_note(clf.reference, bool(p.get("neutral_takes"))),
    }


def _reference_note(reference: str, explicit: bool) -> str:
    """Which reference the model used, in words (``reference`` defaults to neutral when every
    take has a neutral rendition of its movement)."""
    if reference != "neutral":
        return "absolute features: reference none (asked for, or a take lacks a neutral rendition)"
    if explicit:
        return "each take scored against the given neutral_takes of its movement"
    return "each take scored against its movement's takes of style normal or neutral"


def handle_intensity_classify(job: Job, ctx: JobContext) -> dict[str, Any]:
    model_row = TrainedModel.objects.get(pk=job.params["model"])
    clf = li.IntensityClassifier.from_dict(
        job_services.load_model_artifact(model_row)["classifier"]
    )
    out, lines = [], []
    items = load_takes(job.params["takes"])
    refs: list[Any] = [None] * len(items)
    if clf.reference == "neutral":
        explicit = (
            load_takes(job.params["neutral_takes"]) if job.params.get("neutral_takes") else None
        )
        refs = neutral_references([t for t, _ in items], explicit)
    for i, (take, motion) in enumerate(items):
        ctx.progress(0.1 + 0.8 * i / len(items), f"classifying {take.name}")
        verdict = clf.classify_take(motion, refs[i])
        frames = clf.predict_frames(motion, refs[i])
        out.append(
            {
                "take": take.pk,
                "label": verdict["label"],
                "high_fraction": float(verdict["high_fraction"]),
                "n_moving": int(verdict.get("n_moving", int(np.sum(frames["moving"])))),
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
            threshold=0.0,
        )
    )
    return {"model": model_row.pk, "takes": out}


HANDLERS = {
    "intensity_train": handle_intensity_train,
    "intensity_classify": handle_intensity_classify,
}
