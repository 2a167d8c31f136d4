"""The production stack of docker-compose.yml, run without Docker.

This machine has no container engine, so the containers themselves cannot start here; what can
be checked is everything inside them: the `migrate`, `web` and `worker` commands exactly as the
compose file writes them, with its production settings and environment, against this
machine's PostgreSQL and a private Redis, and the health-check commands the file declares.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

import pytest
import yaml
from django.conf import settings
from django.contrib.auth.models import Group, User
from django.db import connection
from django.test import override_settings

from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from tests.conftest import REPO_ROOT, skip_or_fail

from .conftest import worker_database_url

pytestmark = [pytest.mark.integration, pytest.mark.django_db(transaction=True)]

VENV_BIN = Path(sys.executable).parent
PRODUCTION_HASHERS = ["django.contrib.auth.hashers.PBKDF2PasswordHasher"]


def compose() -> dict[str, Any]:
    return yaml.safe_load((REPO_ROOT / "docker-compose.yml").read_text())


def expand(value: str, env: dict[str, str]) -> str:
    """Compose's variable syntax: ${VAR}, ${VAR:-default}, ${VAR:?error}, and $$ for $."""

    def one(m: re.Match[str]) -> str:
        name, op, arg = m.group(1), m.group(2), m.group(3) or ""
        if name in env and env[name] != "":
            return env[name]
        if op == ":?":
            raise AssertionError(f"compose needs {name}: {arg}")
        return arg

    out = re.sub(r"\$\{(\w+)(?:(:-|:\?)([^}]*))?\}", one, value)
    return out.replace("$$", "$")


def command(service: dict[str, Any], env: dict[str, str]) -> list[str]:
    argv = [expand(str(a), env) for a in service["command"]]
    exe = VENV_BIN / argv[0]
    return [str(exe) if exe.exists() else argv[0], *argv[1:]]


def healthcheck(service: dict[str, Any], env: dict[str, str]) -> list[str]:
    test = service["healthcheck"]["test"]
    if test[0] == "CMD-SHELL":
        return ["sh", "-c", expand(test[1], env)]
    assert test[0] == "CMD"
    return command({"command": test[1:]}, env)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Stack:
    """The web and worker services of the compose file as local processes."""

    def __init__(self, env: dict[str, str], tmp: Path) -> None:
        self.env = env
        self.tmp = tmp
        self.procs: list[subprocess.Popen] = []

    def start(self, cwd: Path, argv: list[str], log: str) -> None:
        # The child keeps its own copy of the descriptor; ours can close at once.
        with open(self.tmp / log, "wb") as out:
            proc = subprocess.Popen(
                argv,
                cwd=cwd,
                env=self.env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.procs.append(proc)

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-2000:]}" for p in self.tmp.glob("*.log"))

    def stop(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def request(port: int, path: str, token: str = "", body: dict | None = None) -> tuple[int, Any]:
    headers = {
        "Host": "motion.example.org",
        "X-Forwarded-Proto": "https",  # what the TLS-terminating proxy in front adds
        "Accept": "application/json",
    }
    if token:
        headers["Authorization"] = f"Token {token}"
    data = None
    if body is not None:
        data = json.dumps(body).encode()
        headers["Content-Type"] = "application/json"
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data, headers)
    try:
        with urllib.request.urlopen(req, timeout=10) as resp:
            return resp.status, json.loads(resp.read() or b"null")
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read() or b"null")


