"""Handlers of the ``effort`` family (``workers/jobs/effort.py``): train, predict and the knobs,
run through the real task function in this process, on SYNTHETIC takes whose Effort is known
(``motionlab.laban.effort.synthetic_effort_takes``) and annotated by the documented rule: one
whole-take annotation per take holding the generator's own factor values."""

from __future__ import annotations

import numpy as np
import pytest

from laban import services as laban_services
from laban.models import FACTORS, EffortAnnotation, EffortSuggestion, Panel
from learning.models import Job, TrainedModel
from motionlab.laban import effort as le
from motions import frames as emsf
from motions import services as motion_services
from motions.models import Take
from tests.backend.conftest import assert_error_shape, make_user, media_files

from .helpers import run, submit

pytestmark = pytest.mark.django_db


def store_synthetic_effort(n: int = 8, seed: int = 3, annotate: bool = True) -> list[Take]:
    motions, targets, _, params = le.synthetic_effort_takes(n, seconds=3.0, seed=seed)
    expert = make_user("laban_expert", f"synthetic-rule-{seed}")
    takes = []
    for motion, target, p in zip(motions, targets, params, strict=True):
        take = motion_services.create_take_from_motion(
            motion=motion,
            meta=motion_services.TakeMeta(
                name=f"synthetic effort {p['phrase']} {len(takes)}",
                content=p["phrase"],
                labels={"synthetic": "effort"},
            ),
            source=Take.Source.SYNTHETIC,
        )
        if annotate:
            rated = np.flatnonzero(np.isfinite(target).all(axis=1))
            values = {f: float(np.clip(target[rated[0], k], -1, 1)) for k, f in enumerate(FACTORS)}
            laban_services.create_annotation(
                annotator=expert,
                take=take,
                data={"start_frame": int(rated[0]), "end_frame": int(rated[-1]) + 1, **values},
            )
        takes.append(take)
    return takes


@pytest.fixture
def annotated(db):
    return store_synthetic_effort()


def test_effort_train_learns_the_known_effort_and_beats_nothing_less_than_the_prior(
    researcher, annotated
):
    job = submit(researcher, "effort_train", takes=[t.pk for t in annotated])
    assert job.state == "succeeded", job.error
    result = job.result
    assert set(result["cv"]) == set(FACTORS) and set(result["baseline"]) == set(FACTORS)
    for factor in FACTORS:
        assert set(result["cv"][factor]) >= {"spearman", "r2", "sign_accuracy", "n_frames"}
    assert result["n_takes"] == len(annotated) and result["n_annotated_frames"] > 0
    row = TrainedModel.objects.get(pk=result["model"])
    assert row.algorithm == "effort" and row.params["kind"] == "learned"
    assert len(result["prior"]["descriptor_correlation"]) == 4


def test_effort_train_refusals_are_400s_and_store_nothing(researcher, annotated):
    bare = store_synthetic_effort(2, seed=9, annotate=False)
    markers_only = Take.objects.create(
        name="markers", kind=Take.Kind.MARKERS, frame_count=10, fps=100.0
    )
    cases = {
        "unannotated take": {"takes": [annotated[0].pk, bare[0].pk, annotated[1].pk]},
        "too few takes": {"takes": [annotated[0].pk, annotated[1].pk]},
        "marker-only take": {"takes": [t.pk for t in annotated[:3]] + [markers_only.pk]},
        "unknown region": {"takes": [t.pk for t in annotated], "region": "tail"},
        "unknown algorithm": {"takes": [t.pk for t in annotated], "algorithm": "magic"},
    }
    for name, params in cases.items():
        response = researcher.post("/api/jobs/", {"type": "effort_train", "params": params})
        assert_error_shape(response, 400), name
    assert not Job.objects.exists() and not TrainedModel.objects.exists()


def test_a_factor_that_never_varies_is_refused(researcher, annotated):
    EffortAnnotation.objects.update(flow=0.5)
    response = researcher.post(
        "/api/jobs/", {"type": "effort_train", "params": {"takes": [t.pk for t in annotated]}}
    )
    error = assert_error_shape(response, 400)
    assert "flow never varies" in error["message"]


def test_an_open_panel_is_refused_and_a_closed_one_is_its_consensus(researcher, annotated):
    panel = Panel.objects.create(name="p")
    panel.takes.set(annotated)
    response = researcher.post(
        "/api/jobs/",
        {"type": "effort_train", "params": {"takes": [t.pk for t in annotated], "panel": panel.pk}},
    )
    assert "still open" in assert_error_shape(response, 400)["message"]
    EffortAnnotation.objects.update(panel=panel)
    Panel.objects.filter(pk=panel.pk).update(is_open=False)
    job = submit(researcher, "effort_train", takes=[t.pk for t in annotated], panel=panel.pk)
    assert job.state == "succeeded", job.error


