"""A researcher previews a campaign (nothing stored), and each expert's own progress
(``my_progress``) on the campaign representation."""

from __future__ import annotations

import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext

from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from surveys.models import Campaign, Clip, Question, Response, Serve, SurveySegment

from .conftest import assert_error_shape, client_of, make_user

pytestmark = [pytest.mark.django_db, pytest.mark.database]


@pytest.fixture
def takes(db) -> tuple[Take, Take]:
    def make(name: str) -> Take:
        return motion_services.create_take_from_motion(
            motion=synthetic.phrase("wave", seconds=0.5),
            meta=motion_services.TakeMeta(name=name),
            source=Take.Source.SYNTHETIC,
        )

    return make("synthetic generated"), make("synthetic control")


def small_campaign(takes, questions: int, state: str = Campaign.State.READY) -> Campaign:
    generated, control = takes
    campaign = Campaign.objects.create(
        name=f"{questions} questions",
        low_take=control,
        high_take=control,
        alphas=[0.5],
        factor="weight",
        pole="strong",
        state=state,
    )
    seg = SurveySegment.objects.create(
        campaign=campaign,
        name="s",
        low_start=0,
        low_end=10,
        high_start=0,
        high_end=10,
        factor="weight",
        pole="strong",
    )
    gen = Clip.objects.create(segment=seg, alpha=0.5, take=generated)
    ctl = Clip.objects.create(segment=seg, alpha=1.0, take=control)
    Question.objects.bulk_create(
        Question(
            campaign=campaign,
            segment=seg,
            generated=gen,
            control=ctl,
            control_kind="high",
            alpha=0.5,
            factor="weight",
            pole="strong",
            repetition=i,
        )
        for i in range(questions)
    )
    return campaign


def answer(client, campaign: Campaign, choice: str = "left") -> int:
    q = client.get(f"/api/surveys/{campaign.pk}/next/").json()
    r = client.post(
        f"/api/surveys/{campaign.pk}/responses/", {"question": q["id"], "choice": choice}
    )
    assert r.status_code == 201, r.json()
    return q["id"]


def test_a_researcher_steps_through_every_question_and_nothing_is_stored(takes, researcher):
    campaign = small_campaign(takes, 5)
    seen = []
    for position in range(5):
        r = researcher.get(
            f"/api/surveys/{campaign.pk}/next/", {"preview": 1, "position": position}
        )
        assert r.status_code == 200, r.json()
        q = r.json()
        # what an expert is sent, and that it is a preview
        assert {"id", "left", "right", "prompt", "answered", "total", "remaining"} <= set(q)
        assert (q["preview"], q["position"], q["total"], q["answered"]) == (
            True,
            position,
            5,
            position,
        )
        assert {q["left"], q["right"]} == {t.pk for t in takes}
        seen.append(q["id"])
    assert sorted(seen) == sorted(campaign.questions.values_list("id", flat=True))
    assert (
        researcher.get(
            f"/api/surveys/{campaign.pk}/next/", {"preview": 1, "position": 5}
        ).status_code
        == 204
    )
    # the same position gives the same pair and sides (a preview is stable)
    again = researcher.get(f"/api/surveys/{campaign.pk}/next/", {"preview": 1, "position": 2})
    assert again.json()["id"] == seen[2]
    # answering from the preview is refused with the reason, and nothing is written
    refused = assert_error_shape(
        researcher.post(
            f"/api/surveys/{campaign.pk}/responses/", {"question": seen[0], "choice": "left"}
        ),
        403,
    )
    assert "answers are not recorded" in refused["message"]
    assert Serve.objects.count() == 0 and Response.objects.count() == 0
    # so a previewed campaign can still be generated again: no expert has seen it
    campaign.check_regenerable()


def test_an_admin_previews_too_and_a_closed_campaign_can_be_previewed(takes, client_for):
    campaign = small_campaign(takes, 3, state=Campaign.State.CLOSED)
    r = client_for("admin").get(f"/api/surveys/{campaign.pk}/next/?preview=1")
    assert r.status_code == 200 and r.json()["position"] == 0
    assert Serve.objects.count() == 0


