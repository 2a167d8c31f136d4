"""Laban pipeline jobs, run through the real task function in this process.

The broker path (Redis and a worker process) is covered by tests/integration; here the task body
runs synchronously so each job's params, results, plots and stored models are checked directly.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape, media_files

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


def submit(client, job_type: str, **params) -> Job:
    response = client.post("/api/jobs/", {"type": job_type, "params": params})
    assert response.status_code == 202, response.json()
    return run(response.json()["job"])


def max_angle(a, b) -> float:
    from motionlab import rotations

    return float(np.max(rotations.distance(a, b)))


def test_bands_plots_every_chosen_joint(researcher):
    take = synthetic_take("punch", "high", 1)
    job = submit(researcher, "bands", take=take.pk, joints=["RightForeArm", "Chest"])
    assert job.state == "succeeded", job.error
    assert job.result["joints"] == ["RightForeArm", "Chest"]
    assert job.result["band_count"] == len(job.result["bands"]) >= 3
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"bands-RightForeArm", "bands-Chest", "band-energy"} <= set(plots)
    # Each band says which frequencies it holds (half-power edges; 30 fps: L0 from 3.9 Hz up
    # to Nyquist), in the legend, the heatmap and the result.
    hz = job.result["band_hz"]
    assert [b["band"] for b in hz] == job.result["bands"] and hz[-1]["low"] == 0.0
    assert hz[0]["low"] == pytest.approx(30 / np.pi * np.arccos(2**-0.125), abs=1e-3)
    assert hz[0]["high"] == 15.0 and all(a["low"] == b["high"] for a, b in itertools.pairwise(hz))
    assert plots["band-energy"]["x_ticks"][0] == "L0 · 3.9–15 Hz"
    assert plots["band-energy"]["x_ticks"][-1].startswith(job.result["bands"][-1] + " · < ")
    names = [s["name"] for s in plots["bands-Chest"]["series"]]
    assert names[:2] == ["L0 · 3.9–15 Hz", "L1 · 1.8–3.9 Hz"] and names[-1] == "signal"


def test_bad_band_parameters_are_400s_at_submit_naming_the_field(researcher):
    """Checked before anything is queued: a typo'd joint, too many levels or values for the
    take's frames, non-finite or out-of-range gains, an unknown parameter name."""
    take = synthetic_take("wave", "low", 1)  # 120 frames: 6 levels, 7 bands
    other = synthetic_take("wave", "high", 2)
    cases = [
        ("bands", {"take": take.pk, "joints": ["Tail"]}, "Tail"),
        ("bands", {"take": take.pk, "levels": 16}, "at most 6 levels"),
        ("band_gain", {"take": take.pk, "gains": []}, "at least one"),
        ("band_gain", {"take": take.pk, "gains": [1.0] * 8}, "at most 7 bands"),
        ("band_gain", {"take": take.pk, "gains": [1e308]}, "less than or equal to 10"),
        ("band_gain", {"take": take.pk, "gains": [1.0], "joints": ["Nope"]}, "Nope"),
        ("band_mix", {"take_a": take.pk, "take_b": other.pk, "deltas": [1.0] * 17}, "bands"),
        ("timenorm", {"takes": [take.pk, other.pk], "joints": ["Nope"]}, "Nope"),
        ("interpolate", {"low_take": take.pk, "high_take": other.pk, "alphas": [0.5] * 5000},
         "no more than 16"),
        ("interpolate", {"low_take": take.pk, "high_take": other.pk, "alphas": [0.5, 1, 0.5]},
         "alphas repeat: 0.5"),
        ("bands", {"take": take.pk, "jionts": ["Chest"]}, "no parameter 'jionts'"),
        # An id is an integer: 1.5 was taken for take 1.
        ("bands", {"take": take.pk + 0.5}, "expected a take id, got float"),
        ("bands", {"take": True}, "expected a take id, got bool"),
        ("interpolate", {"low_take": str(take.pk), "high_take": [other.pk]}, "got list"),
    ]  # fmt: skip
    for job_type, params, words in cases:
        response = researcher.post("/api/jobs/", {"type": job_type, "params": params})
        assert response.status_code == 400, (job_type, params)
        assert words in json.dumps(response.json()), (job_type, response.json())
    long = synthetic_take("wave", "high", 3)
    Take.objects.filter(pk=long.pk).update(frame_count=5000)
    for job_type, params in (
        ("interpolate", {"low_take": long.pk, "high_take": long.pk}),
        ("band_mix", {"take_a": long.pk, "take_b": long.pk, "deltas": [1.0]}),
    ):
        response = researcher.post("/api/jobs/", {"type": job_type, "params": params})
        assert response.status_code == 400 and "frame pairs" in json.dumps(response.json())
    short = synthetic_take("wave", "high", 4)
    Take.objects.filter(pk=short.pk).update(frame_count=1)
    for job_type, params in (
        ("bands", {"take": short.pk}),
        ("band_gain", {"take": short.pk, "gains": [1.0]}),
        ("band_mix", {"take_a": take.pk, "take_b": short.pk, "deltas": [1.0]}),
    ):
        response = researcher.post("/api/jobs/", {"type": job_type, "params": params})
        assert response.status_code == 400 and "2 frames" in json.dumps(response.json())
    assert not Job.objects.exists()


