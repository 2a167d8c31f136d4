"""Bad input and odd requests answer 4xx in the one error shape, never a 500 or an HTML page."""

from __future__ import annotations

import json

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.test import Client
from rest_framework.authtoken.models import Token

from common.errors import ServiceError
from laban.models import EffortAnnotation
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from surveys.models import Campaign, Clip, SurveySegment

from .conftest import assert_error_shape, make_user

pytestmark = pytest.mark.django_db

HUGE = "99999999999999999999"  # > 2**63 - 1: OverflowError on SQLite if it reaches a query


def synthetic_take(name: str = "synthetic punch") -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=1.0),
        meta=motion_services.TakeMeta(name=name),
        source=Take.Source.SYNTHETIC,
    )


@pytest.fixture
def take(db) -> Take:
    return synthetic_take()


# ------------------------------------------------------------------ integer query parameters


@pytest.mark.parametrize(
    ("url", "param"),
    [
        ("/api/annotations/?take=abc", "take"),
        ("/api/annotations/?panel=abc", "panel"),
        (f"/api/annotations/?take={HUGE}", "take"),
        (f"/api/annotations/?panel={HUGE}", "panel"),
        (f"/api/annotations/export/?take={HUGE}", "take"),
        ("/api/annotations/?take=-1", "take"),
        (f"/api/segments/?take={HUGE}", "take"),
        ("/api/segments/?take=abc", "take"),
        (f"/api/takes/?skeleton={HUGE}", "skeleton"),
        ("/api/takes/?skeleton=abc", "skeleton"),
        (f"/api/takes/?performer={HUGE}", "performer"),
        ("/api/takes/?performer=-3", "performer"),
    ],
)
def test_an_integer_query_parameter_that_is_no_id_is_a_400_naming_it(client_for, url, param):
    error = assert_error_shape(client_for("admin").get(url), 400, "invalid")
    assert param in error["message"] and param in error["fields"], error


def test_integer_query_parameters_still_filter(client_for, take):
    other = synthetic_take("other")
    client = client_for("admin")
    client.post("/api/segments/", {"take": take.pk, "name": "a", "start_frame": 0, "end_frame": 5})
    assert client.get(f"/api/segments/?take={take.pk}").json()["count"] == 1
    assert client.get(f"/api/segments/?take={other.pk}").json()["count"] == 0
    assert client.get(f"/api/takes/?skeleton={take.skeleton_id}").json()["count"] == 2
    assert client.get("/api/takes/?performer=nobody").json()["count"] == 0
    assert client.get(f"/api/annotations/?take={take.pk}").status_code == 200


def test_a_unicode_digit_is_not_taken_for_an_id(client_for):
    error = assert_error_shape(client_for("admin").get("/api/takes/?skeleton=%C2%B2"), 400)
    assert "skeleton" in error["fields"]


# ------------------------------------------------------------------ deleting a used take


def campaign_on(low: Take, high: Take) -> Campaign:
    return Campaign.objects.create(
        name="weight survey",
        low_take=low,
        high_take=high,
        alphas=[0.5],
        factor="weight",
        pole="strong",
    )


def test_deleting_a_take_that_a_survey_campaign_compares_is_a_409_naming_it(researcher, take):
    campaign = campaign_on(take, synthetic_take("high"))
    error = assert_error_shape(researcher.delete(f"/api/takes/{take.pk}/"), 409, "conflict")
    assert "weight survey" in error["message"] and str(campaign.pk) in error["message"]
    assert Take.objects.filter(pk=take.pk).exists()


def test_deleting_a_survey_clip_take_is_a_409_naming_its_campaign(researcher, take):
    campaign = campaign_on(synthetic_take("low"), synthetic_take("high"))
    segment = SurveySegment.objects.create(
        campaign=campaign,
        name="s",
        low_start=0,
        low_end=5,
        high_start=0,
        high_end=5,
        factor="weight",
        pole="strong",
    )
    Clip.objects.create(segment=segment, alpha=0.5, take=take)
    error = assert_error_shape(researcher.delete(f"/api/takes/{take.pk}/"), 409, "conflict")
    assert "clip" in error["message"] and "weight survey" in error["message"]
    assert Take.objects.filter(pk=take.pk).exists()


def test_an_unused_take_is_still_deleted(researcher, take):
    assert researcher.delete(f"/api/takes/{take.pk}/").status_code == 204
    assert not Take.objects.filter(pk=take.pk).exists()


# ------------------------------------------------------------------ annotation import


def import_json(client, rows) -> object:
    return client.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("rows.json", json.dumps(rows).encode())},
        format="multipart",
    )


def expert():
    from rest_framework.test import APIClient

    client = APIClient()
    client.force_authenticate(make_user("laban_expert", "ann"))
    return client


def test_an_import_row_whose_take_no_column_can_hold_is_a_400_naming_the_row(take):
    rows = [
        {"take": take.pk, "start_frame": 0, "end_frame": 5},
        {"take": int(HUGE), "start_frame": 0, "end_frame": 5},
    ]
    error = assert_error_shape(import_json(expert(), rows), 400)
    assert "row 2" in error["message"] and "take" in error["message"]
    assert not EffortAnnotation.objects.exists()


@pytest.mark.parametrize("comment", ["bad\x00comment", {"an": "object"}, ["a", "list"]])
def test_import_refuses_a_comment_that_posting_refuses(take, comment):
    client = expert()
    row = {"take": take.pk, "start_frame": 0, "end_frame": 5, "comment": comment}
    assert_error_shape(client.post("/api/annotations/", row, format="json"), 400)
    error = assert_error_shape(import_json(client, [row]), 400)
    assert "row 1" in error["message"] and "comment" in error["message"]
    assert not EffortAnnotation.objects.exists()


