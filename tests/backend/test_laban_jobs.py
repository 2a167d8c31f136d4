"""Laban pipeline jobs, run through the real task function in this process.

The broker path (Redis and a worker process) is covered by tests/integration; here the task body
runs synchronously so each job's params, results, plots and stored models are checked directly.
"""

from __future__ import annotations

import pytest

from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape

pytestmark = pytest.mark.django_db


def synthetic_take(phrase: str, level: str, seed: int) -> Take:
    motion = synthetic.phrase(
        phrase, intensity=0.5 if level == "low" else 1.5, seconds=3.0, seed=seed
    )
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"synthetic {phrase} {level} {seed}", content=phrase, intensity=level
        ),
        source=Take.Source.SYNTHETIC,
    )


def run(job_id: int) -> Job:
    from jobs.tasks import run_job

    run_job(job_id)
    return Job.objects.get(pk=job_id)


@pytest.fixture
def intensity_takes(db):
    high = [synthetic_take("wave", "high", s) for s in range(3)]
    low = [synthetic_take("wave", "low", s) for s in range(3, 6)]
    return high, low


def test_intensity_train_reports_cv_metrics_and_stores_a_json_model(researcher, intensity_takes):
    high, low = intensity_takes
    response = researcher.post(
        "/api/jobs/",
        {
            "type": "intensity_train",
            "params": {
                "high_takes": [t.pk for t in high],
                "low_takes": [t.pk for t in low],
                "side": "both",
            },
        },
    )
    assert response.status_code == 202, response.json()
    job = run(response.json()["job"])
    assert job.state == "succeeded", job.error
    result = job.result
    for key in ("model", "cv_accuracy", "take_accuracy", "fisher_ratio", "confusion", "baseline"):
        assert key in result
    assert result["take_accuracy"] >= 0.99  # synthetic low and high waves are far apart
    assert sum(map(sum, result["confusion"])) == 6
    model = TrainedModel.objects.get(pk=result["model"])
    assert model.training_takes.count() == 6
    assert job_services.load_model_artifact(model)["kind"] == "IntensityClassifier"
    plot_ids = {p["id"] for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"projection", "lle", "confusion"} <= plot_ids

    classify = researcher.post(
        "/api/jobs/",
        {
            "type": "intensity_classify",
            "params": {
                "model": model.pk,
                "takes": [
                    synthetic_take("wave", "high", 9).pk,
                    synthetic_take("wave", "low", 10).pk,
                ],
            },
        },
    )
    assert classify.status_code == 202
    done = run(classify.json()["job"])
    assert done.state == "succeeded", done.error
    assert [t["label"] for t in done.result["takes"]] == ["high", "low"]
    assert 0.0 <= done.result["takes"][0]["high_fraction"] <= 1.0


def test_intensity_train_refuses_overlapping_or_missing_takes(researcher, intensity_takes):
    high, low = intensity_takes
    both = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "intensity_train",
                "params": {"high_takes": [high[0].pk], "low_takes": [high[0].pk, low[0].pk]},
            },
        ),
        400,
    )
    assert "params" in both["fields"]
    missing = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {"type": "intensity_train", "params": {"high_takes": [999], "low_takes": [low[0].pk]}},
        ),
        400,
    )
    assert "does not exist" in str(missing["fields"])
    assert not Job.objects.exists()


def test_classify_needs_an_intensity_model(researcher, intensity_takes):
    other = TrainedModel.objects.create(algorithm="spine")
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "intensity_classify",
                "params": {"model": other.pk, "takes": [intensity_takes[0][0].pk]},
            },
        ),
        400,
    )
    assert "intensity" in str(error["fields"])


def test_a_job_whose_takes_vanished_fails_with_a_clear_error(researcher, intensity_takes):
    high, low = intensity_takes
    job = job_services.submit_job(
        job_type="intensity_train",
        params={"high_takes": [t.pk for t in high], "low_takes": [t.pk for t in low]},
    )
    Take.objects.filter(pk=high[0].pk).delete()
    job = run(job.pk)
    assert job.state == "failed"
    assert "no longer exist" in job.error
    assert not TrainedModel.objects.exists()