def test_band_gain_of_one_reproduces_the_take(researcher):
    take = synthetic_take("wave", "high", 2)
    job = submit(researcher, "band_gain", take=take.pk, gains=[1, 1, 1, 1])
    assert job.state == "succeeded", job.error
    out = Take.objects.get(pk=job.result["takes"][0])
    assert out.source == "generated" and out.provenance["job"] == job.pk
    assert list(out.source_takes.values_list("pk", flat=True)) == [take.pk]
    original = motion_services.load_motion(take)
    assert max_angle(motion_services.load_motion(out).rotations, original.rotations) < 1e-6
    # Feet are planted by default; with gains of 1 there is nothing to correct.
    assert {k: v for k, v in job.result["feet"].items() if k != "units"} == {
        "mode": "contact", "note": None, "frames": 0, "max_correction": 0.0, "max_lift": 0.0,
        "max_drop": 0.0, "max_residual": 0.0, "max_toe_lift": 0.0,
    }  # fmt: skip
    assert out.provenance["feet"] == "contact"
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert "gain-energy" in plots and sum(i.startswith("gain-") for i in plots) >= 2
    heat = plots["gain-energy"]
    assert [t.split(" · ")[1] for t in heat["y_ticks"][:2]] == ["input", "output"]
    assert heat["z"][0] == pytest.approx(heat["z"][1], rel=1e-6)  # gains of 1: the same bands


def test_band_gain_plots_show_the_gained_band_change(researcher):
    take = synthetic_take("wave", "high", 2)
    job = submit(researcher, "band_gain", take=take.pk, gains=[2, 1, 1, 1], joints=["RightArm"])
    assert job.state == "succeeded", job.error
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"gain-RightArm", "gain-energy"} <= set(plots)
    before, after = plots["gain-energy"]["z"]
    assert after[0] > 3 * before[0]  # the highest band doubled in amplitude
    assert after[-1] == pytest.approx(before[-1], rel=0.05)