def test_import_still_reads_the_csv_export_with_its_empty_cells(take):
    client = expert()
    text = (
        "id,take,annotator,start_frame,end_frame,body_region,space,weight,time,flow,"
        f"state_drive,confidence,comment,segment\n1,{take.pk},,0,5,,0.5,,,,,,,\n"
    )
    response = client.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("rows.csv", text.encode())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    made = EffortAnnotation.objects.get()
    assert (made.space, made.weight, made.body_region, made.confidence, made.comment) == (
        0.5,
        0.0,
        "whole_body",
        None,
        "",
    )


# ------------------------------------------------------------------ request bodies


def token_client(user) -> tuple[Client, str]:
    return Client(), f"Token {Token.objects.create(user=user).key}"


@pytest.mark.parametrize("url", ["/api/jobs/", "/api/annotations/", "/api/auth/token/"])
def test_a_json_body_over_the_memory_limit_is_a_413_in_the_error_shape(users, settings, url):
    settings.DATA_UPLOAD_MAX_MEMORY_SIZE = 10_000
    client, auth = token_client(users["admin"])
    body = json.dumps({"type": "bands", "params": {"pad": "a" * 20_000}})
    response = client.post(url, body, content_type="application/json", HTTP_AUTHORIZATION=auth)
    error = assert_error_shape(response, 413)
    assert "10000" in error["message"]


def test_a_too_large_body_is_a_413_with_debug_on_too(users, settings):
    settings.DEBUG = True
    settings.DATA_UPLOAD_MAX_MEMORY_SIZE = 10_000
    client = Client()
    client.force_login(users["researcher"])
    body = json.dumps({"type": "bands", "params": {"pad": "a" * 20_000}})
    response = client.post("/api/jobs/", body, content_type="application/json")
    assert response["Content-Type"] == "application/json"
    assert_error_shape(response, 413)


# ------------------------------------------------------------------ DEBUG on (the demo)


def test_with_debug_on_an_unknown_api_url_is_a_json_404(users, settings):
    settings.DEBUG = True
    client = Client()
    client.force_login(users["viewer"])
    for url in ("/api/no-such-thing/", "/api/takes/1/no-such-action/"):
        response = client.get(url)
        assert response["Content-Type"] == "application/json", response.content[:200]
        assert_error_shape(response, 404, "not_found")


def test_with_debug_on_an_api_500_is_json_without_the_traceback(users, settings, monkeypatch):
    from motions import selectors

    def broken(params):
        raise RuntimeError("secret /srv/path in the traceback")

    monkeypatch.setattr(selectors, "takes", broken)
    for debug in (True, False):
        settings.DEBUG = debug
        client = Client(raise_request_exception=False)
        client.force_login(users["viewer"])
        response = client.get("/api/takes/")
        assert response["Content-Type"] == "application/json"
        error = assert_error_shape(response, 500, "server_error")
        assert "secret" not in response.content.decode() and "secret" not in error["message"]


def test_with_debug_on_pages_outside_the_api_keep_the_debug_page(users, settings):
    settings.DEBUG = True
    client = Client()
    client.force_login(users["viewer"])
    response = client.get("/no-such-page/")
    assert response.status_code == 404 and response["Content-Type"].startswith("text/html")


# ------------------------------------------------------------------ input consistency


def test_a_file_name_longer_than_the_name_columns_is_shortened_keeping_its_extension(
    synthetic_bvh,
):
    take = motion_services.import_motion_bytes(
        data=synthetic_bvh, filename="w" * 400 + ".bvh", meta=motion_services.TakeMeta()
    )
    take.refresh_from_db()
    assert len(take.name) <= 255 and take.name.startswith("www")
    assert len(take.original_filename) <= 255 and take.original_filename.endswith(".bvh")
    assert len(take.skeleton.name) <= 200  # named after the file too (PostgreSQL refused it)


def test_take_fields_longer_than_their_columns_are_refused_naming_the_field(synthetic_bvh):
    for key, most in (("content", 100), ("style", 100), ("performer", 200), ("session", 200)):
        meta = motion_services.TakeMeta(**{key: "x" * (most + 1)})
        with pytest.raises(ServiceError, match=key):
            motion_services.import_motion_bytes(data=synthetic_bvh, filename="a.bvh", meta=meta)


@pytest.mark.parametrize("labels", ["just a string", ["a", "list"], 3])
def test_patching_a_take_refuses_labels_that_are_no_object_as_upload_does(researcher, take, labels):
    error = assert_error_shape(
        researcher.patch(f"/api/takes/{take.pk}/", {"labels": labels}, format="json"), 400
    )
    assert "labels" in error["fields"]
    take.refresh_from_db()
    assert take.labels == {}
    response = researcher.patch(f"/api/takes/{take.pk}/", {"labels": {"k": "v"}}, format="json")
    assert response.status_code == 200 and response.json()["labels"] == {"k": "v"}


@pytest.mark.django_db(transaction=True)
def test_takes_created_in_a_family_refused_at_commit_leave_no_folder(no_new_files):
    """SQLite and PostgreSQL check foreign keys at commit: a family of takes refused there
    rolls back every row, and atomic_takes removes their folders too."""
    from django.db import IntegrityError

    motion = synthetic.phrase("walk", seconds=1.0)
    with pytest.raises(IntegrityError), motion_services.atomic_takes():
        for i in range(2):
            take = motion_services.create_take_from_motion(
                motion=motion, meta=motion_services.TakeMeta(name=f"family {i}"),
                source=Take.Source.SYNTHETIC,
            )  # fmt: skip
        # A dangling foreign key: refused only when the transaction commits.
        Take.objects.filter(pk=take.pk).update(created_by_id=10**9)
    assert not Take.objects.exists()
    no_new_files()
