"""Benchmark: survey endpoints and a mixed scenario under 200 concurrent users, via gunicorn.

A real server (gunicorn, gthread workers) on a throwaway PostgreSQL database with Redis as the
broker; 200 simulated users, each one expert with their own keep-alive connection and token.

* Survey runs: each expert loops ``GET /api/surveys/{id}/next/`` -> think ->
  ``POST /api/surveys/{id}/responses/``. The think time stands for watching the looping pair
  before answering: 3-8 s in the "expert pace" run (450-1200 answers an hour, the pace of an
  expert answering hundreds in one sitting), 0.5-2.5 s in the "stress" run, faster than any
  person answers. ``GET /healthz`` under the same load is the floor they compare with.
* Mixed run: each user lists takes, fetches a take's frames, writes an annotation, or answers a
  survey question, chosen at random per action, with 1-3 s between actions.

The load generator is one asyncio process (aiohttp), so the figures measure the server rather
than 200 client threads fighting over the interpreter lock on the same cores. Next to the
latency the client measures, each table shows the server-side time of the same requests
(gunicorn's access log, ``%(D)s``: from the parsed request to the last byte written) and the
CPU time spent per request by the gunicorn workers, the PostgreSQL backends and the client.
A test-client probe counts the SQL statements each endpoint runs.

Bounded and self-stopping: every run has a fixed duration, every request a 30 s timeout, and
all traffic goes to 127.0.0.1. Skips (prints a note) when PostgreSQL or Redis is not reachable.
Standalone: ``.venv/bin/python tests/bench/bench_survey_load.py`` (``make bench`` runs it too).
Knobs (environment): EMS_BENCH_EXPERTS, EMS_BENCH_SECONDS, EMS_BENCH_RAMP,
EMS_BENCH_MIXED_SECONDS, EMS_BENCH_RUNS (any of expert,stress,mixed), EMS_BENCH_WEB_WORKERS,
EMS_BENCH_WEB_THREADS, EMS_BENCH_PIN (1: client on the last core, server on the others).
"""

from __future__ import annotations

import asyncio
import json
import os
import random
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
PG = os.environ.get("TEST_POSTGRES_URL", "postgres://postgres@127.0.0.1:5432/test")
REDIS = os.environ.get("TEST_REDIS_URL", "redis://127.0.0.1:6379/14")
EXPERTS = int(os.environ.get("EMS_BENCH_EXPERTS", "200"))
SECONDS = float(os.environ.get("EMS_BENCH_SECONDS", "40"))
RAMP = float(os.environ.get("EMS_BENCH_RAMP", "10"))
MIXED_SECONDS = float(os.environ.get("EMS_BENCH_MIXED_SECONDS", "130"))
# 16 comparisons x REPEATS + 2 attention checks: 98 questions, more than an expert answers in
# the three runs together, so that nobody runs out and the mix stays as designed.
REPEATS = int(os.environ.get("EMS_BENCH_QUESTIONS_PER_PAIR", "6"))
RUNS = os.environ.get("EMS_BENCH_RUNS", "expert,stress,mixed").split(",")
WORKERS = int(os.environ.get("EMS_BENCH_WEB_WORKERS", "3"))
THREADS = int(os.environ.get("EMS_BENCH_WEB_THREADS", "4"))
PIN = os.environ.get("EMS_BENCH_PIN", "0") == "1"
TIMEOUT = 30.0
DB_NAME = "ems_bench_survey"
SURVEY_TARGET_MS = 50.0
MIXED_TARGET_MS = 100.0
THINK = {"expert pace": (3.0, 8.0), "stress": (0.5, 2.5)}
MIXED_THINK = (1.0, 3.0)
MIXED_ACTIONS = ("list takes", "frames", "annotation write", "survey next", "survey response")
TICK = os.sysconf("SC_CLK_TCK")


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


# ----------------------------------------------------------------------------- CPU accounting


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (all its threads), 0 when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return 0.0
    return (int(fields[11]) + int(fields[12])) / TICK


def children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                found.append(int(entry.name))
    return found


def pg_backends(base: str) -> list[int]:
    """The PostgreSQL server processes serving the bench database (the server's connections)."""
    out = subprocess.run(
        [
            "psql",
            f"{base}/postgres",
            "-Atc",
            f"SELECT pid FROM pg_stat_activity WHERE datname = '{DB_NAME}'",
        ],
        capture_output=True,
        text=True,
    )
    return [int(p) for p in out.stdout.split() if p.isdigit()]