def test_band_mix_makes_a_generated_take_from_both_inputs(researcher):
    a, b = synthetic_take("reach", "low", 3), synthetic_take("reach", "high", 4)
    job = submit(researcher, "band_mix", take_a=a.pk, take_b=b.pk, deltas=[1, 1, 0, 0])
    assert job.state == "succeeded", job.error
    out = Take.objects.get(pk=job.result["takes"][0])
    assert set(out.source_takes.values_list("pk", flat=True)) == {a.pk, b.pk}
    assert job.result["feet"]["mode"] == "free" and job.result["feet"]["frames"] == 0
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert "mix-energy" in plots and sum(i.startswith("mix-") for i in plots) == 4
    line = next(p for i, p in plots.items() if i != "mix-energy")
    assert [s["name"] for s in line["series"]] == ["a (aligned)", "b (aligned)", "mix"]
    # delta 1 keeps take_a's band (7.3), 0 takes take_b's: on the mix's clock the mix's energy
    # in L0 is nearer a's, in L2 nearer b's (rows per joint: a, b, mix). Nearer on a log
    # scale: decomposing the mix again spreads each band into its neighbours.
    z = np.log10(np.maximum(np.asarray(plots["mix-energy"]["z"], dtype=float), 1e-12))
    labels = plots["mix-energy"]["x_ticks"]
    l0, l2 = (next(i for i, t in enumerate(labels) if t.startswith(f"{b} ")) for b in ("L0", "L2"))
    checked = 0
    for ea, eb, em in (z[i : i + 3] for i in range(0, len(z), 3)):
        if abs(ea[l0] - eb[l0]) > 0.3:  # the inputs differ there by 2x or more
            assert abs(em[l0] - ea[l0]) < abs(em[l0] - eb[l0])
            checked += 1
        if abs(ea[l2] - eb[l2]) > 0.3:
            assert abs(em[l2] - eb[l2]) < abs(em[l2] - ea[l2])
            checked += 1
    assert checked >= 2
    assert "keeps take_a" in plots["mix-energy"]["note"]


def test_interpolate_reproduces_the_inputs_at_alpha_0_and_1(researcher):
    low, high = synthetic_take("wave", "low", 5), synthetic_take("wave", "high", 6)
    job = submit(
        researcher,
        "interpolate",
        low_take=low.pk,
        high_take=high.pk,
        alphas=[0.0, 1.0, 2.0],
        timing="low",
    )
    assert job.state == "succeeded", job.error
    assert job.result["alphas"] == [0.0, 1.0, 2.0] and len(job.result["takes"]) == 3
    assert (job.result["low_take"], job.result["high_take"]) == (low.pk, high.pk)
    at0 = motion_services.load_motion(Take.objects.get(pk=job.result["takes"][0]))
    assert max_angle(at0.rotations, motion_services.load_motion(low).rotations) < 1e-6
    high_job = submit(
        researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[1.0], timing="high"
    )
    at1 = motion_services.load_motion(Take.objects.get(pk=high_job.result["takes"][0]))
    assert max_angle(at1.rotations, motion_services.load_motion(high).rotations) < 1e-6
    generated = Take.objects.get(pk=job.result["takes"][2])
    assert generated.provenance["alpha"] == 2.0 and generated.source == "generated"


def test_interpolate_plants_the_feet_by_default_and_reports_it(researcher):
    low, high = synthetic_take("wave", "low", 5), synthetic_take("wave", "high", 6)
    job = submit(
        researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[0.0, 2.0],
        timing="low",
    )  # fmt: skip
    assert job.state == "succeeded", job.error
    feet = job.result["feet"]
    assert feet["mode"] == "contact" and feet["note"] is None
    assert [r["alpha"] for r in feet["per_alpha"]] == [0.0, 2.0]
    assert feet["per_alpha"][0] == {
        "alpha": 0.0, "frames": 0, "max_correction": 0.0, "max_lift": 0.0, "max_residual": 0.0,
        "max_drop": 0.0, "max_toe_lift": 0.0,
    }  # fmt: skip
    generated = Take.objects.get(pk=job.result["takes"][1])
    assert generated.provenance["feet"] == "contact"
    free = submit(
        researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[2.0], feet="free"
    )
    assert free.result["feet"]["mode"] == "free"
    assert free.result["feet"]["per_alpha"][0]["frames"] == 0
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "interpolate",
                "params": {"low_take": low.pk, "high_take": high.pk, "feet": "glued"},
            },
        ),
        400,
    )
    assert "feet" in str(error["fields"])


