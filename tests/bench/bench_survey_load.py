"""Benchmark: survey endpoints and a mixed scenario under 200 concurrent users, via gunicorn.

A real server (gunicorn, gthread workers) on a throwaway PostgreSQL database with Redis as the
broker and cache; 200 client threads, each one expert with a keep-alive connection, loop
``GET /api/surveys/{id}/next/`` -> think -> ``POST /api/surveys/{id}/responses/``. The think
time stands for watching the looping pair: 3-8 s in the "expert pace" run (hundreds of answers
an hour), 0.5-2.5 s in the "stress" run, which is faster than any person answers.
``GET /healthz`` under the same load is the floor the survey endpoints compare with.
Skips (prints a note) when PostgreSQL or Redis is not reachable.
"""

from __future__ import annotations

import http.client
import json
import os
import random
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PG = os.environ.get("TEST_POSTGRES_URL", "postgres://postgres@127.0.0.1:5432/test")
REDIS = os.environ.get("TEST_REDIS_URL", "redis://127.0.0.1:6379/14")
EXPERTS = int(os.environ.get("EMS_BENCH_EXPERTS", "200"))
SECONDS = float(os.environ.get("EMS_BENCH_SECONDS", "40"))
RAMP = float(os.environ.get("EMS_BENCH_RAMP", "10"))
MIXED_SECONDS = float(os.environ.get("EMS_BENCH_MIXED_SECONDS", "130"))
DB_NAME = "ems_bench_survey"


def reachable(host: str, port: int) -> bool:
    try:
        socket.create_connection((host, port), timeout=2).close()
        return True
    except OSError:
        return False


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def setup(env: dict[str, str]) -> tuple[int, list[str], int]:
    """Migrate, make a ready campaign and the experts' tokens, in a child Django process."""
    code = f"""
import django, json
django.setup()
from django.core.management import call_command
call_command("migrate", verbosity=0)
from django.contrib.auth.models import Group, User
from rest_framework.authtoken.models import Token
from motionlab import synthetic
from motions import services
from motions.models import Take
from surveys import services as survey_services
from learning.models import Job
researcher = User.objects.create_user("bench-researcher", password="x-Bench-pw-1")
takes = [services.create_take_from_motion(
    motion=synthetic.phrase("punch", seconds=2.0, intensity=i, seed=s),
    meta=services.TakeMeta(name=f"synthetic punch {{i}}"), source=Take.Source.SYNTHETIC)
    for i, s in ((0.5, 1), (1.5, 2))]
campaign = survey_services.create_campaign(data={{
    "name": "bench", "low_take": takes[0], "high_take": takes[1],
    "alphas": [-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2], "controls": "both",
    "questions_per_segment": 3, "factor": "weight", "pole": "strong"}}, user=researcher)
from jobs.tasks import run_job
run_job(campaign.job_id)
assert Job.objects.get(pk=campaign.job_id).state == "succeeded"
group = Group.objects.get_or_create(name="laban_expert")[0]
tokens = []
for n in range({EXPERTS}):
    u = User.objects.create_user(f"bench-expert-{{n}}", password="x-Bench-pw-1")
    u.groups.add(group)
    tokens.append(Token.objects.create(user=u).key)
print(json.dumps({{"campaign": campaign.pk, "tokens": tokens, "take": takes[1].pk}}))
"""
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        cwd=REPO / "backend",
        capture_output=True,
        text=True,
        check=True,
    )
    data = json.loads(out.stdout.strip().splitlines()[-1])
    return data["campaign"], data["tokens"], data["take"]


