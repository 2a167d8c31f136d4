"""Handlers of the ``intensity`` family (``workers/jobs/intensity.py``), run through the real task
function in this process; the broker path (Redis, a worker process) is tests/integration's."""

from __future__ import annotations

import pytest

from learning import services as job_services
from learning.models import Job, TrainedModel
from motions import services as motion_services
from motions.models import Take
from tests.backend.conftest import assert_error_shape

from .helpers import (
    run,
    styled_take,
    submit,
    synthetic_take,
)

pytestmark = pytest.mark.django_db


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
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"projection", "lle", "confusion"} <= set(plots)
    assert "in-sample" in plots["projection"]["note"]  # not mistaken for a held-out result
    assert "warnings" not in result  # CV beats the baseline here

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


def test_a_neutral_reference_model_compares_each_take_with_its_movements_normal_take(researcher):
    high = [styled_take("wave", "high", s) for s in range(3)]
    low = [styled_take("wave", "low", s) for s in range(3, 6)]
    styled_take("wave", "neutral", 9, style="normal")  # found by content and style
    response = researcher.post(
        "/api/jobs/",
        {
            "type": "intensity_train",
            "params": {
                "high_takes": [t.pk for t in high],
                "low_takes": [t.pk for t in low],
                "reference": "neutral",
            },
        },
    )
    assert response.status_code == 202, response.json()
    job = run(response.json()["job"])
    assert job.state == "succeeded", job.error
    assert job.result["reference"] == "neutral" and job.result["take_accuracy"] >= 0.99
    model = TrainedModel.objects.get(pk=job.result["model"])
    assert model.params["reference"] == "neutral" and model.params["aggregate"] == "mean"

    unseen = [styled_take("wave", "high", 20), styled_take("wave", "low", 21)]
    classify = researcher.post(
        "/api/jobs/",
        {
            "type": "intensity_classify",
            "params": {"model": model.pk, "takes": [t.pk for t in unseen]},
        },
    )
    done = run(classify.json()["job"])
    assert done.state == "succeeded", done.error
    assert [t["label"] for t in done.result["takes"]] == ["high", "low"]

    # A take whose movement has no neutral rendition is refused at submit, naming it.
    orphan = styled_take("wave", "high", 22, content="a movement nobody did normally")
    n_jobs = Job.objects.count()
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {"type": "intensity_classify", "params": {"model": model.pk, "takes": [orphan.pk]}},
        ),
        400,
    )
    assert "no neutral reference" in str(error["fields"]) and f"take {orphan.pk}" in str(error)
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "intensity_train",
                "params": {
                    "high_takes": [orphan.pk, high[0].pk],
                    "low_takes": [low[0].pk],
                    "reference": "neutral",
                },
            },
        ),
        400,
    )
    assert "no neutral reference" in str(error["fields"]["params"]["neutral_takes"])
    assert Job.objects.count() == n_jobs


def test_neutral_takes_need_the_neutral_reference_and_cannot_be_training_takes(
    researcher, intensity_takes
):
    high, low = intensity_takes
    ids = {"high_takes": [t.pk for t in high], "low_takes": [t.pk for t in low]}
    for params in (
        {**ids, "neutral_takes": [high[0].pk], "reference": "neutral"},
        # Given neutral takes, a missing reference means neutral; an explicit none refuses them.
        {**ids, "neutral_takes": [styled_take("wave", "neutral", 30).pk], "reference": "none"},
    ):
        error = assert_error_shape(
            researcher.post("/api/jobs/", {"type": "intensity_train", "params": params}), 400
        )
        assert "neutral" in str(error["fields"])
    assert not Job.objects.exists()


def test_intensity_train_refuses_a_class_of_one_take_before_queueing(researcher, intensity_takes):
    # Grouped CV holds that one take out of a fold, which then lacks the class: the worker
    # used to fail with "both classes need at least one sample".
    high, low = intensity_takes
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "intensity_train",
                "params": {"high_takes": [high[0].pk], "low_takes": [t.pk for t in low]},
            },
        ),
        400,
    )
    assert "each class needs 2 takes" in str(error["fields"]["params"]["high_takes"])
    assert not Job.objects.exists()