def test_interpolate_refuses_alphas_outside_the_range(researcher):
    low, high = synthetic_take("wave", "low", 5), synthetic_take("wave", "high", 6)
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "interpolate",
                "params": {"low_take": low.pk, "high_take": high.pk, "alphas": [3.0]},
            },
        ),
        400,
    )
    assert "alphas" in str(error["fields"])


def test_timenorm_groups_by_intensity_and_fits_the_band_regression(researcher):
    takes = [
        synthetic_take("punch", level, seed)
        for seed, level in enumerate(["low", "high", "low", "high", "high"])
    ]
    job = submit(
        researcher, "timenorm", takes=[t.pk for t in takes], length=200, joints=["RightForeArm"]
    )
    assert job.state == "succeeded", job.error
    assert sorted(job.result["groups"]) == ["high", "low"]
    assert job.result["counts"] == {"low": 2, "high": 3}
    assert len(job.result["band_regression"]["pairs"]) == 2
    # The third high take has no low partner: named, not silently left out.
    assert job.result["unpaired_takes"] == [takes[4].pk]
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"timenorm-RightForeArm", "band-regression"} <= set(plots)
    assert f"takes {takes[4].pk}" in plots["band-regression"]["note"]


def test_personality_train_and_apply_on_style_labels(researcher):
    takes = []
    for i, phrase in enumerate(("walk", "wave", "punch", "reach")):
        for level in ("low", "high"):
            t = synthetic_take(phrase, level, 20 + i * 2 + (level == "high"))
            Take.objects.filter(pk=t.pk).update(style=f"{level}-energy")
            takes.append(t)
    job = submit(researcher, "personality_train", takes=[t.pk for t in takes], label="style")
    assert job.state == "succeeded", job.error
    assert job.result["chance"] == 0.5 and job.result["accuracy"] >= 0.75
    assert sorted(job.result["classes"]) == ["high-energy", "low-energy"]
    subject = synthetic_take("wave", "low", 99)
    applied = submit(
        researcher,
        "personality_apply",
        model=job.result["model"],
        take=subject.pk,
        target="high-energy",
    )
    assert applied.state == "succeeded", applied.error
    assert applied.result["after"] >= applied.result["before"]
    assert Take.objects.get(pk=applied.result["takes"][0]).source == "generated"


def styled_take(phrase: str, level: str, seed: int, style: str = "", content: str = "") -> Take:
    intensity = {"low": 0.5, "neutral": 1.0, "high": 1.5}[level]
    motion = synthetic.phrase(phrase, intensity=intensity, seconds=3.0, seed=seed)
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"synthetic {phrase} {level} {seed}",
            content=content or phrase,
            style=style,
            intensity=level if level != "neutral" else "neutral",
        ),
        source=Take.Source.SYNTHETIC,
    )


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
        {**ids, "neutral_takes": [styled_take("wave", "neutral", 30).pk]},
    ):
        error = assert_error_shape(
            researcher.post("/api/jobs/", {"type": "intensity_train", "params": params}), 400
        )
        assert "neutral" in str(error["fields"])
    assert not Job.objects.exists()


def test_an_interpolated_family_that_fails_half_way_leaves_no_take_and_no_file(
    researcher, monkeypatch
):
    """The family is one transaction; a failure after some takes were written (the audit
    deleted an input mid-job: a foreign key refused at commit) left their folders behind."""
    import jobs.laban as handlers

    low, high = synthetic_take("reach", "low", 3), synthetic_take("reach", "high", 4)
    before = set(Take.objects.values_list("pk", flat=True))
    files = set(media_files())
    real = handlers.save_generated
    calls = itertools.count()

    def fail_on_the_third(*args, **kwargs):
        if next(calls) == 2:
            raise RuntimeError("disk went away")
        return real(*args, **kwargs)

    monkeypatch.setattr(handlers, "save_generated", fail_on_the_third)
    job = submit(researcher, "interpolate", low_take=low.pk, high_take=high.pk,
                 alphas=[0.0, 0.5, 1.0, 2.0])  # fmt: skip
    assert job.state == "failed" and "disk went away" in job.error
    assert set(Take.objects.values_list("pk", flat=True)) == before
    assert set(media_files()) == files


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


