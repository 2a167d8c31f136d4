"""Handlers of the ``markers`` family: raw optical markers to clean motion (5.1.2, issue 20).

``clean_markers`` fills the gaps of a C3D take and filters it (``motionlab.markers.clean``);
the result is a new marker take with provenance (the job, its parameters, the source take),
the source take is never changed. ``solve_skeleton`` fits the 17-joint rig to a C3D take by
weighted least squares (``motionlab.markers.solve``) and stores it as a generated skeleton take,
playable in the viewer and exportable as BVH like any other.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from learning.models import Job
from motionlab.io.c3d import MarkerData
from motionlab.markers.clean import clean_markers
from motionlab.markers.gaps import missing_mask
from motionlab.markers.solve import relabel, resolve_markerset, scale_motion, solve_skeleton
from motions import services as motion_services
from motions.models import Take

from . import plots
from .context import JobContext
from .spine import take_markers
from .takes import save_generated

AXES = ("x", "y", "z")
COLORS = ("#1b4965", "#e4572e", "#4f8a1f")


def _trajectory_plot(
    raw: np.ndarray,
    clean: np.ndarray,
    label: str,
    rate: float,
    units: str,
    filled: list[dict[str, Any]],
) -> dict[str, Any]:
    """One marker before (dashed) and after, about its filled stretches (a second either
    side), each coordinate less its straight-line trend there so that a fill is visible on a
    moving marker; the filled stretches are named in the note."""
    lo = max(min(g["start"] for g in filled) - int(rate), 0) if filled else 0
    hi = min(max(g["start"] + g["length"] for g in filled) + int(rate), raw.shape[0])
    hi = hi if filled else raw.shape[0]
    t = np.arange(lo, hi) / rate
    series = []
    for a, axis in enumerate(AXES):
        ok = np.isfinite(clean[lo:hi, a])
        if ok.sum() >= 2:  # the straight line through the stretch: a walk's drift comes out
            centre = np.polyval(np.polyfit(t[ok], clean[lo:hi, a][ok], 1), t)
        else:
            centre = np.zeros(t.shape)
        series.append(
            plots.series(f"{axis} raw", t, raw[lo:hi, a] - centre, color=COLORS[a], dash="4 3")
        )
        series.append(plots.series(f"{axis} cleaned", t, clean[lo:hi, a] - centre, color=COLORS[a]))
    # The filled stretches as a shaded band over the plot's height (a series with no line).
    values = np.concatenate([np.asarray(x["y"], dtype=float) for x in series if x["y"]])
    values = values[np.isfinite(values)]
    if filled and values.size:
        inside = np.zeros(t.shape, dtype=bool)
        for g in filled:
            inside[max(g["start"] - lo, 0) : g["start"] + g["length"] - lo] = True
        lower = np.where(inside, values.min(), np.nan)
        upper = np.where(inside, values.max(), np.nan)
        series.append(
            plots.series(
                "filled", t, np.full(t.shape, np.nan), band=(lower, upper), color="#7a5195"
            )
        )
    spans = ", ".join(
        f"{g['start'] / rate:.2f}-{(g['start'] + g['length']) / rate:.2f} s ({g['method']})"
        for g in filled
    )
    return plots.plot(
        f"trajectory-{label}",
        f"Marker {label} before and after cleaning",
        "line",
        "time (s)",
        f"position less its trend ({units})",
        series,
        note=f"filled: {spans}" if spans else "no gap filled",
        highlights=[
            {
                "start": g["start"] / rate,
                "stop": (g["start"] + g["length"]) / rate,
                "label": g["method"],
            }
            for g in filled
        ],
    )


def _residual_plot(filter_info: dict[str, Any], units: str) -> dict[str, Any] | None:
    curve = filter_info.get("analysis")
    if not curve:
        return None
    fc = np.asarray(curve["cutoffs"])
    return plots.plot(
        "residual-analysis",
        "Residual analysis (Winter): residual against cut-off",
        "line",
        "cut-off (Hz)",
        f"residual RMS ({units})",
        [
            plots.series("residual", fc, curve["residuals"]),
            plots.series(
                "noise level", fc, np.full(fc.shape, filter_info["noise_rms"]), dash="5 4"
            ),
        ],
        note=f"chosen cut-off {filter_info.get('cutoff_hz', 0):g} Hz",
    )


def handle_clean_markers(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    source = Take.objects.select_related("markers", "performer").get(pk=p["take"])
    md = take_markers(source)
    filt = p["filter"]
    ctx.progress(0.05, f"filling the gaps of {md.n_markers} markers ({p['fill']})")
    result = clean_markers(
        md.positions,
        md.labels,
        md.rate,
        fill=p["fill"],
        max_gap=max(round(p["max_gap"] * md.rate), 1),
        filter_type=filt["type"],
        cutoff_hz=filt.get("cutoff_hz"),
        order=int(filt.get("order") or 4),
        markers=p.get("markers"),
    )
    ctx.progress(0.8, "storing the cleaned take")
    filter_info = dict(result.filter)
    analysis = filter_info.pop("analysis", None)
    cleaned = MarkerData(
        labels=md.labels, rate=md.rate, units=md.units, positions=result.positions, first_frame=1
    )
    take = motion_services.create_take_from_markers(
        markers=cleaned,
        meta=motion_services.TakeMeta(
            name=f"{source.name} (cleaned)",
            content=source.content,
            style=source.style,
            performer=source.performer.name if source.performer else None,
            intensity=source.intensity,
        ),
        source=Take.Source.GENERATED,
        provenance={
            "job": job.pk,
            "type": job.type,
            "params": job.params,
            "source_takes": [source.pk],
            **motion_services.inherited_units([source]),
            "filter": filter_info,
        },
        source_takes=[source],
        source_job=job,
        created_by=job.created_by,
    )
    # Plot the marker with the most filled frames (the one a user most wants to check).
    by_marker: dict[str, list[dict[str, Any]]] = {}
    for g in result.fill.filled:
        by_marker.setdefault(g["marker"], []).append(g)
    if by_marker:
        label = max(by_marker, key=lambda k: sum(g["length"] for g in by_marker[k]))
        m = md.labels.index(label)
        ctx.plots.append(
            _trajectory_plot(
                md.positions[:, m],
                result.positions[:, m],
                label,
                md.rate,
                md.units,
                by_marker[label],
            )
        )
    residual = _residual_plot({**filter_info, "analysis": analysis}, md.units)
    if residual is not None:
        ctx.plots.append(residual)
    still = float(missing_mask(result.positions).mean())
    # One flat row per gap (the job page shows records as a table): auto's cross-validated
    # error of each candidate becomes a column of its own.
    filled = [
        {
            **{k: v for k, v in g.items() if k != "cv_rms"},
            **{f"cv_rms_{m}": e for m, e in (g.get("cv_rms") or {}).items()},
        }
        for g in result.fill.filled
    ]
    return {
        "take": take.pk,
        "source_take": source.pk,
        "filled": filled,
        "unfilled": result.fill.unfilled,
        "filter": filter_info,
        "fraction_missing": {"before": float(missing_mask(md.positions).mean()), "after": still},
        "plots": [plot["id"] for plot in ctx.plots],
    }


#: Length units of a solved take by its scale (the solve works in metres).
UNITS = {1.0: "m", 100.0: "cm", 1000.0: "mm"}
#: The result's residual table (markers x time) has at most this many rows, each the mean over
#: ``frame_step`` frames, so the job page stays readable; the heatmap plot has 300 columns.
MAX_RESIDUAL_ROWS = 120


def _residual_plots(
    residual: np.ndarray, labels: tuple[str, ...], rate: float
) -> list[dict[str, Any]]:
    T = residual.shape[0]
    t = np.arange(T) / rate
    with np.errstate(all="ignore"):
        median = np.nanmedian(residual, axis=1)
        worst = np.nanmax(residual, axis=1)
    line = plots.plot(
        "residual-per-frame",
        "Marker residual per frame",
        "line",
        "time (s)",
        "residual (mm)",
        [
            plots.series("median over markers", t, median),
            plots.series("worst marker", t, worst, dash="5 4"),
        ],
    )
    step = max(1, int(np.ceil(T / 300)))
    cols = np.arange(0, T, step)
    with np.errstate(all="ignore"):
        z = np.stack([np.nanmean(residual[c : c + step], axis=0) for c in cols], axis=1)  # (M, C)
    heat = plots.heatmap(
        "residual-heatmap",
        "Residual per marker and time (mm)",
        z,
        [f"{c / rate:.1f}" for c in cols],
        list(labels),
        x_label="time (s)",
        y_label="marker",
        note=f"mean over {step} frames per column" if step > 1 else "",
    )
    return [line, heat]


def handle_solve_skeleton(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    source = Take.objects.select_related("markers", "performer").get(pk=p["take"])
    md = take_markers(source)
    ms, rename = resolve_markerset(p.get("markerset"), md.labels)
    ctx.progress(0.05, f"solving {md.n_frames} frames on marker set {ms.name}")
    started = time.perf_counter()
    solved = solve_skeleton(relabel(md, rename), ms, weights=p.get("weights") or None)
    seconds = time.perf_counter() - started
    scale = float(p.get("scale") or 1.0)
    motion = scale_motion(solved.motion, scale) if scale != 1.0 else solved.motion
    ctx.progress(0.8, "storing the solved take")
    units = UNITS.get(scale)
    take = save_generated(
        job,
        motion,
        f"{source.name} (solved, {ms.name})",
        [source],
        markerset=ms.name,
        **({"units": units} if units else {}),
    )
    ctx.plots.extend(_residual_plots(solved.residual_mm, solved.labels, md.rate))
    R = solved.residual_mm
    step = max(1, int(np.ceil(R.shape[0] / MAX_RESIDUAL_ROWS)))
    with np.errstate(all="ignore"):
        table = np.round(
            np.stack([np.nanmean(R[s : s + step], axis=0) for s in range(0, R.shape[0], step)]), 1
        )
    return {
        "take": take.pk,
        "source_take": source.pk,
        "markerset": ms.name,
        "frames": int(md.n_frames),
        "solve_seconds": round(seconds, 3),
        "units": units or f"{scale:g} x m",
        "residual": solved.summary(),
        "residual_per_frame": {
            "markers": list(solved.labels),
            "frame_step": step,
            "first_frames": list(range(0, R.shape[0], step)),
            "unit": "mm",
            "values": [[None if not np.isfinite(v) else float(v) for v in row] for row in table],
        },
        "plots": [plot["id"] for plot in ctx.plots],
    }


HANDLERS = {"clean_markers": handle_clean_markers, "solve_skeleton": handle_solve_skeleton}
