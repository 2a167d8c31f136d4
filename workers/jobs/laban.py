"""Handlers of the Laban pipelines (dissertation 7.3-7.6)."""

from __future__ import annotations

from typing import Any

import numpy as np

from learning import services as job_services
from learning.job_types import neutral_reference_takes
from learning.models import Job, TrainedModel
from motionlab.kinematics import Motion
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


#: Styles that mark a take as the neutral rendition of its movement (Bandai: "normal").


def neutral_references(
    takes: list[Take], explicit: list[tuple[Take, Any]] | None
) -> list[list[Any]]:
    """For each take, the neutral takes of its movement (``reference="neutral"`` models).

    With ``explicit`` (the job's ``neutral_takes``) a take gets those of its own content, or all
    of them when none shares it. Otherwise the database is asked for captured or synthetic
    takes of the same content whose style is ``normal`` or ``neutral``, preferring the same
    performer (:func:`learning.job_types.neutral_reference_takes`). A take with no reference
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
    reference = p.get("reference", "none")
    if reference == "neutral":
        defaults = dict(li.NEUTRAL_REFERENCE_MODEL)
        defaults.update({k: p[k] for k in ("features", "aggregate", "window") if p.get(k)})
    else:
        defaults = {"features": p.get("features") or lf.DEFAULT_FEATURES}
        defaults.update({k: p[k] for k in ("aggregate", "window") if p.get(k) is not None})
    defaults.pop("reference", None)
    clf = li.IntensityClassifier(
        side=p.get("side", "both"),
        discriminant=p.get("discriminant", "lda"),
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
    }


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


# ---------------------------------------------------------------------------- bands, timenorm

BAND_COLORS = [
    "#1b4965",
    "#5fa8d3",
    "#2a7f8f",
    "#7b6fb0",
    "#d9822b",
    "#e76f51",
    "#bc4749",
    "#6a994e",
    "#7c9a2e",
    "#386641",
    "#8d99ae",
    "#2b2d42",
]


def most_active_joints(motion: Any, n: int = 4) -> list[str]:
    """Joints whose local rotation moves most: a skeleton-agnostic default for plots."""
    from motionlab import rotations

    speed = np.linalg.norm(rotations.angular_velocity(motion.rotations, motion.frame_time), axis=-1)
    order = np.argsort(-speed.mean(axis=0))
    return [motion.skeleton.names[j] for j in order[:n]]


def _check_joints(motion: Any, joints: list[str] | None) -> list[str]:
    if not joints:
        return most_active_joints(motion)
    unknown = [j for j in joints if j not in motion.skeleton.names]
    if unknown:
        raise ValueError(
            f"unknown joints {unknown}; this skeleton has {list(motion.skeleton.names)}"
        )
    return joints


def save_generated(
    job: Job, motion: Any, name: str, sources: list[Take], **provenance: Any
) -> Take:
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=name,
            content=sources[0].content if sources else "",
            performer=sources[0].performer.name if sources and sources[0].performer else None,
            intensity=provenance.pop("intensity", Take.Intensity.NEUTRAL),
        ),
        source=Take.Source.GENERATED,
        provenance={
            "job": job.pk,
            "type": job.type,
            "params": job.params,
            "source_takes": [t.pk for t in sources],
            **motion_services.inherited_units(sources),
            **provenance,
        },
        source_takes=sources,
        source_job=job,
        created_by=job.created_by,
    )


def _hz(x: float) -> str:
    return f"{x:.2g}" if x < 10 else f"{x:.0f}"


def band_names(labels: tuple[str, ...] | list[str], fps: float) -> list[str]:
    """Band labels with their half-power frequency ranges, e.g. "L0 · 3.9-15 Hz"."""
    from motionlab.signal import bands as sbands

    edges = sbands.band_edges(len(labels) - 1, fps)
    return [
        f"{label} · {_hz(lo)}–{_hz(hi)} Hz" if lo > 0 else f"{label} · < {_hz(hi)} Hz"
        for label, (lo, hi) in zip(labels, edges, strict=True)
    ]


def _band_hz(labels: tuple[str, ...], fps: float) -> list[dict[str, Any]]:
    """``[{"band": "L0", "low": ..., "high": ...}, ...]``: half-power edges in Hz per band
    (``motionlab.signal.bands``), in band order (a list: PostgreSQL's jsonb reorders keys)."""
    from motionlab.signal import bands as sbands

    edges = sbands.band_edges(len(labels) - 1, fps)
    return [
        {"band": label, "low": round(lo, 4), "high": round(hi, 4)}
        for label, (lo, hi) in zip(labels, edges, strict=True)
    ]


def handle_bands(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import style

    ((take, motion),) = load_takes([job.params["take"]])
    joints = _check_joints(motion, job.params.get("joints"))
    ctx.progress(0.2, "Laplacian pyramid")
    table = style.band_table(motion, joints, magnitude=True, levels=job.params.get("levels"))
    names = band_names(table.band_labels, motion.fps)
    energy = {}
    for name in joints:
        values = table.values[name]  # (bands, T) magnitudes
        ctx.plots.append(
            plots.plot(
                f"bands-{name}",
                f"{name}: log-map magnitude per band (figs. 7.11-7.13)",
                "line",
                "time (s)",
                "|log map| (rad/2)",
                [
                    plots.series(
                        label, table.time, values[b], color=BAND_COLORS[b % len(BAND_COLORS)]
                    )
                    for b, label in enumerate(names)
                ]
                + [plots.series("signal", table.time, table.signal[name], color="#111111")],
            )
        )
        energy[name] = [float(np.mean(values[b] ** 2)) for b in range(values.shape[0])]
    ctx.plots.append(
        plots.heatmap(
            "band-energy",
            "Mean squared magnitude per band, (rad/2)²",
            [energy[j] for j in joints],
            names,
            joints,
            "band",
            "joint",
            note="The mean over the take of each band's squared log-map magnitude (half-angles, "
            "as in the band plots), in (rad/2)²; darker cells hold more of the joint's motion.",
        )
    )
    return {
        "take": take.pk,
        "joints": joints,
        "bands": list(table.band_labels),
        "band_count": len(table.band_labels),
        "band_hz": _band_hz(table.band_labels, motion.fps),
        "energy": energy,
    }


def _compare_bands(
    ctx: JobContext,
    prefix: str,
    motions: dict[str, Any],
    joints: list[str],
    levels: int | None,
    colors: dict[str, str],
    note: str = "",
) -> None:
    """Plots of a band job's inputs beside its output, for the result page.

    Per joint, the log-map magnitude over normalised time (takes of different lengths, e.g.
    a DTW-aligned mix, share one axis), and one heatmap of the mean squared magnitude per band.
    Every take is decomposed about the same tangent points, the first take's mean rotations,
    so that equal bands mean the same thing in each (as the mix itself is computed).
    """
    from motionlab.laban import style
    from motionlab.signal import bands as sbands

    first = next(iter(motions.values()))
    n = min(sbands.band_count(m.n_frames) for m in motions.values())
    lv = min(levels, n) if levels is not None else n
    mean = style.band_decompose(first, joints, lv).pyramid.mean
    tables = {
        k: style.band_table(m, joints, magnitude=True, levels=lv, mean=mean)
        for k, m in motions.items()
    }
    rows, ticks = [], []
    for name in joints:
        ctx.plots.append(
            plots.plot(
                f"{prefix}-{name}",
                f"{name}: log-map magnitude about the input's mean rotation",
                "line",
                "normalised time",
                "|log map| (rad/2)",
                [
                    plots.series(
                        k,
                        np.linspace(0.0, 1.0, t.time.size),
                        t.signal[name],
                        color=colors[k],
                        dash="5 4" if i < len(tables) - 1 else None,
                    )
                    for i, (k, t) in enumerate(tables.items())
                ],
            )
        )
        for k, t in tables.items():
            rows.append([float(np.mean(t.values[name][b] ** 2)) for b in range(len(t.band_labels))])
            ticks.append(f"{name} · {k}")
    ctx.plots.append(
        plots.heatmap(
            f"{prefix}-energy",
            "Mean squared magnitude per band, (rad/2)²",
            rows,
            band_names(next(iter(tables.values())).band_labels, first.fps),
            ticks,
            "band",
            "joint · take",
            note=note,
        )
    )


def handle_band_mix(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import style

    (a_take, a), (b_take, b) = load_takes([job.params["take_a"], job.params["take_b"]])
    feet = job.params.get("feet", "free")
    ctx.progress(0.2, "aligning and mixing bands" + (", planting feet" * (feet == "contact")))
    path = style.align(a, b)
    report: list[dict[str, Any]] = []
    mixed = style.band_mix(
        a, b, job.params["deltas"], levels=job.params.get("levels"), path=path, feet=feet,
        feet_report=report,
    )  # fmt: skip
    take = save_generated(
        job,
        mixed,
        f"band mix of {a_take.name} and {b_take.name}",
        [a_take, b_take],
        deltas=job.params["deltas"],
        feet=feet,
    )
    ctx.progress(0.8, "plots")
    # The inputs on the mix's own (DTW-warped) clock, so that a band taken from one input
    # shows that input's energy in the mix's row.
    warped = {
        f"{k} (aligned)": Motion(m.skeleton, m.frame_time, m.rotations[path[:, i]],
                                 m.translations[path[:, i]])
        for i, (k, m) in enumerate((("a", a), ("b", b)))
    }  # fmt: skip
    _compare_bands(
        ctx, "mix", {**warped, "mix": mixed}, most_active_joints(a, 3), job.params.get("levels"),
        {"a (aligned)": "#2e86ab", "b (aligned)": "#e4572e", "mix": "#111111"},
        note="delta 1 keeps take_a's band (the dissertation's low), 0 takes take_b's; the "
        "inputs are shown DTW-aligned, on the mix's clock",
    )  # fmt: skip
    units = motion_services.inherited_units([a_take, b_take])
    return {
        "takes": [take.pk],
        "frames": mixed.n_frames,
        "alignment_frames": int(path.shape[0]),
        "feet": {**_feet_mode(feet, a, units), **_feet_numbers(report[0])},
    }


def handle_band_gain(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import style

    ((src, motion),) = load_takes([job.params["take"]])
    joints = job.params.get("joints") or None
    if joints:
        _check_joints(motion, joints)
    feet = job.params.get("feet", "contact")
    ctx.progress(0.2, "equalising bands" + (", planting feet" * (feet == "contact")))
    report: list[dict[str, Any]] = []
    out = style.band_gain(motion, job.params["gains"], joints=joints, feet=feet, feet_report=report)
    take = save_generated(
        job, out, f"{src.name} (band gains)", [src], gains=job.params["gains"], feet=feet
    )
    ctx.progress(0.8, "plots")
    _compare_bands(
        ctx, "gain", {"input": motion, "output": out}, (joints or most_active_joints(motion))[:4],
        None, {"input": "#888888", "output": "#2e86ab"},
        note="the output's bands are measured by decomposing it again; Laplacian-pyramid bands "
        "are not orthogonal, so a gain on one band also shows in its neighbours (a gain of 1 "
        "everywhere reproduces the take)",
    )  # fmt: skip
    units = motion_services.inherited_units([src])
    return {
        "takes": [take.pk],
        "frames": out.n_frames,
        "feet": {**_feet_mode(feet, motion, units), **_feet_numbers(report[0])},
    }


def handle_timenorm(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import style

    p = job.params
    items = load_takes(p["takes"])
    takes = [t for t, _ in items]
    motions = [m for _, m in items]
    first = takes[0].skeleton
    if first is None or not all(first.same_joints(t.skeleton) for t in takes[1:]):
        raise ValueError("time normalisation compares joint angles: all takes need one skeleton")

    def group(t: Take) -> str:
        who = t.performer.name if (p.get("by_performer") and t.performer) else ""
        return f"{t.intensity} · {who}" if who else t.intensity

    groups = [group(t) for t in takes]
    joints = _check_joints(motions[0], p.get("joints"))
    ctx.progress(0.2, "time-normalising every take")
    tn = style.group_time_normalize(
        motions,
        groups,
        n_harmonics=p.get("harmonics", 7),
        length=p.get("length", 1000),
        joints=joints,
    )
    x = np.linspace(0.0, 1.0, tn.mean.shape[1])
    colors = ["#e4572e", "#2e86ab", "#76b041", "#ffc914", "#8e5572", "#17bebb"]
    for j, name in enumerate(tn.joint_names):
        series = []
        for g, label in enumerate(tn.labels):
            mean = np.linalg.norm(tn.mean[g, :, j], axis=-1)
            sd = np.linalg.norm(tn.std[g, :, j], axis=-1)
            series.append(
                plots.series(
                    f"{label} (n={tn.counts.get(label, 0)})",
                    x,
                    mean,
                    band=(mean - sd, mean + sd),
                    color=colors[g % len(colors)],
                )
            )
        ctx.plots.append(
            plots.plot(
                f"timenorm-{name}",
                f"{name}: mean ± sd after time normalisation",
                "line",
                "normalised time",
                "|log map| about the pooled mean",
                series,
            )
        )
    result: dict[str, Any] = {
        "groups": [str(g) for g in tn.labels],
        "counts": {str(k): v for k, v in tn.counts.items()},
        "joints": list(tn.joint_names),
        "length": int(tn.mean.shape[1]),
    }
    highs = [(t, m) for t, m in items if t.intensity == Take.Intensity.HIGH]
    lows = [(t, m) for t, m in items if t.intensity == Take.Intensity.LOW]
    pairs = _pairs(highs, lows)
    paired = {t.pk for pair in pairs for t, _ in pair}
    unpaired = sorted(t.pk for t, _ in highs + lows if t.pk not in paired)
    if unpaired:
        result["unpaired_takes"] = unpaired
    if pairs:
        ctx.progress(0.6, "band regression high -> low")
        reg = style.band_regression(
            [h for (_, h), _ in pairs],
            [lo for _, (_, lo) in pairs],
            joints=joints,
            performers=[(h.performer.name if h.performer else "") for (h, _), _ in pairs],
        )
        result["band_regression"] = {
            "joints": list(reg.joint_names),
            "bands": list(reg.band_labels),
            "coefficients": np.round(reg.coefficients, 6).tolist(),
            "residual_rms": np.round(reg.residual_rms, 6).tolist(),
            "identity_rms": np.round(reg.identity_rms, 6).tolist(),
            "pairs": [[h.pk, lo.pk] for (h, _), (lo, _) in pairs],
        }
        ctx.plots.append(
            plots.heatmap(
                "band-regression",
                "Band coefficients mapping high to low",
                reg.coefficients,
                list(reg.band_labels),
                list(reg.joint_names),
                "band",
                "joint",
                note="1 keeps the band; < 1 damps it. Each coefficient is a least-squares fit "
                f"over the time-normalised frames of {len(pairs)} high/low pair"
                f"{'s' if len(pairs) != 1 else ''} (same performer and content)"
                + (
                    f"; left out for want of a partner: takes {', '.join(map(str, unpaired))}"
                    if unpaired
                    else ""
                ),
            )
        )
    return result


def _pairs(highs: list[tuple[Take, Any]], lows: list[tuple[Take, Any]]) -> list[tuple[Any, Any]]:
    """High and low takes of the same performer and content, paired in upload order."""

    def key(t: Take) -> tuple[Any, str]:
        return (t.performer_id, t.content)

    out: list[tuple[Any, Any]] = []
    for k in {key(t) for t, _ in highs}:
        hs = sorted((x for x in highs if key(x[0]) == k), key=lambda x: x[0].pk)
        ls = sorted((x for x in lows if key(x[0]) == k), key=lambda x: x[0].pk)
        out.extend(zip(hs, ls, strict=False))
    return out


# ---------------------------------------------------------------------------- interpolation


def handle_interpolate(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import interpolation

    p = job.params
    (low_take, low), (high_take, high) = load_takes([p["low_take"], p["high_take"]])
    ctx.progress(0.1, "DTW alignment")
    alignment = interpolation.align_takes(low, high)
    feet = p.get("feet", "contact")
    ctx.progress(
        0.4, f"slerp at {len(p['alphas'])} alphas" + (", planting feet" * (feet == "contact"))
    )
    reports: list[dict[str, Any]] = []
    motions = interpolation.interpolate(
        low,
        high,
        p["alphas"],
        timing=p.get("timing", "blend"),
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
                timing=p.get("timing", "blend"),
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
        "timing": p.get("timing", "blend"),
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
        **_feet_mode(feet, low, units),
        "per_alpha": [
            {"alpha": a, **_feet_numbers(r)} for a, r in zip(alphas, reports, strict=True)
        ],
    }


def _feet_mode(feet: str, motion: Any, units: dict[str, str]) -> dict[str, Any]:
    """The feet mode a job ran with (``free`` where no legs are recognised), a note, the units."""
    from motionlab import contact

    legs = contact.find_legs(motion.skeleton) if feet == "contact" else []
    note = None
    if feet == "contact" and not legs:
        note = "no legs recognised in this skeleton: the feet were left free"
    return {
        "mode": feet if (feet == "free" or legs) else "free",
        "note": note,
        "units": units.get("units", "unknown"),
    }


def _feet_numbers(report: dict[str, Any]) -> dict[str, Any]:
    """One :func:`motionlab.contact.lock_feet` report, rounded for the result."""
    return {
        "frames": report["frames"],
        "max_correction": round(report["max_correction"], 4),
        "max_lift": round(report["max_lift"], 4),
        "max_drop": round(report["max_drop"], 4),
        "max_residual": round(report["max_residual"], 4),
        "max_toe_lift": round(report["max_toe_lift"], 4),
    }


# ---------------------------------------------------------------------------- personality


def take_label(take: Take, label: str) -> str | None:
    if label == "style":
        return take.style or None
    from laban.selectors import consensus_state_drive

    return consensus_state_drive(take)


def handle_personality_train(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import personality as lp

    p = job.params
    items = load_takes(p["takes"])
    labelled = [(t, m, take_label(t, p["label"])) for t, m in items]
    missing = [t.pk for t, _, lab in labelled if not lab]
    if missing:
        raise ValueError(f"takes {missing} have no {p['label']} label")
    ctx.progress(0.2, "take features")
    X = np.stack([lp.take_features(m) for _, m, _ in labelled])
    labels = [lab for _, _, lab in labelled]
    groups = [
        (t.content if p.get("group_by", "content") == "content" else t.performer_id)
        for t, _, _ in labelled
    ]
    if len(set(groups)) < 2:
        raise ValueError(f"leave-one-{p.get('group_by', 'content')}-out needs at least 2 groups")
    ctx.progress(0.4, "leave-one-group-out evaluation")
    report = lp.evaluate_leave_one_group_out(
        None, labels, groups, method=p.get("method", "lda"), features=X
    )
    classes = [str(c) for c in report["labels"]]
    ctx.plots.append(
        plots.heatmap(
            "confusion",
            "Confusion (leave one group out)",
            report["confusion"],
            classes,
            classes,
            "predicted",
            "true",
        )
    )
    per_group = {str(k): v for k, v in (report.get("per_group") or {}).items()}
    if per_group:
        ctx.plots.append(
            plots.plot(
                "per-group",
                "Accuracy per held-out group",
                "bar",
                "group",
                "accuracy",
                [
                    plots.series(
                        "accuracy",
                        list(range(len(per_group))),
                        [
                            float(v if not isinstance(v, dict) else v.get("accuracy", 0))
                            for v in per_group.values()
                        ],
                    )
                ],
                x_ticks=list(per_group),
            )
        )
    model = job_services.create_trained_model(
        algorithm="personality",
        name=f"personality ({p['label']}, {p.get('method', 'lda')})",
        # The artifact holds the training features and labels: loading refits the same
        # deterministic estimator, so no pickle is ever stored.
        artifact={
            "kind": "PersonalityClassifier",
            "method": p.get("method", "lda"),
            "features": np.round(X, 9).tolist(),
            "labels": labels,
            "takes": [t.pk for t, _, _ in labelled],
        },
        params={k: p.get(k) for k in ("label", "method", "group_by")},
        metrics={k: v for k, v in report.items() if k != "per_group"} | {"per_group": per_group},
        training_takes=[t for t, _, _ in labelled],
        job=job,
        user=job.created_by,
    )
    return {
        "model": model.pk,
        "accuracy": report["accuracy"],
        "chance": report["chance"],
        "majority": report["majority"],
        "classes": classes,
        "confusion": report["confusion"],
        "n_takes": len(labelled),
    }


def _personality_model(model_row: TrainedModel) -> tuple[Any, dict[str, Any]]:
    from motionlab.laban import personality as lp

    art = job_services.load_model_artifact(model_row)
    clf = lp.PersonalityClassifier(method=art["method"], random_state=0)
    clf.fit(np.asarray(art["features"]), art["labels"])
    return clf, art


def _no_examples_message(take: Take, target: str, example_ids: list[int], rows: Any) -> str:
    """Why a personality cannot be transferred to ``take``: no training take of ``target``
    is left, or none has the take's joints."""
    if not rows:
        return (
            f"the model's training takes of {target!r} ({example_ids}) no longer exist: "
            "retrain the model"
        )
    rigs = sorted({f"{t.skeleton.joint_count} joints" for t in rows if t.skeleton})
    return (
        f"no training take of {target!r} has the joints of take {take.pk} "
        f"({take.skeleton.joint_count if take.skeleton else 0} joints); the model's examples of "
        f"{target!r} are on rigs of {', '.join(rigs) or 'no skeleton'}"
    )


def handle_personality_apply(job: Job, ctx: JobContext) -> dict[str, Any]:
    from motionlab.laban import personality as lp

    p = job.params
    model_row = TrainedModel.objects.get(pk=p["model"])
    clf, art = _personality_model(model_row)
    if p["target"] not in art["labels"]:
        raise ValueError(
            f"the model knows no class {p['target']!r}; it has {sorted(set(art['labels']))}"
        )
    ((take, motion),) = load_takes([p["take"]])
    example_ids = [
        t for t, lab in zip(art["takes"], art["labels"], strict=True) if lab == p["target"]
    ]
    rows = Take.objects.filter(pk__in=example_ids).select_related("skeleton")
    own = take.skeleton
    same = {t.pk for t in rows if own is not None and own.same_joints(t.skeleton)}
    examples = [m for t, m in load_takes([i for i in example_ids if i in same])]
    if not examples:
        raise ValueError(_no_examples_message(take, p["target"], example_ids, rows))
    ctx.progress(0.3, f"transferring {p['target']} from {len(examples)} examples")
    out = lp.apply_personality(motion, examples, amount=p.get("amount", 1.0))
    classes = list(clf.classes_)
    k = classes.index(p["target"])
    before = float(clf.predict_proba(lp.take_features(motion)[None])[0, k])
    after = float(clf.predict_proba(lp.take_features(out)[None])[0, k])
    new = save_generated(job, out, f"{take.name} as {p['target']}", [take], target=p["target"])
    ctx.plots.append(
        plots.plot(
            "target-probability",
            f"P({p['target']}) before and after",
            "bar",
            "",
            "probability",
            [plots.series("P", [0, 1], [before, after])],
            x_ticks=["before", "after"],
        )
    )
    return {
        "takes": [new.pk],
        "target": p["target"],
        "before": before,
        "after": after,
        "examples": len(examples),
    }


HANDLERS.update(
    {
        "bands": handle_bands,
        "band_mix": handle_band_mix,
        "band_gain": handle_band_gain,
        "timenorm": handle_timenorm,
        "interpolate": handle_interpolate,
        "personality_train": handle_personality_train,
        "personality_apply": handle_personality_apply,
    }
)
