"""Every refusal of an import speaks in words (issue 23): seeded mutations of small valid
files in each format go through the reader the upload uses, and each one either reads or
raises ``ValueError`` whose message names no Python internals (no exception class names, no
numpy wording such as "reshape", no traceback). Small files and a fixed seed keep it fast.

C3D: MIPS files are read end to end by the project's own reader, so their mutations go the
whole way in-process; Intel files go through the project's gate, :func:`validate_c3d_header`
(1,000 cases), and a smaller seeded set the whole way through ezc3d, in a child process that
restarts after a crash (ezc3d's crashes are ``test_c3d_fuzz``'s subject).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from motionlab import io as mio
from motionlab import synthetic
from motionlab.io.asfamc import parse_asf_amc
from motionlab.io.c3d import read_c3d_bytes, validate_c3d_header
from motionlab.io.trc import parse_trc_bytes
from tests.engine.test_io_asfamc import amc_text, asf_text, motion_values
from tests.engine.test_io_c3d_quirks import take, write_ezc3d, write_ieee_c3d
from tests.engine.test_io_trc import LABELS, marker_take, trc_text

CASES = 1000
INTERNALS = re.compile(
    r"Traceback|\b\w*(Error|Exception)\b|reshape|broadcast|unpack requires|invalid literal|"
    r"could not convert|object has no attribute|index \d+ is out of bounds|list index|"
    r"codec can't|NoneType|not subscriptable|dtype|ndarray|std::|bad_alloc|iostream"
)


def mutate(data: bytes, rng: np.random.Generator, text: bool) -> bytes:
    out = bytearray(data)
    kind = int(rng.integers(5))
    if kind == 0:  # change a few bytes (printable ones for text formats)
        for _ in range(int(rng.integers(1, 6))):
            pos = int(rng.integers(0, max(len(out), 1)))
            value = rng.choice(list(b"0123456789-.eE \t\nxX:#")) if text else rng.integers(256)
            if out:
                out[pos] = int(value)
    elif kind == 1:  # cut
        out = out[: int(rng.integers(0, len(out) + 1))]
    elif kind == 2 and text:  # drop, repeat or swap lines
        lines = bytes(out).split(b"\n")
        i, j = (int(x) for x in rng.integers(0, len(lines), size=2))
        choice = int(rng.integers(3))
        if choice == 0:
            del lines[i]
        elif choice == 1:
            lines.insert(i, lines[j])
        else:
            lines[i], lines[j] = lines[j], lines[i]
        out = bytearray(b"\n".join(lines))
    elif kind == 3:  # overwrite a run
        pos, n = int(rng.integers(0, max(len(out), 1))), int(rng.integers(1, 32))
        out[pos : pos + n] = bytes(rng.integers(0, 256, size=n, dtype=np.uint8))
    else:  # a number replaced by a huge or odd one
        for token in (b"1e309", b"-0", b"nan", b"99999999999", b"-1"):
            if rng.random() < 0.3 and text:
                pos = int(rng.integers(0, max(len(out), 1)))
                out[pos:pos] = token
        if not text and len(out) > 20:
            pos = int(rng.integers(0, min(len(out), 1600) - 2))
            out[pos : pos + 2] = bytes(rng.integers(0, 256, size=2, dtype=np.uint8))
    return bytes(out)


def fuzz(read: Callable[[bytes], object], seed_file: bytes, *, text: bool, salt: int) -> dict:
    outcomes = {"read": 0, "refused": 0}
    for i in range(CASES):
        data = mutate(seed_file, np.random.default_rng([20261222, salt, i]), text)
        try:
            read(data)
        except ValueError as exc:
            message = str(exc)
            assert message and not INTERNALS.search(message), (i, message)
            outcomes["refused"] += 1
        else:
            outcomes["read"] += 1
    assert outcomes["refused"] > CASES // 10, outcomes  # the mutations reach the error paths
    return outcomes


def test_fuzzed_bvh_refusals_speak_in_words() -> None:
    seed = mio.write_bvh(synthetic.phrase("walk", seconds=0.2)).encode()
    fuzz(lambda d: mio.read_bvh(d, warnings=[]), seed, text=True, salt=1)


def test_fuzzed_trc_refusals_speak_in_words() -> None:
    seed = trc_text(marker_take(frames=8), LABELS).encode()
    fuzz(lambda d: parse_trc_bytes(d, warnings=[]), seed, text=True, salt=2)


def test_fuzzed_amc_and_asf_refusals_speak_in_words() -> None:
    asf, amc = asf_text().encode(), amc_text(motion_values(frames=4)).encode()
    fuzz(lambda d: parse_asf_amc(asf, d), amc, text=True, salt=3)
    fuzz(lambda d: parse_asf_amc(d, amc), asf, text=True, salt=4)


def test_fuzzed_mips_c3d_refusals_speak_in_words(tmp_path: Path) -> None:
    seed = write_ieee_c3d(tmp_path / "sgi.c3d", take(frames=6), ["A", "B", "C", "D"], endian=">")
    fuzz(read_c3d_bytes, seed, text=False, salt=5)


def test_fuzzed_c3d_headers_are_refused_in_words(tmp_path: Path) -> None:
    seed = write_ieee_c3d(tmp_path / "intel.c3d", take(frames=6), ["A", "B", "C", "D"])
    fuzz(lambda d: validate_c3d_header(d, warnings=[]), seed, text=False, salt=6)


@pytest.mark.parametrize("data", [b"", b"\xff\xfe\x00", b"HIERARCHY\n", b"\x02\x50" + bytes(600)])
def test_tiny_inputs_are_refused_in_words_by_every_reader(data: bytes) -> None:
    asf = asf_text().encode()
    readers = [
        lambda d: mio.read_bvh(d),
        parse_trc_bytes,
        lambda d: parse_asf_amc(asf, d),
        lambda d: parse_asf_amc(d, d),
        read_c3d_bytes,
    ]
    for read in readers:
        with pytest.raises(ValueError) as info:
            read(data)
        assert str(info.value) and not INTERNALS.search(str(info.value)), str(info.value)


EZC3D_CASES = int(os.environ.get("EMS_FUZZ_EZC3D_CASES", "200"))

CHILD = r"""
import json, resource, signal, sys
import numpy as np
resource.setrlimit(resource.RLIMIT_AS, (2 * 1024**3, 2 * 1024**3))
from motionlab.io.c3d import read_c3d_bytes
from tests.engine.test_io_fuzz_messages import mutate
base = open(sys.argv[1], "rb").read()
for i in range(int(sys.argv[2]), int(sys.argv[3])):
    data = mutate(base, np.random.default_rng([20261222, 7, i]), False)
    signal.alarm(2)  # a hang kills the child like a crash; the parent goes on after it
    try:
        read_c3d_bytes(data, isolated=False)
        out = {"i": i}
    except ValueError as exc:
        out = {"i": i, "message": str(exc)}
    signal.alarm(0)
    print(json.dumps(out), flush=True)
