"""Handlers of the deformable-skeleton pipeline (dissertation chapter 8).

``spine_train`` learns a spine from takes with a deformable spine (C3D trunk markers, CMU /
Character Creator BVH spines); ``spine_reconstruct`` puts a learned spine into any take that maps
to the 17 standard joints; ``spine_exaggerate`` turns the squash-and-stretch knob. Generated takes
are stored like every generated take (``takes.save_generated``) plus their spine data
(``spine.npz`` beside the take's arrays), in one transaction, so a failure leaves nothing.
"""

from __future__ import annotations

import uuid
from pathlib import PurePosixPath
from typing import Any

import numpy as np

from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab.io.c3d import MarkerData
from motionlab.kinematics import Motion
from motionlab.spine import pipeline
from motionlab.spine.markersets import fit_rigid_skeleton
from motionlab.spine.representation import SpineRepresentation
from motionlab.spine.ukf import filter_spine
from motions import services as motion_services
from motions import storage
from motions.models import Take

from . import plots
from .context import JobContext
from .takes import save_generated

SPINE_FILE = "spine.npz"
#: Series colours, each at least 3:1 against the page's white.
COLORS = ["#1b4965", "#e4572e", "#4f8a1f", "#b8860b", "#8e5572", "#12857f", "#2b2d42"]


# ---------------------------------------------------------------------------- loading


def spine_file(take: Take) -> PurePosixPath:
    """The media name of a take's spine data."""
    return storage.key(f"{take.data_path}/{SPINE_FILE}")


def read_spine(take: Take) -> pipeline.SpineData | None:
    """The stored spine data of a deformable take, or None."""
    try:
        payload = storage.read_bytes(spine_file(take))
    except FileNotFoundError:
        return None
    return pipeline.spine_from_bytes(payload)


def take_markers(take: Take) -> MarkerData:
    info = take.markers
    return MarkerData(
        labels=tuple(info.labels),
        rate=float(info.rate),
        units=info.units,
        positions=motion_services.load_markers(take),
        first_frame=1,
    )


def take_source(take: Take) -> MarkerData | Motion:
    """A take's own data: marker trajectories (C3D) or its motion (BVH)."""
    if take.kind == Take.Kind.MARKERS:
        return take_markers(take)
    return motion_services.load_motion(take)


def own_spine(take: Take) -> pipeline.SpineData:
    """Stored spine data, else the spine in the take's own data (C3D trunk, BVH spine)."""
    stored = read_spine(take)
    if stored is not None:
        return stored
    source = take_source(take)
    if isinstance(source, MarkerData):
        data = pipeline.spine_data_from_markers(source)
    else:
        data = pipeline.spine_data_from_bvh(source)
    data.meta = {"rigid_take": take.pk, "model": None}
    return data


def rigid_input(take: Take) -> Motion:
    """The rigid body the learner reads: a BVH take's motion, or the 17-joint fit of a C3D."""
    source = take_source(take)
    if isinstance(source, MarkerData):
        return fit_rigid_skeleton(source)
    return source


def source_rig(take: Take) -> Motion:
    """A take's own rig to carry a deformable spine: a BVH take's motion (C3D has none)."""
    source = take_source(take)
    if isinstance(source, MarkerData):
        raise ValueError(
            f"take {take.pk} is a C3D capture: it has no rig of its own; use rig 'standard'"
        )
    return source


def load_spine_model(row: TrainedModel) -> pipeline.SpineModel:
    art = job_services.load_model_artifact(row)
    if art.get("kind") != "SpineModel":
        raise ValueError(f"model {row.pk} is not a spine model")
    arrays = pipeline.arrays_from_bytes(storage.read_bytes(art["arrays"]))
    return pipeline.load_model(art["spec"], arrays)


# ---------------------------------------------------------------------------- saving


def save_deformable(
    job: Job,
    data: pipeline.SpineData,
    name: str,
    sources: list[Take],
    on_rig: Motion | None = None,
    **provenance: Any,
) -> Take:
    """The deformable take and its spine data, together or not at all.

    The take plays the spine on the standard joints plus the spine points
    (:func:`~motionlab.spine.pipeline.deformable_motion`), or, given ``on_rig`` (a source
    take's own motion), on that rig (:func:`~motionlab.spine.pipeline.deformable_on_rig`).
    """
    if sources and all(t.kind == Take.Kind.MARKERS for t in sources):
        provenance.setdefault("units", "m")  # the rigid fit of a C3D capture is in metres
    if on_rig is None:
        motion = pipeline.deformable_motion(data)
        provenance["rig"] = "standard"
    else:
        motion = pipeline.deformable_on_rig(data, on_rig)
        provenance["rig"] = "source"
    payload = pipeline.spine_to_bytes(data)
    # The take and its spine file together: a failure at either, or at commit, leaves neither.
    with motion_services.atomic_takes():
        take = save_generated(job, motion, name, sources, **provenance)
        storage.atomic_write(spine_file(take), payload)
        Take.objects.filter(pk=take.pk).update(data_bytes=storage.folder_bytes(take.data_path))
    return take