def test_experts_and_viewers_cannot_preview(takes, client_for):
    campaign = small_campaign(takes, 3)
    for role in ("laban_expert", "viewer"):
        body = assert_error_shape(
            client_for(role).get(f"/api/surveys/{campaign.pk}/next/?preview=1"), 403
        )
        assert "researchers and admins" in body["message"]
    assert Serve.objects.count() == 0
    # and a researcher still cannot take the survey as an expert (no ?preview)
    assert_error_shape(client_for("researcher").get(f"/api/surveys/{campaign.pk}/next/"), 403)


def test_an_expert_is_still_not_told_the_sources(takes):
    campaign = small_campaign(takes, 2)
    expert = client_of(make_user("laban_expert", "blind"))
    body = expert.get(f"/api/surveys/{campaign.pk}/").json()
    assert not {"low_take", "high_take", "segment_list", "job", "effort_jobs"} & set(body)


@pytest.mark.parametrize(
    ("query", "status"),
    [
        ("preview=1&position=-1", 400),
        ("preview=1&position=x", 400),
        ("preview=1&position=2.5", 400),
        ("preview=1&position=%C2%B2", 400),  # a digit to str.isdigit, not to int()
    ],
)
def test_a_bad_preview_position_is_a_400_naming_it(takes, researcher, query, status):
    campaign = small_campaign(takes, 2)
    body = assert_error_shape(researcher.get(f"/api/surveys/{campaign.pk}/next/?{query}"), status)
    assert "position" in body["fields"]


def test_a_campaign_still_generating_cannot_be_previewed(takes, researcher):
    campaign = small_campaign(takes, 0, state=Campaign.State.GENERATING)
    assert_error_shape(
        researcher.get(f"/api/surveys/{campaign.pk}/next/?preview=1"), 409, "campaign_not_ready"
    )


def test_my_progress_counts_the_requesting_experts_own_answers(takes):
    campaign = small_campaign(takes, 4)
    first = client_of(make_user("laban_expert", "first"))
    other = client_of(make_user("laban_expert", "other"))
    answer(other, campaign)
    for _ in range(3):
        answer(first, campaign, "cannot_tell")
    url = f"/api/surveys/{campaign.pk}/"
    assert first.get(url).json()["my_progress"] == {"answered": 3, "total": 4, "finished": False}
    listed = first.get("/api/surveys/").json()["results"][0]
    assert listed["my_progress"] == {"answered": 3, "total": 4, "finished": False}
    assert other.get(url).json()["my_progress"] == {"answered": 1, "total": 4, "finished": False}
    answer(first, campaign)
    assert first.get(url).json()["my_progress"] == {"answered": 4, "total": 4, "finished": True}


def test_my_progress_is_null_for_users_who_are_not_laban_experts(takes, client_for):
    campaign = small_campaign(takes, 2)
    for role in ("researcher", "viewer"):
        assert client_for(role).get(f"/api/surveys/{campaign.pk}/").json()["my_progress"] is None
    # admins hold every role, the expert's too (they may answer): they get theirs
    admin = client_for("admin").get(f"/api/surveys/{campaign.pk}/").json()["my_progress"]
    assert admin == {"answered": 0, "total": 2, "finished": False}


def test_a_campaign_with_no_questions_yet_is_not_finished(takes):
    campaign = small_campaign(takes, 0, state=Campaign.State.GENERATING)
    expert = client_of(make_user("laban_expert", "early"))
    progress = expert.get(f"/api/surveys/{campaign.pk}/").json()["my_progress"]
    assert progress == {"answered": 0, "total": 0, "finished": False}


def test_the_list_counts_progress_in_one_query_however_many_campaigns(takes):
    expert = client_of(make_user("laban_expert", "counter"))
    small_campaign(takes, 2)

    captured_last: list = []

    def queries() -> int:
        with CaptureQueriesContext(connection) as captured:
            assert expert.get("/api/surveys/").status_code == 200
        captured_last[:] = captured.captured_queries
        return len(captured)

    queries()  # the first request also reads the user's roles
    one = queries()
    for n in (3, 4, 5, 6):
        answer(expert, small_campaign(takes, n))
    assert queries() == one, "\n".join(q["sql"][:300] for q in captured_last)
    rows = expert.get("/api/surveys/").json()["results"]
    assert sorted((r["my_progress"]["answered"], r["questions"]) for r in rows) == [
        (0, 2),
        (1, 3),
        (1, 4),
        (1, 5),
        (1, 6),
    ]
