"""Survey safety: campaign size bounds, no regeneration over experts' answers, blinding."""

from __future__ import annotations

import pytest
from django.test import override_settings
from rest_framework.test import APIClient

from learning.models import Job
from motions import frames as frame_format
from motions import storage
from motions.models import Take
from surveys import services as survey_services
from surveys.models import Campaign, Clip, Question, Response, Serve

from .conftest import assert_error_shape, make_user, media_files
from .test_surveys import campaign, expert, pair, run  # noqa: F401  (fixtures)

pytestmark = pytest.mark.django_db


def _base(pair):  # noqa: F811
    low, high = pair
    return {
        "name": "bounded",
        "low_take": low.pk,
        "high_take": high.pk,
        "factor": "weight",
        "pole": "strong",
    }


def _segments(n: int) -> list[dict]:
    return [{"name": f"s{i}", "low_range": [0, 10], "high_range": [0, 10]} for i in range(n)]


# ---------------------------------------------------------------------------- 1. bounds


@pytest.mark.parametrize(
    ("bad", "field"),
    [
        ({"questions_per_segment": 100_000_000}, "questions_per_segment"),
        ({"questions_per_segment": 21}, "questions_per_segment"),
        ({"questions_per_segment": 0}, "questions_per_segment"),
        ({"segments": _segments(51)}, "segments"),
        ({"alphas": [i / 8 - 2 for i in range(17)]}, "alphas"),
        ({"alphas": [0.0, 2.5]}, "alphas"),
        # each bound on its own is met, together they make 50 * 30 * 20 = 30,000 questions
        (
            {
                "segments": _segments(50),
                "alphas": [i / 4 - 2 for i in range(16)],
                "controls": "both",
                "questions_per_segment": 20,
            },
            "questions_per_segment",
        ),
        (
            {"segments": [{"name": "n" * 201, "low_range": [0, 9], "high_range": [0, 9]}]},
            "segments",
        ),
    ],
    ids=[
        "huge-reps",
        "reps-21",
        "reps-0",
        "51-segments",
        "17-alphas",
        "alpha-2.5",
        "total",
        "name",
    ],
)
def test_oversized_campaigns_are_refused_naming_the_field(researcher, pair, bad, field):  # noqa: F811
    response = researcher.post("/api/surveys/", {**_base(pair), **bad}, format="json")
    error = assert_error_shape(response, 400)
    assert field in error.get("fields", {}), error
    assert not Campaign.objects.exists() and not Job.objects.exists()


@pytest.mark.parametrize(
    ("bound", "value"), [("MAX_DTW_CELLS", 30 * 30), ("MAX_CLIP_FRAMES", 6 * 59)]
)
def test_segments_too_long_to_align_or_store_are_refused(
    researcher,
    pair,  # noqa: F811
    monkeypatch,
    bound,
    value,
):
    # The bounds are millions of frames; lowered here so that two 30-frame segments break them.
    monkeypatch.setattr(survey_services, bound, value)
    two = [
        {"name": "a", "low_range": [0, 30], "high_range": [0, 30]},
        {"name": "b", "low_range": [30, 60], "high_range": [30, 60]},
    ]
    body = {**_base(pair), "alphas": [-1.0, 0.5, 2.0, 1.0], "segments": two}
    error = assert_error_shape(researcher.post("/api/surveys/", body, format="json"), 400)
    assert "segments" in error["fields"], error
    assert not Campaign.objects.exists() and not Job.objects.exists()
    monkeypatch.setattr(survey_services, bound, value * 2)
    assert researcher.post("/api/surveys/", body, format="json").status_code == 201


def test_a_campaign_at_the_bounds_is_accepted(researcher, pair):  # noqa: F811
    body = {
        **_base(pair),
        "segments": _segments(survey_services.MAX_SEGMENTS),
        "alphas": [i / 4 - 2 for i in range(survey_services.MAX_ALPHAS)],
        "controls": "high",
        "questions_per_segment": 5,
    }
    response = researcher.post("/api/surveys/", body, format="json")
    assert response.status_code == 201, response.json()


# ---------------------------------------------------------------------------- 2. regeneration


def _regenerate(campaign, user):  # noqa: F811
    job = Job.objects.create(
        type="survey_generate", params={"campaign": campaign.pk}, created_by=user
    )
    return run(job.pk)