def test_the_compose_services_commands_run_as_written_with_production_settings(
    private_redis, tmp_path
):
    if connection.vendor != "postgresql":
        skip_or_fail("the production stack runs on PostgreSQL")
    c = compose()
    app = c["x-app"]
    port = free_port()
    env = {
        **os.environ,
        **{k: str(v) for k, v in app["environment"].items()},
        # What .env and the compose network would provide:
        "DJANGO_SECRET_KEY": secrets.token_urlsafe(64),
        "DJANGO_ALLOWED_HOSTS": "motion.example.org",
        "POSTGRES_PASSWORD": "unused-here",
        "DATABASE_URL": worker_database_url(),
        "REDIS_URL": private_redis.url,
        "MEDIA_ROOT": str(settings.MEDIA_ROOT),
        "WEB_CONCURRENCY": "2",
        "WORKER_CONCURRENCY": "1",
        "HOSTNAME": socket.gethostname(),
        "PATH": os.pathsep.join([str(VENV_BIN), os.environ.get("PATH", "")]),  # as in the image
        "PYTHONPATH": os.pathsep.join([str(REPO_ROOT / "backend"), str(REPO_ROOT / "workers")]),
    }
    env.pop("CELERY_BROKER_URL", None)  # the compose file sets REDIS_URL only
    env.pop("DJANGO_ALLOW_ASYNC_UNSAFE", None)
    services = c["services"]

    migrate = subprocess.run(
        command(services["migrate"], env), cwd=REPO_ROOT, env=env, capture_output=True, text=True
    )
    assert migrate.returncode == 0, migrate.stdout + migrate.stderr

    web_argv = command(services["web"], env)
    web_argv[web_argv.index("0.0.0.0:8000")] = f"127.0.0.1:{port}"  # the port mapping
    stack = Stack(env, tmp_path)
    try:
        stack.start(REPO_ROOT, web_argv, "web.log")
        worker_dir = REPO_ROOT / Path(services["worker"]["working_dir"]).relative_to("/app")
        stack.start(worker_dir, command(services["worker"], env), "worker.log")

        web_check = [a.replace(":8000/", f":{port}/") for a in healthcheck(services["web"], env)]
        deadline = time.monotonic() + 90
        while subprocess.run(web_check, env=env, capture_output=True).returncode != 0:
            assert time.monotonic() < deadline, f"web never became healthy\n{stack.logs()}"
            time.sleep(0.5)
        worker_check = healthcheck(services["worker"], env)
        deadline = time.monotonic() + 90
        while (
            check := subprocess.run(
                worker_check, cwd=worker_dir, env=env, capture_output=True, text=True
            )
        ).returncode:
            assert time.monotonic() < deadline, (
                f"worker never became healthy: {worker_check}\n{check.stdout}{check.stderr}\n"
                f"{stack.logs()}"
            )
            time.sleep(1)

        # Plain HTTP from outside the container is sent to HTTPS; the proxy's header passes.
        plain = urllib.request.Request(
            f"http://127.0.0.1:{port}/api/takes/", headers={"Host": "motion.example.org"}
        )
        with pytest.raises(urllib.error.HTTPError) as redirect:
            urllib.request.build_opener(NoRedirect).open(plain, timeout=10)
        assert redirect.value.code == 301
        assert redirect.value.headers["Location"].startswith("https://")

        # The production hasher: the test settings' fast MD5 one is unknown to the stack.
        with override_settings(PASSWORD_HASHERS=PRODUCTION_HASHERS):
            user = User.objects.create_user(
                "compose-researcher", password="a-Long-pw-for-compose-7"
            )
        user.groups.add(Group.objects.get_or_create(name="researcher")[0])
        status, body = request(
            port,
            "/api/auth/token/",
            body={"username": "compose-researcher", "password": "a-Long-pw-for-compose-7"},
        )
        assert status == 200, body
        token = body["token"]
        take = motion_services.create_take_from_motion(
            motion=synthetic.phrase("wave", seconds=1.0),
            meta=motion_services.TakeMeta(name="synthetic wave for the stack"),
            source=Take.Source.SYNTHETIC,
        )
        status, body = request(
            port, "/api/jobs/", token, {"type": "positions", "params": {"take": take.pk}}
        )
        assert status == 202, body
        job_id = body["job"]
        deadline = time.monotonic() + 90
        while body.get("state") not in ("succeeded", "failed"):
            assert time.monotonic() < deadline, f"the job never finished\n{stack.logs()}"
            time.sleep(0.3)
            status, body = request(port, f"/api/jobs/{job_id}/", token)
        assert body["state"] == "succeeded", body
    finally:
        stack.stop()


class NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, *args: Any, **kwargs: Any) -> None:
        return None
