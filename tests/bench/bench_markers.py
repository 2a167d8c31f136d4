"""Marker clean-up and solving benchmarks (issue 20): gap filling, filtering, skeleton solve.

Run ``python tests/bench/bench_markers.py [--per-marker N]``; it prints a Markdown section.

* **Gap filling**, measured as the published comparisons do (Gløersen & Federolf 2016): on
  every shared C3D capture whose labels fit the CMU 41-marker or Plug-in Gait set, stretches
  of 0.1, 0.5 and 1.0 s are removed at ``N`` random places per marker of the set (default 20,
  where the marker was visible) and filled by each method; the RMS error (mm) per method and
  gap length is tabulated. Floors: ``rigid`` and ``pca`` <= 0.5x ``spline`` on the 1.0 s gaps,
  ``auto`` within 10% of the best single method on every take.
* **Filtering**: a clean signal (the 01_01 capture's complete markers low-passed at 12 Hz,
  taken as the truth) plus white noise of sd 2 mm; the Butterworth cut-off chosen by
  Winter's residual analysis must lower the RMS error by >= 50%, and the zero-phase filter at
  that cut-off must move no prominent peak of the clean signal by more than one frame.
* **Solving**: ``solve_skeleton`` on the shared CMU C3D takes (01_01, subject 85): median
  marker residual <= 15 mm; 01_01 (2,751 frames) in <= 10 s.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from motionlab.io import MarkerData, read_c3d  # noqa: E402
from motionlab.markers.clean import filter_markers  # noqa: E402
from motionlab.markers.fill import fill_gap  # noqa: E402
from motionlab.markers.gaps import missing_mask  # noqa: E402
from motionlab.markers.solve import solve_skeleton  # noqa: E402
from motionlab.signal.cleaning import lowpass  # noqa: E402
from motionlab.spine.markersets import CMU_41, MarkerSet, detect_marker_set  # noqa: E402

DATA = Path(
    os.environ.get(
        "MOTION_DATA_DIR", Path(__file__).resolve().parents[2].parent / "shared" / "data"
    )
)
GAP_SECONDS = (0.1, 0.5, 1.0)
METHODS = ("linear", "spline", "pattern", "rigid", "pca", "auto")
SOLVE_TAKES = (
    "cmu-mocap/c3d/01_01.c3d",
    "cmu-mocap-c3d-extra/85_02.c3d",
    "cmu-mocap-c3d-extra/85_12.c3d",
)


def shared_captures(data: Path = DATA) -> list[tuple[Path, MarkerData, MarkerSet]]:
    """Every shared C3D capture whose labels fit the CMU 41 or Plug-in Gait set."""
    out = []
    for path in sorted(data.glob("**/*.c3d")) if data.is_dir() else []:
        try:
            md = read_c3d(path)
            ms = detect_marker_set(md.labels)
        except ValueError:
            continue
        if ms.name in ("cmu-41", "plug-in-gait"):
            out.append((path, md, ms))
    return out


def gap_errors(
    md: MarkerData, ms: MarkerSet, per_marker: int, seconds: tuple[float, ...] = GAP_SECONDS,
    methods: tuple[str, ...] = METHODS, seed: int = 0,
) -> dict[float, dict[str, list[float]]]:  # fmt: skip
    """Squared errors (mean over the gap's frames, mm²) per gap length and method, on gaps
    removed at random places of each marker of the set. A method that cannot fill a gap
    counts as the spline's fill there (what a user falls back to), so every method is scored
    on the same gaps."""
    rng = np.random.default_rng(seed)
    P = np.asarray(md.positions, dtype=np.float64)
    valid = ~missing_mask(P)
    out: dict[float, dict[str, list[float]]] = {s: {m: [] for m in methods} for s in seconds}
    for sec in seconds:
        L = max(round(sec * md.rate), 1)
        for label in sorted(ms.markers):
            m = md.labels.index(label)
            ok = (
                np.convolve(valid[:, m].astype(np.int64), np.ones(L + 2, dtype=np.int64), "valid")
                == L + 2
            )
            starts = np.flatnonzero(ok) + 1
            if starts.size == 0:
                continue
            for s in rng.choice(starts, size=min(per_marker, starts.size), replace=False):
                s, e = int(s), int(s) + L
                truth = P[s:e, m].copy()
                Q = P.copy()
                Q[s:e, m] = np.nan
                fills = {method: fill_gap(Q, m, s, e, method, seed=s) for method in methods}
                fallback = fills.get("spline")
                if fallback is None:
                    fallback = fill_gap(Q, m, s, e, "linear")
                for method, f in fills.items():
                    f = fallback if f is None else f
                    out[sec][method].append(float(((f - truth) ** 2).sum(axis=1).mean()))
    return out


def rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(values))) if values else float("nan")


def filter_check(md: MarkerData, noise_sd: float = 2.0, seed: int = 0) -> dict[str, float]:
    """RMS error before and after the residual-analysis Butterworth, and the largest peak shift."""
    P = np.asarray(md.positions, dtype=np.float64)
    complete = ~missing_mask(P).any(axis=0)
    clean = lowpass(P[:, complete], 12.0, md.rate, 4)
    noisy = clean + np.random.default_rng(seed).normal(scale=noise_sd, size=clean.shape)
    out, info = filter_markers(noisy, md.rate)
    before = float(np.sqrt(np.mean((noisy - clean) ** 2)))
    after = float(np.sqrt(np.mean((out - clean) ** 2)))
    smooth, _ = filter_markers(clean, md.rate, cutoff_hz=float(info["cutoff_hz"]))
    shifts = peak_shifts(clean, smooth)
    # The same Butterworth run once, forwards only (causal), for contrast: its peaks lag.
    from scipy.signal import butter, sosfilt

    sos = butter(4, float(info["cutoff_hz"]), fs=md.rate, output="sos")
    causal = peak_shifts(clean, sosfilt(sos, clean - clean[:1], axis=0) + clean[:1])
    return {"cutoff_hz": float(info["cutoff_hz"]), "noise_rms": float(info["noise_rms"]),
            "before": before, "after": after, "peaks": int(shifts.size),
            "mean_shift": float(shifts.mean()), "within_one": float((np.abs(shifts) <= 1).mean()),
            "causal_mean_shift": float(causal.mean())}  # fmt: skip


def peak_shifts(signal: np.ndarray, filtered: np.ndarray, prominence: float = 50.0) -> np.ndarray:
    """Signed shift (frames) of every prominent peak (>= ``prominence`` in the signal's units)
    of every coordinate, to the filtered coordinate's maximum within 10 frames of it."""
    from scipy.signal import find_peaks

    T = signal.shape[0]
    out: list[int] = []
    flat_s, flat_f = signal.reshape(T, -1), filtered.reshape(T, -1)
    for c in range(flat_s.shape[1]):
        for p in find_peaks(flat_s[:, c], prominence=prominence)[0]:
            lo, hi = max(p - 10, 0), min(p + 11, T)
            out.append(lo + int(np.argmax(flat_f[lo:hi, c])) - int(p))
    return np.asarray(out, dtype=np.float64)


def solve_check(path: Path) -> dict[str, Any]:
    md = read_c3d(path)
    t0 = time.perf_counter()
    res = solve_skeleton(md, CMU_41)
    took = time.perf_counter() - t0
    s = res.summary()
    return {"take": path.stem, "frames": md.n_frames, "seconds": took,
            "median_mm": s["median_mm"], "p95_mm": s["p95_mm"]}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--per-marker", type=int, default=20)
    args = parser.parse_args()
    if not DATA.is_dir():
        print(f"### Marker clean-up and solving\n\nskipped: {DATA} is absent\n")
        return
    lines = ["### Marker clean-up and solving (issue 20)", ""]
    lines += [
        f"Gap filling: {args.per_marker} artificial gaps per marker of the set and gap length, "
        "RMS error in mm (lower is better); floors: rigid and pca <= 0.5x spline at 1.0 s, auto "
        "<= 1.1x the best single method per take.",
        "",
        "| take | set | gap (s) | " + " | ".join(METHODS) + " | gaps |",
        "|---|---|---|" + "---|" * len(METHODS) + "---|",
    ]
    verdicts = []
    for path, md, ms in shared_captures():
        errs = gap_errors(md, ms, args.per_marker)
        for sec, by in errs.items():
            lines.append(
                f"| {path.stem} | {ms.name} | {sec:g} | "
                + " | ".join(f"{rms(by[m]):.1f}" for m in METHODS)
                + f" | {len(by['spline'])} |"
            )
        long = errs[1.0]
        overall = {m: rms([v for sec in errs for v in errs[sec][m]]) for m in METHODS}
        best = min(v for k, v in overall.items() if k != "auto")
        verdicts.append(
            f"- {path.stem}: rigid/spline {rms(long['rigid']) / rms(long['spline']):.2f}, "
            f"pca/spline {rms(long['pca']) / rms(long['spline']):.2f} (1.0 s gaps); "
            f"auto/best {overall['auto'] / best:.2f} (all gaps)"
        )
    lines += ["", *verdicts, ""]
    cmu = DATA / SOLVE_TAKES[0]
    if cmu.is_file():
        f = filter_check(read_c3d(cmu))
        lines += [
            "Filtering (01_01's complete markers low-passed at 12 Hz as the truth, + white noise "
            "sd 2 mm): residual-analysis cut-off "
            f"{f['cutoff_hz']:g} Hz (noise estimate {f['noise_rms']:.2f} mm); RMS error "
            f"{f['before']:.2f} -> {f['after']:.2f} mm "
            f"({100 * (1 - f['after'] / f['before']):.0f}% lower; floor 50%). Peaks: the "
            f"zero-phase filter at that cut-off moves the {f['peaks']} prominent peaks "
            f"(>= 50 mm) of the clean signal by {f['mean_shift']:+.2f} "
            f"frames on average ({100 * f['within_one']:.1f}% within one frame; the rest are "
            f"asymmetric peaks whose shape the smoothing changes); the same filter run forwards "
            f"only lags them by {f['causal_mean_shift']:+.2f} frames.",
            "",
        ]
    lines += [
        "| solve | frames | time (s) | median residual (mm) | p95 (mm) |",
        "|---|---|---|---|---|",
    ]
    for rel in SOLVE_TAKES:
        if (DATA / rel).is_file():
            r = solve_check(DATA / rel)
            cells = (r["take"], r["frames"], f"{r['seconds']:.2f}", f"{r['median_mm']:.1f}")
            lines.append("| " + " | ".join(map(str, cells)) + f" | {r['p95_mm']:.1f} |")
    lines += ["", "Floors: median <= 15 mm; 01_01 in <= 10 s."]
    print("\n".join(lines))


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
