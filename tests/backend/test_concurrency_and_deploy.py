"""Two concurrent uploads of one file stay independent; production settings pass --deploy."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.db import connection
from rest_framework.test import APIClient

from motions import services
from motions.models import Take
from tests.conftest import REPO_ROOT

from .conftest import make_user


@pytest.mark.django_db(transaction=True)
def test_two_concurrent_uploads_of_one_file_make_two_intact_takes(synthetic_bvh):
    from django.contrib.auth.models import Group

    Group.objects.get_or_create(name="researcher")
    user = make_user("researcher", "racer")
    barrier = threading.Barrier(2)
    results: list[int] = []

    def upload() -> None:
        client = APIClient()
        client.force_authenticate(user)
        barrier.wait()
        r = client.post(
            "/api/takes/",
            {"file": SimpleUploadedFile("same.bvh", synthetic_bvh), "allow_duplicate": "true"},
            format="multipart",
        )
        results.append(r.status_code)
        connection.close()

    threads = [threading.Thread(target=upload) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == [201, 201]
    a, b = Take.objects.order_by("pk")
    assert a.data_path != b.data_path
    ma, mb = services.load_motion(a), services.load_motion(b)
    np.testing.assert_array_equal(ma.rotations, mb.rotations)
    assert a.frame_count == b.frame_count == ma.n_frames


def test_production_settings_pass_the_deploy_check():
    env = {
        **{k: v for k, v in os.environ.items() if k != "DJANGO_ALLOW_ASYNC_UNSAFE"},
        "DJANGO_SETTINGS_MODULE": "config.settings.prod",
        "DJANGO_SECRET_KEY": "x" * 20 + "-a-long-random-looking-secret-for-the-check-only-9f3k",
        "DJANGO_ALLOWED_HOSTS": "motion.example.org",
    }
    proc = subprocess.run(
        [sys.executable, "manage.py", "check", "--deploy", "--fail-level", "WARNING"],
        cwd=REPO_ROOT / "backend",
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "no issues" in proc.stdout


def test_production_settings_refuse_to_start_without_a_secret_key():
    env = {k: v for k, v in os.environ.items() if k != "DJANGO_SECRET_KEY"}
    env["DJANGO_SETTINGS_MODULE"] = "config.settings.prod"
    proc = subprocess.run(
        [sys.executable, "manage.py", "check"],
        cwd=REPO_ROOT / "backend",
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0 and "DJANGO_SECRET_KEY" in proc.stderr


@pytest.mark.django_db
def test_login_is_throttled(monkeypatch):
    from django.core.cache import cache
    from rest_framework.throttling import ScopedRateThrottle

    monkeypatch.setattr(ScopedRateThrottle, "THROTTLE_RATES", {"login": "3/min"})
    cache.clear()
    client = APIClient()
    codes = [
        client.post("/api/auth/token/", {"username": "x", "password": "y"}).status_code
        for _ in range(4)
    ]
    assert codes == [400, 400, 400, 429]
    body = client.post("/api/auth/token/", {"username": "x", "password": "y"}).json()
    assert body["error"]["code"] == "throttled"
    cache.clear()


def test_production_settings_share_the_login_throttle_cache_through_redis():
    """Each gunicorn worker must count the same login attempts: not a per-process cache."""
    env = {
        **{k: v for k, v in os.environ.items() if k != "DJANGO_ALLOW_ASYNC_UNSAFE"},
        "DJANGO_SETTINGS_MODULE": "config.settings.prod",
        "DJANGO_SECRET_KEY": "x" * 20 + "-a-long-random-looking-secret-for-the-check-only-9f3k",
        "DJANGO_ALLOWED_HOSTS": "motion.example.org",
        "REDIS_URL": "redis://redis.example.invalid:6379/0",
    }
    code = "from django.conf import settings as s; c = s.CACHES['default']; "
    code += "print(c['BACKEND'], c['LOCATION'])"
    proc = subprocess.run(
        [sys.executable, "manage.py", "shell", "-c", code],
        cwd=REPO_ROOT / "backend",
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[-2:] == [
        "django.core.cache.backends.redis.RedisCache",
        "redis://redis.example.invalid:6379/0",
    ]
