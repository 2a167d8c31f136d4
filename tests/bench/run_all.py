"""`make bench`: run every benchmark script and write BENCHMARKS.md.

Each ``tests/bench/bench_*.py`` is a standalone script that prints a Markdown section and
measures its peer in the same run. They run one after another, never in parallel, so they do
not compete for the two cores; the header records the machine and how loaded it was.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


def machine() -> list[str]:
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f"{kb / 1024 / 1024:.1f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    import numpy
    import scipy

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return [
        f"- date: {dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC",
        f"- machine: {platform.system()} {platform.machine()}, {cpu}, "
        f"{os.cpu_count()} cores, {mem}",
        f"- Python {platform.python_version()}, numpy {numpy.__version__}, "
        f"scipy {scipy.__version__}",
        f"- load average at start: {load:.2f}",
    ]


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--output", default=str(REPO / "BENCHMARKS.md"))
    parser.add_argument("only", nargs="*", help="bench script names to run (default: all)")
    args = parser.parse_args()
    scripts = sorted(HERE.glob("bench_*.py"))
    if args.only:
        scripts = [s for s in scripts if any(o in s.stem for o in args.only)]
    sections = []
    failed = []
    for script in scripts:
        print(f"running {script.name} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-W", "ignore", str(script)],
            capture_output=True,
            text=True,
            cwd=REPO,
            env={
                **os.environ,
                "PYTHONPATH": os.pathsep.join(
                    [str(REPO), str(REPO / "backend"), str(REPO / "workers")]
                ),
            },
        )
        took = time.perf_counter() - t0
        if proc.returncode != 0:
            failed.append(script.name)
            sections.append(f"### {script.name}: FAILED\n\n```\n{proc.stderr[-3000:]}\n```\n")
        else:
            sections.append(proc.stdout.rstrip() + f"\n\n_{script.name} ran in {took:.0f} s._\n")
    text = "\n".join(
        [
            "# Benchmarks",
            "",
            "Written by `make bench` (tests/bench/run_all.py); every peer was measured in the same",
            "run on the same machine. Targets are the issues' acceptance numbers.",
            "",
            *machine(),
            "",
            *sections,
        ]
    )
    Path(args.output).write_text(text)
    print(f"wrote {args.output}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
