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
import re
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


_RAN = re.compile(r"^_(bench_\w+\.py) ran in [^\n]*_$", re.MULTILINE)


def previous_sections(text: str) -> tuple[dict[str, str], list[str]]:
    """The sections of an earlier BENCHMARKS.md by script (each ends with its "ran in" line)
    and its header's bullet lines."""
    first = text.find("\n### ")
    head = text if first < 0 else text[:first]
    header = [line for line in head.splitlines() if line.startswith("- ")]
    out: dict[str, str] = {}
    start = 0 if first < 0 else first + 1
    for m in _RAN.finditer(text):
        out[m.group(1)] = text[start : m.end()].strip("\n") + "\n"
        start = m.end() + 1
    return out, header


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--output", default=str(REPO / "BENCHMARKS.md"))
    parser.add_argument("only", nargs="*", help="bench script names to run (default: all)")
    args = parser.parse_args()
    scripts = sorted(HERE.glob("bench_*.py"))
    if args.only:
        scripts = [s for s in scripts if any(o in s.stem for o in args.only)]
    sections: list[tuple[str, str]] = []
    failed = []
    now = f"{dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC"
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
        stamp = f"_{script.name} ran in {took:.0f} s" + (f" on {now}._" if args.only else "._")
        if proc.returncode != 0:
            failed.append(script.name)
            body = f"### {script.name}: FAILED\n\n```\n{proc.stderr[-3000:]}\n```"
        else:
            body = proc.stdout.rstrip()
        sections.append((script.name, f"{body}\n\n{stamp}\n"))
    header = machine()
    output = Path(args.output)
    if args.only and output.exists():
        # A partial run replaces its own sections and keeps the others as they were measured
        # (each says when); the header keeps the full run's machine and adds this one's.
        kept, old_header = previous_sections(output.read_text())
        fresh = dict(sections)
        merged = {**kept, **fresh}
        order = [s.name for s in sorted(HERE.glob("bench_*.py"))]
        sections = [(n, merged[n]) for n in order if n in merged]
        names = ", ".join(fresh)
        header = [*old_header, f"- partial run ({names}) at {now}; load average at start: "
                  f"{header[-1].rsplit(' ', 1)[-1]}"]  # fmt: skip
    text = "\n".join(
        [
            "# Benchmarks",
            "",
            "Written by `make bench` (tests/bench/run_all.py); every peer was measured in the same",
            "run on the same machine. Targets are the issues' acceptance numbers.",
            "",
            *header,
            "",
            *(body for _, body in sections),
        ]
    )
    Path(args.output).write_text(text)
    print(f"wrote {args.output}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
