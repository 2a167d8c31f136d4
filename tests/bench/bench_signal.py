"""Signal benchmarks: geodesic DTW of two 2,000-frame 22-joint takes against tslearn/dtaidistance.

Run ``python tests/bench/bench_signal.py``; it prints a Markdown section to stdout. Inputs are
synthetic (seeded): take A is smooth joint motion about random rest rotations, take B is A under
a non-linear time warp plus small rotation noise. Target: our geodesic DTW (cost matrix +
accumulation + path) under 1 s in total.

Peers, measured in the same run:

* tslearn ``dtw_path_from_metric(C, metric="precomputed")`` on *our* geodesic cost matrix: the
  same problem, numba accumulation only (the cost matrix time is ours); the distances must agree.
* tslearn ``dtw_path`` on the flattened log-map vectors (2,000 x 66): a different, Euclidean
  cost in the tangent space at each joint's mean, ``sqrt(Σ |v_a - v_b|²)`` along the path.
* dtaidistance ``dtw_ndim.distance_fast`` (C) on the same log-map vectors: the same Euclidean
  quantity as tslearn's, distance only (no path).
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np
from timing import best_of, peak_bytes  # sibling module: tests/bench/timing.py

from motionlab import rotations
from motionlab.signal import dtw as sdtw

N_FRAMES, N_JOINTS = 2000, 22


def synthetic_takes(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Two synthetic (T, J, 4) takes: B is A re-timed by a smooth warp, plus noise."""
    rng = np.random.default_rng(seed)
    rest = rotations.normalize(rng.normal(size=(N_JOINTS, 4)))
    freqs = rng.uniform(0.2, 1.5, size=(N_JOINTS, 3))
    phases = rng.uniform(0, 2 * np.pi, size=(N_JOINTS, 3))
    amps = rng.uniform(0.05, 0.4, size=(N_JOINTS, 3))

    def take(time_s: np.ndarray) -> np.ndarray:
        v = amps * np.sin(2 * np.pi * freqs * time_s[:, None, None] + phases)  # (T, J, 3)
        return rotations.multiply(rest[None], rotations.exp(v))

    t = np.arange(N_FRAMES) / 120.0
    warped = t[-1] * (t / t[-1]) ** 1.25
    a = take(t)
    noise = rotations.exp(rng.normal(scale=0.005, size=(N_FRAMES, N_JOINTS, 3)))
    b = rotations.multiply(take(warped), noise)
    return a, b


def log_map_vectors(q: np.ndarray, mean: np.ndarray) -> np.ndarray:
    return rotations.log_at(mean[None], q).reshape(q.shape[0], -1)


def main() -> None:
    a, b = synthetic_takes()

    ours = {}

    def run_ours() -> None:
        ours["result"] = sdtw.dtw(a, b, metric="geodesic")

    run_ours()  # warm the page cache / allocator
    t_total = best_of(run_ours)
    dist, path = ours["result"]
    C = sdtw.geodesic_cost_matrix(a, b)
    t_cost = best_of(lambda: sdtw.geodesic_cost_matrix(a, b))
    t_acc = best_of(lambda: sdtw.dtw_from_cost(C))
    t_weighted = best_of(lambda: sdtw.dtw_from_cost(C, step_pattern="weighted"))
    peak = peak_bytes(run_ours)
    threads = min(2, os.cpu_count() or 1)
    t_threads = best_of(lambda: sdtw.dtw(a, b, metric="geodesic", workers=threads))

    rows: list[tuple[str, str, str, str]] = []
    rows.append(
        (
            "motionlab `dtw(metric='geodesic')` total (cost + accumulation + path)",
            f"{t_total * 1e3:.0f}",
            f"{dist:.4f} rad",
            f"{peak / 2**20:.0f}",
        )
    )
    rows.append(("&nbsp;&nbsp;of which geodesic cost matrix", f"{t_cost * 1e3:.0f}", "", ""))
    rows.append(("&nbsp;&nbsp;of which accumulation + backtracking", f"{t_acc * 1e3:.0f}", "", ""))
    rows.append(
        (f"motionlab total with `workers={threads}` threads", f"{t_threads * 1e3:.0f}", "", "")
    )
    rows.append(("motionlab accumulation, 7.3 weighted pattern", f"{t_weighted * 1e3:.0f}", "", ""))

    notes: list[str] = []
    mean = np.stack([rotations.mean(a[:, j]) for j in range(N_JOINTS)])
    la, lb = log_map_vectors(a, mean), log_map_vectors(b, mean)
    try:
        from tslearn.metrics import dtw_path, dtw_path_from_metric

        t0 = time.perf_counter()
        dtw_path_from_metric(C[:50, :50], metric="precomputed")  # numba compilation
        dtw_path(la[:50], lb[:50])
        t_jit = time.perf_counter() - t0
        res: dict[str, object] = {}

        def ts_pre() -> None:
            res["pre"] = dtw_path_from_metric(C, metric="precomputed")

        t_ts_pre = best_of(ts_pre)
        ts_dist = float(res["pre"][1])  # type: ignore[index]
        agree = abs(ts_dist - dist) / dist
        rows.append(
            (
                "tslearn `dtw_path_from_metric` on our cost matrix (accumulation only)",
                f"{t_ts_pre * 1e3:.0f} (+{t_cost * 1e3:.0f} cost)",
                f"{ts_dist:.4f} rad (rel. diff {agree:.1e})",
                f"{peak_bytes(ts_pre) / 2**20:.0f}",
            )
        )

        def ts_vec() -> None:
            res["vec"] = dtw_path(la, lb)

        t_ts_vec = best_of(ts_vec)
        rows.append(
            (
                "tslearn `dtw_path` on flattened log-map vectors (Euclidean, 66-D)",
                f"{t_ts_vec * 1e3:.0f}",
                f"{float(res['vec'][1]):.4f} (sqrt of sum of squares)",  # type: ignore[index]
                f"{peak_bytes(ts_vec) / 2**20:.0f}",
            )
        )
        notes.append(f"tslearn numba compilation on first call: {t_jit:.1f} s (not in the table).")
    except ImportError:  # pragma: no cover - tslearn is a project dependency
        notes.append("tslearn is not installed; its rows are missing.")
    try:
        from dtaidistance import dtw_ndim

        out: dict[str, float] = {}

        def dd() -> None:
            out["d"] = dtw_ndim.distance_fast(la, lb)

        t_dd = best_of(dd)
        rows.append(
            (
                "dtaidistance `dtw_ndim.distance_fast` (C) on the same log-map vectors",
                f"{t_dd * 1e3:.0f}",
                f"{out['d']:.4f} (distance only, no path)",
                f"{peak_bytes(dd) / 2**20:.0f}",
            )
        )
    except ImportError:  # pragma: no cover
        notes.append("dtaidistance is not installed; its row is missing.")

    print("### Signal: geodesic DTW of two 2,000-frame, 22-joint takes (synthetic)")
    print()
    print(
        f"Python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} CPUs; "
        f"best of 3 runs; path length {len(path)} steps; target for ours: < 1000 ms total."
    )
    print()
    print("| method | time (ms) | distance | peak memory (MiB, tracemalloc) |")
    print("|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print()
    for note in notes:
        print(f"- {note}")
    print(
        "- Geodesic cost: sum over joints of 2 arccos|p . q| (radians, unsquared). The "
        "Euclidean peers use a different per-frame cost, so their distances are not comparable "
        "to ours; they show what the same-sized problem costs in those libraries."
    )
    print(f"- Total under 1 s: {'yes' if t_total < 1.0 else 'NO'}.")


if __name__ == "__main__":
    main()
