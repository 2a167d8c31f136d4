"""The jobs list names each job's inputs (takes by name), its worker and its run time."""

from __future__ import annotations

import json
from datetime import timedelta

import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext
from django.utils import timezone

from learning import services
from learning.models import Job
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

pytestmark = pytest.mark.django_db


def make_take(name: str) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("wave", seconds=0.5),
        meta=motion_services.TakeMeta(name=name),
        source=Take.Source.SYNTHETIC,
    )


def test_each_job_names_its_input_takes_in_parameter_order(researcher):
    low, high, extra = make_take("synthetic low"), make_take("synthetic high"), make_take("x")
    job = Job.objects.create(
        type="interpolate", params={"low_take": low.pk, "high_take": high.pk, "alphas": [0.5]}
    )
    train = Job.objects.create(
        type="intensity_train", params={"high_takes": [high.pk, extra.pk], "low_takes": [low.pk]}
    )
    rows = {r["id"]: r for r in researcher.get("/api/jobs/").json()["results"]}
    assert rows[job.pk]["inputs"] == [
        {"param": "low_take", "take": low.pk, "name": "synthetic low"},
        {"param": "high_take", "take": high.pk, "name": "synthetic high"},
    ]
    assert [(i["param"], i["name"]) for i in rows[train.pk]["inputs"]] == [
        ("high_takes", "synthetic high"),
        ("high_takes", "x"),
        ("low_takes", "synthetic low"),
    ]
    # One job alone names its takes too, and a deleted take keeps its id without a name.
    low_id = low.pk
    motion_services.delete_take(take=low)
    one = researcher.get(f"/api/jobs/{job.pk}/").json()
    assert one["inputs"][0] == {"param": "low_take", "take": low_id, "name": None}
    assert one["inputs"][1]["name"] == "synthetic high"


def test_a_job_without_take_parameters_has_no_inputs(researcher):
    job = Job.objects.create(type="import", params={"path": "/data/x"})
    assert researcher.get(f"/api/jobs/{job.pk}/").json()["inputs"] == []


def test_the_take_names_of_a_whole_page_cost_one_query(researcher):
    """Ten jobs naming twenty takes cost what one job does: the names come in one query."""
    takes = [make_take(f"t{i}") for i in range(20)]
    Job.objects.create(type="positions", params={"take": takes[0].pk})
    researcher.get("/api/jobs/")  # warm up: the job-type registry, the session
    with CaptureQueriesContext(connection) as one:
        assert researcher.get("/api/jobs/").status_code == 200
    for i in range(1, 10):
        Job.objects.create(
            type="band_mix", params={"take_a": takes[2 * i].pk, "take_b": takes[2 * i + 1].pk}
        )
    with CaptureQueriesContext(connection) as ten:
        body = researcher.get("/api/jobs/").json()
    assert len(body["results"]) == 10
    assert all(i["name"] for r in body["results"] for i in r["inputs"])
    assert len(ten.captured_queries) == len(one.captured_queries)
    named = [q for q in ten.captured_queries if "motions_take" in q["sql"]]
    assert len(named) == 1


def test_duration_runs_from_start_to_finish_or_to_now(researcher):
    now = timezone.now()
    done = Job.objects.create(
        type="import",
        state="succeeded",
        started_at=now - timedelta(seconds=90),
        finished_at=now - timedelta(seconds=15),
    )
    running = Job.objects.create(
        type="import", state="running", started_at=now - timedelta(seconds=60)
    )
    queued = Job.objects.create(type="import")
    rows = {r["id"]: r for r in researcher.get("/api/jobs/").json()["results"]}
    assert rows[done.pk]["duration_s"] == pytest.approx(75.0)
    assert rows[running.pk]["duration_s"] == pytest.approx(60.0, abs=5)
    assert rows[queued.pk]["duration_s"] is None


def test_the_worker_that_starts_a_job_is_recorded(researcher):
    job = Job.objects.create(type="import")
    assert researcher.get(f"/api/jobs/{job.pk}/").json()["worker"] == ""
    services.start_job(job.pk, worker="celery@node-1")
    assert researcher.get("/api/jobs/").json()["results"][0]["worker"] == "celery@node-1"
    services.start_job(job.pk, worker="celery@node-2")  # redelivered to another worker
    assert Job.objects.get(pk=job.pk).worker == "celery@node-2"
    (live,) = researcher.get("/api/dashboard/").json()["jobs"]["live"]
    assert live["worker"] == "celery@node-2"


def test_the_schema_documents_the_new_fields(researcher):
    response = researcher.get("/api/schema/", HTTP_ACCEPT="application/vnd.oai.openapi+json")
    schema = json.loads(response.content)
    props = schema["components"]["schemas"]["Job"]["properties"]
    for field in ("worker", "inputs", "duration_s"):
        assert props[field].get("readOnly") and props[field].get("description"), field
    assert props["inputs"]["type"] == "array"
