"""Jobs sent through a real Redis broker to a real worker process, on PostgreSQL."""

from __future__ import annotations

import pytest
from django.contrib.auth.models import Group, User
from django.core.files.uploadedfile import SimpleUploadedFile
from rest_framework.test import APIClient

from motionlab import io as mio
from motionlab import synthetic
from motions.models import Take

from .conftest import wait_for_job

pytestmark = [pytest.mark.integration, pytest.mark.django_db(transaction=True)]


@pytest.fixture
def client(worker) -> APIClient:
    user = User.objects.create_user("itest-researcher", password="x-Test-pw-9")
    user.groups.add(Group.objects.get_or_create(name="researcher")[0])  # flushed between tests
    c = APIClient()
    c.force_authenticate(user)
    return c


def test_a_large_upload_is_imported_by_the_worker(client, settings):
    settings.SYNC_IMPORT_MAX_BYTES = 1000
    data = mio.write_bvh(synthetic.phrase("punch", seconds=3.0)).encode()
    response = client.post(
        "/api/takes/",
        {"file": SimpleUploadedFile("punch.bvh", data), "intensity": "high"},
        format="multipart",
    )
    assert response.status_code == 202, response.json()
    job = wait_for_job(client, response.json()["job"])
    assert job["state"] == "succeeded", job
    assert job["progress"] == 1.0
    take = Take.objects.get(pk=job["result"]["takes"][0])
    assert take.frame_count == 90 and take.intensity == "high"
    assert take.source_job_id == job["id"]


def test_a_positions_job_succeeds_on_the_worker(client):
    data = mio.write_bvh(synthetic.phrase("wave", seconds=2.0)).encode()
    take_id = client.post(
        "/api/takes/", {"file": SimpleUploadedFile("wave.bvh", data)}, format="multipart"
    ).json()["id"]
    response = client.post(
        "/api/jobs/", {"type": "positions", "params": {"take": take_id, "force": True}}
    )
    assert response.status_code == 202
    job = wait_for_job(client, response.json()["job"])
    assert job["state"] == "succeeded", job
    assert job["result"]["take"] == take_id and job["result"]["bytes"] > 0


def test_the_worker_that_ran_a_job_is_named_in_the_jobs_list(client):
    import socket

    data = mio.write_bvh(synthetic.phrase("wave", seconds=1.0)).encode()
    take = client.post(
        "/api/takes/", {"file": SimpleUploadedFile("wave.bvh", data)}, format="multipart"
    ).json()
    job_id = client.post(
        "/api/jobs/", {"type": "positions", "params": {"take": take["id"], "force": True}}
    ).json()["job"]
    job = wait_for_job(client, job_id)
    assert job["state"] == "succeeded", job
    # The fixture's worker runs as --hostname=itest@%h: its node name, from the task request.
    assert job["worker"] == f"itest@{socket.gethostname()}"
    (row,) = [r for r in client.get("/api/jobs/").json()["results"] if r["id"] == job_id]
    assert row["worker"] == job["worker"] and row["duration_s"] > 0
    assert row["inputs"] == [{"param": "take", "take": take["id"], "name": take["name"]}]


def test_a_failing_job_keeps_its_error_and_creates_nothing(client, settings):
    settings.SYNC_IMPORT_MAX_BYTES = 10
    response = client.post(
        "/api/takes/",
        {"file": SimpleUploadedFile("bad.bvh", b"HIERARCHY\nnonsense" * 10)},
        format="multipart",
    )
    assert response.status_code == 202
    job = wait_for_job(client, response.json()["job"])
    assert job["state"] == "failed"
    assert "bad.bvh" in job["error"]
    assert not Take.objects.exists()