def _refused_regeneration(researcher, campaign, code):  # noqa: F811
    """POST /api/jobs/ for a survey_generate of ``campaign``: a 409 with ``code``, no job."""
    before = Job.objects.count()
    response = researcher.post(
        "/api/jobs/",
        {"type": "survey_generate", "params": {"campaign": campaign.pk}},
        format="json",
    )
    assert_error_shape(response, 409, code)
    assert Job.objects.count() == before


def _snapshot(campaign):  # noqa: F811
    return (
        sorted(Clip.objects.filter(segment__campaign=campaign).values_list("pk", "take_id")),
        sorted(Question.objects.filter(campaign=campaign).values_list("pk", flat=True)),
        sorted(Serve.objects.filter(question__campaign=campaign).values_list("pk", flat=True)),
        sorted(Response.objects.filter(question__campaign=campaign).values_list("pk", flat=True)),
    )


def test_the_worker_refuses_to_regenerate_a_campaign_experts_answered(
    campaign,  # noqa: F811
    expert,  # noqa: F811
    users,
    django_capture_on_commit_callbacks,
):
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    assert (
        expert.post(
            f"/api/surveys/{campaign.pk}/responses/", {"question": q["id"], "choice": "left"}
        ).status_code
        == 201
    )
    expert.get(f"/api/surveys/{campaign.pk}/next/")  # served, not yet answered
    before, files = _snapshot(campaign), media_files()
    with django_capture_on_commit_callbacks(execute=True):
        job = _regenerate(campaign, users["researcher"])
    assert job.state == "failed"
    assert "shown to experts" in job.error and "cannot be generated again" in job.error
    assert _snapshot(campaign) == before and media_files() == files
    campaign.refresh_from_db()
    assert campaign.state == "ready"
    assert expert.get(f"/api/surveys/{campaign.pk}/next/").status_code == 200


def test_an_expert_served_while_clips_are_generated_stops_the_swap_and_its_takes_go(
    campaign,  # noqa: F811
    expert,  # noqa: F811
    users,
    monkeypatch,
    django_capture_on_commit_callbacks,
):
    real = survey_services.check_regenerable
    calls = []

    def served_in_between(c, *, job=None):
        calls.append(job)
        real(c, job=job)
        if len(calls) == 1:  # passed at the start; an expert is served before the swap
            q = Question.objects.filter(campaign=c).first()
            Serve.objects.create(question=q, expert=expert.user, generated_on_left=True)

    monkeypatch.setattr(survey_services, "check_regenerable", served_in_between)
    before, takes, files = _snapshot(campaign), Take.objects.count(), media_files()
    with django_capture_on_commit_callbacks(execute=True):
        job = _regenerate(campaign, users["researcher"])
    assert len(calls) == 2 and job.state == "failed" and "shown to experts" in job.error
    clips, questions, serves, responses = _snapshot(campaign)
    assert (clips, questions, responses) == before[:2] + before[3:] and len(serves) == 1
    # the clips it had stored before the swap were discarded, files and all
    assert Take.objects.count() == takes and media_files() == files
    campaign.refresh_from_db()
    assert campaign.state == "ready"


def test_check_regenerable_refuses_with_409_once_a_question_was_served(
    campaign,  # noqa: F811
    expert,  # noqa: F811
):
    survey_services.check_regenerable(campaign)  # nothing served yet: allowed
    expert.get(f"/api/surveys/{campaign.pk}/next/")
    with pytest.raises(survey_services.ServiceError) as refused:
        survey_services.check_regenerable(campaign)
    assert refused.value.status_code == 409 and refused.value.error_code == "conflict"


def test_check_regenerable_refuses_while_another_generation_is_queued(campaign, users):  # noqa: F811
    queued = Job.objects.create(type="survey_generate", params={"campaign": campaign.pk})
    with pytest.raises(survey_services.ServiceError, match=f"job {queued.pk} is already"):
        survey_services.check_regenerable(campaign)
    survey_services.check_regenerable(campaign, job=queued)  # the job itself may run


def test_submitting_a_regeneration_of_an_answered_campaign_is_a_409(
    campaign,  # noqa: F811
    expert,  # noqa: F811
    researcher,
):
    expert.get(f"/api/surveys/{campaign.pk}/next/")
    _refused_regeneration(researcher, campaign, "conflict")