def _ratio_plot(
    plot_id: str,
    title: str,
    segments: list[str],
    frame_time: float,
    lengths: np.ndarray,
    truth: np.ndarray | None = None,
    truth_label: str = "true",
    label: str = "reconstructed",
) -> dict[str, Any]:
    """Length ratios over time of every segment, the most stretching first; with ``truth``
    (the captured spine, or the input of an exaggeration) dashed beside each in its colour."""
    t = np.arange(lengths.shape[0]) * frame_time
    ref = lengths if truth is None else truth
    order = np.argsort(-np.var(ref, axis=0), kind="stable")
    series = []
    for k, s in enumerate(order):
        color = COLORS[k % len(COLORS)]
        name = segments[s]
        if truth is not None:
            series.append(
                plots.series(f"{name} {truth_label}", t, truth[:, s], color=color, dash="5 4")
            )
            name += f" {label}"
        series.append(plots.series(name, t, lengths[:, s], color=color))
    return plots.plot(plot_id, title, "line", "time (s)", "length ratio l_i", series)


def _data_plot(
    plot_id: str, title: str, data: pipeline.SpineData, before: pipeline.SpineData | None = None
) -> dict[str, Any]:
    """``data``'s length ratios; with ``before`` (an exaggeration's input) dashed beside them."""
    rep = data.representation()
    if before is None:
        return _ratio_plot(plot_id, title, data.segments, data.frame_time, rep.lengths)
    return _ratio_plot(
        plot_id, title, data.segments, data.frame_time, rep.lengths,
        before.representation().lengths, "input", "result",
    )  # fmt: skip


# ---------------------------------------------------------------------------- handlers


def _train_item(take: Take, mirror: bool = False) -> tuple[list[Any], float, Any]:
    """The take's spine data (and, with ``mirror``, its mirrored copy's), trunk and source."""
    source = take_source(take)
    subject = take.performer.name if take.performer else f"take-{take.pk}"
    st = [pipeline.spine_take(source, name=take.name, subject=subject)]
    if mirror:
        st.append(pipeline.spine_take(source, name=take.name, subject=subject, mirror=True))
    return st, pipeline.source_trunk(source), source


def error_units(takes: list[Take]) -> str:
    """The unit of ``spine_position_mse`` for these takes: cm² when they are in metres (the
    rigid fit of a C3D capture is), else their squared unit x 10⁴ (it scales by 10⁴ as if
    metres). The y label used to say "cm² for metres" whatever the takes were."""
    units = {
        "m" if t.kind == Take.Kind.MARKERS else str((t.provenance or {}).get("units") or "unknown")
        for t in takes
    }
    if units == {"m"}:
        return "cm²"
    if len(units) == 1 and units != {"unknown"}:
        return f"{units.pop()}² x 10⁴"
    return "take units² x 10⁴"