class CpuMeter:
    """CPU seconds of the gunicorn processes, the bench database's PostgreSQL backends and this
    client process between ``start()`` and ``stop()`` (backends that started meanwhile count
    from zero; with persistent connections none end during a run)."""

    def __init__(self, server_pid: int, base: str) -> None:
        self.server_pid, self.base = server_pid, base

    def _sample(self) -> dict[str, Any]:
        web = [self.server_pid, *children(self.server_pid)]
        return {
            "web": {p: cpu_seconds(p) for p in web},
            "db": {p: cpu_seconds(p) for p in pg_backends(self.base)},
            "client": time.process_time(),
        }

    def start(self) -> None:
        self.before = self._sample()

    def stop(self) -> dict[str, float]:
        after = self._sample()
        return {
            "web": sum(v - self.before["web"].get(p, 0.0) for p, v in after["web"].items()),
            "db": sum(v - self.before["db"].get(p, 0.0) for p, v in after["db"].items()),
            "client": after["client"] - self.before["client"],
        }


# ----------------------------------------------------------------------------- setup

SETUP = """
import django, json
django.setup()
from django.core.management import call_command
call_command("migrate", verbosity=0)
from django.contrib.auth.models import Group, User
from django.db import connection
from django.test import Client
from django.test.utils import CaptureQueriesContext
from rest_framework.authtoken.models import Token
from motionlab import synthetic
from motions import services
from motions.models import Take
from surveys import services as survey_services
from learning.models import Job
researcher = User.objects.create_user("bench-researcher", password="x-Bench-pw-1")
takes = [services.create_take_from_motion(
    motion=synthetic.phrase("punch", seconds=2.0, intensity=i, seed=s),
    meta=services.TakeMeta(name=f"synthetic punch {i}"), source=Take.Source.SYNTHETIC)
    for i, s in ((0.5, 1), (1.5, 2))]
campaign = survey_services.create_campaign(data={
    "name": "bench", "low_take": takes[0], "high_take": takes[1],
    "alphas": [-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2], "controls": "both",
    "questions_per_segment": REPEATS, "factor": "weight", "pole": "strong"}, user=researcher)
from jobs.tasks import run_job
run_job(campaign.job_id)
assert Job.objects.get(pk=campaign.job_id).state == "succeeded"
services.ensure_frames(take=takes[1])
group = Group.objects.get_or_create(name="laban_expert")[0]
tokens = []
for n in range(EXPERTS + 1):
    u = User.objects.create_user(f"bench-expert-{n}", password="x-Bench-pw-1")
    u.groups.add(group)
    tokens.append(Token.objects.create(user=u).key)

# SQL statements per request, through the whole middleware and DRF stack (the last expert is
# the probe; the load uses the others).
probe = Client(HTTP_AUTHORIZATION=f"Token {tokens.pop()}", HTTP_HOST="127.0.0.1")
def count(name, call, expect):
    with CaptureQueriesContext(connection) as ctx:
        r = call()
        if hasattr(r, "streaming_content"):
            b"".join(r.streaming_content)
    assert r.status_code == expect, (name, r.status_code)
    return name, len(ctx.captured_queries), r
queries = []
survey = f"/api/surveys/{campaign.pk}"
name, n, r = count("GET next (first time shown)", lambda: probe.get(f"{survey}/next/"), 200)
queries.append((name, n))
question = r.json()["id"]
queries.append(count("GET next (shown before)", lambda: probe.get(f"{survey}/next/"), 200)[:2])
queries.append(count("POST responses", lambda: probe.post(f"{survey}/responses/",
    {"question": question, "choice": "left", "response_ms": 1500},
    content_type="application/json"), 201)[:2])
queries.append(count("GET takes list", lambda: probe.get("/api/takes/?page_size=20"), 200)[:2])
queries.append(count("GET frames", lambda: probe.get(f"/api/takes/{takes[1].pk}/frames/"),
    200)[:2])
queries.append(count("POST annotation", lambda: probe.post("/api/annotations/",
    {"take": takes[1].pk, "start_frame": 0, "end_frame": 10, "weight": 0.5},
    content_type="application/json"), 201)[:2])
from django.conf import settings
db = settings.DATABASES["default"]
print(json.dumps({"campaign": campaign.pk, "tokens": tokens, "take": takes[1].pk,
                  "queries": queries, "questions": campaign.questions.count(),
                  "conn_max_age": db["CONN_MAX_AGE"],
                  "health_checks": db.get("CONN_HEALTH_CHECKS", False)}))
"""


