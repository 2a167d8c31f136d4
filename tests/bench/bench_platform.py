"""Benchmark: the platform path of a take, import (parse + store + viewer frames) and frames.

Run as a script; prints a Markdown section. Uses the test settings with a throwaway SQLite
database and media folder, so it touches nothing of the demo.

* import: ``motions.services.import_motion_bytes`` on a real 481-frame Bandai take (when the
  data folder exists) and on a synthetic 100,000-frame, 22-joint take (made by bench_io's
  generator, labelled synthetic), i.e. what ``POST /api/takes/`` does after receiving the file;
* frames: server time of ``GET /api/takes/{id}/frames/`` for the 100,000-frame take through
  Django's test client, body fully read (the cached stream is a plain file response).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
for sub in ("backend", "workers", ""):
    sys.path.insert(0, str(REPO / sub))

_tmp = Path(tempfile.mkdtemp(prefix="ems-bench-"))
os.environ["DJANGO_SETTINGS_MODULE"] = "config.settings.test"
os.environ["DATABASE_URL"] = f"sqlite:///{_tmp / 'bench.sqlite3'}"
os.environ["MEDIA_ROOT"] = str(_tmp / "media")

import django  # noqa: E402

django.setup()

from django.contrib.auth.models import Group, User  # noqa: E402
from django.core.management import call_command  # noqa: E402
from rest_framework.test import APIClient  # noqa: E402
from timing import best_of  # noqa: E402  # sibling module: tests/bench/timing.py

from motions import services  # noqa: E402
from tests.bench.bench_io import find_bandai_take, synthetic_bvh  # noqa: E402


def main() -> None:
    from django.test.utils import setup_test_environment

    setup_test_environment()  # the test client's host, as in the test suite
    call_command("migrate", verbosity=0)
    rows = []
    real = find_bandai_take(481)
    if real is not None:
        data = real.read_bytes()
        t = best_of(
            lambda: services.import_motion_bytes(
                data=data, filename=real.name, meta=services.TakeMeta(), allow_duplicate=True
            ),
            5,
        )
        rows.append(
            (
                f"import real Bandai take ({real.name}, 481 frames)",
                f"{t * 1000:.1f} ms",
                f"{481 / t:,.0f} frames/s",
            )
        )
    big = _tmp / "synthetic_100k.bvh"
    synthetic_bvh(big, 100_000)
    data = big.read_bytes()
    holder = {}

    def import_big() -> None:
        holder["take"] = services.import_motion_bytes(
            data=data,
            filename=big.name,
            meta=services.TakeMeta(name="synthetic 100k"),
            allow_duplicate=True,  # best of two imports of one file
        )

    t = best_of(import_big, 2)
    rows.append(
        (
            "import synthetic take (100,000 frames x 22 joints)",
            f"{t * 1000:.0f} ms",
            f"{100_000 / t:,.0f} frames/s",
        )
    )
    take = holder["take"]
    user = User.objects.create_user("bench", password="x-Bench-pw-1")
    user.groups.add(Group.objects.get_or_create(name="viewer")[0])
    client = APIClient()
    client.force_authenticate(user)
    url = f"/api/takes/{take.pk}/frames/"
    nbytes = 0

    def fetch() -> None:
        nonlocal nbytes
        response = client.get(url, HTTP_ACCEPT="application/octet-stream")
        assert response.status_code == 200
        nbytes = sum(len(c) for c in response.streaming_content)

    fetch()  # the first request computes nothing more (frames were cached at import)
    t = best_of(fetch, 5)
    verdict = "met" if t < 0.2 else "NOT met"
    rows.append(
        (
            f"GET frames, 100,000 x {take.joint_count} joints ({nbytes / 1e6:.1f} MB)",
            f"{t * 1000:.0f} ms",
            f"target < 200 ms: {verdict}",
        )
    )
    print("### Platform: import and frames endpoint\n")
    print("| what | time (best) | throughput / verdict |")
    print("| --- | ---: | --- |")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} |")
    print()


if __name__ == "__main__":
    main()