def test_intensity_train_refuses_two_high_takes_that_share_a_fold(researcher):
    """Two high takes among ten: the 5 grouped folds hold out two takes each, and these two
    (by their ids, as GroupKFold deals them) land in one fold, which then trains on low takes
    only. The 2-per-class rule let it through; the worker failed with 'both classes need at
    least one sample'."""
    takes = [synthetic_take("wave", "high" if i in (0, 5) else "low", 60 + i) for i in range(10)]
    high = [t.pk for i, t in enumerate(takes) if i in (0, 5)]
    low = [t.pk for i, t in enumerate(takes) if i not in (0, 5)]
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {"type": "intensity_train", "params": {"high_takes": high, "low_takes": low}},
        ),
        400,
    )
    message = str(error["fields"]["params"]["high_takes"])
    assert "without a high take" in message and str(high[0]) in message
    assert not Job.objects.exists()
    # One more high take and every fold trains on both classes: accepted, and it fits.
    response = researcher.post(
        "/api/jobs/",
        {
            "type": "intensity_train",
            "params": {"high_takes": [*high, low[0]], "low_takes": low[1:]},
        },
    )
    assert response.status_code == 202, response.json()
    job = run(response.json()["job"])
    assert job.state == "succeeded", job.error


# ---------------------------------------------------------------- real data (Bandai Namco)

BANDAI_2 = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_*.bvh"
BANDAI_1 = "bandai-namco-motiondataset-1/data/dataset-1_*_{}_*.bvh"
STYLE_INTENSITY = {"active": "high", "exhausted": "low", "tired": "low", "normal": "neutral"}


def _import_bandai(path) -> Take:
    _, content, style, _ = path.stem.split("_")
    return motion_services.import_motion_path(
        path=path,
        meta=motion_services.TakeMeta(
            content=content, style=style, intensity=STYLE_INTENSITY[style]
        ),
    )


@pytest.mark.data
def test_the_default_reference_on_dataset_2_classifies_other_movements_as_well_as_neutral(
    researcher, motion_data_dir
):
    """``intensity_train`` with no ``reference``, on the dataset-2 takes (each movement has its
    normal takes), picks ``neutral`` and says so; on the dataset-1 takes of other movements whose
    style marks their intensity (active high, tired low) it is right at least as often as the
    neutral-reference model scored by the engine on the same takes (13/14 when measured). The
    85%-per-movement target this replaces is retired (dataset-1's only normal run is 0.8 s)."""
    from motionlab.laban import features as lf
    from motionlab.laban.intensity import (
        NEUTRAL_REFERENCE_MODEL,
        IntensityClassifier,
        evaluate_transfer,
    )
    from tests.conftest import data_files

    train = [_import_bandai(p) for p in data_files(BANDAI_2)]
    test_paths = data_files(BANDAI_1.format("active")) + data_files(BANDAI_1.format("tired"))
    tests = [_import_bandai(p) for p in test_paths]
    for p in data_files(BANDAI_1.format("normal")):
        _import_bandai(p)
    if len(train) < 20 or len(tests) < 12:
        pytest.fail(f"expected the Bandai Namco takes under {motion_data_dir}")
    high = [t.pk for t in train if t.intensity == "high"]
    low = [t.pk for t in train if t.intensity == "low"]
    job = submit(researcher, "intensity_train", high_takes=high, low_takes=low)
    assert job.state == "succeeded", job.error
    assert job.params["reference"] == "neutral" and job.result["reference"] == "neutral"
    assert "neutral" in job.result["reference_note"]
    classified = submit(
        researcher, "intensity_classify", model=job.result["model"], takes=[t.pk for t in tests]
    )
    assert classified.state == "succeeded", classified.error
    truth = {t.pk: t.intensity for t in tests}
    right = sum(row["label"] == truth[row["take"]] for row in classified.result["takes"])

    def standard(take: Take):
        return lf.to_standard(motion_services.load_motion(take))

    normals = [standard(t) for t in Take.objects.filter(content=train[0].content, style="normal")]
    by_content: dict[str, list] = {}
    for t in Take.objects.filter(style="normal").exclude(content=train[0].content):
        by_content.setdefault(t.content, []).append(standard(t))
    engine = evaluate_transfer(
        [standard(Take.objects.get(pk=i)) for i in high + low],
        ["high"] * len(high) + ["low"] * len(low),
        [standard(t) for t in tests],
        [t.intensity for t in tests],
        [t.content for t in tests],
        classifier=IntensityClassifier(**NEUTRAL_REFERENCE_MODEL),
        train_references=[normals] * (len(high) + len(low)),
        test_references=[by_content[t.content] for t in tests],
    )
    print(f"default: {right}/{len(tests)} takes; neutral-reference model: "
          f"{engine['take_accuracy']:.3f}")  # fmt: skip
    assert right / len(tests) >= engine["take_accuracy"] - 1e-9
    assert right / len(tests) >= 0.85
