"""Pairwise survey: campaign generation, serving, responses, rules and analysis."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from django.db import connection

from learning.models import Job
from motionlab import rotations, synthetic
from motionlab.laban import interpolation
from motions import services as motion_services
from motions.models import Take
from surveys.models import Campaign, Clip, Question, Response

from .conftest import assert_error_shape, make_user

pytestmark = pytest.mark.django_db


def synthetic_take(level: str, seed: int) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase(
            "punch", intensity=0.5 if level == "low" else 1.5, seconds=2.0, seed=seed
        ),
        meta=motion_services.TakeMeta(name=f"synthetic punch {level}", intensity=level),
        source=Take.Source.SYNTHETIC,
        provenance={"units": "cm"},  # as the demo's synthetic takes
    )


def run(job_id: int) -> Job:
    from jobs.tasks import run_job

    run_job(job_id)
    return Job.objects.get(pk=job_id)


@pytest.fixture
def pair(db):
    return synthetic_take("low", 1), synthetic_take("high", 2)


@pytest.fixture
def campaign(researcher, pair, django_capture_on_commit_callbacks):
    low, high = pair
    with django_capture_on_commit_callbacks(execute=True):
        response = researcher.post(
            "/api/surveys/",
            {
                "name": "punch weight",
                "low_take": low.pk,
                "high_take": high.pk,
                "alphas": [-1.0, 0.0, 0.5, 1.0, 2.0],
                "controls": "both",
                "questions_per_segment": 2,
                "factor": "weight",
                "pole": "strong",
                "segments": [
                    {"name": "first half", "low_range": [0, 30], "high_range": [0, 30]},
                    {
                        "name": "second half",
                        "low_range": [30, 60],
                        "high_range": [30, 60],
                        "factor": "time",
                        "pole": "sudden",
                    },
                ],
            },
        )
    assert response.status_code == 201, response.json()
    body = response.json()
    job = run(body["job"])
    assert job.state == "succeeded", job.error
    return Campaign.objects.get(pk=body["id"])


def test_creating_a_campaign_generates_clips_and_questions(campaign):
    assert campaign.state == "ready"
    assert Clip.objects.filter(segment__campaign=campaign).count() == 2 * 5
    # per segment: 5 alphas x 2 controls minus the 2 self-pairs, x 2 repetitions, + 2 checks
    assert Question.objects.filter(campaign=campaign).count() == 2 * ((5 * 2 - 2) * 2 + 2)
    second = campaign.segments.get(name="second half")
    assert set(second.questions.values_list("factor", "pole")) == {("time", "sudden")}
    clip = Clip.objects.filter(segment=second).first()
    assert clip.take.source == "generated" and clip.take.provenance["campaign"] == campaign.pk
    # Clips keep their sources' unit, so a clip and its control are drawn at one scale.
    assert clip.take.provenance["units"] == "cm"


def test_clips_at_alpha_0_and_1_equal_the_aligned_low_and_high_takes(campaign, pair):
    low, high = (motion_services.load_motion(t) for t in pair)
    seg = campaign.segments.get(name="first half")
    lo = interpolation.interpolate(
        *[_cut(m, 0, 30) for m in (low, high)], [0.0, 1.0], timing="aligned"
    )
    alignment = interpolation.align_takes(_cut(low, 0, 30), _cut(high, 0, 30))
    path = np.asarray(alignment.path)
    at0 = motion_services.load_motion(Clip.objects.get(segment=seg, alpha=0.0).take)
    at1 = motion_services.load_motion(Clip.objects.get(segment=seg, alpha=1.0).take)
    assert np.max(rotations.distance(at0.rotations, low.rotations[path[:, 0]])) < 1e-6
    assert np.max(rotations.distance(at1.rotations, high.rotations[path[:, 1]])) < 1e-6
    assert np.max(rotations.distance(at0.rotations, lo[0].rotations)) < 1e-6


def _cut(m, a, b):
    from motionlab.kinematics import Motion

    return Motion(
        skeleton=m.skeleton,
        frame_time=m.frame_time,
        rotations=m.rotations[a:b],
        translations=m.translations[a:b],
    )


@pytest.fixture
def expert():
    from rest_framework.test import APIClient

    client = APIClient()
    user = make_user("laban_expert", "expert1")
    client.force_authenticate(user)
    client.user = user
    return client


def test_an_expert_answers_every_question_then_gets_204(campaign, expert):
    total = Question.objects.filter(campaign=campaign).count()
    seen = set()
    for _ in range(total):
        q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
        assert {"id", "left", "right", "prompt"} <= set(q)
        assert "generated" not in str(q).lower()  # never says which side is generated
        assert q["prompt"].startswith("Which animation better demonstrates")
        seen.add(q["id"])
        r = expert.post(
            f"/api/surveys/{campaign.pk}/responses/",
            {"question": q["id"], "choice": "left", "response_ms": 900},
        )
        assert r.status_code == 201, r.json()
    assert len(seen) == total
    assert expert.get(f"/api/surveys/{campaign.pk}/next/").status_code == 204


def test_the_order_and_sides_are_randomised_per_expert_and_stable(campaign, expert):
    from rest_framework.test import APIClient

    other = APIClient()
    other.force_authenticate(make_user("laban_expert", "expert2"))
    firsts = [
        expert.get(f"/api/surveys/{campaign.pk}/next/?ahead={i}").json()["id"] for i in range(8)
    ]
    again = [
        expert.get(f"/api/surveys/{campaign.pk}/next/?ahead={i}").json()["id"] for i in range(8)
    ]
    theirs = [
        other.get(f"/api/surveys/{campaign.pk}/next/?ahead={i}").json()["id"] for i in range(8)
    ]
    assert firsts == again  # resumable: the same order every time
    assert firsts != theirs
    from surveys.models import Serve

    sides = set(
        Serve.objects.filter(question__campaign=campaign).values_list(
            "generated_on_left", flat=True
        )
    )
    assert sides == {True, False}


def test_response_rules(campaign, expert, researcher):
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    url = f"/api/surveys/{campaign.pk}/responses/"
    assert expert.post(url, {"question": q["id"], "choice": "right"}).status_code == 201
    assert_error_shape(expert.post(url, {"question": q["id"], "choice": "left"}), 409)
    unserved = (
        Question.objects.filter(campaign=campaign)
        .exclude(pk=q["id"])
        .exclude(serves__expert=expert.user)
        .first()
    )
    assert_error_shape(
        expert.post(url, {"question": unserved.pk, "choice": "left"}), 400, "not_served"
    )
    assert_error_shape(expert.post(url, {"question": q["id"], "choice": "both"}), 400)
    assert_error_shape(researcher.post(url, {"question": q["id"], "choice": "left"}), 403)
    assert_error_shape(researcher.get(f"/api/surveys/{campaign.pk}/next/"), 403)
    assert Response.objects.count() == 1


@pytest.mark.django_db(transaction=True)
def test_two_concurrent_identical_responses_store_exactly_one(
    researcher, pair, django_capture_on_commit_callbacks
):
    from django.contrib.auth.models import Group
    from rest_framework.test import APIClient

    for name in ("viewer", "laban_expert", "researcher", "admin"):
        Group.objects.get_or_create(name=name)
    low, high = pair
    with django_capture_on_commit_callbacks(execute=True):
        body = researcher.post(
            "/api/surveys/",
            {
                "name": "race",
                "low_take": low.pk,
                "high_take": high.pk,
                "alphas": [0.0, 1.0, 2.0],
                "factor": "weight",
                "pole": "strong",
                "attention_checks": False,
            },
        ).json()
    run(body["job"])
    user = make_user("laban_expert", "racer")
    client = APIClient()
    client.force_authenticate(user)
    q = client.get(f"/api/surveys/{body['id']}/next/").json()
    statuses: list[int] = []
    barrier = threading.Barrier(2)

    def post() -> None:
        c = APIClient()
        c.force_authenticate(user)
        barrier.wait()
        statuses.append(
            c.post(
                f"/api/surveys/{body['id']}/responses/", {"question": q["id"], "choice": "left"}
            ).status_code
        )
        connection.close()

    threads = [threading.Thread(target=post) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(statuses) == [201, 409]
    assert Response.objects.filter(question_id=q["id"]).count() == 1


def test_bad_campaigns_are_refused_and_create_nothing(researcher, pair):
    low, high = pair
    base = {
        "name": "x",
        "low_take": low.pk,
        "high_take": high.pk,
        "factor": "weight",
        "pole": "strong",
    }
    for bad in (
        {"pole": "sudden"},
        {"factor": "speed"},
        {"alphas": [0, 3]},
        {"segments": [{"name": "s", "low_range": [0, 999], "high_range": [0, 10]}]},
    ):
        assert_error_shape(researcher.post("/api/surveys/", {**base, **bad}), 400)
    assert not Campaign.objects.exists() and not Job.objects.exists()


def test_analysis_reports_rates_strengths_fits_and_experts(campaign, expert, researcher):
    rng = np.random.default_rng(0)
    from surveys.models import Serve

    while True:
        r = expert.get(f"/api/surveys/{campaign.pk}/next/")
        if r.status_code == 204:
            break
        q = r.json()
        question = Question.objects.get(pk=q["id"])
        serve = Serve.objects.get(question=question, expert=expert.user)
        # a simulated expert who prefers the generated side more as alpha grows
        prefer = rng.random() < 1 / (1 + np.exp(-2 * (question.alpha - 0.5)))
        side = "left" if prefer == serve.generated_on_left else "right"
        expert.post(
            f"/api/surveys/{campaign.pk}/responses/",
            {"question": q["id"], "choice": side, "response_ms": 1200},
        )
    report = researcher.get(f"/api/surveys/{campaign.pk}/analysis/").json()
    assert report["responses"] == Question.objects.filter(campaign=campaign).count()
    row = report["rates"][0]
    assert {"factor", "pole", "control", "alpha", "rate", "ci95"} <= set(row)
    assert 0 <= row["ci95"][0] <= row["ci95"][1] <= 1
    assert set(report["bradley_terry"]) >= {"-1", "2"}
    assert report["experts"][0]["attention_checks"] == 4
    csv_lines = researcher.get(f"/api/surveys/{campaign.pk}/export/").content.decode().splitlines()
    assert len(csv_lines) == report["responses"] + 1
    assert_error_shape(expert.get(f"/api/surveys/{campaign.pk}/analysis/"), 403)


def test_experts_cannot_look_up_which_survey_clip_is_generated(campaign, expert, researcher):
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    for side in ("left", "right"):
        assert_error_shape(expert.get(f"/api/takes/{q[side]}/"), 404)
        assert expert.get(f"/api/takes/{q[side]}/frames/").status_code == 200
    listed = {t["id"] for t in expert.get("/api/takes/", {"page_size": 500}).json()["results"]}
    assert q["left"] not in listed and q["right"] not in listed
    assert researcher.get(f"/api/takes/{q['left']}/").status_code == 200


def test_experts_are_not_told_which_takes_a_campaign_compares(campaign, expert, researcher):
    """The experts' survey list linked the campaign's low and high takes, so an expert could
    study the sources before the blind comparison."""
    hidden = {"low_take", "high_take", "segment_list", "job"}
    for body in (
        expert.get(f"/api/surveys/{campaign.pk}/").json(),
        expert.get("/api/surveys/").json()["results"][0],
    ):
        assert not hidden & set(body) and body["name"] == "punch weight"
    assert hidden <= set(researcher.get(f"/api/surveys/{campaign.pk}/").json())


def test_a_closed_campaign_refuses_answers_even_to_a_question_already_on_screen(
    campaign, expert, researcher
):
    # The expert's page shows a pair served while the campaign was ready ...
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    url = f"/api/surveys/{campaign.pk}/responses/"
    assert expert.post(url, {"question": q["id"], "choice": "left"}).status_code == 201
    following = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    # ... when the campaign closes: the answer is refused with its own code (not the
    # "already answered" conflict a page may treat as saved), and nothing is stored.
    Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.CLOSED)
    refused = expert.post(url, {"question": following["id"], "choice": "right"})
    assert_error_shape(refused, 409, "campaign_closed")
    assert "closed" in refused.json()["error"]["message"]
    assert_error_shape(expert.get(f"/api/surveys/{campaign.pk}/next/"), 409, "campaign_closed")
    assert Response.objects.filter(question__campaign=campaign).count() == 1
    # the results stay readable to the researcher
    assert researcher.get(f"/api/surveys/{campaign.pk}/analysis/").json()["responses"] == 1


def test_a_researcher_closes_a_campaign_through_the_api_and_it_stays_closed(
    campaign, expert, researcher, client_for
):
    """POST /api/surveys/{id}/close/: researchers and admins only; the first close time is
    kept; answers stop and the analysis stays."""
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    url = f"/api/surveys/{campaign.pk}/responses/"
    assert expert.post(url, {"question": q["id"], "choice": "left"}).status_code == 201
    close = f"/api/surveys/{campaign.pk}/close/"
    assert_error_shape(expert.post(close), 403)
    assert_error_shape(client_for("viewer").post(close), 403)
    assert Campaign.objects.get(pk=campaign.pk).state == Campaign.State.READY
    first = researcher.post(close)
    assert first.status_code == 200, first.content
    body = first.json()
    assert body["state"] == "closed" and body["closed_at"]
    again = researcher.post(close).json()
    assert again["closed_at"] == body["closed_at"]  # closing twice keeps the first time
    following = expert.get(f"/api/surveys/{campaign.pk}/next/")
    assert_error_shape(following, 409, "campaign_closed")
    assert researcher.get(f"/api/surveys/{campaign.pk}/analysis/").json()["responses"] == 1


def test_a_campaign_still_generating_cannot_be_closed(campaign, researcher):
    Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.GENERATING)
    error = assert_error_shape(researcher.post(f"/api/surveys/{campaign.pk}/close/"), 409)
    assert "generating" in error["message"]
    assert Campaign.objects.get(pk=campaign.pk).closed_at is None


def test_a_second_answer_to_one_question_is_a_conflict_not_a_closed_campaign(campaign, expert):
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    url = f"/api/surveys/{campaign.pk}/responses/"
    assert expert.post(url, {"question": q["id"], "choice": "left"}).status_code == 201
    assert_error_shape(expert.post(url, {"question": q["id"], "choice": "left"}), 409, "conflict")


def test_a_bad_segment_names_its_problem_in_the_field_errors_the_form_shows(researcher, pair):
    low, high = pair
    base = {"name": "x", "low_take": low.pk, "high_take": high.pk, "factor": "weight"}
    out_of_take = {"name": "s", "low_range": [0, 999], "high_range": [0, 10]}
    error = assert_error_shape(
        researcher.post("/api/surveys/", {**base, "pole": "strong", "segments": [out_of_take]}),
        400,
    )
    (message,) = error["fields"]["segments"]
    assert f"within [0, {low.frame_count}]" in message and "low_range" in message
    unnamed = {"low_range": [0, 10], "high_range": [0, 10]}
    error = assert_error_shape(
        researcher.post("/api/surveys/", {**base, "pole": "strong", "segments": [unnamed]}), 400
    )
    assert error["fields"]["segments"] == ["segment 1 needs a name"]


def test_the_csv_export_keeps_a_response_time_of_zero(campaign, expert, researcher):
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    expert.post(
        f"/api/surveys/{campaign.pk}/responses/",
        {"question": q["id"], "choice": "left", "response_ms": 0},
    )
    import csv
    import io

    rows = list(
        csv.DictReader(
            io.StringIO(researcher.get(f"/api/surveys/{campaign.pk}/export/").content.decode())
        )
    )
    assert [r["response_ms"] for r in rows] == ["0"]
