"""Effort knobs: live-preview latency on a 1,000-frame take (issue 18: median <= 150 ms).

What the preview endpoint does per slider move, once the take is prepared: the linearised
solve, the edit, forward kinematics and the EMSF encoding (``learning.effort_preview``), here
without HTTP. The peer, measured in the same run, is the full ``effort_edit`` solve of the same
knobs (what "Create take" runs). The take is the first 1,000 frames of a real CMU take (its
Character Creator rig) when the shared data is there, else a SYNTHETIC phrase of 1,000 frames.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from motionlab.io import read_bvh
from motionlab.kinematics import Motion, forward_kinematics
from motionlab.laban import effort as le
from motionlab.synthetic import phrase

FRAMES = 1000
TARGET_MS = 150.0
DATA = Path(os.environ.get("MOTION_DATA_DIR", Path(__file__).resolve().parents[3] / "shared/data"))


def take_of(frames: int) -> tuple[Motion, str]:
    path = DATA / "cmu-mocap" / "bvh-iclone-ccrig" / "001_01.bvh"  # 1,376 frames, CC rig
    if path.is_file():
        m = read_bvh(path)
        n = min(frames, m.n_frames)
        return Motion(m.skeleton, m.frame_time, m.rotations[:n], m.translations[:n]), (
            f"real CMU take `{path.name}` (Character Creator rig, {m.n_joints} joints), first "
            f"{n} frames"
        )
    m = phrase("walk", seconds=frames / 30.0, fps=30.0, seed=1)
    return m, f"SYNTHETIC walk, {frames} frames"


def main() -> int:
    motion, what = take_of(FRAMES)
    refs, _, _, _ = le.synthetic_effort_takes(6, seconds=4.0, seed=5)
    prior = le.DescriptorPrior().fit([motion, *refs])
    t0 = time.perf_counter()
    editor = le.prepare(motion, prior)
    prepare_s = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    settings = [dict(zip(le.FACTORS, rng.uniform(-2, 2, 4), strict=True)) for _ in range(25)]
    latencies = []
    for knobs in settings:
        t0 = time.perf_counter()
        result = editor.preview(knobs)
        sk = result.motion.skeleton
        forward_kinematics(sk.parents, result.motion.rotations, result.motion.translations)
        np.ascontiguousarray(result.positions, dtype="<f4").tobytes()
        latencies.append((time.perf_counter() - t0) * 1000)
    median = statistics.median(latencies)
    p95 = float(np.percentile(latencies, 95))
    t0 = time.perf_counter()
    editor.solve(settings[0])
    solve_s = time.perf_counter() - t0
    print("### Effort knobs: live preview (motionlab.laban.effort)\n")
    print(f"Take: {what}; model: the descriptor prior; 25 random knob settings in [-2, 2].\n")
    print("| measurement | value | target | ok |")
    print("|---|---:|---:|---|")
    print(f"| preview latency, median | {median:.0f} ms | <= {TARGET_MS:.0f} ms | "
          f"{'yes' if median <= TARGET_MS else 'NO'} |")  # fmt: skip
    print(f"| preview latency, p95 | {p95:.0f} ms | | |")
    print(f"| prepare (once per take and model: bands, sensitivities) | {prepare_s:.2f} s | | |")
    print(f"| peer: full effort_edit solve of the same knobs | {solve_s:.2f} s | | |")
    print(
        "\nThe preview is the linearised solve at the prepared take; `effort_edit` iterates "
        "(Levenberg-Marquardt) to convergence for the take it stores.\n"
    )
    return 0 if median <= TARGET_MS else 1


if __name__ == "__main__":
    sys.exit(main())
