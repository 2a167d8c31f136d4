"""Benchmark and acceptance report of the spine engine (dissertation chapter 8).

Run standalone: ``python tests/bench/bench_spine.py``; prints a Markdown section. Uses the CMU
C3D captures of ../shared/data (three subjects), one BLAS thread (one core).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from sklearn.linear_model import Ridge  # noqa: E402
from sklearn.model_selection import cross_val_score  # noqa: E402

from motionlab.io import read_c3d  # noqa: E402
from motionlab.spine.learners import (  # noqa: E402
    FinalSpineModel,
    GlobalPCARegressor,
    MeanPredictor,
    NearestNeighbour,
    blocked_time_splits,
    markdown_table,
    posture_weights,
    spine_scorer,
)
from motionlab.spine.representation import (  # noqa: E402
    SpineRepresentation,
    decode,
    make_dataset,
    take_from_markers,
)
from motionlab.spine.ukf import filter_spine, jitter, smooth_spine  # noqa: E402

FILES = {
    "01_01": ("cmu-mocap/c3d/01_01.c3d", "01"),
    "85_02": ("cmu-mocap-c3d-extra/85_02.c3d", "85"),
    "85_12": ("cmu-mocap-c3d-extra/85_12.c3d", "85"),
    "02_05": ("cmu-mocap-c3d-extra/cmu_02_05.c3d", "02"),
}
STEP = 4  # rows kept for learning (dynamics are computed at the full 120 Hz first)


def data_dir() -> Path:
    here = Path(__file__).resolve().parents[2]
    return Path(os.environ.get("MOTION_DATA_DIR", here.parent / "shared" / "data"))


def _err(P: np.ndarray, T: np.ndarray) -> float:
    return float(np.mean(np.sum((P[:, 1:] - T[:, 1:]) ** 2, -1)) * 1e4)


def _final(qb: tuple[int, ...], k: int = 8) -> FinalSpineModel:
    return FinalSpineModel(
        k, None, 9, quaternion_blocks=qb, feature_weights=posture_weights() * 159
    )


def main() -> None:
    root = data_dir()
    if not all((root / f).is_file() for f, _ in FILES.values()):
        print("### Spine engine\n\nskipped: CMU C3D captures not found under", root)
        return
    takes = [
        take_from_markers(read_c3d(root / f), name=n, subject=s) for n, (f, s) in FILES.items()
    ]
    w = posture_weights()
    rows, filt_rows = [], []
    for held in ("01", "85", "02"):
        tr = make_dataset([t for t in takes if t.subject != held], step=STEP)
        te = make_dataset([t for t in takes if t.subject == held], step=STEP)
        qb = tr.layout.quaternion_blocks
        cands = {
            "ridge(10)": Ridge(10.0),
            "NN(25)": NearestNeighbour(25, w),
            "final(k=8)": _final(qb),
        }
        cv = blocked_time_splits(len(tr.X), 3, gap=120 // STEP)
        cvs = {n: cross_val_score(e, tr.X, tr.Y, cv=cv, scoring=spine_scorer(tr.layout)).mean()
               for n, e in cands.items()}  # fmt: skip
        sel = max(cvs, key=lambda n: cvs[n])
        ests = {
            "mean": MeanPredictor(), "nearest neighbour": NearestNeighbour(1, w),
            "global PCA (d=16)": GlobalPCARegressor(16, qb), "final 8.3 (k=8)": _final(qb),
            f"selected by blocked CV: {sel}": cands[sel],
        }  # fmt: skip
        row: dict[str, object] = {"held-out subject": held}
        for name, est in ests.items():
            est.fit(tr.X, tr.Y)
            row[name] = _err(te.decode(est.predict(te.X)), te.decode())
        rows.append(row)
        final = ests["final 8.3 (k=8)"]
        for tk in (t for t in takes if t.subject == held):
            rep = SpineRepresentation.from_output_vectors(
                final.predict(tk.X), tk.rep.n_segments, tk.rep.frame_time
            )
            z = np.zeros((tk.n_frames, 3))
            P0 = decode(rep, tk.base, z, tk.root_rotations)
            Pf = decode(filter_spine(rep), tk.base, z, tk.root_rotations)
            Ps = decode(smooth_spine(rep), tk.base, z, tk.root_rotations)
            e0, j0 = _err(P0, tk.points), jitter(P0)
            filt_rows.append({
                "take": tk.name, "raw mse cm²": e0, "raw jitter mm²": j0,
                "UKF error change %": 100 * (_err(Pf, tk.points) / e0 - 1),
                "UKF jitter cut %": 100 * (1 - jitter(Pf) / j0),
                "smoother error change %": 100 * (_err(Ps, tk.points) / e0 - 1),
                "smoother jitter cut %": 100 * (1 - jitter(Ps) / j0),
                "true jitter mm²": jitter(tk.points),
            })  # fmt: skip
    # Speed: train on 10,000 frames, one-frame inference, reconstruction with the filter.
    full = make_dataset(takes, step=1)
    idx = np.resize(np.arange(len(full.X)), 10_000)
    X10, Y10 = full.X[idx], full.Y[idx]
    t0 = time.perf_counter()
    model = _final(full.layout.quaternion_blocks, 32).fit(X10, Y10)
    train_s = time.perf_counter() - t0
    x1 = X10[:1]
    model.predict(x1)
    t0 = time.perf_counter()
    for i in range(300):
        model.predict(X10[i : i + 1])
    one_ms = (time.perf_counter() - t0) / 300 * 1e3
    tk = takes[0]
    t0 = time.perf_counter()
    rep = SpineRepresentation.from_output_vectors(
        model.predict(tk.X), tk.rep.n_segments, tk.rep.frame_time
    )
    decode(filter_spine(rep), tk.base, np.zeros((tk.n_frames, 3)), tk.root_rotations)
    fps = tk.n_frames / (time.perf_counter() - t0)
    print("### Spine engine (deformable skeleton, dissertation ch. 8)\n")
    print("Leave-one-subject-out spine error, mean squared control-point position error after")
    print(f"decode, cm² (CMU C3D, 3 subjects, every {STEP}th frame):\n")
    print(markdown_table(rows) + "\n")
    print("Temporal filter on the final method's full-rate test predictions:\n")
    print(markdown_table(filt_rows) + "\n")
    print(markdown_table([{
        "training on 10,000 frames (k=32) s": train_s, "clusters": model.n_clusters_,
        "one-frame inference ms": one_ms, "reconstruction + UKF + decode frames/s": fps,
    }]))  # fmt: skip
    sys.stdout.flush()


if __name__ == "__main__":
    main()
