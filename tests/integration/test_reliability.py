"""Failure is visible and recoverable: killed workers, a stopped broker, a restarted database.

Each test uses real processes: the session's Celery worker, a private redis-server it can stop
and start, and the machine's PostgreSQL cluster, restarted with pg_ctlcluster.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import threading
import time

import pytest
from django.contrib.auth.models import Group, User
from django.db import connection
from rest_framework.test import APIClient

from learning.models import Job, TrainedModel
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from tests.conftest import skip_or_fail

from .conftest import (
    start_worker,
    wait_for_job,
    wait_for_ping,
    worker_database_url,
)

pytestmark = [pytest.mark.integration, pytest.mark.django_db(transaction=True)]


def researcher_client(name: str = "rel-researcher") -> APIClient:
    user = User.objects.create_user(name, password="x-Test-pw-9")
    user.groups.add(Group.objects.get_or_create(name="researcher")[0])
    client = APIClient()
    client.force_authenticate(user)
    return client


def synthetic_take(level: str, seconds: float, seed: int) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase(
            "walk", intensity=0.5 if level == "low" else 1.5, seconds=seconds, fps=60, seed=seed
        ),
        meta=motion_services.TakeMeta(name=f"synthetic walk {level}", intensity=level),
        source=Take.Source.SYNTHETIC,
    )


def worker_children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(p) for p in out.stdout.split()]


def test_a_worker_killed_mid_job_is_retried_and_leaves_no_half_written_takes(worker):
    client = researcher_client()
    low, high = synthetic_take("low", 60, 1), synthetic_take("high", 60, 2)
    alphas = [-1.0, 0.0, 0.5, 1.0, 2.0]
    response = client.post(
        "/api/jobs/",
        {
            "type": "interpolate",
            "params": {"low_take": low.pk, "high_take": high.pk, "alphas": alphas},
        },
    )
    assert response.status_code == 202
    job_id = response.json()["job"]
    deadline = time.monotonic() + 60
    while Job.objects.get(pk=job_id).state != "running":
        assert time.monotonic() < deadline, "the job never started"
        time.sleep(0.05)
    children = worker_children(worker.pid)
    assert children, "the prefork worker has no pool process"
    for pid in children:
        os.kill(pid, signal.SIGKILL)  # the pool process running the job dies (OOM-killer style)
    job = wait_for_job(client, job_id, timeout=180)
    generated = Take.objects.filter(source_job_id=job_id)
    if job["state"] == "succeeded":
        assert job["attempts"] >= 2  # redelivered after the loss, then ran to the end
        assert generated.count() == len(alphas)  # no leftovers from the killed attempt
    else:
        assert job["state"] == "failed" and job["error"]
        assert not generated.exists()
        retried = client.post(f"/api/jobs/{job_id}/retry/").json()["job"]
        assert wait_for_job(client, retried, timeout=180)["state"] == "succeeded"


def test_a_stopped_broker_gives_503_keeps_reads_working_and_recovers(private_redis):
    client = researcher_client()
    take = synthetic_take("low", 2, 3)
    submit = {"type": "positions", "params": {"take": take.pk}}
    assert client.post("/api/jobs/", submit).status_code == 202
    private_redis.stop()
    before = Job.objects.count()
    down = client.post("/api/jobs/", submit)
    assert down.status_code == 503
    assert down.json()["error"]["code"] == "service_unavailable"
    assert Job.objects.count() == before  # nothing written
    assert client.get("/api/takes/").status_code == 200  # reads keep working
    assert client.get(f"/api/takes/{take.pk}/frames/").status_code == 200
    private_redis.start()  # same port: the web process is not restarted
    assert client.post("/api/jobs/", submit).status_code == 202


def wave_take(level: str, seconds: float, seed: int) -> Take:
    motion = synthetic.phrase(
        "wave", intensity=0.5 if level == "low" else 1.5, seconds=seconds, fps=120, seed=seed
    )
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(name=f"synthetic wave {level} {seed}", intensity=level),
        source=Take.Source.SYNTHETIC,
    )


def test_a_worker_machine_lost_mid_training_is_redelivered_after_the_visibility_timeout(
    private_redis, tmp_path
):
    """SIGKILL of the worker's main process and its pool (the machine is gone): the broker
    still holds the unacknowledged message; after the visibility timeout a new worker gets
    it again, the job runs to the end once and leaves exactly one model."""
    if connection.vendor != "postgresql":
        skip_or_fail("needs PostgreSQL")
    visibility = 3
    log_path = tmp_path / "worker.log"
    env = {"EMS_VISIBILITY_TIMEOUT": str(visibility)}
    first, log = start_worker(
        worker_database_url(), private_redis.url, log_path, "lost@%h", env, new_session=True
    )
    second = None
    try:
        wait_for_ping(first, log_path)
        client = researcher_client("rel-lost")
        high = [wave_take("high", 40, s) for s in range(3)]
        low = [wave_take("low", 40, s) for s in range(3, 6)]
        response = client.post(
            "/api/jobs/",
            {
                "type": "intensity_train",
                "params": {"high_takes": [t.pk for t in high], "low_takes": [t.pk for t in low]},
            },
        )
        assert response.status_code == 202, response.json()
        job_id = response.json()["job"]
        deadline = time.monotonic() + 120
        while Job.objects.get(pk=job_id).progress < 0.1:  # inside the handler, computing
            assert time.monotonic() < deadline, "the job never started"
            time.sleep(0.05)
        os.killpg(first.pid, signal.SIGKILL)  # main process and pool process, no goodbye
        first.wait(timeout=10)
        killed = Job.objects.get(pk=job_id)
        assert killed.state == "running", "the job finished before the kill; make it longer"
        assert not TrainedModel.objects.filter(job_id=job_id).exists()

        time.sleep(visibility + 1)  # the message is unacknowledged for longer than the timeout
        second, _ = start_worker(
            worker_database_url(), private_redis.url, log_path, "rescue@%h", env, True
        )
        job = wait_for_job(client, job_id, timeout=240)
        if job["state"] == "succeeded":
            assert job["attempts"] == 2, job  # redelivered once, ran to the end once
            models = TrainedModel.objects.filter(job_id=job_id)
            assert [m.pk for m in models] == [job["result"]["model"]]  # no leftover model
            assert client.get(f"/api/models/{job['result']['model']}/").status_code == 200
        else:
            assert job["state"] == "failed" and job["error"], job
            assert not TrainedModel.objects.filter(job_id=job_id).exists()
            retried = client.post(f"/api/jobs/{job_id}/retry/").json()["job"]
            assert wait_for_job(client, retried, timeout=240)["state"] == "succeeded"
    finally:
        for proc in (first, second):
            if proc is not None and proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
        log.close()


def _pg_cluster() -> tuple[str, str] | None:
    if not shutil.which("pg_ctlcluster"):
        return None
    versions = sorted(os.listdir("/etc/postgresql")) if os.path.isdir("/etc/postgresql") else []
    return (versions[-1], "main") if versions else None


def test_requests_fail_cleanly_while_postgresql_restarts_and_recover_after():
    if connection.vendor != "postgresql":
        skip_or_fail("needs PostgreSQL")
    cluster = _pg_cluster()
    if cluster is None:
        skip_or_fail("pg_ctlcluster is not available to restart PostgreSQL")
    client = researcher_client("rel-pg")
    synthetic_take("low", 1, 4)
    statuses: list[int] = []
    stop = threading.Event()

    def load() -> None:
        c = APIClient()
        c.force_authenticate(User.objects.get(username="rel-pg"))
        while not stop.is_set():
            try:
                statuses.append(c.get("/api/takes/").status_code)
            except Exception as exc:  # a request must never crash the client side either
                statuses.append(-1)
                print("request raised", exc)
            time.sleep(0.01)
        connection.close()

    thread = threading.Thread(target=load)
    thread.start()
    time.sleep(0.5)
    restarted = subprocess.run(
        ["pg_ctlcluster", "--skip-systemctl-redirect", *cluster, "restart", "-m", "fast"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    time.sleep(1.0)
    stop.set()
    thread.join(timeout=30)
    assert restarted.returncode == 0, restarted.stderr
    connection.close()  # this thread's connection died with the server
    assert set(statuses) <= {200, 503}, sorted(set(statuses))
    assert client.get("/api/takes/").status_code == 200