def test_the_prior_needs_no_annotations(researcher):
    takes = store_synthetic_effort(3, annotate=False)
    job = submit(researcher, "effort_train", takes=[t.pk for t in takes], algorithm="prior")
    assert job.state == "succeeded", job.error
    assert job.result["kind"] == "prior" and job.result["n_takes"] == 3
    assert TrainedModel.objects.get(pk=job.result["model"]).name == "effort prior"


def test_effort_predict_stores_a_machine_suggestion_not_an_annotation(researcher, annotated, users):
    before = EffortAnnotation.objects.count()
    job = submit(researcher, "effort_predict", take=annotated[0].pk)
    assert job.state == "succeeded", job.error
    assert EffortAnnotation.objects.count() == before  # never an expert annotation
    suggestion = EffortSuggestion.objects.get(pk=job.result["suggestion"])
    assert suggestion.frames == annotated[0].frame_count
    assert job.result["model"]["name"] == "effort prior"  # no learned model yet
    from rest_framework.test import APIClient

    expert = APIClient()
    expert.force_authenticate(users["laban_expert"])
    body = expert.get(f"/api/takes/{annotated[0].pk}/effort/").json()
    (shown,) = body["suggestions"]
    assert shown["model_name"] == "effort prior" and len(shown["curves"]["time"]) == shown["frames"]
    agreement = expert.get(f"/api/takes/{annotated[0].pk}/agreement/").json()
    assert agreement["annotators"] == ["synthetic-rule-3"]  # the model is not an annotator


def test_effort_edit_makes_a_take_that_records_its_source_model_and_knobs(researcher, annotated):
    job = submit(researcher, "effort_edit", take=annotated[0].pk, time=1.0)
    assert job.state == "succeeded", job.error
    result = job.result
    made = Take.objects.get(pk=result["take"])
    assert made.source == "generated" and made.provenance["source_takes"] == [annotated[0].pk]
    assert made.provenance["knobs"]["time"] == 1.0 and made.provenance["model"]
    before, after = result["predicted"]["before"], result["predicted"]["after"]
    assert after["time"] > before["time"]
    assert set(result["descriptors"]) == {"before", "after"}
    assert 1 / 3 - 1e-9 <= result["edit"]["gain_range"][0] <= result["edit"]["gain_range"][1] <= 3
    src, out = motion_services.load_motion(annotated[0]), motion_services.load_motion(made)
    assert np.array_equal(src.skeleton.offsets, out.skeleton.offsets)


def test_an_effort_family_makes_one_take_per_value(researcher, annotated):
    job = submit(
        researcher, "effort_edit", take=annotated[1].pk,
        family={"factor": "weight", "values": [-1.0, 1.0]},
    )  # fmt: skip
    assert job.state == "succeeded", job.error
    members = job.result["family"]["members"]
    assert [m["value"] for m in members] == [-1.0, 1.0] and len(job.result["takes"]) == 2
    assert members[0]["predicted"]["weight"] < members[1]["predicted"]["weight"]


def test_effort_edit_bad_input_is_a_400_and_writes_nothing(researcher, annotated):
    files = set(media_files())
    takes = Take.objects.count()
    markers_only = Take.objects.create(
        name="markers", kind=Take.Kind.MARKERS, frame_count=10, fps=100.0
    )
    cases = [
        {"take": annotated[0].pk, "time": 2.5},
        {"take": annotated[0].pk, "space": "far"},
        {"take": annotated[0].pk, "model": 999999},
        {"take": markers_only.pk, "time": 1.0},
        {"take": annotated[0].pk, "family": {"factor": "mood", "values": [1]}},
        {"take": annotated[0].pk, "family": {"factor": "time", "values": [0, 1]}},
    ]
    for params in cases:
        response = researcher.post("/api/jobs/", {"type": "effort_edit", "params": params})
        assert_error_shape(response, 400)
    assert not Job.objects.exists()
    assert Take.objects.count() == takes + 1 and set(media_files()) == files


def test_the_preview_streams_the_edited_take_with_the_models_reading(researcher, annotated, users):
    url = f"/api/takes/{annotated[0].pk}/effort/preview/"
    plain = researcher.get(url)
    assert plain.status_code == 200, plain.content[:300]
    header, positions = emsf.decode(plain.content)
    assert header["effort"]["model"]["name"] == "effort prior"
    turned = researcher.get(url, {"time": 1.5})
    header2, positions2 = emsf.decode(turned.content)
    after = header2["effort"]["predicted"]["after"]
    assert after["time"] > header2["effort"]["predicted"]["before"]["time"]
    assert positions2.shape[0] != positions.shape[0] or not np.allclose(positions2, positions)
    assert_error_shape(researcher.get(url, {"time": 9}), 400)
    assert_error_shape(researcher.get(url, {"tempo": 1}), 400)
    from rest_framework.test import APIClient

    viewer = APIClient()
    viewer.force_authenticate(users["viewer"])
    assert_error_shape(viewer.get(url), 403)


