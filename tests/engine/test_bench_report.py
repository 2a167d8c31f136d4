"""`make bench`'s report: a partial run (`run_all.py NAME`) replaces only its own sections."""

from __future__ import annotations

from tests.bench.run_all import previous_sections

REPORT = """# Benchmarks

Written by `make bench`.

- date: 2026-12-22 10:57 UTC
- load average at start: 3.13

### Engine

| a | b |

_bench_engine.py ran in 3 s._

### IO, part one

text

### IO, part two

_bench_io.py ran in 57 s on 2026-12-22 12:00 UTC._
"""


def test_the_sections_of_an_earlier_report_are_read_back_by_script():
    sections, header = previous_sections(REPORT)
    assert list(sections) == ["bench_engine.py", "bench_io.py"]
    assert (
        sections["bench_engine.py"] == "### Engine\n\n| a | b |\n\n_bench_engine.py ran in 3 s._\n"
    )
    assert sections["bench_io.py"].startswith("### IO, part one\n")
    assert "### IO, part two" in sections["bench_io.py"]
    assert header == ["- date: 2026-12-22 10:57 UTC", "- load average at start: 3.13"]


def test_a_report_without_sections_has_only_its_header():
    sections, header = previous_sections("# Benchmarks\n\n- date: x\n")
    assert sections == {} and header == ["- date: x"]
