"""Media in an S3 bucket (``EMS_MEDIA_STORAGE=s3``), against a real S3-protocol server process.

The server is moto's standalone server (``moto_server``, from ``moto[server]`` in the dev extra),
started as a subprocess on a free loopback port: boto3 talks HTTP to it exactly as it would to
AWS S3 or MinIO. Each test gets a fresh bucket and the ``STORAGES["default"]`` that
``config.settings.base.media_storage`` builds from the same environment variables production
reads. The filesystem default is compared against it for identical bytes and values.
"""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import environ
import numpy as np
import pytest
from django.core.exceptions import ImproperlyConfigured
from django.core.files.uploadedfile import SimpleUploadedFile
from django.test import override_settings
from numpy.testing import assert_allclose

from learning.models import Job
from motionlab import io as mio
from motionlab import synthetic
from motions import services as motion_services
from motions import storage
from motions.models import Skeleton, Take
from tests.conftest import skip_or_fail
from tests.jobs.spine_fixtures import make_deformable_take, run_job_now

from .conftest import assert_error_shape, media_files

pytestmark = pytest.mark.django_db

REGION = "us-east-1"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture(scope="module")
def s3_endpoint() -> Iterator[str]:
    """A moto S3 server process on loopback; its URL."""
    try:
        import boto3  # noqa: F401
        import moto  # noqa: F401
        import storages  # noqa: F401
    except ImportError as exc:
        skip_or_fail(f"object-storage tests need django-storages[s3] and moto[server]: {exc}")
    exe = shutil.which("moto_server") or str(Path(sys.executable).with_name("moto_server"))
    if not Path(exe).exists():
        skip_or_fail("moto_server (from moto[server]) is not installed")
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    proc = subprocess.Popen(
        [exe, "-H", "127.0.0.1", "-p", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                urllib.request.urlopen(f"{url}/moto-api/", timeout=1).close()
                break
            except (urllib.error.URLError, ConnectionError, OSError):
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"moto_server did not start on {url} (exit {proc.poll()})")
                time.sleep(0.2)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@dataclass
class Bucket:
    name: str
    client: Any

    def keys(self, prefix: str = "") -> dict[str, int]:
        pages = self.client.get_paginator("list_objects_v2").paginate(
            Bucket=self.name, Prefix=prefix
        )
        return {o["Key"]: o["Size"] for page in pages for o in page.get("Contents", [])}

    def get(self, key: str) -> bytes:
        return self.client.get_object(Bucket=self.name, Key=key)["Body"].read()

    def drop(self) -> None:
        for key in self.keys():
            self.client.delete_object(Bucket=self.name, Key=key)
        self.client.delete_bucket(Bucket=self.name)


def s3_env(monkeypatch, endpoint: str, bucket: str) -> dict[str, Any]:
    """Set the production variables and build STORAGES["default"] from them, as settings do."""
    from config.settings.base import media_storage

    for var, value in {
        "EMS_MEDIA_STORAGE": "s3",
        "AWS_STORAGE_BUCKET_NAME": bucket,
        "AWS_S3_ENDPOINT_URL": endpoint,
        "AWS_S3_REGION_NAME": REGION,
        "AWS_ACCESS_KEY_ID": "test-key-id",  # moto accepts any; read from env by boto3
        "AWS_SECRET_ACCESS_KEY": "test-secret",
        "AWS_S3_MAX_ATTEMPTS": "1",
        "AWS_S3_CONNECT_TIMEOUT": "2",
    }.items():
        monkeypatch.setenv(var, value)
    return media_storage(environ.Env())


@pytest.fixture
def s3(s3_endpoint, monkeypatch, settings) -> Iterator[Bucket]:
    """A fresh bucket, and media storage switched to it for the test."""
    import boto3

    name = f"ems-{uuid.uuid4().hex[:12]}"
    conf = s3_env(monkeypatch, s3_endpoint, name)
    client = boto3.client("s3", endpoint_url=s3_endpoint, region_name=REGION)
    client.create_bucket(Bucket=name)
    # Through pytest-django's fixture (not a context manager), so that the test's own
    # ``settings.X = ...`` changes are undone in the right order.
    settings.STORAGES = {**settings.STORAGES, "default": conf}
    assert not storage.is_local()
    yield Bucket(name, client)


def upload(client, data: bytes, name: str, **fields):
    # These tests store the same bytes on purpose (in the bucket and on disk, two takes to
    # delete one of), so the duplicate check is waived.
    fields.setdefault("allow_duplicate", "true")
    return client.post(
        "/api/takes/", {"file": SimpleUploadedFile(name, data), **fields}, format="multipart"
    )


@pytest.fixture
def synthetic_c3d(tmp_path) -> bytes:
    """SYNTHETIC: a 40-frame, 3-marker C3D written by ezc3d, one marker lost in frame 7."""
    import ezc3d

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("A", "B", "C")
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    rng = np.random.default_rng(3)
    points = np.ones((4, 3, 40))
    points[:3] = rng.normal(500.0, 100.0, size=(3, 3, 40))
    points[:3, 1, 7] = 0.0
    c3d["data"]["points"] = points
    path = tmp_path / "markers.c3d"
    c3d.write(str(path))
    return path.read_bytes()


def frames_of(client, take_id: int) -> bytes:
    response = client.get(f"/api/takes/{take_id}/frames/", HTTP_ACCEPT="application/octet-stream")
    assert response.status_code == 200, response
    body = b"".join(response.streaming_content)
    assert int(response["Content-Length"]) == len(body)
    assert response["Cache-Control"] == "private, max-age=3600"
    return body


def export_of(client, take_id: int, fmt: str) -> bytes:
    response = client.get(f"/api/takes/{take_id}/export/", {"format": fmt})
    assert response.status_code == 200, response
    return response.content if fmt == "bvh" else b"".join(response.streaming_content)


# ---------------------------------------------------------------------------- settings


def test_settings_switch_only_with_a_bucket_and_keep_credentials_out(monkeypatch):
    from config.settings.base import media_storage

    monkeypatch.delenv("EMS_MEDIA_STORAGE", raising=False)
    default = media_storage(environ.Env())
    assert default == {"BACKEND": "django.core.files.storage.FileSystemStorage"}
    monkeypatch.setenv("EMS_MEDIA_STORAGE", "s3")
    monkeypatch.delenv("AWS_STORAGE_BUCKET_NAME", raising=False)
    with pytest.raises(ImproperlyConfigured, match="AWS_STORAGE_BUCKET_NAME"):
        media_storage(environ.Env())
    monkeypatch.setenv("EMS_MEDIA_STORAGE", "ftp")
    with pytest.raises(ImproperlyConfigured, match="filesystem or s3"):
        media_storage(environ.Env())
    conf = s3_env(monkeypatch, "http://127.0.0.1:9", "media")
    assert conf["BACKEND"] == "storages.backends.s3.S3Storage"
    options = conf["OPTIONS"]
    assert options["bucket_name"] == "media" and options["endpoint_url"] == "http://127.0.0.1:9"
    assert options["region_name"] == REGION and options["file_overwrite"] is True
    assert not {"access_key", "secret_key"} & set(options)  # boto3 reads them from the env


# ---------------------------------------------------------------------------- imports and reads


def test_uploaded_bvh_and_c3d_go_to_the_bucket_and_nothing_to_local_disk(
    s3, researcher, synthetic_bvh, synthetic_c3d
):
    local_before = set(media_files())
    bvh = upload(researcher, synthetic_bvh, "walk.bvh")
    c3d = upload(researcher, synthetic_c3d, "markers.c3d")
    assert bvh.status_code == 201, bvh.json()
    assert c3d.status_code == 201, c3d.json()
    for body, kind in ((bvh.json(), "skeleton"), (c3d.json(), "markers")):
        take = Take.objects.get(pk=body["id"])
        assert take.kind == kind
        objects = s3.keys(f"{take.data_path}/")
        assert set(objects) == {f"{take.data_path}/motion.npz", f"{take.data_path}/frames.emsf"}
        assert take.data_bytes == sum(objects.values())  # sizes from the listing
        assert storage.folder_bytes(take.data_path) == take.data_bytes
    markers = motion_services.load_markers(Take.objects.get(pk=c3d.json()["id"]))
    assert markers.shape == (40, 3, 3) and np.isnan(markers[7, 1]).all()
    assert storage.total_bytes() == sum(s3.keys().values())
    assert set(media_files()) == local_before, "object storage wrote to the local media folder"


def test_frames_export_and_spine_are_identical_to_the_filesystem_storage(
    s3, researcher, synthetic_bvh, synthetic_c3d, settings
):
    in_bucket = {
        "bvh": upload(researcher, synthetic_bvh, "walk.bvh").json()["id"],
        "c3d": upload(researcher, synthetic_c3d, "markers.c3d").json()["id"],
    }
    spine_s3 = make_deformable_take(c=1.3)
    s3_reads = {
        "frames": {k: frames_of(researcher, v) for k, v in in_bucket.items()},
        "bvh": export_of(researcher, in_bucket["bvh"], "bvh"),
        "csv": {k: export_of(researcher, v, "csv") for k, v in in_bucket.items()},
        "spine": researcher.get(f"/api/takes/{spine_s3.pk}/spine/", {"c": 0.8}).json(),
    }
    assert f"{spine_s3.data_path}/spine.npz" in s3.keys(spine_s3.data_path)
    # The same files and the same job with the filesystem default.
    filesystem = {"BACKEND": "django.core.files.storage.FileSystemStorage"}
    with override_settings(STORAGES={**settings.STORAGES, "default": filesystem}):
        assert storage.is_local()
        on_disk = {
            "bvh": upload(researcher, synthetic_bvh, "walk.bvh").json()["id"],
            "c3d": upload(researcher, synthetic_c3d, "markers.c3d").json()["id"],
        }
        spine_fs = make_deformable_take(c=1.3)
        assert storage.media_path(f"{spine_fs.data_path}/spine.npz").is_file()
        for kind in ("bvh", "c3d"):
            assert frames_of(researcher, on_disk[kind]) == s3_reads["frames"][kind]
            assert export_of(researcher, on_disk[kind], "csv") == s3_reads["csv"][kind]
        assert export_of(researcher, on_disk["bvh"], "bvh") == s3_reads["bvh"]
        spine_disk = researcher.get(f"/api/takes/{spine_fs.pk}/spine/", {"c": 0.8}).json()
    ids = {"take", "rigid_take"}
    assert {k: v for k, v in spine_disk.items() if k not in ids} == {
        k: v for k, v in s3_reads["spine"].items() if k not in ids
    }
    assert_allclose(np.asarray(s3_reads["spine"]["positions"]).shape[0], spine_s3.frame_count)


def test_deleting_a_take_removes_its_objects(
    s3, researcher, synthetic_bvh, django_capture_on_commit_callbacks
):
    keep = upload(researcher, synthetic_bvh, "keep.bvh").json()["id"]
    gone = upload(researcher, synthetic_bvh, "gone.bvh").json()["id"]
    prefix = Take.objects.get(pk=gone).data_path
    assert s3.keys(f"{prefix}/")
    with django_capture_on_commit_callbacks(execute=True):
        assert researcher.delete(f"/api/takes/{gone}/").status_code == 204
    assert not s3.keys(f"{prefix}/")
    assert s3.keys(f"{Take.objects.get(pk=keep).data_path}/")  # the other take is untouched
    assert not Take.objects.filter(pk=gone).exists()


# ---------------------------------------------------------------------------- failures


def test_a_failing_put_is_a_clear_503_and_creates_no_row(
    s3, researcher, synthetic_bvh, settings, monkeypatch, s3_endpoint
):
    s3.drop()  # the bucket is gone: every PUT is refused by the server
    error = assert_error_shape(
        upload(researcher, synthetic_bvh, "a.bvh"), 503, "storage_unavailable"
    )
    assert "nothing was saved" in error["message"] and "NoSuchBucket" in error["message"]
    assert not Take.objects.exists() and not Skeleton.objects.exists()

    # The endpoint is down (nothing listens on the port): connection refused, same answer.
    down = s3_env(monkeypatch, f"http://127.0.0.1:{free_port()}", s3.name)
    with override_settings(STORAGES={**settings.STORAGES, "default": down}):
        started = time.monotonic()
        error = assert_error_shape(
            upload(researcher, synthetic_bvh, "b.bvh"), 503, "storage_unavailable"
        )
        assert time.monotonic() - started < 20
        assert "nothing was saved" in error["message"]
        with override_settings(SYNC_IMPORT_MAX_BYTES=100):  # the staged-upload path refuses too
            staged = upload(researcher, synthetic_bvh, "c.bvh")
        assert_error_shape(staged, 503, "storage_unavailable")
    assert not Take.objects.exists() and not Job.objects.exists()


def test_reading_from_an_unreachable_store_is_a_503(
    s3, researcher, synthetic_bvh, monkeypatch, settings
):
    take_id = upload(researcher, synthetic_bvh, "walk.bvh").json()["id"]
    down = s3_env(monkeypatch, f"http://127.0.0.1:{free_port()}", s3.name)
    with override_settings(STORAGES={**settings.STORAGES, "default": down}):
        for url in (f"/api/takes/{take_id}/frames/", f"/api/takes/{take_id}/export/"):
            assert_error_shape(researcher.get(url), 503, "storage_unavailable")


# ---------------------------------------------------------------------------- jobs


def test_jobs_run_in_process_write_their_outputs_to_the_bucket(
    s3, researcher, synthetic_bvh, settings
):
    local_before = set(media_files())
    take = Take.objects.get(pk=upload(researcher, synthetic_bvh, "walk.bvh").json()["id"])
    frames_key = f"{take.data_path}/frames.emsf"
    s3.client.delete_object(Bucket=s3.name, Key=frames_key)
    positions = run_job_now("positions", {"take": take.pk})
    assert positions.state == "succeeded", positions.error
    assert positions.result["bytes"] == s3.keys(frames_key)[frames_key]

    def synthetic_take(level: str, seed: int) -> Take:
        motion = synthetic.phrase("wave", intensity=0.5 if level == "low" else 1.5, seconds=2.0)
        return motion_services.create_take_from_motion(
            motion=motion,
            meta=motion_services.TakeMeta(name=f"wave {level} {seed}", intensity=level),
            source=Take.Source.SYNTHETIC,
        )

    low, high = synthetic_take("low", 1), synthetic_take("high", 2)
    job = run_job_now(
        "interpolate", {"low_take": low.pk, "high_take": high.pk, "alphas": [0.0, 0.5]}
    )
    assert job.state == "succeeded", job.error
    made = [Take.objects.get(pk=pk) for pk in job.result["takes"]]
    for generated in made:
        assert generated.source == "generated" and generated.source_job_id == job.pk
        assert f"{generated.data_path}/motion.npz" in s3.keys(generated.data_path)
    at0 = motion_services.load_motion(made[0])
    assert_allclose(at0.translations, motion_services.load_motion(low).translations, atol=1e-9)
    plots_key = f"jobs/{job.pk}/plots.json"
    assert plots_key in s3.keys("jobs/")
    plots = researcher.get(f"/api/jobs/{job.pk}/plots/").json()
    assert plots["plots"] and plots == json.loads(s3.get(plots_key))
    # A large upload is staged in the bucket, imported by its job, and the staged copy removed.
    settings.SYNC_IMPORT_MAX_BYTES = 100
    staged = upload(researcher, synthetic_bvh, "big.bvh")
    assert staged.status_code == 202, staged.json()
    assert len(s3.keys("uploads/")) == 1
    from jobs.tasks import run_job

    run_job(staged.json()["job"])
    imported = Job.objects.get(pk=staged.json()["job"])
    assert imported.state == "succeeded", imported.error
    assert not s3.keys("uploads/")
    new = Take.objects.get(pk=imported.result["takes"][0])
    assert mio.read_bvh(export_of(researcher, new.pk, "bvh")).n_frames == take.frame_count
    assert set(media_files()) == local_before, "object storage wrote to the local media folder"


def test_a_key_prefix_keeps_media_under_it(
    s3, s3_endpoint, researcher, synthetic_bvh, monkeypatch, settings,
    django_capture_on_commit_callbacks,
):  # fmt: skip
    monkeypatch.setenv("AWS_LOCATION", "/lab/ems/")
    from config.settings.base import media_storage

    settings.STORAGES = {**settings.STORAGES, "default": media_storage(environ.Env())}
    take = Take.objects.get(pk=upload(researcher, synthetic_bvh, "walk.bvh").json()["id"])
    objects = s3.keys(f"lab/ems/{take.data_path}/")
    assert len(objects) == 2 and set(s3.keys()) == set(objects)
    assert storage.folder_bytes(take.data_path) == take.data_bytes == sum(objects.values())
    assert [name for name, _ in storage.list_files("takes")] == sorted(
        key.removeprefix("lab/ems/") for key in objects
    )
    assert len(frames_of(researcher, take.pk)) == objects[f"lab/ems/{take.data_path}/frames.emsf"]
    with django_capture_on_commit_callbacks(execute=True):
        assert researcher.delete(f"/api/takes/{take.pk}/").status_code == 204
    assert not s3.keys()
