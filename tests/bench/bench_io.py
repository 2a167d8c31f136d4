"""Benchmark: BVH parse throughput of motionlab.io against the PyPI `bvh` and `bvhio` packages.

Run as a script (``python tests/bench/bench_io.py``); it prints a Markdown section to stdout.
Every reader is timed from the file path to numeric channel data in memory:

* ours: ``read_bvh(path)`` -> ``Motion`` (quaternions and translations, validated);
* ``bvh`` 0.3: ``Bvh(open(path).read())`` plus ``[list(map(float, f)) for f in mocap.frames]``,
  since its ``frames`` are strings and the comparison needs numbers;
* ``bvhio``: ``readAsBvh(path)`` (its loading call, which parses the frame values into
  per-joint keyframes; ``readAsHierarchy`` is far slower and is not what we compare).

Inputs: a real 481-frame Bandai Namco take from ``$MOTION_DATA_DIR`` (skipped with a note when
the folder is absent) and a synthetic 100,000-frame take with 22 joints x 6 channels, generated
into a temporary folder. A peer whose 20,000-frame time predicts more than 60 s on the big file
is timed on 20,000 frames and extrapolated linearly, which the table says.
"""

from __future__ import annotations

import csv
import gc
import os
import platform
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "workers"))

from motionlab.io import bvh as bvh_module  # noqa: E402
from motionlab.io import read_bvh, write_bvh  # noqa: E402

BIG_FRAMES = 100_000
PROBE_FRAMES = 20_000
PEER_LIMIT_S = 60.0
TARGET = 10.0


def data_dir() -> Path:
    return Path(os.environ.get("MOTION_DATA_DIR", REPO.parent / "shared" / "data"))


def find_bandai_take(frames: int = 481) -> Path | None:
    """The Bandai take with ``frames`` frames per its MANIFEST.tsv, else the closest one."""
    folder = data_dir() / "bandai-namco-motiondataset-1"
    manifest = folder / "MANIFEST.tsv"
    if not manifest.is_file():
        return None
    best: tuple[int, Path] | None = None
    with manifest.open(newline="") as fh:
        for row in csv.DictReader(fh, delimiter="\t"):
            if row.get("bvh_frames") and (folder / row["local_path"]).is_file():
                gap = abs(int(row["bvh_frames"]) - frames)
                if best is None or gap < best[0]:
                    best = (gap, folder / row["local_path"])
    return best[1] if best else None


# --------------------------------------------------------------------------- synthetic take

_CHAINS = [
    ["Hips", "Spine", "Chest", "Neck", "Head"],
    ["Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L"],
    ["Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R"],
    ["UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L"],
    ["UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R"],
]
_CHANNELS = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"