def main() -> None:
    print("### Survey endpoints under load (200 concurrent experts)\n")
    if not (reachable("127.0.0.1", 5432) and reachable("127.0.0.1", 6379)):
        print("_skipped: PostgreSQL or Redis not reachable on this machine._\n")
        return
    base = PG.rsplit("/", 1)[0]
    subprocess.run(
        ["psql", f"{base}/postgres", "-q", "-c", f"DROP DATABASE IF EXISTS {DB_NAME}"],
        check=True,
        capture_output=True,
    )
    subprocess.run(
        ["psql", f"{base}/postgres", "-q", "-c", f"CREATE DATABASE {DB_NAME}"],
        check=True,
        capture_output=True,
    )
    media = Path(os.environ.get("TMPDIR", "/tmp")) / "ems-bench-media"
    env = {
        **os.environ,
        "DJANGO_SETTINGS_MODULE": "config.settings.dev",
        "DJANGO_DEBUG": "false",
        "DATABASE_URL": f"{base}/{DB_NAME}",
        "REDIS_URL": REDIS,
        "CELERY_BROKER_URL": REDIS,
        "MEDIA_ROOT": str(media),
        "DJANGO_CONN_MAX_AGE": "60",
        "PYTHONPATH": os.pathsep.join([str(REPO / "backend"), str(REPO / "workers")]),
    }
    campaign, tokens, take = setup(env)
    port = free_port()
    workers = os.environ.get("EMS_BENCH_WEB_WORKERS", "3")
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gunicorn",
            "config.wsgi:application",
            "--bind",
            f"127.0.0.1:{port}",
            "--workers",
            workers,
            "--threads",
            "16",
            "--worker-class",
            "gthread",
            "--keep-alive",
            "30",
            "--log-level",
            "warning",
        ],
        cwd=REPO / "backend",
        env={**env, "DJANGO_SETTINGS_MODULE": "config.settings.dev"},
    )
    try:
        deadline = time.monotonic() + 30
        while not reachable("127.0.0.1", port):
            if time.monotonic() > deadline:
                raise RuntimeError("gunicorn did not start")
            time.sleep(0.2)
        runs = [
            (name, run_load(port, campaign, tokens, think))
            for name, think in (("expert pace", (3.0, 8.0)), ("stress", (0.5, 2.5)))
        ]
        mixed = run_mixed(port, campaign, tokens, take)
    finally:
        server.terminate()
        server.wait(timeout=30)
        subprocess.run(
            [
                "psql",
                f"{base}/postgres",
                "-q",
                "-c",
                f"DROP DATABASE IF EXISTS {DB_NAME} WITH (FORCE)",
            ],
            capture_output=True,
        )
    print(
        f"gunicorn gthread, {workers} workers x 16 threads; {len(tokens)} experts, "
        f"{SECONDS:.0f} s per run of which the first {RAMP:.0f} s (arrivals) are not measured; "
        f"PostgreSQL database `{DB_NAME}`, Redis; the 200 client "
        "threads run on the same 2 cores as the server.\n"
    )
    print("| run | endpoint | requests | errors | p50 ms | p95 ms | p99 ms | target |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for run, results in runs:
        for name, target in (
            ("GET next", 50.0),
            ("POST responses", 50.0),
            ("GET /healthz", None),
        ):
            lat = results[name]["ms"]
            p95 = percentile(lat, 0.95)
            if target is None:
                verdict = "floor (same load)"
            else:
                verdict = "p95 < 50 ms: met" if p95 < target else "p95 < 50 ms: NOT met"
            print(
                f"| {run} | {name} | {len(lat)} | {results[name]['errors']} |"
                f" {percentile(lat, 0.5):.1f} | {p95:.1f} | {percentile(lat, 0.99):.1f} |"
                f" {verdict} |"
            )
    print()
    print(
        f"#### Mixed load: {len(tokens)} users, {MIXED_SECONDS:.0f} s (first {RAMP:.0f} s not "
        "measured), think time 1-3 s between actions\n"
    )
    print(
        "Each user lists takes, fetches a take's frames, writes an annotation, or answers a "
        "survey question, chosen at random per action.\n"
    )
    total = sum(len(v["ms"]) for v in mixed.values())
    errors = sum(v["errors"] for v in mixed.values())
    window = MIXED_SECONDS - RAMP
    print("| action | requests | errors | p50 ms | p95 ms | p99 ms |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    everything: list[float] = []
    for name, v in mixed.items():
        everything += v["ms"]
        print(
            f"| {name} | {len(v['ms'])} | {v['errors']} | {percentile(v['ms'], 0.5):.1f} |"
            f" {percentile(v['ms'], 0.95):.1f} | {percentile(v['ms'], 0.99):.1f} |"
        )
    p95 = percentile(everything, 0.95)
    print(
        f"| all | {total} | {errors} | {percentile(everything, 0.5):.1f} | {p95:.1f} |"
        f" {percentile(everything, 0.99):.1f} |\n"
    )
    verdict = "met" if p95 < 100 and errors == 0 else "NOT met"
    print(
        f"Throughput {total / window:.0f} requests/s; error rate {errors / max(total, 1):.2%}; "
        f"target p95 < 100 ms and zero errors: {verdict}.\n"
    )


def run_load(
    port: int, campaign: int, tokens: list[str], think: tuple[float, float]
) -> dict[str, dict]:
    results = {k: {"ms": [], "errors": 0} for k in ("GET next", "POST responses", "GET /healthz")}
    lock = threading.Lock()
    start = time.monotonic()
    measure_from = start + RAMP  # experts arrive over RAMP seconds; steady state is measured
    stop_at = start + SECONDS
    barrier = threading.Barrier(len(tokens))

    def record(name: str, ms: float, ok: bool) -> None:
        if time.monotonic() < measure_from:
            return
        with lock:
            results[name]["ms"].append(ms)
            results[name]["errors"] += 0 if ok else 1

    def expert(n: int, token: str) -> None:
        rng = random.Random(n)
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        headers = {"Authorization": f"Token {token}", "Content-Type": "application/json"}
        barrier.wait()
        time.sleep(rng.uniform(0, RAMP))  # experts arrive over the ramp-up
        while time.monotonic() < stop_at:
            t0 = time.perf_counter()
            conn.request("GET", f"/api/surveys/{campaign}/next/", headers=headers)
            resp = conn.getresponse()
            body = resp.read()
            record("GET next", (time.perf_counter() - t0) * 1000, resp.status in (200, 204))
            if resp.status != 200:
                break
            question = json.loads(body)["id"]
            time.sleep(rng.uniform(*think))
            payload = json.dumps(
                {
                    "question": question,
                    "choice": rng.choice(["left", "right", "cannot_tell"]),
                    "response_ms": 1500,
                }
            )
            t0 = time.perf_counter()
            conn.request(
                "POST", f"/api/surveys/{campaign}/responses/", body=payload, headers=headers
            )
            resp = conn.getresponse()
            resp.read()
            record("POST responses", (time.perf_counter() - t0) * 1000, resp.status == 201)
            if n % 10 == 0:
                t0 = time.perf_counter()
                conn.request("GET", "/healthz")
                resp = conn.getresponse()
                resp.read()
                record("GET /healthz", (time.perf_counter() - t0) * 1000, resp.status == 200)
        conn.close()

    threads = [threading.Thread(target=expert, args=(n, t)) for n, t in enumerate(tokens)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results


def run_mixed(port: int, campaign: int, tokens: list[str], take: int) -> dict[str, dict]:
    names = ("list takes", "frames", "annotation write", "survey next", "survey response")
    results = {k: {"ms": [], "errors": 0} for k in names}
    lock = threading.Lock()
    start = time.monotonic()
    measure_from, stop_at = start + RAMP, start + MIXED_SECONDS

    def record(name: str, ms: float, ok: bool) -> None:
        if time.monotonic() < measure_from:
            return
        with lock:
            results[name]["ms"].append(ms)
            results[name]["errors"] += 0 if ok else 1

    def call(conn, name, method, path, headers, body=None, ok=(200,)):
        t0 = time.perf_counter()
        conn.request(method, path, body=body, headers=headers)
        resp = conn.getresponse()
        data = resp.read()
        record(name, (time.perf_counter() - t0) * 1000, resp.status in ok)
        return resp.status, data

    def user(n: int, token: str) -> None:
        rng = random.Random(1000 + n)
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        headers = {"Authorization": f"Token {token}", "Content-Type": "application/json"}
        time.sleep(rng.uniform(0, RAMP))
        while time.monotonic() < stop_at:
            action = rng.random()
            if action < 0.3:
                call(conn, "list takes", "GET", "/api/takes/?page_size=20", headers)
            elif action < 0.6:
                call(conn, "frames", "GET", f"/api/takes/{take}/frames/", headers)
            elif action < 0.8:
                start_frame = rng.randrange(0, 40)
                body = json.dumps(
                    {
                        "take": take,
                        "start_frame": start_frame,
                        "end_frame": start_frame + 10,
                        "weight": round(rng.uniform(-1, 1), 2),
                    }
                )
                call(
                    conn, "annotation write", "POST", "/api/annotations/", headers, body, ok=(201,)
                )
            else:
                status, data = call(
                    conn,
                    "survey next",
                    "GET",
                    f"/api/surveys/{campaign}/next/",
                    headers,
                    ok=(200, 204),
                )
                if status == 200:
                    body = json.dumps({"question": json.loads(data)["id"], "choice": "left"})
                    call(
                        conn,
                        "survey response",
                        "POST",
                        f"/api/surveys/{campaign}/responses/",
                        headers,
                        body,
                        ok=(201,),
                    )
            time.sleep(rng.uniform(1.0, 3.0))
        conn.close()

    threads = [threading.Thread(target=user, args=(n, t)) for n, t in enumerate(tokens)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results


if __name__ == "__main__":
    main()
