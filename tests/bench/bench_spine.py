"""Benchmark and acceptance report of the spine engine (dissertation chapter 8).

Run standalone: ``python tests/bench/bench_spine.py``; prints a Markdown section. Uses the CMU
C3D captures of ../shared/data (three subjects: 01 jumps, 85 breakdance, 02 punches) with one
BLAS thread (one core). ``tests/engine/test_spine_learning_real.py`` asserts the acceptance
ratios on the same evaluation (:func:`leave_one_subject_out`), on fewer rows.

Evaluation (issue 6, "trained on the shared C3D captures and tested on takes of subjects it
has not seen"): leave one subject out; the spine template (8.3's rest-pose template) comes
from the training subjects only and is placed on each take's rigid trunk (SpineAnchors), so no
test take is decoded with its own spine; hyper-parameters of the selected learner are chosen by
:func:`~motionlab.spine.learners.choose_by_cv` on the training subjects only (folds grouped
by subject, with a time gap); every learner is scored with the same metric, the mean squared
control-point position error after decoding in cm² (pelvis excluded).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from sklearn.base import clone  # noqa: E402

from motionlab.io import read_c3d  # noqa: E402
from motionlab.spine.learners import (  # noqa: E402
    POSE_WIDTH,
    FinalSpineModel,
    GlobalPCARegressor,
    MeanPredictor,
    MixtureOfGaussiansRegressor,
    NearestNeighbour,
    SpineRidge,
    choose_by_cv,
    default_learners,
    markdown_table,
    posture_weights,
    spine_position_mse,
)
from motionlab.spine.representation import (  # noqa: E402
    SpineRepresentation,
    SpineTake,
    SpineTemplate,
    decode,
    make_dataset,
    rebase,
    take_from_markers,
)
from motionlab.spine.ukf import filter_spine, jitter, smooth_spine  # noqa: E402

FILES = {
    "01_01": ("cmu-mocap/c3d/01_01.c3d", "01"),
    "85_02": ("cmu-mocap-c3d-extra/85_02.c3d", "85"),
    "85_12": ("cmu-mocap-c3d-extra/85_12.c3d", "85"),
    "02_05": ("cmu-mocap-c3d-extra/cmu_02_05.c3d", "02"),
}
SUBJECTS = ("01", "85", "02")
STEP = 4  # rows kept for learning (dynamics are computed at the full 120 Hz first)
#: The learners every table row reports (default_learners names).
FINAL = "final 8.3 (k=4, all components, ridge 0.03)"


def data_dir() -> Path:
    here = Path(__file__).resolve().parents[2]
    return Path(os.environ.get("MOTION_DATA_DIR", here.parent / "shared" / "data"))


def load_takes(root: Path | None = None, mirror: bool = False) -> list[SpineTake] | None:
    """The CMU takes of :data:`FILES`, or None when any is missing.

    With ``mirror`` every take is followed by its left/right mirrored copy (``mirrored``,
    name ending in ``~``; :func:`~motionlab.spine.markersets.mirror_markers`), used only to
    train: a subject's takes stay contiguous, as subject-grouped CV folds need.
    """
    root = root or data_dir()
    if not all((root / f).is_file() for f, _ in FILES.values()):
        return None
    out = []
    for n, (f, s) in FILES.items():
        markers = read_c3d(root / f)
        out.append(take_from_markers(markers, name=n, subject=s))
        if mirror:
            out.append(take_from_markers(markers, name=n + "~", subject=s, mirror=True))
    return out


def families(layout: Any) -> dict[str, dict[str, Any]]:
    """Per learner family, the hyper-parameter candidates blocked CV chooses from."""
    qb = layout.quaternion_blocks
    w = posture_weights(dynamics=False) * POSE_WIDTH

    def final(k: int, d: int | None, ridge: float | None) -> FinalSpineModel:
        return FinalSpineModel(
            k, None, d, quaternion_blocks=qb, feature_weights=w, pose_only=True, ridge=ridge,
        )  # fmt: skip

    # The final method's grid (as the job's GRIDS["final"]): the dissertation's read-out (d=9,
    # least squares) and the regularised one (all components, ridge r on the PCA weights),
    # for 2, 4 and 8 clusters.
    final_grid = [(9, None), *((None, r) for r in (0.03, 0.1, 0.3))]

    def final_name(k: int, d: int | None, r: float | None) -> str:
        return f"final 8.3 (k={k}, " + (f"d={d})" if r is None else f"all d, ridge {r:g})")

    return {
        "nearest neighbour": {
            f"nearest neighbour (k={k})": NearestNeighbour(k, w, pose_only=True) for k in (1, 25)
        },
        "global PCA": {
            f"global PCA (d={d})": GlobalPCARegressor(d, qb, pose_only=True) for d in (8, 16)
        },
        "final 8.3": {
            final_name(k, d, r): final(k, d, r) for k in (2, 4, 8) for d, r in final_grid
        },
        "ridge": {f"ridge (alpha={a:g})": SpineRidge(a) for a in (0.3, 1.0, 3.0, 10.0)},
        "mixture of Gaussians": {
            "mixture of Gaussians (k=8)": MixtureOfGaussiansRegressor(8, pose_only=True)
        },
    }


def _err(P: np.ndarray, T: np.ndarray) -> float:
    return float(np.mean(np.sum((P[:, 1:] - T[:, 1:]) ** 2, -1)) * 1e4)


def leave_one_subject_out(
    takes: list[SpineTake], step: int = STEP, filter_step: int = 1, mirror: bool = False
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Errors per held-out subject (cm²) and the temporal filters' effect on its takes.

    Returns ``(rows, filter_rows)``: one row per held-out subject with every baseline's test
    error, the CV-selected learner's name and error and the acceptance ratios; one row per
    test take and method (final, selected) with the UKF's jitter cut and error change and the
    smoother's error change, on full-rate (every ``filter_step``-th frame) predictions.
    Jitter is measured in the pelvis frame (:func:`~motionlab.spine.ukf.jitter`).

    With ``mirror`` the mirrored copies among ``takes`` (:func:`load_takes` with ``mirror``)
    augment the training subjects for every learner alike; the template comes from the
    original takes, CV folds are scored on original rows only, and no mirrored take is ever
    tested on. Without it (default, as the ``spine_train`` job without ``mirror``) the copies are
    dropped.
    """
    rows, filt_rows = [], []
    if not mirror:
        takes = [t for t in takes if not t.mirrored]
    for held in SUBJECTS:
        train_takes = [t for t in takes if t.subject != held]
        test_takes = [t for t in takes if t.subject == held and not t.mirrored]
        template = SpineTemplate.fit([t for t in train_takes if not t.mirrored])
        tr = make_dataset(train_takes, step=step, template=template)
        te = make_dataset(test_takes, step=step, template=template)
        original = ~np.array([tr.takes[i].mirrored for i in tr.take_index], dtype=bool)
        gap = max(1, 120 // step)  # one second at 120 Hz
        chosen: dict[str, tuple[str, Any, float]] = {}
        for fam, cands in families(tr.layout).items():
            name, scores = choose_by_cv(cands, tr, gap=gap, score_rows=original)
            chosen[fam] = (name, cands[name], scores[name])
        sel = min(chosen, key=lambda f: chosen[f][2])
        learners = {
            "mean": MeanPredictor(),
            "nearest neighbour": chosen["nearest neighbour"][1],
            "global PCA": chosen["global PCA"][1],
            "final 8.3": chosen["final 8.3"][1],
            "selected": chosen[sel][1],
        }
        row: dict[str, Any] = {"held-out subject": held}
        fitted = {}
        for name, est in learners.items():
            est = clone(est).fit(tr.X, tr.Y)
            fitted[name] = est
            row[name] = spine_position_mse(te, est.predict(te.X))
        s = row["selected"]
        row["selected is"] = chosen[sel][0]
        row["final is"] = chosen["final 8.3"][0]
        row["selected / global PCA"] = s / row["global PCA"]
        row["selected < NN"] = bool(s < row["nearest neighbour"])
        row["final < NN"] = bool(row["final 8.3"] < row["nearest neighbour"])
        row["final / mean"] = row["final 8.3"] / row["mean"]
        rows.append(row)
        # When CV selects the final method itself, its filter rows would be listed twice.
        same = row["selected is"] == row["final is"]
        for method in ("final 8.3",) if same else ("final 8.3", "selected"):
            est = fitted[method]
            for tk in (rebase(t, template) for t in test_takes):
                rep = SpineRepresentation.from_output_vectors(
                    est.predict(tk.X[::filter_step]), tk.rep.n_segments,
                    tk.rep.frame_time * filter_step,
                )  # fmt: skip
                Q = tk.root_rotations[::filter_step]
                truth = tk.points[::filter_step]
                z = np.zeros((rep.n_frames, 3))
                P0 = decode(rep, tk.base, z, Q)
                Pf = decode(filter_spine(rep), tk.base, z, Q)
                Ps = decode(smooth_spine(rep), tk.base, z, Q)
                e0, j0 = _err(P0, truth), jitter(P0, Q)
                filt_rows.append({
                    "take": tk.name, "method": row[f"{method.split()[0]} is"], "raw mse cm²": e0,
                    "raw jitter mm²": j0,
                    "UKF jitter cut %": 100 * (1 - jitter(Pf, Q) / j0),
                    "UKF error change %": 100 * (_err(Pf, truth) / e0 - 1),
                    "smoother jitter cut %": 100 * (1 - jitter(Ps, Q) / j0),
                    "smoother error change %": 100 * (_err(Ps, truth) / e0 - 1),
                    "UKF jitter cut %, body frame": 100 * (1 - jitter(Pf) / jitter(P0)),
                })  # fmt: skip
    return rows, filt_rows


def speed(takes: list[SpineTake], n_train: int = 10_000) -> dict[str, float]:
    """Training on 10,000 frames, one-frame inference and reconstruction with the UKF (the
    core loop, and the whole path the spine_reconstruct job runs).

    Times are the process's CPU time (:func:`time.process_time`, one BLAS thread, so one
    core), best of a few repeats: on a shared machine wall-clock time also counts the waits
    for the other processes. Wall-clock figures are reported beside them.
    """
    template = SpineTemplate.fit([t for t in takes if not t.mirrored])
    full = make_dataset(takes, step=1, template=template)
    idx = np.resize(np.arange(len(full.X)), n_train)
    X10, Y10 = full.X[idx], full.Y[idx]
    model = clone(default_learners(full.layout)[FINAL])
    c0, t0 = time.process_time(), time.perf_counter()
    model.fit(X10, Y10)
    train_cpu, train_wall = time.process_time() - c0, time.perf_counter() - t0
    for i in range(50):
        model.predict_one(X10[i])
    one_cpu = one_wall = np.inf
    for _ in range(5):
        c0, t0 = time.process_time(), time.perf_counter()
        for i in range(1000):
            model.predict_one(X10[i])
        one_cpu = min(one_cpu, (time.process_time() - c0) / 1000 * 1e3)
        one_wall = min(one_wall, (time.perf_counter() - t0) / 1000 * 1e3)
    tk = takes[0]
    z = np.zeros((tk.n_frames, 3))
    fps_cpu = fps_wall = 0.0
    for _ in range(3):
        c0, t0 = time.process_time(), time.perf_counter()
        base = template.base_for(tk)  # the template placed on the take's rigid trunk
        rep = SpineRepresentation.from_output_vectors(
            model.predict(tk.X), tk.rep.n_segments, tk.rep.frame_time
        )
        decode(filter_spine(rep), base, z, tk.root_rotations)
        fps_cpu = max(fps_cpu, tk.n_frames / max(time.process_time() - c0, 1e-9))
        fps_wall = max(fps_wall, tk.n_frames / (time.perf_counter() - t0))
    # The whole spine_reconstruct path on a rigid body (features, prediction, UKF and smoother,
    # decoding, jitter in both frames): pipeline.reconstruct_with_jitter on the first capture.
    from motionlab.spine import pipeline
    from motionlab.spine.markersets import fit_rigid_skeleton

    first = next(f for f, _ in FILES.values())
    rigid = fit_rigid_skeleton(read_c3d(data_dir() / first))
    spine_model = pipeline.SpineModel(
        model, "final", {}, full.layout, template.base_for(takes[0]), takes[0].trunk_scale,
        full.tau, template.anchors,
    )  # fmt: skip
    job_cpu = np.inf
    for _ in range(2):
        c0 = time.process_time()
        pipeline.reconstruct_with_jitter(spine_model, rigid)
        job_cpu = min(job_cpu, time.process_time() - c0)
    return {
        "training on 10,000 frames s (CPU)": train_cpu,
        "(wall)": train_wall,
        "one-frame inference ms (CPU)": one_cpu,
        "(wall) ": one_wall,
        "reconstruction + UKF + decode frames/s (CPU)": fps_cpu,
        "(wall)  ": fps_wall,
        "spine_reconstruct path frames/s (CPU)": rigid.n_frames / max(job_cpu, 1e-9),
    }


#: BVH takes of other rigs for :func:`cross_rig` (path under the data folder, rig).
OTHER_RIGS = (
    ("bandai-namco-motiondataset-1/data/dataset-1_walk_normal_001.bvh", "Bandai Namco"),
    ("bandai-namco-motiondataset-1/data/dataset-1_bow_active_001.bvh", "Bandai Namco"),
    ("bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_active_001.bvh",
     "Bandai Namco"),
    ("cmu-mocap/bvh-iclone-ccrig/001_01.bvh", "Character Creator"),
    ("cmu-mocap/bvh-cgspeed/walking_136_743.bvh", "CMU (cgspeed)"),
)  # fmt: skip


def _trunk_angle(data: Any, rigid_positions: np.ndarray) -> np.ndarray:
    """Degrees between the spine's pelvis -> C7 (else its neck or head point) and the rigid
    pelvis -> thorax, per frame."""
    spine = data.positions()
    at = next((data.names.index(n) for n in ("C7", "Neck", "head", "Head") if n in data.names), -1)
    top = spine[:, at] - spine[:, 0]
    trunk = rigid_positions[:, 1] - rigid_positions[:, 0]
    cos = np.sum(top * trunk, -1) / np.linalg.norm(top, axis=-1) / np.linalg.norm(trunk, axis=-1)
    return np.asarray(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def cross_rig(root: Path | None = None) -> list[dict[str, Any]]:
    """A model learnt from the C3D captures (job defaults, every 8th frame) put into BVH takes
    of other rigs: the spine must stand on the body. The captured spines' own angle to their
    rigid fit is the reference (C7 is a marker on the back, the thorax joint sits inside)."""
    from motionlab.io import read_bvh
    from motionlab.spine import pipeline

    root = root or data_dir()
    c3d = [(root / f, s) for f, s in FILES.values()]
    markers = [read_c3d(f) for f, _ in c3d]
    train = [
        pipeline.spine_take(m, name=f.stem, subject=s)
        for m, (f, s) in zip(markers, c3d, strict=True)
    ]
    model, _ = pipeline.train_spine(
        train[:-1], train[-1:], step=8, tables=False,
        trunks=[pipeline.source_trunk(m) for m in markers[:-1]],
    )  # fmt: skip
    rows: list[dict[str, Any]] = []
    for m, (f, _) in zip(markers, c3d, strict=True):
        truth = pipeline.spine_data_from_markers(m)
        pos, _ = pipeline._world(truth.rigid)
        a = _trunk_angle(truth, pos)
        rows.append({"take": f.name, "rig": "C3D capture (its own spine)", "frames":
                     truth.n_frames, "median angle °": float(np.median(a)),
                     "max angle °": float(a.max()), "length ratios": "captured"})  # fmt: skip
    for rel, rig in OTHER_RIGS:
        path = root / rel
        if not path.is_file():
            continue
        motion = read_bvh(path)
        data, _ = pipeline.reconstruct(model, motion)
        pos, _ = pipeline._world(pipeline.to_standard(motion))
        a = _trunk_angle(data, pos)
        lr = data.neutral().lengths
        rows.append({"take": path.name, "rig": rig, "frames": data.n_frames,
                     "median angle °": float(np.median(a)), "max angle °": float(a.max()),
                     "length ratios": f"{lr.min():.2f}-{lr.max():.2f}"})  # fmt: skip
    return rows


def pooled(rows: list[dict[str, Any]]) -> str:
    """The usual leave-one-subject-out summary: errors averaged over the held-out subjects."""
    avg = {k: float(np.mean([r[k] for r in rows])) for k in ("mean", "global PCA", "final 8.3")}
    sel = float(np.mean([r["selected"] for r in rows]))
    return (
        f"Averaged over the {len(rows)} held-out subjects: final 8.3 {avg['final 8.3']:.1f}, "
        f"mean {avg['mean']:.1f}, global PCA {avg['global PCA']:.1f}, selected {sel:.1f} cm²; "
        f"final / mean {avg['final 8.3'] / avg['mean']:.2f}, selected / global PCA "
        f"{sel / avg['global PCA']:.2f} (the per-subject ratios above are the strict reading)."
    )


def main() -> None:
    takes = load_takes(mirror=True)
    if takes is None:
        print("### Spine engine\n\nskipped: CMU C3D captures not found under", data_dir())
        return
    rows, filt_rows = leave_one_subject_out(takes)
    mirrored, mirrored_filt = leave_one_subject_out(takes, mirror=True)
    sp = speed(takes)
    rigs = cross_rig()
    print("### Spine engine (deformable skeleton, dissertation ch. 8)\n")
    print("Leave-one-subject-out spine error: mean squared control-point position error after")
    print(f"decode, cm² (CMU C3D, 3 subjects, every {STEP}th frame; template from the training")
    print("subjects placed on each take's rigid trunk line; selection by subject-grouped blocked")
    print("CV on the training subjects). Targets: selected / global PCA <= 0.85, selected < NN,")
    print("final < NN, final / mean <= 0.45.\n")
    print(markdown_table(rows) + "\n")
    print(pooled(rows) + "\n")
    print("Experiment: the same with the training takes augmented by their left/right mirrored")
    print("copies (mirror_markers; every learner alike, CV scored and tests run on original")
    print('takes only; what spine_train does with "mirror": true, off by default):\n')
    print(markdown_table(mirrored) + "\n")
    print(pooled(mirrored) + "\n")
    print("Temporal filters of the mirror-augmented models (columns as below):\n")
    print(markdown_table(mirrored_filt) + "\n")
    print("Temporal filters on full-rate test predictions (jitter in the pelvis frame; the last")
    print("column in the root-removed body frame, where the pelvis's own rotation adds jitter no")
    print("spine filter touches). Targets: UKF jitter cut >= 70 % with error change <= +3 %;")
    print("smoother error change <= 0.\n")
    print(markdown_table(filt_rows) + "\n")
    print("Cross-rig reconstruction: a model learnt from the C3D captures (01, 85; spine_train")
    print("defaults, every 8th frame) put into BVH takes of other rigs, whose joint frames differ")
    print("(Bandai Namco's bones run along their local X, its pelvis has X up). Angle between")
    print("the spine's pelvis -> C7 and the rigid pelvis -> thorax; the captured spines' own")
    print("angle to their rigid fit is the reference:\n")
    print(markdown_table(rigs) + "\n")
    print("Speed, one core (targets: training < 60 s, one frame < 0.1 ms, >= 1,200 frames/s):\n")
    print(markdown_table([sp]))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