def take_with_end_sites(phrase: str, level: str, seed: int, end_site: float) -> Take:
    """A synthetic take whose End Site offsets are ``end_site`` along x: a second Skeleton row
    of the same rig, as Bandai Namco's "normal" takes make beside their other styles."""
    import dataclasses

    motion = synthetic.phrase(
        phrase, intensity=0.5 if level == "low" else 1.5, seconds=2.0, seed=seed
    )
    skel = motion.skeleton
    ends = np.zeros_like(skel.end_sites)
    ends[:, 0] = end_site
    motion = dataclasses.replace(motion, skeleton=dataclasses.replace(skel, end_sites=ends))
    return motion_services.create_take_from_motion(
        motion=motion,
        meta=motion_services.TakeMeta(
            name=f"synthetic {phrase} {level} {seed}", content=phrase, intensity=level,
            style="normal" if level == "low" else "active",
        ),
        source=Take.Source.SYNTHETIC,
    )  # fmt: skip


def test_takes_of_one_rig_with_other_end_sites_interpolate_mix_and_time_normalise(researcher):
    low = take_with_end_sites("wave", "low", 1, 0.0)
    high = take_with_end_sites("wave", "high", 2, 10.0)
    assert low.skeleton_id != high.skeleton_id  # two rows, one hierarchy
    family = submit(researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[0.5])
    assert family.state == "succeeded", family.error
    mix = submit(researcher, "band_mix", take_a=low.pk, take_b=high.pk, deltas=[0.0])
    assert mix.state == "succeeded", mix.error
    norm = submit(researcher, "timenorm", takes=[low.pk, high.pk], length=50)
    assert norm.state == "succeeded", norm.error


def test_takes_of_other_joints_are_refused_naming_both(researcher):
    low = take_with_end_sites("wave", "low", 1, 0.0)
    other = motion_services.create_take_from_motion(
        motion=synthetic.spine_rig(seconds=1.0),
        meta=motion_services.TakeMeta(name="other rig"),
        source=Take.Source.SYNTHETIC,
    )
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "interpolate",
                "params": {"low_take": low.pk, "high_take": other.pk, "alphas": [0.5]},
            },
        ),
        400,
    )
    message = error["message"]
    assert "must share one skeleton" in message and f"take {other.pk}" in message
    assert not Job.objects.exists()


def test_personality_apply_takes_a_take_of_the_rig_with_other_end_sites(researcher):
    takes = [take_with_end_sites(p, lv, 30 + i, 0.0) for i, (p, lv) in
             enumerate(itertools.product(("walk", "wave", "punch"), ("low", "high")))]  # fmt: skip
    model = submit(researcher, "personality_train", takes=[t.pk for t in takes], label="style")
    assert model.state == "succeeded", model.error
    subject = take_with_end_sites("wave", "low", 99, 10.0)  # a second Skeleton row
    applied = submit(
        researcher, "personality_apply", model=model.result["model"], take=subject.pk,
        target="active",
    )  # fmt: skip
    assert applied.state == "succeeded", applied.error


def test_personality_train_refuses_folds_lda_cannot_fit(researcher):
    # Two contents of two styles: each fold would train LDA on 2 takes of 2 classes, which
    # sklearn refuses ("The number of samples must be more than the number of classes").
    takes = [take_with_end_sites(p, lv, 40 + i, 0.0) for i, (p, lv) in
             enumerate(itertools.product(("walk", "wave"), ("low", "high")))]  # fmt: skip
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {"type": "personality_train", "params": {"takes": [t.pk for t in takes]}},
        ),
        400,
    )
    assert "LDA needs more takes than classes" in str(error["fields"]["params"]["takes"])
    assert not Job.objects.exists()