"""


def test_fuzzed_intel_c3d_refusals_through_ezc3d_speak_in_words(tmp_path: Path) -> None:
    """The whole Intel path (header gate, then ezc3d) in a child process: ezc3d's own
    refusals reach the user as sentences about the file, not C++ (``std::bad_alloc``)."""
    write_ezc3d(tmp_path / "seed.c3d", frames=6, markers=4)
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), str(root / "workers")])}
    messages: list[str] = []
    seen, start = 0, 0
    while start < EZC3D_CASES:
        proc = subprocess.run(
            [sys.executable, str(script), str(tmp_path / "seed.c3d"), str(start), str(EZC3D_CASES)],
            capture_output=True,
            text=True,
            env=env,
            timeout=600,
        )
        last = start - 1
        for line in proc.stdout.splitlines():
            row = json.loads(line)
            last, seen = row["i"], seen + 1
            if "message" in row:
                messages.append(row["message"])
        if proc.returncode == 0:
            break
        assert proc.returncode < 0, proc.stderr[-3000:]  # > 0: an exception other than ValueError
        start = last + 2  # the case after the one that crashed or hung
    bad = [m for m in messages if not m or INTERNALS.search(m)]
    assert not bad, bad[:5]
    assert len(messages) > EZC3D_CASES // 3 and seen > EZC3D_CASES // 2
