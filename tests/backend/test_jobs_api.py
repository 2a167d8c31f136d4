"""Jobs API: 202 on submit, validation, cancel, retry, and the broker-down answer."""

from __future__ import annotations

import pytest

from learning import services
from learning.models import Job
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape, client_of, make_user

pytestmark = pytest.mark.django_db


@pytest.fixture
def take(db) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("wave", seconds=1.0),
        meta=motion_services.TakeMeta(name="synthetic wave"),
        source=Take.Source.SYNTHETIC,
    )


def test_submitting_a_job_answers_202_with_its_id(researcher, take):
    response = researcher.post("/api/jobs/", {"type": "positions", "params": {"take": take.pk}})
    assert response.status_code == 202, response.json()
    body = response.json()
    assert body["job"] == body["id"]
    for key in ("id", "type", "state", "progress", "message", "error", "result"):
        assert key in body
    assert body["state"] == "queued" and body["progress"] == 0
    polled = researcher.get(f"/api/jobs/{body['job']}/").json()
    assert polled["type"] == "positions"


def test_job_types_describe_each_field_by_the_input_it_needs(researcher):
    """The form builds its inputs from these kinds: a list of joint names is "strings" (a
    comma-separated text box), not a JSON object box."""
    types = {t["type"]: t for t in researcher.get("/api/job-types/").json()["types"]}
    kinds = {t: {f["name"]: f["kind"] for f in d["fields"]} for t, d in types.items()}
    assert kinds["bands"]["joints"] == kinds["band_gain"]["joints"] == "strings"
    assert kinds["interpolate"]["alphas"] == "numbers"
    assert kinds["intensity_train"]["high_takes"] == "takes"
    assert kinds["spine_train"]["params"] == "object"


def test_an_unknown_job_type_is_refused(researcher):
    error = assert_error_shape(researcher.post("/api/jobs/", {"type": "teleport"}), 400)
    assert "type" in error["fields"]
    assert not Job.objects.exists()


def test_bad_params_name_the_field(researcher):
    error = assert_error_shape(
        researcher.post("/api/jobs/", {"type": "positions", "params": {"take": 424242}}), 400
    )
    assert "params" in error["fields"]
    assert not Job.objects.exists()


def test_import_by_path_is_confined_to_the_import_roots(researcher, settings, tmp_path):
    settings.EMS_IMPORT_ROOTS = [str(tmp_path)]
    error = assert_error_shape(
        researcher.post("/api/jobs/", {"type": "import", "params": {"path": "/etc"}}), 400
    )
    assert "params" in error["fields"]


def test_a_client_cannot_name_a_media_file_for_the_import_job(researcher, settings, tmp_path):
    """The worker reads a staged upload and then deletes it: a client naming any media file
    (a job's plots, a take's arrays) would have lost it. Only POST /api/takes/ stages."""
    from motions import storage

    storage.write_bytes("jobs/1/plots.json", b'{"plots": []}')
    for upload in ("jobs/1/plots.json", "uploads/" + "a" * 32 + ".bvh", "../etc/passwd"):
        error = assert_error_shape(
            researcher.post(
                "/api/jobs/",
                {"type": "import", "params": {"upload": upload, "filename": "x.bvh"}},
            ),
            400,
        )
        assert "POST /api/takes/" in str(error["fields"]["params"]["upload"])
    assert storage.exists("jobs/1/plots.json") and not Job.objects.exists()


def test_the_import_job_checks_its_take_fields_at_submit(researcher, settings, tmp_path):
    settings.EMS_IMPORT_ROOTS = [str(tmp_path)]
    for meta, word in (({"bogus": 1}, "bogus"), ({"intensity": "loud"}, "intensity")):
        error = assert_error_shape(
            researcher.post(
                "/api/jobs/", {"type": "import", "params": {"path": str(tmp_path), "meta": meta}}
            ),
            400,
        )
        assert word in str(error["fields"]["params"]["meta"])
    assert not Job.objects.exists()


def test_a_staged_upload_is_a_server_parameter_and_its_import_cannot_be_retried(take):
    from learning.job_types import validate_params

    name = "uploads/" + "0" * 32 + ".c3d"
    assert validate_params("import", {"upload": name}, internal=True)["upload"] == name
    job = Job.objects.create(type="import", params={"upload": name}, state=Job.State.FAILED)
    with pytest.raises(Exception, match="upload it again"):
        services.retry_job(job=job)


def test_a_queued_job_can_be_cancelled_once(researcher, take):
    job_id = researcher.post(
        "/api/jobs/", {"type": "positions", "params": {"take": take.pk}}
    ).json()["job"]
    response = researcher.post(f"/api/jobs/{job_id}/cancel/")
    assert response.status_code == 200 and response.json()["state"] == "cancelled"
    assert_error_shape(researcher.post(f"/api/jobs/{job_id}/cancel/"), 409, "conflict")


def test_only_the_submitter_or_an_admin_cancels_a_job(researcher, users, take):
    job_id = researcher.post(
        "/api/jobs/", {"type": "positions", "params": {"take": take.pk}}
    ).json()["job"]
    colleague = client_of(make_user("researcher", "colleague"))
    error = assert_error_shape(colleague.post(f"/api/jobs/{job_id}/cancel/"), 403)
    assert "user-researcher" in error["message"] and "admin" in error["message"]
    assert Job.objects.get(pk=job_id).state == "queued"
    assert client_of(users["admin"]).post(f"/api/jobs/{job_id}/cancel/").status_code == 200