def test_a_job_that_names_a_vanished_model_fails_clearly(researcher, annotated):
    trained = submit(researcher, "effort_train", takes=[t.pk for t in annotated])
    response = researcher.post(
        "/api/jobs/",
        {
            "type": "effort_edit",
            "params": {"take": annotated[0].pk, "model": trained.result["model"]},
        },
    )
    TrainedModel.objects.filter(pk=trained.result["model"]).delete()
    job = run(response.json()["job"])
    assert job.state == "failed" and job.error


def test_a_survey_of_an_effort_family_recovers_the_experts_slope(researcher, annotated):
    """The loop closes (7.5): a campaign from an effort_edit family asks about the turned
    factor with the unedited take as control; scripted experts who prefer the edit as the
    more Sudden one with probability logistic(1.5 v) give a slope whose CI excludes 0."""
    from rest_framework.test import APIClient

    from surveys.models import Campaign, Question, Serve

    family = submit(
        researcher, "effort_edit", take=annotated[2].pk,
        family={"factor": "time", "values": [-2.0, -1.0, 1.0, 2.0]},
    )  # fmt: skip
    assert family.state == "succeeded", family.error
    response = researcher.post(
        "/api/surveys/",
        {"name": "knob check", "effort_job": family.pk, "questions_per_segment": 12},
    )
    assert response.status_code == 201, response.json()
    body = response.json()
    assert body["factor"] == "time" and body["pole"] == "sudden"
    assert body["alphas"] == [-2.0, -1.0, 1.0, 2.0] and body["controls"] == "low"
    generation = run(body["job"])
    assert generation.state == "succeeded", generation.error
    campaign = Campaign.objects.get(pk=body["id"])
    clip_takes = {c.alpha: c.take for c in campaign.segments.get().clips.all()}
    assert set(clip_takes) == {-2.0, -1.0, 0.0, 1.0, 2.0}
    assert clip_takes[0.0].provenance["effort_take"] == annotated[2].pk  # the control
    rng = np.random.default_rng(7)
    for name in ("e1", "e2", "e3"):
        expert = APIClient()
        user = make_user("laban_expert", f"expert-{name}")
        expert.force_authenticate(user)
        while (r := expert.get(f"/api/surveys/{campaign.pk}/next/")).status_code != 204:
            q = r.json()
            question = Question.objects.get(pk=q["id"])
            generated_left = Serve.objects.get(question=question, expert=user).generated_on_left
            if question.kind == Question.Kind.COMPARISON:
                prefer = rng.random() < 1 / (1 + np.exp(-1.5 * question.alpha))
            else:
                prefer = rng.random() < 0.5
            side = "left" if prefer == generated_left else "right"
            answer = expert.post(
                f"/api/surveys/{campaign.pk}/responses/", {"question": q["id"], "choice": side}
            )
            assert answer.status_code in (200, 201), answer.json()
    report = researcher.get(f"/api/surveys/{campaign.pk}/analysis/").json()
    fit = report["psychometric"]["low"]
    lo, hi = fit["slope_ci95"]
    assert fit["slope"] > 0 and lo > 0 and hi > lo, fit


def test_an_effort_campaign_refuses_edits_that_turn_several_factors(researcher, annotated):
    job = submit(researcher, "effort_edit", take=annotated[0].pk, time=1.0, weight=1.0)
    response = researcher.post("/api/surveys/", {"name": "mixed", "effort_job": job.pk})
    assert "exactly one" in assert_error_shape(response, 400)["message"]
    response = researcher.post("/api/surveys/", {"name": "none", "effort_job": 987654})
    assert_error_shape(response, 400)
    response = researcher.post(
        "/api/surveys/", {"name": "both", "effort_job": job.pk, "low_take": annotated[0].pk}
    )
    assert_error_shape(response, 400)


# ------------------------------------------------ real data: Bandai Namco takes, fixture labels

