"""A real Redis broker, a real Celery worker process and PostgreSQL.

The worker is started as a subprocess pointed at the test database that pytest-django created,
the test's media folder and the Redis broker; tests use ``transactional_db`` so what they write
is committed and visible to it.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import IO

import pytest
from django.conf import settings
from django.db import connection

from tests.conftest import REPO_ROOT, skip_or_fail


def _require_services() -> None:
    if connection.vendor != "postgresql":
        skip_or_fail(
            "integration tests need PostgreSQL: run them with DATABASE_URL set (make test does)"
        )
    if not settings.CELERY_BROKER_URL.startswith("redis://"):
        skip_or_fail(
            "integration tests need a Redis broker: set CELERY_BROKER_URL (make test does)"
        )
    import redis

    try:
        redis.Redis.from_url(settings.CELERY_BROKER_URL, socket_timeout=2).ping()
    except redis.RedisError as exc:
        skip_or_fail(f"Redis at {settings.CELERY_BROKER_URL} is not reachable: {exc}")


def start_worker(
    database_url: str,
    broker_url: str,
    log_path: Path,
    hostname: str,
    extra_env: dict[str, str] | None = None,
    new_session: bool = False,
) -> tuple[subprocess.Popen, IO[bytes]]:
    """A real prefork Celery worker (one pool process) on the test database and media folder.

    ``new_session`` puts it in its own process group, so a test can SIGKILL the main process
    together with its pool children, as a machine losing the worker would.
    """
    env = {
        **os.environ,
        "DJANGO_SETTINGS_MODULE": "config.settings.test",
        "DATABASE_URL": database_url,
        "CELERY_BROKER_URL": broker_url,
        "MEDIA_ROOT": str(settings.MEDIA_ROOT),
        "PYTHONPATH": os.pathsep.join([str(REPO_ROOT / "backend"), str(REPO_ROOT / "workers")]),
        **(extra_env or {}),
    }
    log = open(log_path, "ab")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "celery",
            "-A",
            "config.celery_app",
            "worker",
            "--pool=prefork",
            "--concurrency=1",
            "--loglevel=INFO",
            f"--hostname={hostname}",
            "--without-gossip",
            "--without-mingle",
        ],
        cwd=REPO_ROOT,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=new_session,
    )
    return proc, log


def worker_database_url() -> str:
    """The URL of the test database pytest-django created, for a worker subprocess."""
    db = connection.settings_dict
    return f"postgres://{db['USER']}@{db['HOST'] or '127.0.0.1'}:{db['PORT'] or 5432}/{db['NAME']}"


def wait_for_ping(proc: subprocess.Popen, log_path: Path, timeout: float = 60.0) -> None:
    """Until a worker on the app's (current) broker answers a ping; fail with its log if not."""
    from config.celery_app import app

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the worker exited early:\n{Path(log_path).read_text()[-3000:]}")
        if app.control.ping(timeout=1.0):
            return
    proc.terminate()
    pytest.fail(
        f"the worker did not answer a ping in {timeout:.0f} s:\n"
        f"{Path(log_path).read_text()[-3000:]}"
    )


@pytest.fixture(scope="session")
def worker(django_db_setup, django_db_blocker, tmp_path_factory):
    with django_db_blocker.unblock():
        _require_services()
        url = worker_database_url()
    import redis

    redis.Redis.from_url(settings.CELERY_BROKER_URL).flushdb()  # no stale messages from before
    log_path = tmp_path_factory.mktemp("worker") / "worker.log"
    proc, log = start_worker(url, settings.CELERY_BROKER_URL, log_path, hostname="itest@%h")
    try:  # whatever fails from here on, the worker must not outlive the session
        wait_for_ping(proc, log_path)
        yield proc
    finally:
        children = _children(proc.pid)
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        for child in children:  # a pool process its parent did not take down
            with contextlib.suppress(ProcessLookupError):
                os.kill(child, 9)
        log.close()


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(p) for p in out.stdout.split()]


def wait_for_job(client, job_id: int, timeout: float = 90.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        body = client.get(f"/api/jobs/{job_id}/").json()
        if body["state"] in ("succeeded", "failed", "cancelled"):
            return body
        time.sleep(0.2)
    raise AssertionError(f"job {job_id} did not finish in {timeout} s: {body}")


# ---------------------------------------------------------------- a private broker


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PrivateRedis:
    def __init__(self, tmp: Path) -> None:
        self.port = _free_port()
        self.tmp = tmp
        self.proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"redis://127.0.0.1:{self.port}/0"

    def start(self) -> None:
        self.proc = subprocess.Popen(
            [
                "redis-server",
                "--port",
                str(self.port),
                "--bind",
                "127.0.0.1",
                "--save",
                "",
                "--appendonly",
                "no",
                "--dir",
                str(self.tmp),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("private redis did not start")

    def stop(self) -> None:
        if self.proc:
            self.proc.terminate()
            self.proc.wait(timeout=10)
            self.proc = None


@pytest.fixture
def private_redis(tmp_path, monkeypatch):
    if not shutil.which("redis-server"):
        skip_or_fail("redis-server is not installed")
    redis = PrivateRedis(tmp_path)
    redis.start()
    from config.celery_app import app

    monkeypatch.setattr(app.conf, "broker_write_url", redis.url)
    monkeypatch.setattr(app.conf, "broker_read_url", redis.url)
    drop_pooled_connections(app)
    yield redis
    redis.stop()
    monkeypatch.undo()
    drop_pooled_connections(app)


def drop_pooled_connections(app) -> None:
    """Forget pooled broker connections so the next publish connects to the configured URL.

    Celery caches both a connection pool and a producer pool bound to the old URL; neither
    has a public reset (``app.close()`` also unregisters the app), hence the private names.
    """
    from kombu import pools

    # kombu keeps one pool per broker URL in process-wide registries, and the app's pool is
    # taken from there: closing only the app's would hand the same, closed, pool back later.
    pools.reset()
    app._pool = None
    app.amqp._producer_pool = None
    # The control mailbox (ping, inspect) caches the producer pool too, as Celery's own
    # after-fork clean-up knows; without this a later ping acquires from the closed pool.
    with contextlib.suppress(AttributeError):  # not cached yet
        del app.control.mailbox.producer_pool
