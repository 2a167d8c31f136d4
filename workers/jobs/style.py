"""Handlers of the ``style`` family: frequency bands, band mixing, the band equalizer and time
normalisation (3.1, 7.3). Params in ``learning/job_types/style.py``, engine
``motionlab.laban.style`` (on ``motionlab.signal.bands``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from learning.models import Job
from motionlab import rotations
from motionlab.kinematics import Motion
from motionlab.laban import style
from motionlab.signal import bands as sbands
from motions import services as motion_services
from motions.models import Take

from . import plots
from .context import JobContext
from .feet import feet_mode, feet_numbers
from .takes import load_takes, save_generated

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


def _hz(x: float) -> str:
    return f"{x:.2g}" if x < 10 else f"{x:.0f}"


def band_names(labels: tuple[str, ...] | list[str], fps: float) -> list[str]:
    """Band labels with their half-power frequency ranges, e.g. "L0 · 3.9-15 Hz"."""
    edges = sbands.band_edges(len(labels) - 1, fps)
    return [
        f"{label} · {_hz(lo)}–{_hz(hi)} Hz" if lo > 0 else f"{label} · < {_hz(hi)} Hz"
        for label, (lo, hi) in zip(labels, edges, strict=True)
    ]


def _band_hz(labels: tuple[str, ...], fps: float) -> list[dict[str, Any]]:
    """``[{"band": "L0", "low": ..., "high": ...}, ...]``: half-power edges in Hz per band
    (``motionlab.signal.bands``), in band order (a list: PostgreSQL's jsonb reorders keys)."""
    edges = sbands.band_edges(len(labels) - 1, fps)
    return [
        {"band": label, "low": round(lo, 4), "high": round(hi, 4)}
        for label, (lo, hi) in zip(labels, edges, strict=True)
    ]


def handle_bands(job: Job, ctx: JobContext) -> dict[str, Any]:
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
    (a_take, a), (b_take, b) = load_takes([job.params["take_a"], job.params["take_b"]])
    feet = job.params["feet"]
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
        "feet": {**feet_mode(feet, a, units), **feet_numbers(report[0])},
    }


def handle_band_gain(job: Job, ctx: JobContext) -> dict[str, Any]:
    ((src, motion),) = load_takes([job.params["take"]])
    joints = job.params.get("joints") or None
    if joints:
        _check_joints(motion, joints)
    feet = job.params["feet"]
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
        "feet": {**feet_mode(feet, motion, units), **feet_numbers(report[0])},
    }


def handle_timenorm(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    items = load_takes(p["takes"])
    takes = [t for t, _ in items]
    motions = [m for _, m in items]
    first = takes[0].skeleton
    if first is None or not all(first.same_joints(t.skeleton) for t in takes[1:]):
        raise ValueError("time normalisation compares joint angles: all takes need one skeleton")

    def group(t: Take) -> str:
        who = t.performer.name if (p["by_performer"] and t.performer) else ""
        return f"{t.intensity} · {who}" if who else t.intensity

    groups = [group(t) for t in takes]
    joints = _check_joints(motions[0], p.get("joints"))
    ctx.progress(0.2, "time-normalising every take")
    tn = style.group_time_normalize(
        motions,
        groups,
        n_harmonics=p["harmonics"],
        length=p["length"],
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


HANDLERS = {
    "bands": handle_bands,
    "band_mix": handle_band_mix,
    "band_gain": handle_band_gain,
    "timenorm": handle_timenorm,
}
