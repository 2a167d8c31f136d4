"""Engine benchmarks: quaternion mean vs scipy, forward-kinematics throughput, peak memory.

Run ``python tests/bench/bench_engine.py``; it prints a Markdown section to stdout. Inputs are
synthetic (seeded random quaternions and a random 22-joint tree). Targets:

* ``rotations.mean`` of 1,000,000 quaternions within 1.2x of ``scipy Rotation.mean``;
* ``forward_kinematics`` at >= 10 million joint-frames per second on one core.
"""

from __future__ import annotations

import os
import platform
from functools import partial

import numpy as np
import timing
from scipy.spatial.transform import Rotation

from motionlab import kinematics, rotations

best_of = partial(timing.best_of, repeats=5)
peak_bytes = timing.peak_bytes


def main() -> None:
    rng = np.random.default_rng(0)
    n = 1_000_000
    quats = rotations.normalize(rng.normal(size=(n, 4)))
    sp = Rotation.from_quat(rotations.to_scipy_order(quats))
    t_ours = best_of(lambda: rotations.mean(quats))
    t_scipy = best_of(lambda: sp.mean())
    agree = rotations.distance(
        rotations.mean(quats), rotations.from_scipy_order(sp.mean().as_quat())
    )

    T, J = 100_000, 22
    parents = np.array([-1] + [int(rng.integers(0, j)) for j in range(1, J)])
    local = rotations.normalize(rng.normal(size=(T, J, 4)))
    trans = rng.normal(size=(T, J, 3))

    def fk() -> object:
        return kinematics.forward_kinematics(parents, local, trans)

    fk()  # first touch of the output pages is not what we measure
    t_fk = best_of(fk)
    rate = T * J / t_fk
    fk_peak = peak_bytes(fk)
    mean_peak = peak_bytes(lambda: rotations.mean(quats))

    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    print("### Engine benchmarks (motionlab.rotations, motionlab.kinematics)\n")
    print(
        f"Synthetic seeded inputs; Python {platform.python_version()}, numpy {np.__version__}, "
        f"{os.cpu_count()} CPUs, OMP_NUM_THREADS={threads}; best of 5.\n"
    )
    print("| measurement | value | target | ok |")
    print("|---|---|---|---|")
    ratio = t_ours / t_scipy
    print(f"| `rotations.mean`, 1,000,000 quaternions | {t_ours * 1e3:.1f} ms | | |")
    print(f"| scipy `Rotation.mean`, same data | {t_scipy * 1e3:.1f} ms | | |")
    print(f"| ratio ours / scipy | {ratio:.2f}x | <= 1.2x | {'yes' if ratio <= 1.2 else 'NO'} |")
    ok_agree = "yes" if agree < 1e-9 else "NO"
    print(f"| mean agreement (geodesic angle) | {agree:.1e} rad | < 1e-9 | {ok_agree} |")
    print(f"| `forward_kinematics`, {T:,} frames x {J} joints | {t_fk * 1e3:.1f} ms | | |")
    print(
        f"| FK throughput | {rate / 1e6:.1f} M joint-frames/s | >= 10 M | "
        f"{'yes' if rate >= 10e6 else 'NO'} |"
    )
    inputs_mb = (local.nbytes + trans.nbytes) / 2**20
    print(f"| FK peak traced memory (inputs {inputs_mb:.0f} MiB) | {fk_peak / 2**20:.0f} MiB | | |")
    q_mb = quats.nbytes / 2**20
    print(f"| mean peak traced memory (input {q_mb:.0f} MiB) | {mean_peak / 2**20:.1f} MiB | | |")


if __name__ == "__main__":
    main()
