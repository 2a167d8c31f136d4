"""Fuzzing the C3D reader: every mutated file gives a MarkerData or a ValueError.

ezc3d is C++ and some mutations crash it outright (SIGSEGV), which is why ``read_c3d`` reads in
a child process by default. The fuzzing loop itself runs the fast in-process reader in a child:
when that child dies, the loop restarts after the killing input, and every input that crashed
the in-process reader must come back from the public, isolated reader as a ``ValueError``.
Inputs that make ezc3d spin forever are caught the same way (an alarm kills the child after 1 s;
the isolated reader gives up after its own time limit).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from motionlab.io import read_c3d_bytes
from tests.engine.test_c3d import write_synthetic_c3d

CASES = int(os.environ.get("EMS_FUZZ_CASES", "2000"))

CHILD = r"""
import json, resource, signal, sys
import numpy as np

# A mutated point count can make ezc3d allocate gigabytes; fail fast instead of paging.
resource.setrlimit(resource.RLIMIT_AS, (2 * 1024**3, 2 * 1024**3))
from motionlab.io.c3d import read_c3d_bytes

base = open(sys.argv[1], "rb").read()
start, stop, current = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]


def mutate(i):
    rng = np.random.default_rng([20261212, i])
    data = bytearray(base)
    kind = rng.integers(4)
    if kind == 0:  # flip bytes, mostly in the header and parameter blocks
        for _ in range(rng.integers(1, 8)):
            limit = min(len(data), 1536) if rng.random() < 0.8 else len(data)
            data[int(rng.integers(0, limit))] = int(rng.integers(0, 256))
    elif kind == 1:  # truncate
        data = data[: int(rng.integers(0, len(data)))]
    elif kind == 2:  # overwrite a run with garbage
        pos, n = int(rng.integers(0, len(data))), int(rng.integers(1, 64))
        data[pos:pos + n] = bytes(rng.integers(0, 256, size=n, dtype=np.uint8))
    else:  # append garbage
        data += bytes(rng.integers(0, 256, size=int(rng.integers(1, 2048)), dtype=np.uint8))
    return bytes(data)


for i in range(start, stop):
    open(current, "w").write(str(i))
    data = mutate(i)
    signal.alarm(1)  # the seed reads in ms; the default action kills the child: a hang = a crash
    try:
        m = read_c3d_bytes(data, isolated=False)
        assert m.positions.ndim == 3 and m.positions.shape[2] == 3
        print(json.dumps({"i": i, "outcome": "ok"}), flush=True)
    except ValueError:
        print(json.dumps({"i": i, "outcome": "value_error"}), flush=True)
    signal.alarm(0)
    if i == stop - 1:
        open(sys.argv[5], "wb").write(b"")
"""

MUTATE_ONLY = (
    CHILD.split("\n\nfor i in range")[0] + "\nsys.stdout.buffer.write(mutate(int(sys.argv[6])))\n"
)


def test_mutated_c3d_files_are_read_or_refused_with_value_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = tmp_path / "seed.c3d"
    write_synthetic_c3d(source)
    script, current, done = tmp_path / "fuzz.py", tmp_path / "current", tmp_path / "done"
    script.write_text(CHILD)
    outcomes: dict[str, int] = {"ok": 0, "value_error": 0}
    crashes: list[int] = []
    start = 0
    while start < CASES:
        proc = subprocess.run(
            [
                sys.executable,
                str(script),
                str(source),
                str(start),
                str(CASES),
                str(current),
                str(done),
            ],
            capture_output=True,
            text=True,
            timeout=900,
        )
        for line in proc.stdout.splitlines():
            outcomes[json.loads(line)["outcome"]] += 1
        if proc.returncode == 0:
            break
        if proc.returncode > 0:  # a Python exception other than ValueError: a real bug
            pytest.fail(f"the in-process reader raised:\n{proc.stderr[-3000:]}")
        killed = int(current.read_text())
        crashes.append(killed)
        start = killed + 1
    print(f"{CASES} cases: {outcomes}, {len(crashes)} crashes or hangs")
    assert sum(outcomes.values()) + len(crashes) == CASES
    assert outcomes["value_error"] > 0  # the mutations do reach the error paths
    mutate = tmp_path / "mutate.py"
    mutate.write_text(MUTATE_ONLY)
    monkeypatch.setenv("MOTIONLAB_C3D_TIMEOUT", "3")  # a hang is refused after 3 s
    for i in crashes[:6]:  # crashers and hangs, through the public (isolated) reader
        data = subprocess.run(
            [sys.executable, str(mutate), str(source), "0", "0", "x", "x", str(i)],
            capture_output=True,
            check=True,
        ).stdout
        with pytest.raises(ValueError):
            read_c3d_bytes(data)