def handle_spine_train(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    ids, test_ids = list(p["takes"]), list(p["test_takes"])
    rows = {t.pk: t for t in Take.objects.filter(pk__in=ids + test_ids).select_related("markers")}
    missing = [i for i in ids + test_ids if i not in rows]
    if missing:
        raise ValueError(f"takes {missing} no longer exist")
    train: list[Any] = []
    test: list[Any] = []
    trunks: list[float] = []
    for k, i in enumerate(ids + test_ids):
        ctx.progress(0.02 + 0.1 * k / len(ids + test_ids), f"spine data of {rows[i].name}")
        st, trunk, _ = _train_item(rows[i], mirror=bool(p["mirror"]) and i in ids)
        (train if i in ids else test).extend(st)
        if i in ids:
            trunks.append(trunk)

    def say(f: float, m: str) -> None:
        ctx.progress(0.12 + 0.7 * f, m)

    model, metrics = pipeline.train_spine(
        train, test, algorithm=p.get("algorithm"), params=p.get("params") or {}, progress=say,
        step=int(p["step"]), tables=bool(p["tables"]), trunks=trunks,
    )  # fmt: skip
    ctx.progress(0.85, "plots")
    metrics["error_units"] = error_units([rows[i] for i in ids + test_ids])
    keys = list(metrics["test_mse"])
    ctx.plots.append(
        plots.plot(
            "spine-errors",
            "Spine error per learner (train vs held-out test takes)",
            "bar",
            "learner",
            f"mean squared error ({metrics['error_units']})",
            [
                plots.series(
                    "train", list(range(len(keys))), [metrics["train_mse"][k] for k in keys]
                ),
                plots.series(
                    "test", list(range(len(keys))), [metrics["test_mse"][k] for k in keys]
                ),
            ],
            x_ticks=keys,
            note=f"selected: {metrics['selected']}",
        )
    )
    tk = test[0]
    raw = model.predict(tk.X, tk.rep.frame_time)
    rec = filter_spine(SpineRepresentation.from_parts(raw.lengths, raw.rotations, raw.frame_time))
    names = list(tk.base.names) or [f"p{i}" for i in range(tk.base.n_points)]
    segments = [f"{names[int(tk.base.parents[i])]}-{names[i]}" for i in range(1, len(names))]
    ctx.plots.append(
        _ratio_plot(
            "length-ratios",
            f"Length ratios on test take {rows[test_ids[0]].name}: true vs reconstructed (UKF)",
            segments,
            tk.rep.frame_time,
            rec.lengths,
            tk.rep.lengths,
        )
    )
    ctx.progress(0.92, "storing the model")
    spec, arrays = pipeline.save_model(model)
    relpath = f"models/{uuid.uuid4().hex}.npz"
    storage.atomic_write(storage.key(relpath), pipeline.arrays_to_bytes(arrays))
    try:
        row = job_services.create_trained_model(
            algorithm="spine",
            name=f"spine ({metrics['selected']})",
            artifact={"kind": "SpineModel", "spec": spec, "arrays": relpath},
            params={
                "algorithm": p.get("algorithm"),
                "selected": metrics["selected"],
                "params": model.params,
                "test_takes": test_ids,
                "mirror": bool(p["mirror"]),
                "chain": list(model.template.names),
            },
            metrics=metrics,
            training_takes=[rows[i] for i in ids],
            job=job,
            user=job.created_by,
        )
    except BaseException:
        storage.delete(relpath)
        raise
    return {"model": row.pk, "metrics": metrics}


def handle_spine_reconstruct(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    row = TrainedModel.objects.get(pk=p["model"])
    take = Take.objects.select_related("markers", "skeleton", "performer").get(pk=p["take"])
    filt = p["filter"]
    ctx.progress(0.1, "loading the model and the take")
    model = load_spine_model(row)
    motion = rigid_input(take)
    rig = p["rig"]
    on_rig = source_rig(take) if rig == "source" else None  # fails before the work, if it must
    ctx.progress(0.3, f"reconstructing the spine ({filt})")
    data, jit = pipeline.reconstruct_with_jitter(model, motion, filt)
    data.meta = {"rigid_take": take.pk, "model": row.pk, "filter": filt}
    ctx.progress(0.7, "storing the deformable take")
    new = save_deformable(
        job, data, f"{take.name} (deformable spine{', own rig' if rig == 'source' else ''})",
        [take], on_rig=on_rig,
        model=row.pk, rigid_take=take.pk, filter=filt,
    )  # fmt: skip
    ctx.plots.append(_data_plot("length-ratios", "Reconstructed length ratios", data))
    return {
        "take": new.pk,
        "model": row.pk,
        "source_take": take.pk,
        "frames": data.n_frames,
        "jitter": jit["world"],
        "jitter_pelvis_frame": jit["pelvis"],
        "rig": rig,
        "units": (
            "jitter: mean squared second difference of the spine's control points per frame, "
            "in mm²/frame² when the model was trained on metres (C3D captures), else in the "
            "training units² x 10⁶; as the viewer shows them (world) and with the pelvis's own "
            "motion removed (pelvis frame, where the filters act); none = per-frame learner "
            "output, ukf = causal unscented Kalman filter, smoother = zero-phase low-pass"
        ),
    }


def handle_spine_exaggerate(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    take = Take.objects.select_related("markers", "skeleton", "performer").get(pk=p["take"])
    c, variant, limbs = float(p["c"]), p["variant"], bool(p["limbs"])
    ctx.progress(0.1, "loading the spine")
    data = own_spine(take)
    before = data.ranges()
    ctx.progress(0.4, f"exaggerating (c={c:g}, {variant})")
    out = data.with_knob(c, variant, limbs)
    out.meta = {**data.meta, "source_take": take.pk}
    after = out.ranges()
    rig = p["rig"]
    on_rig = None
    if rig == "source":
        rigid = data.meta.get("rigid_take")
        source = Take.objects.filter(pk=rigid).first() if rigid is not None else None
        if source is None:
            raise ValueError(
                f"the rigid take this spine came from ({rigid or 'not recorded'}) is gone: "
                "there is no rig to carry it; use rig 'standard'"
            )
        on_rig = source_rig(source)
    own = (", limbs" if limbs else "") + (", own rig" if on_rig is not None else "")
    new = save_deformable(
        job, out, f"{take.name} (spine c={c:g}, {variant}{own})", [take], on_rig=on_rig,
        c=c, variant=variant, limbs=limbs, rigid_take=data.meta.get("rigid_take"),
        model=data.meta.get("model"),
    )  # fmt: skip
    ctx.plots.append(
        _data_plot("length-ratios", f"Length ratios at c={c:g} ({variant})", out, before=data)
    )
    return {
        "take": new.pk,
        "source_take": take.pk,
        "c": c,
        "variant": variant,
        "limbs": limbs,
        "rig": rig,
        "limb_weights": out.limb_weights() if limbs else {},
        "ranges": {**after, "input": before},
        # Row names of the ranges (one per spine segment); angles are in radians.
        "segments": list(out.segments),
    }


HANDLERS = {
    "spine_train": handle_spine_train,
    "spine_reconstruct": handle_spine_reconstruct,
    "spine_exaggerate": handle_spine_exaggerate,
}