def test_regenerating_before_anyone_answered_replaces_the_clip_takes_and_their_files(
    campaign,  # noqa: F811
    users,
    django_capture_on_commit_callbacks,
):
    old = list(Clip.objects.filter(segment__campaign=campaign).select_related("take"))
    old_dirs = [storage.media_path(c.take.data_path) for c in old]
    assert all(d.exists() for d in old_dirs)
    takes_before = Take.objects.count()
    with django_capture_on_commit_callbacks(execute=True):
        job = _regenerate(campaign, users["researcher"])
    assert job.state == "succeeded", job.error
    assert not Take.objects.filter(pk__in=[c.take_id for c in old]).exists()
    assert not any(d.exists() for d in old_dirs), "old clip files left behind"
    assert Take.objects.count() == takes_before
    new = Clip.objects.filter(segment__campaign=campaign)
    assert new.count() == len(old) and all(c.take.source_job_id == job.pk for c in new)
    campaign.refresh_from_db()
    assert campaign.state == "ready" and campaign.job_id == job.pk
    assert Question.objects.filter(campaign=campaign).count() == job.result["questions"]


def test_a_clip_take_another_campaign_uses_is_kept_when_regenerating(
    campaign,  # noqa: F811
    users,
    django_capture_on_commit_callbacks,
):
    old = list(Clip.objects.filter(segment__campaign=campaign).values_list("take_id", flat=True))
    used = Take.objects.get(pk=old[0])
    Campaign.objects.create(
        name="built on a clip",
        low_take=used,
        high_take=used,
        alphas=[0.0, 1.0],
        factor="weight",
        pole="strong",
    )
    with django_capture_on_commit_callbacks(execute=True):
        job = _regenerate(campaign, users["researcher"])
    assert job.state == "succeeded", job.error
    assert list(Take.objects.filter(pk__in=old).values_list("pk", flat=True)) == [used.pk]
    assert storage.media_path(used.data_path).exists()


# ---------------------------------------------------------------------------- 3. blinding


def test_clip_take_ids_do_not_follow_alpha(campaign):  # noqa: F811
    for seg in campaign.segments.all():
        by_alpha = list(seg.clips.order_by("alpha").values_list("take_id", flat=True))
        assert by_alpha != sorted(by_alpha)


def test_question_ids_do_not_follow_alpha_control_or_kind(campaign):  # noqa: F811
    """In creation order the ids would give each question's alpha, control and repetition,
    and put the attention checks last in each segment's block."""
    kind_rank = {"comparison": 0, "identical": 1, "obvious": 2}
    rows = list(
        Question.objects.filter(campaign=campaign)
        .order_by("pk")
        .values_list("segment__order", "kind", "alpha", "control_kind", "repetition")
    )
    built = sorted(rows, key=lambda r: (r[0], kind_rank[r[1]], r[2], r[3] != "high", r[4]))
    assert rows != built


def test_orders_and_sides_depend_on_the_server_secret(campaign):  # noqa: F811
    """An expert who reads the code and knows the ids cannot compute the sides or the order."""
    user = make_user("laban_expert", "reader")
    qids = list(Question.objects.filter(campaign=campaign).values_list("pk", flat=True))
    with override_settings(SECRET_KEY="one-secret-" + "x" * 40):
        order_a = survey_services.question_order(campaign, user)
        sides_a = [survey_services._side(q, user) for q in qids]
    with override_settings(SECRET_KEY="another-secret-" + "y" * 40):
        order_b = survey_services.question_order(campaign, user)
        sides_b = [survey_services._side(q, user) for q in qids]
    assert order_a != order_b and sides_a != sides_b


@pytest.mark.parametrize("role", ["laban_expert", "viewer"])
def test_experts_and_viewers_cannot_read_survey_generation_jobs(
    campaign,  # noqa: F811
    client_for,
    role,
):
    client = client_for(role)
    assert_error_shape(client.get(f"/api/jobs/{campaign.job_id}/"), 404)
    assert_error_shape(client.get(f"/api/jobs/{campaign.job_id}/plots/"), 404)
    listed = client.get("/api/jobs/", {"page_size": 500}).json()["results"]
    assert campaign.job_id not in {j["id"] for j in listed}
    assert client.get("/api/jobs/", {"type": "survey_generate"}).json()["results"] == []


@pytest.mark.parametrize("role", ["researcher", "admin"])
def test_researchers_and_admins_still_read_survey_jobs_in_full(campaign, client_for, role):  # noqa: F811
    body = client_for(role).get(f"/api/jobs/{campaign.job_id}/").json()
    assert body["params"] == {"campaign": campaign.pk}
    takes = body["result"]["takes"]
    expected = Clip.objects.filter(segment__campaign=campaign).order_by("segment__order", "alpha")
    assert takes == list(expected.values_list("take_id", flat=True))
    listed = client_for(role).get("/api/jobs/", {"type": "survey_generate"}).json()["results"]
    assert campaign.job_id in {j["id"] for j in listed}


