"""Laban engine benchmarks: interpolation (7.5) and frequency-band editing (7.3).

Run ``python tests/bench/bench_laban.py``; it prints a Markdown section to stdout. Inputs are
synthetic (``motionlab.synthetic``, seeded), so the numbers need no third-party data:

* ``interpolate`` - five alphas (-2, -1, 0, 1, 2) between two 1,000-frame 20-joint takes, for
  each timing mode; includes the geodesic DTW (the dominant cost) and planting the feet
  (``feet="contact"``, the default: contact detection and leg IK). Target < 2 s (the speed
  target lives here, not in a timed test).
* ``band_decompose`` / ``band_gain`` - a 10,000-frame take, all 20 joints (13 bands). Target
  < 2 s each.

Peak memory is measured separately with ``tracemalloc`` (which slows the code it traces, so
timings come from untraced runs, best of three).
"""

from __future__ import annotations

import os
import platform
import tracemalloc
from collections.abc import Callable

from timing import best_of  # sibling module: tests/bench/timing.py

from motionlab import synthetic
from motionlab.laban import style
from motionlab.laban.interpolation import interpolate

ALPHAS = [-2.0, -1.0, 0.0, 1.0, 2.0]
TARGET_S = 2.0


def peak_mib(fn: Callable[[], object]) -> float:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def main() -> None:
    fps = 30.0
    low = synthetic.phrase("reach", intensity=0.5, seconds=1000 / fps, fps=fps, seed=1)
    high = synthetic.phrase("reach", intensity=1.5, seconds=1000 / fps, fps=fps, seed=2)
    long_take = synthetic.phrase("walk", intensity=1.0, seconds=10_000 / fps, fps=fps, seed=3)

    def interpolation(timing: str) -> Callable[[], object]:
        return lambda: interpolate(low, high, ALPHAS, timing=timing)  # type: ignore[arg-type]

    cases: list[tuple[str, str, Callable[[], object]]] = [
        (f"interpolate, 5 alphas, timing={t}", "2 x 1,000 frames, 20 joints", interpolation(t))
        for t in ("low", "high", "blend")
    ]
    cases += [
        (
            "band_decompose (all joints)",
            "10,000 frames, 20 joints",
            lambda: style.band_decompose(long_take),
        ),
        (
            "band_gain (all joints)",
            "10,000 frames, 20 joints",
            lambda: style.band_gain(long_take, [1.5, 1.2, 1.0, 0.8]),
        ),
    ]
    print("### Laban engine: interpolation and frequency bands (synthetic takes)\n")
    print(
        f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs; "
        f"best of 3 runs; peak memory by tracemalloc in a separate run.\n"
    )
    print("| operation | input | time (s) | target (s) | peak memory (MiB) |")
    print("|---|---|---:|---:|---:|")
    for name, what, fn in cases:
        fn()  # warm caches and imports
        t = best_of(fn)
        mem = peak_mib(fn)
        flag = "" if t < TARGET_S else " (over)"
        print(f"| {name} | {what} | {t:.3f}{flag} | {TARGET_S:.0f} | {mem:.1f} |")


if __name__ == "__main__":
    main()