def synthetic_bvh(path: Path, frames: int, seed: int = 0) -> None:
    """A Bandai-like take: 22 joints, 6 channels each, values printed like Bandai's (%.6g)."""
    lines = ["HIERARCHY", "ROOT joint_Root", "{", "OFFSET 0 0 0", _CHANNELS]

    def chain(names: list[str]) -> None:
        for name in names:
            lines.extend([f"JOINT {name}", "{", "OFFSET 0 10 0", _CHANNELS])
        lines.extend(["End Site", "{", "OFFSET 0 5 0", "}"])
        lines.extend(["}"] * len(names))

    # Hips spine chain first; limbs hang off Chest (arms) and Hips (legs), as in Bandai files.
    lines.extend(["JOINT Hips", "{", "OFFSET 0 93.9 -3", _CHANNELS])
    lines.extend(["JOINT Spine", "{", "OFFSET 15.7 0 0", _CHANNELS])
    lines.extend(["JOINT Chest", "{", "OFFSET 8.9 -0.4 0", _CHANNELS])
    chain(["Neck", "Head"])
    chain(_CHAINS[1])
    chain(_CHAINS[2])
    lines.extend(["}", "}"])  # Chest, Spine
    chain(_CHAINS[3])
    chain(_CHAINS[4])
    lines.extend(["}", "}"])  # Hips, root
    n_channels = 22 * 6
    assert sum(1 for ln in lines if ln.startswith(("ROOT", "JOINT"))) == 22
    lines += ["MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    rng = np.random.default_rng(seed)
    row_fmt = " ".join(["%.6g"] * n_channels) + "\n"
    with path.open("w") as fh:
        fh.write("\n".join(lines) + "\n")
        for start in range(0, frames, 5000):
            n = min(5000, frames - start)
            vals = rng.uniform(-180, 180, (n, n_channels))
            fh.write((row_fmt * n) % tuple(vals.ravel().tolist()))


def truncated_copy(src: Path, dst: Path, frames: int) -> None:
    """The same take cut to its first ``frames`` rows (for timing slow peers)."""
    text = src.read_text()
    head, motion = text.split("MOTION\n", 1)
    rows = motion.split("\n", 2)[2].split("\n", frames)[:frames]
    dst.write_text(
        f"{head}MOTION\nFrames: {frames}\nFrame Time: 0.0333333\n" + "\n".join(rows) + "\n"
    )


# ------------------------------------------------------------------------------- readers


def ours(path: Path) -> int:
    return read_bvh(path).n_frames


def peer_bvh(path: Path) -> int:
    from bvh import Bvh

    mocap = Bvh(path.read_text())
    values = [list(map(float, f)) for f in mocap.frames]
    return len(values)


def peer_bvhio(path: Path) -> int:
    import bvhio

    return len(bvhio.readAsBvh(str(path)).Root.Keyframes)


def best_time(fn: Callable[[Path], int], path: Path, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        fn(path)
        times.append(time.perf_counter() - t0)
    return min(times)


def peak_memory_mb(path: Path) -> float:
    gc.collect()
    tracemalloc.start()
    read_bvh(path)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def main() -> None:
    rows: list[str] = []
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="bench-io-") as tmp:
        big = Path(tmp) / "synthetic_100k.bvh"
        probe = Path(tmp) / "synthetic_20k.bvh"
        synthetic_bvh(big, BIG_FRAMES)
        truncated_copy(big, probe, PROBE_FRAMES)
        ours(probe)  # warm-up: imports pandas and numpy code paths once, outside the timings

        bandai = find_bandai_take()
        if bandai is None:
            notes.append(f"Real Bandai take skipped: no data folder at {data_dir()}.")
        else:
            n = read_bvh(bandai).n_frames
            t = {
                name: best_time(fn, bandai, 5)
                for name, fn in [("ours", ours), ("bvh", peer_bvh), ("bvhio", peer_bvhio)]
            }
            rows.append(table_row(f"real Bandai take `{bandai.name}`", n, t, {}, bandai))

        t_big: dict[str, float] = {"ours": best_time(ours, big, 3)}
        extrapolated: dict[str, bool] = {}
        for name, fn in [("bvh", peer_bvh), ("bvhio", peer_bvhio)]:
            t_probe = best_time(fn, probe, 1)
            predicted = t_probe * BIG_FRAMES / PROBE_FRAMES
            if predicted > PEER_LIMIT_S:
                t_big[name], extrapolated[name] = predicted, True
            else:
                t_big[name], extrapolated[name] = best_time(fn, big, 1), False
        rows.append(table_row("synthetic, 22 joints x 6 ch", BIG_FRAMES, t_big, extrapolated, big))
        motion = read_bvh(big)
        t0 = time.perf_counter()
        write_bvh(motion, Path(tmp) / "written.bvh")
        notes.append(
            f"Writing the 100,000-frame synthetic take with `write_bvh`: "
            f"{time.perf_counter() - t0:.2f} s ({BIG_FRAMES / (time.perf_counter() - t0):,.0f} "
            "frames/s)."
        )

    print("### BVH parse throughput (motionlab.io.read_bvh vs PyPI `bvh` 0.3 and `bvhio`)\n")
    print(
        "| take | frames | ours (frames/s) | `bvh` (frames/s) | `bvhio` (frames/s) "
        "| ours / faster peer | target | ours peak memory |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(r)
    print()
    print(
        "Times are best of 5 (real take) or 3 (synthetic) for ours and one run per peer on "
        "the big file; each reader goes from the path to numeric data: ours to quaternions "
        "and translations, `bvh` to `Bvh(text)` plus every frame as floats, `bvhio` the "
        "`readAsBvh` load. Peak memory is tracemalloc's peak during one `read_bvh`; "
        "pandas' C tokenizer buffers are outside tracemalloc's view, so it is a lower bound. "
        + (
            "Ours parsed with the project's compiled tokenizer (`_bvhrows.c`, built by "
            "`make setup`)."
            if bvh_module._compiled_reader() is not None
            else "The compiled tokenizer was not built (no C compiler): numpy/pandas parsed."
        )
    )
    for n in notes:
        print(f"\n{n}")
    print(
        f"\nMachine: {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"numpy {np.__version__}. Ratios, not frames/s, carry across machines."
    )


def table_row(
    label: str, frames: int, t: dict[str, float], extrapolated: dict[str, bool], path: Path
) -> str:
    def cell(name: str) -> str:
        fps = frames / t[name]
        return f"{fps:,.0f}" + (
            " (extrapolated from 20,000 frames)" if extrapolated.get(name) else ""
        )

    faster_peer = min(("bvh", "bvhio"), key=lambda k: t[k])
    ratio = t[faster_peer] / t["ours"]
    verdict = "met" if ratio >= TARGET else "NOT met"
    return (
        f"| {label} | {frames:,} | {cell('ours')} | {cell('bvh')} | {cell('bvhio')} "
        f"| {ratio:.1f}x vs `{faster_peer}` | >= {TARGET:.0f}x ({verdict}) "
        f"| {peak_memory_mb(path):.0f} MB |"
    )


if __name__ == "__main__":
    main()