#: TEST FIXTURE, not expert data: the Effort this test annotates on each Bandai Namco style
#: (space, weight, time, flow), a plausible Laban reading of the style's name written once for
#: the test. Written through the API as one whole-take annotation per take.
STYLE_EFFORT = {
    "active": (0.3, 0.3, 0.6, -0.3),
    "angry": (0.6, 0.8, 0.7, 0.6),
    "childish": (-0.4, -0.4, 0.4, -0.6),
    "chimpira": (-0.3, 0.5, 0.2, -0.2),
    "feminine": (-0.3, -0.6, -0.2, -0.2),
    "giant": (0.2, 0.9, -0.6, 0.3),
    "happy": (-0.2, -0.5, 0.4, -0.7),
    "masculinity": (0.5, 0.7, 0.0, 0.3),
    "musical": (-0.5, -0.3, 0.1, -0.6),
    "normal": (0.0, 0.0, 0.0, 0.0),
    "not-confident": (-0.7, -0.5, -0.3, 0.5),
    "old": (-0.3, -0.4, -0.8, 0.6),
    "proud": (0.7, 0.4, -0.2, 0.4),
    "sad": (-0.5, -0.7, -0.7, 0.3),
    "tired": (-0.4, -0.6, -0.7, -0.1),
}
BANDAI_1 = "bandai-namco-motiondataset-1/data/dataset-1_{}_*.bvh"


@pytest.mark.data
def test_on_real_takes_the_learned_model_beats_the_descriptor_prior(researcher, motion_data_dir):
    from rest_framework.test import APIClient

    from tests.conftest import data_files

    paths = [p for c in ("walk", "bow", "byebye") for p in data_files(BANDAI_1.format(c))]
    if len(paths) < 40:
        pytest.fail(f"expected the Bandai Namco dataset-1 takes under {motion_data_dir}")
    expert = APIClient()
    expert.force_authenticate(make_user("laban_expert", "fixture-annotator"))
    takes = []
    for path in paths:
        _, content, style, _ = path.stem.split("_")
        take = motion_services.import_motion_path(
            path=path, meta=motion_services.TakeMeta(content=content, style=style)
        )
        values = dict(zip(FACTORS, STYLE_EFFORT[style], strict=True))
        response = expert.post(
            "/api/annotations/",
            {"take": take.pk, "start_frame": 0, "end_frame": take.frame_count, **values,
             "comment": "test fixture (style rule), not expert data"},
        )  # fmt: skip
        assert response.status_code == 201, response.json()
        takes.append(take)
    job = submit(researcher, "effort_train", takes=[t.pk for t in takes])
    assert job.state == "succeeded", job.error
    cv, prior = job.result["cv"], job.result["baseline"]
    print({f: (round(cv[f]["spearman"], 3), round(prior[f]["spearman"], 3)) for f in FACTORS})
    # Measured: learned 0.35 / 0.54 / 0.44 (weight, time, flow) against the prior's 0.23 / 0.38 /
    # 0.19; Space, read here from the wrists' path directness, is not learnt from these labels
    # (-0.11 against 0.02): the style names say little about the paths of a walk or a bow.
    better = [f for f in FACTORS if cv[f]["spearman"] > prior[f]["spearman"]]
    assert {"weight", "time", "flow"} <= set(better), better
    mean = sum(cv[f]["spearman"] for f in FACTORS) / 4
    assert mean > sum(prior[f]["spearman"] for f in FACTORS) / 4 + 0.05


def test_a_preview_with_no_model_and_too_few_takes_is_a_409(researcher):
    (take,) = store_synthetic_effort(1, annotate=False)
    response = researcher.get(f"/api/takes/{take.pk}/effort/preview/", {"time": 1})
    error = assert_error_shape(response, 409, "no_effort_model")
    assert "two takes" in error["message"] and not TrainedModel.objects.exists()


@pytest.mark.database  # a JSON-field lookup through a many-to-many, on each database
def test_an_expert_in_an_open_panel_sees_no_suggestion_learnt_from_that_take(researcher, annotated):
    """Blinding: a learned model's reading of a take it was trained on carries the other
    experts' annotations of it, so while the take is in an open panel its experts do not see it
    (the prior's reading, trained on no annotation, stays visible)."""
    from rest_framework.test import APIClient

    trained = submit(researcher, "effort_train", takes=[t.pk for t in annotated])
    submit(researcher, "effort_predict", take=annotated[0].pk, model=trained.result["model"])
    submit(researcher, "effort_predict", take=annotated[0].pk, model="prior")
    expert_user = make_user("laban_expert", "panel-member")
    panel = Panel.objects.create(name="blind")
    panel.takes.add(annotated[0])
    panel.experts.add(expert_user)
    expert = APIClient()
    expert.force_authenticate(expert_user)
    url = f"/api/takes/{annotated[0].pk}/effort/"
    shown = [s["model_name"] for s in expert.get(url).json()["suggestions"]]
    assert shown == ["effort prior"]
    assert len(researcher.get(url).json()["suggestions"]) == 2
    Panel.objects.filter(pk=panel.pk).update(is_open=False)
    assert len(expert.get(url).json()["suggestions"]) == 2