def test_what_an_expert_gets_says_nothing_of_alpha_or_provenance(campaign, expert):  # noqa: F811
    q = expert.get(f"/api/surveys/{campaign.pk}/next/").json()
    assert set(q) == {
        "id",
        "left",
        "right",
        "prompt",
        "factor",
        "pole",
        "answered",
        "total",
        "remaining",
    }
    answer = expert.post(
        f"/api/surveys/{campaign.pk}/responses/", {"question": q["id"], "choice": "left"}
    ).json()
    assert not {"chose_generated", "alpha", "kind", "generated", "control"} & set(answer)
    headers = []
    for side in ("left", "right"):
        take_id = q[side]
        assert_error_shape(expert.get(f"/api/takes/{take_id}/"), 404)
        assert_error_shape(expert.get(f"/api/takes/{take_id}/export/?format=bvh"), 404)
        stream = expert.get(f"/api/takes/{take_id}/frames/")
        assert stream.status_code == 200
        meta, _ = frame_format.decode(b"".join(stream.streaming_content))
        text = str(meta)
        assert "α" not in text and "alpha" not in text and campaign.name not in text
        headers.append({k: v for k, v in meta.items() if k != "frames"})
    assert headers[0] == headers[1]  # same source, units, names: nothing tells them apart


def test_an_unrelated_client_without_a_role_cannot_see_jobs(campaign):  # noqa: F811
    client = APIClient()
    client.force_authenticate(make_user(None, "nobody"))
    assert client.get(f"/api/jobs/{campaign.job_id}/").status_code == 403


def test_clip_order_never_follows_alpha_whatever_the_seed():
    """Not left to chance: the shuffle of five clips comes out in alpha order (either way
    round) for 1 seed in 60, and then the take ids would follow alpha."""
    from types import SimpleNamespace

    alphas = [-2.0, -1.0, 0.0, 1.0, 2.0]
    for pk in range(600):
        order = survey_services.clip_order(SimpleNamespace(pk=pk), SimpleNamespace(pk=3), alphas)
        assert sorted(order) == alphas
        assert order not in (alphas, alphas[::-1]), pk


def test_a_closed_campaign_is_not_reopened_by_generating_its_clips_again(
    campaign,  # noqa: F811
    researcher,
    users,
    django_capture_on_commit_callbacks,
):
    """Closed before any expert saw it: a regeneration (submitted, or a job queued before
    the close that runs after it) used to set it ready again, its closed_at still set, and
    experts could answer a campaign the researcher had closed."""
    queued = Job.objects.create(type="survey_generate", params={"campaign": campaign.pk})
    # A generation is queued: closing now would be undone when it runs.
    refused = researcher.post(f"/api/surveys/{campaign.pk}/close/")
    assert "generat" in assert_error_shape(refused, 409, "conflict")["message"]
    Job.objects.filter(pk=queued.pk).update(state=Job.State.CANCELLED)
    assert researcher.post(f"/api/surveys/{campaign.pk}/close/").status_code == 200
    _refused_regeneration(researcher, campaign, "campaign_closed")
    # A job that gets past submission (queued, or retried) refuses too, and leaves it closed.
    snapshot = _snapshot(campaign)
    with django_capture_on_commit_callbacks(execute=True):
        job = _regenerate(campaign, users["researcher"])
    assert job.state == "failed" and "closed" in job.error
    campaign.refresh_from_db()
    assert campaign.state == Campaign.State.CLOSED and campaign.closed_at is not None
    assert _snapshot(campaign) == snapshot


def test_a_campaign_closed_as_its_generation_starts_stays_closed(
    campaign,  # noqa: F811
    users,
    monkeypatch,
    django_capture_on_commit_callbacks,
):
    real = survey_services.check_regenerable
    calls = []

    def closed_in_between(c, *, job=None):
        real(c, job=job)
        calls.append(job)
        if len(calls) == 1:  # passed at the start; the researcher closes it right after
            Campaign.objects.filter(pk=c.pk).update(state=Campaign.State.CLOSED)

    monkeypatch.setattr(survey_services, "check_regenerable", closed_in_between)
    snapshot = _snapshot(campaign)
    with django_capture_on_commit_callbacks(execute=True):
        job = _regenerate(campaign, users["researcher"])
    assert job.state == "failed" and "closed" in job.error
    campaign.refresh_from_db()
    assert campaign.state == Campaign.State.CLOSED
    assert _snapshot(campaign) == snapshot