def test_a_cancelled_job_is_never_started(take):
    job = Job.objects.create(type="positions", params={"take": take.pk}, state="cancelled")
    assert services.start_job(job.pk) is None


def test_progress_on_a_cancelled_job_stops_the_handler(take):
    job = Job.objects.create(type="positions", params={"take": take.pk})
    assert services.start_job(job.pk) is not None
    services.set_progress(job.pk, 0.5, "half")
    Job.objects.filter(pk=job.pk).update(state="cancelled")
    with pytest.raises(services.JobCancelled):
        services.set_progress(job.pk, 0.6, "more")


def test_a_failed_job_keeps_its_error_and_can_be_retried(researcher, take):
    job = Job.objects.create(type="positions", params={"take": take.pk})
    services.start_job(job.pk)
    services.fail_job(job.pk, error="disk on fire")
    job.refresh_from_db()
    assert job.state == "failed" and job.error == "disk on fire"
    response = researcher.post(f"/api/jobs/{job.pk}/retry/")
    assert response.status_code == 202
    assert response.json()["job"] != job.pk
    job.refresh_from_db()
    assert job.error == "disk on fire"


def test_job_submission_answers_503_and_writes_nothing_when_the_broker_is_down(
    researcher, take, monkeypatch
):
    from celery import Celery

    import config.celery_app

    # A real Celery client against a real closed port: the connection genuinely fails.
    dead = Celery("dead-broker", broker="redis://127.0.0.1:1/0")
    # broker_write_url, because Celery lets a CELERY_BROKER_URL variable override broker_url.
    dead.conf.broker_write_url = dead.conf.broker_read_url = "redis://127.0.0.1:1/0"
    dead.conf.broker_connection_timeout = 1
    dead.conf.task_publish_retry_policy = {"max_retries": 1, "interval_start": 0}
    monkeypatch.setattr(config.celery_app, "app", dead)
    response = researcher.post("/api/jobs/", {"type": "positions", "params": {"take": take.pk}})
    assert_error_shape(response, 503, "service_unavailable")
    assert not Job.objects.exists()


def test_a_value_the_database_refuses_becomes_a_400_and_an_outage_a_503(rf):
    import json

    from django.db import DataError, OperationalError

    from common.middleware import DatabaseUnavailableMiddleware

    mw = DatabaseUnavailableMiddleware(lambda request: None)
    request = rf.post("/api/surveys/")
    refused = mw.process_exception(request, DataError("A string literal cannot contain NUL"))
    assert refused.status_code == 400
    assert json.loads(refused.content)["error"]["code"] == "invalid"
    down = mw.process_exception(request, OperationalError("server closed the connection"))
    assert down.status_code == 503 and down["Retry-After"] == "5"
    assert mw.process_exception(request, ValueError("not ours")) is None


def _leftovers(job: Job, take: Take) -> tuple[Take, int]:
    """What an attempt killed between storing its outputs and recording success leaves."""
    generated = motion_services.create_take_from_motion(
        motion=synthetic.phrase("wave", seconds=0.5),
        meta=motion_services.TakeMeta(name="half-finished output"),
        source=Take.Source.GENERATED,
        source_takes=[take],
        source_job=job,
    )
    model = services.create_trained_model(algorithm="intensity", artifact={"k": 1}, job=job)
    return generated, model.pk


def test_a_redelivered_job_discards_what_its_killed_attempt_stored(
    take, django_capture_on_commit_callbacks
):
    from learning.models import TrainedModel
    from motions.storage import media_path

    job = Job.objects.create(type="positions", params={"take": take.pk})
    assert services.start_job(job.pk).attempts == 1
    generated, model_id = _leftovers(job, take)
    artifact = media_path(TrainedModel.objects.get(pk=model_id).artifact_path)
    kept = services.create_trained_model(algorithm="intensity", artifact={"k": 2})  # no job
    with django_capture_on_commit_callbacks(execute=True):
        again = services.start_job(job.pk)  # the broker delivers the message a second time
    assert again.attempts == 2 and again.state == "running"
    assert not Take.objects.filter(pk=generated.pk).exists()
    assert not TrainedModel.objects.filter(pk=model_id).exists() and not artifact.exists()
    assert TrainedModel.objects.filter(pk=kept.pk).exists()  # other results stay intact
    assert Take.objects.filter(pk=take.pk).exists()  # and so does the job's input


def test_a_failing_handler_leaves_its_error_and_no_outputs(take, monkeypatch):
    from jobs import handlers
    from jobs.tasks import run_job
    from learning.models import TrainedModel

    def half_then_fail(job, ctx):
        _leftovers(job, take)
        raise ValueError("the data ran out half-way")

    monkeypatch.setitem(handlers.HANDLERS, "positions", half_then_fail)
    job = Job.objects.create(type="positions", params={"take": take.pk})
    run_job(job.pk)
    job.refresh_from_db()
    assert job.state == "failed" and "ran out half-way" in job.error
    assert not TrainedModel.objects.filter(job=job).exists()
    assert not Take.objects.filter(source_job=job).exists()