def setup(env: dict[str, str]) -> dict[str, Any]:
    """Migrate, make a ready campaign and the experts' tokens, in a child Django process."""
    out = subprocess.run(
        [sys.executable, "-c", f"EXPERTS = {EXPERTS}\nREPEATS = {REPEATS}\n{SETUP}"],
        env=env,
        cwd=REPO / "backend",
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        raise RuntimeError(f"bench setup failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------- load client


class Recorder:
    """Client-side latency per endpoint; requests are tagged so that the server's access log
    lines of the same requests can be told apart (run, endpoint, measured or ramp-up)."""

    def __init__(self, run: str, names: tuple[str, ...], measure_from: float) -> None:
        self.run, self.measure_from = run, measure_from
        self.results: dict[str, dict[str, Any]] = {n: {"ms": [], "errors": 0} for n in names}
        self.sent = 0  # every request, ramp-up included (the CPU meter covers the whole run)
        self.ran_out = 0  # survey answers asked for after an expert had answered everything

    def tag(self, name: str) -> str:
        measured = time.monotonic() >= self.measure_from
        return f"{self.run}|{name}|{'m' if measured else 'w'}"

    def record(self, name: str, tag: str, ms: float, ok: bool) -> None:
        self.sent += 1
        if tag.endswith("|m"):
            self.results[name]["ms"].append(ms)
            self.results[name]["errors"] += 0 if ok else 1

    async def call(
        self,
        session: Any,
        name: str,
        method: str,
        path: str,
        ok: tuple[int, ...] = (200,),
        payload: dict[str, Any] | None = None,
    ) -> tuple[int, bytes]:
        tag = self.tag(name)
        t0 = time.perf_counter()
        try:
            async with session.request(
                method, path, json=payload, headers={"X-Bench-Tag": tag}
            ) as resp:
                body = await resp.read()
                status = resp.status
        except Exception as exc:  # timeouts, refused or reset connections: errors, not crashes
            self.record(name, tag, (time.perf_counter() - t0) * 1000, False)
            print(f"{name}: {exc.__class__.__name__}: {exc}", file=sys.stderr)
            return 0, b""
        self.record(name, tag, (time.perf_counter() - t0) * 1000, status in ok)
        return status, body


async def drive(
    port: int,
    tokens: list[str],
    seconds: float,
    user: Callable[[Any, random.Random, float], Awaitable[None]],
) -> None:
    """Run ``user(session, rng, stop_at)`` for every token, each on its own connection."""
    import aiohttp

    stop_at = time.monotonic() + seconds

    async def one(n: int, token: str) -> None:
        rng = random.Random(n)
        connector = aiohttp.TCPConnector(limit=1)
        async with aiohttp.ClientSession(
            base_url=f"http://127.0.0.1:{port}",
            connector=connector,
            headers={"Authorization": f"Token {token}"},
            timeout=aiohttp.ClientTimeout(total=TIMEOUT),
        ) as session:
            await asyncio.sleep(rng.uniform(0, RAMP))  # users arrive over the ramp-up
            await user(session, rng, stop_at)

    await asyncio.wait_for(
        asyncio.gather(*(one(n, t) for n, t in enumerate(tokens))), seconds + 2 * TIMEOUT
    )


def warm_up(port: int, campaign: int, tokens: list[str], take: int) -> None:
    """Every user reads a few times at once, so that each gunicorn worker has imported its code
    and each of its threads holds its database connection before anything is measured (a
    server that has been up a while); nothing is written and nothing is recorded."""
    rec = Recorder("warm-up", ("read",), float("inf"))

    async def user(session: Any, rng: random.Random, stop_at: float) -> None:
        for path in ("/api/takes/?page_size=20", f"/api/takes/{take}/frames/", "/api/me/"):
            await rec.call(session, "read", "GET", path)
            await asyncio.sleep(rng.uniform(0, 1))

    asyncio.run(drive(port, tokens, 0.0, user))


def run_survey(port: int, campaign: int, tokens: list[str], run: str) -> Recorder:
    think = THINK[run]
    rec = Recorder(run, ("GET next", "POST responses", "GET /healthz"), time.monotonic() + RAMP)
    survey = f"/api/surveys/{campaign}"

    async def expert(session: Any, rng: random.Random, stop_at: float) -> None:
        n = rng.randrange(10)
        while time.monotonic() < stop_at:
            status, body = await rec.call(session, "GET next", "GET", f"{survey}/next/", (200, 204))
            if status != 200:
                rec.ran_out += status == 204
                break
            question = json.loads(body)["id"]
            await asyncio.sleep(rng.uniform(*think))
            payload = {
                "question": question,
                "choice": rng.choice(["left", "right", "cannot_tell"]),
                "response_ms": 1500,
            }
            await rec.call(
                session, "POST responses", "POST", f"{survey}/responses/", (201,), payload
            )
            if n == 0:  # a tenth of the experts also probe the floor
                await rec.call(session, "GET /healthz", "GET", "/healthz")

    asyncio.run(drive(port, tokens, SECONDS, expert))
    return rec


def run_mixed(port: int, campaign: int, tokens: list[str], take: int) -> Recorder:
    rec = Recorder("mixed", MIXED_ACTIONS, time.monotonic() + RAMP)
    survey = f"/api/surveys/{campaign}"

    async def user(session: Any, rng: random.Random, stop_at: float) -> None:
        while time.monotonic() < stop_at:
            action = rng.random()
            if action < 0.3:
                await rec.call(session, "list takes", "GET", "/api/takes/?page_size=20")
            elif action < 0.6:
                await rec.call(session, "frames", "GET", f"/api/takes/{take}/frames/")
            elif action < 0.8:
                start = rng.randrange(0, 40)
                payload = {
                    "take": take,
                    "start_frame": start,
                    "end_frame": start + 10,
                    "weight": round(rng.uniform(-1, 1), 2),
                }
                await rec.call(
                    session, "annotation write", "POST", "/api/annotations/", (201,), payload
                )
            else:
                status, body = await rec.call(
                    session, "survey next", "GET", f"{survey}/next/", (200, 204)
                )
                rec.ran_out += status == 204
                if status == 200:
                    payload = {"question": json.loads(body)["id"], "choice": "left"}
                    await rec.call(
                        session, "survey response", "POST", f"{survey}/responses/", (201,), payload
                    )
            await asyncio.sleep(rng.uniform(*MIXED_THINK))

    asyncio.run(drive(port, tokens, MIXED_SECONDS, user))
    return rec


def server_times(log: Path) -> dict[tuple[str, str], list[float]]:
    """Server-side milliseconds of the measured requests, by (run, endpoint)."""
    times: dict[tuple[str, str], list[float]] = {}
    for line in log.read_text().splitlines():
        parts = line.split("|")
        if len(parts) == 5 and parts[2] == "m":
            times.setdefault((parts[0], parts[1]), []).append(int(parts[4]) / 1000)
    return times


# ----------------------------------------------------------------------------- main


def bench_env(base: str, tmp: Path) -> dict[str, str]:
    return {
        **os.environ,
        "DJANGO_SETTINGS_MODULE": "config.settings.dev",
        "DJANGO_DEBUG": "false",
        "DATABASE_URL": f"{base}/{DB_NAME}",
        "REDIS_URL": REDIS,
        "CELERY_BROKER_URL": REDIS,
        "MEDIA_ROOT": str(tmp / "media"),
        "OMP_NUM_THREADS": "1",
        "PYTHONPATH": os.pathsep.join([str(REPO / "backend"), str(REPO / "workers")]),
    }


def psql(base: str, sql: str, check: bool = True) -> None:
    subprocess.run(["psql", f"{base}/postgres", "-q", "-c", sql], check=check, capture_output=True)


def start_server(
    env: dict[str, str], log: Path, workers: int, threads: int, server_cores: list[int] | None
) -> tuple[subprocess.Popen, int]:
    """gunicorn (gthread) on a free loopback port; returns once it accepts connections."""
    port = free_port()
    cmd = [
        sys.executable,
        "-m",
        "gunicorn",
        "config.wsgi:application",
        "--bind",
        f"127.0.0.1:{port}",
        "--workers",
        str(workers),
        "--threads",
        str(threads),
        "--worker-class",
        "gthread",
        "--keep-alive",
        "75",
        "--log-level",
        "warning",
        "--access-logfile",
        str(log),
        "--access-logformat",
        "%({x-bench-tag}i)s|%(s)s|%(D)s",
    ]
    if server_cores:
        cmd = ["taskset", "-c", ",".join(map(str, server_cores)), *cmd]
    server = subprocess.Popen(cmd, cwd=REPO / "backend", env=env)
    deadline = time.monotonic() + 30
    while not reachable("127.0.0.1", port):
        if time.monotonic() > deadline or server.poll() is not None:
            server.kill()
            raise RuntimeError("gunicorn did not start")
        time.sleep(0.2)
    return server, port


def measure(
    env: dict[str, str],
    base: str,
    data: dict[str, Any],
    log: Path,
    workers: int,
    threads: int,
    server_cores: list[int] | None,
) -> list[tuple[str, Recorder, dict[str, float]]]:
    """Start a server, warm it up, run the selected runs, stop it."""
    campaign, tokens, take = data["campaign"], data["tokens"], data["take"]
    server, port = start_server(env, log, workers, threads, server_cores)
    runs: list[tuple[str, Recorder, dict[str, float]]] = []
    try:
        warm_up(port, campaign, tokens, take)
        meter = CpuMeter(server.pid, base)
        for run in ("expert pace", "stress", "mixed"):
            if run.split()[0] not in RUNS:
                continue
            meter.start()
            if run == "mixed":
                rec = run_mixed(port, campaign, tokens, take)
            else:
                rec = run_survey(port, campaign, tokens, run)
            runs.append((run, rec, meter.stop()))
    finally:
        server.terminate()
        server.wait(timeout=30)
    return runs


def main() -> None:
    print("### Survey endpoints under load (200 concurrent experts)\n")
    if not (reachable("127.0.0.1", 5432) and reachable("127.0.0.1", 6379)):
        print("_skipped: PostgreSQL or Redis not reachable on this machine._\n")
        return
    try:
        import aiohttp  # noqa: F401
    except ImportError:
        print("_skipped: aiohttp is not installed (`pip install -e '.[bench]'`)._\n")
        return
    base = PG.rsplit("/", 1)[0]
    psql(base, f"DROP DATABASE IF EXISTS {DB_NAME} WITH (FORCE)")
    psql(base, f"CREATE DATABASE {DB_NAME}")
    tmp = Path(tempfile.mkdtemp(prefix="ems-bench-load-"))
    env = bench_env(base, tmp)
    cores = sorted(os.sched_getaffinity(0))
    pinned = PIN and len(cores) >= 2
    try:
        data = setup(env)
        if pinned:
            os.sched_setaffinity(0, {cores[-1]})
        runs = measure(
            env, base, data, tmp / "access.log", WORKERS, THREADS, cores[:-1] if pinned else None
        )
    finally:
        psql(base, f"DROP DATABASE IF EXISTS {DB_NAME} WITH (FORCE)", check=False)
    served = server_times(tmp / "access.log")
    report(runs, served, data, len(data["tokens"]), pinned, cores)
    shutil.rmtree(tmp, ignore_errors=True)


def cpu_line(rec: Recorder, cpu: dict[str, float]) -> str:
    per = {k: v / max(rec.sent, 1) * 1000 for k, v in cpu.items()}
    return (
        f"CPU per request: gunicorn {per['web']:.2f} ms, PostgreSQL {per['db']:.2f} ms, "
        f"load client {per['client']:.2f} ms"
    )


def report(
    runs: list[tuple[str, Recorder, dict[str, float]]],
    served: dict[tuple[str, str], list[float]],
    data: dict[str, Any],
    users: int,
    pinned: bool,
    cores: list[int],
) -> None:
    queries = data["queries"]
    health = "on" if data["health_checks"] else "off"
    placement = (
        f"the load client pinned to core {cores[-1]} and gunicorn to core(s) "
        f"{','.join(map(str, cores[:-1]))} (taskset), PostgreSQL and Redis unpinned"
        if pinned
        else f"client, gunicorn, PostgreSQL and Redis share the machine's {len(cores)} cores"
    )
    print(
        f"gunicorn gthread, {WORKERS} workers x {THREADS} threads, keep-alive; persistent "
        f"database connections (CONN_MAX_AGE {data['conn_max_age']}, health checks {health}); "
        f"PostgreSQL database `{DB_NAME}`, Redis; a campaign of {data['questions']} questions. "
        f"{users} experts, each with a token and a keep-alive connection of its own, driven by "
        f"one asyncio process (aiohttp); {placement}. Each expert loops next -> think -> "
        f"answer; the think time is {THINK['expert pace'][0]:.0f}-{THINK['expert pace'][1]:.0f} s "
        "in the expert-pace run (watching the looping pair, 450-1200 answers an hour) and "
        f"{THINK['stress'][0]}-{THINK['stress'][1]} s in the stress run (faster than any person). "
        f"Each survey run lasts {SECONDS:.0f} s, of which the first {RAMP:.0f} s (arrivals) are "
        'not measured. "ms" is the latency the client measured; "server" is the same requests\' '
        "time inside gunicorn (access log `%(D)s`, from the parsed request to the last byte "
        "written). Before measuring, every user reads a few times so that each worker thread "
        "holds its database connection.\n"
    )
    survey_runs = [r for r in runs if r[0] != "mixed"]
    if survey_runs:
        print(
            "| run | endpoint | requests | errors | p50 ms | p95 ms | p99 ms "
            "| server p50 | server p95 | target |"
        )
        print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
        for run, rec, _cpu in survey_runs:
            for name, res in rec.results.items():
                lat = res["ms"]
                srv = served.get((run, name), [])
                p95 = percentile(lat, 0.95)
                if name == "GET /healthz":
                    verdict = "floor (same load)"
                else:
                    met = "met" if p95 < SURVEY_TARGET_MS and res["errors"] == 0 else "NOT met"
                    verdict = f"p95 < {SURVEY_TARGET_MS:.0f} ms: {met}"
                print(
                    f"| {run} | {name} | {len(lat)} | {res['errors']} |"
                    f" {percentile(lat, 0.5):.1f} | {p95:.1f} | {percentile(lat, 0.99):.1f} |"
                    f" {percentile(srv, 0.5):.1f} | {percentile(srv, 0.95):.1f} | {verdict} |"
                )
        print()
        for run, rec, cpu in survey_runs:
            total = sum(len(v["ms"]) for v in rec.results.values())
            ran_out = f"; {rec.ran_out} experts ran out of questions" if rec.ran_out else ""
            print(
                f"- {run}: {total / (SECONDS - RAMP):.0f} requests/s; {cpu_line(rec, cpu)}"
                f"{ran_out}."
            )
        print()
    for run, rec, cpu in runs:
        if run != "mixed":
            continue
        window = MIXED_SECONDS - RAMP
        print(
            f"#### Mixed load: {users} users, {MIXED_SECONDS:.0f} s (first {RAMP:.0f} s not "
            f"measured), think time {MIXED_THINK[0]:.0f}-{MIXED_THINK[1]:.0f} s between actions\n"
        )
        print(
            "Each user lists takes, fetches a take's frames, writes an annotation, or answers a "
            "survey question, chosen at random per action.\n"
        )
        print("| action | requests | errors | p50 ms | p95 ms | p99 ms | server p50 | server p95 |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        everything: list[float] = []
        all_served: list[float] = []
        for name, v in rec.results.items():
            everything += v["ms"]
            srv = served.get((run, name), [])
            all_served += srv
            print(
                f"| {name} | {len(v['ms'])} | {v['errors']} | {percentile(v['ms'], 0.5):.1f} |"
                f" {percentile(v['ms'], 0.95):.1f} | {percentile(v['ms'], 0.99):.1f} |"
                f" {percentile(srv, 0.5):.1f} | {percentile(srv, 0.95):.1f} |"
            )
        total = len(everything)
        errors = sum(v["errors"] for v in rec.results.values())
        p95 = percentile(everything, 0.95)
        print(
            f"| all | {total} | {errors} | {percentile(everything, 0.5):.1f} | {p95:.1f} |"
            f" {percentile(everything, 0.99):.1f} | {percentile(all_served, 0.5):.1f} |"
            f" {percentile(all_served, 0.95):.1f} |\n"
        )
        verdict = "met" if p95 < MIXED_TARGET_MS and errors == 0 else "NOT met"
        print(
            f"Throughput {total / window:.0f} requests/s; error rate "
            f"{errors / max(total, 1):.2%}; target p95 < {MIXED_TARGET_MS:.0f} ms and zero "
            f"errors: {verdict}. {cpu_line(rec, cpu)}."
            + (f" {rec.ran_out} survey turns found nothing left to answer." if rec.ran_out else "")
            + "\n"
        )
    print("SQL statements per request (test-client probe on the same database, whole stack):\n")
    print("| request | statements |")
    print("| --- | ---: |")
    for name, n in queries:
        print(f"| {name} | {n} |")
    print()


if __name__ == "__main__":
    main()
