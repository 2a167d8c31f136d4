"""Request plumbing every endpoint shares: JSON nesting, trailing slashes, query parameters
and the error shape's ``fields``."""

from __future__ import annotations

import io
import json

import pytest
from django.test import Client
from rest_framework.test import APIClient

from common import parsers
from laban.models import EffortAnnotation
from learning.models import Job
from motions.models import Take

from .conftest import assert_error_shape, client_of, make_user

pytestmark = pytest.mark.django_db

DEEP = "[" * 3000 + "]" * 3000  # RecursionError in json.loads: was a 500
DEEP_OBJECT = '{"a":' * 3000 + "1" + "}" * 3000


def just_too_deep() -> str:
    depth = parsers.MAX_JSON_DEPTH + 1  # parses without recursion trouble, still refused
    return "[" * depth + "]" * depth


def post_json(client: APIClient, url: str, body: str, method: str = "post"):
    return getattr(client, method)(url, body, content_type="application/json")


def assert_too_deep(response) -> dict:
    error = assert_error_shape(response, 400)
    assert "nested" in error["message"] and str(parsers.MAX_JSON_DEPTH) in error["message"]
    assert isinstance(error["fields"], dict)
    return error


# ------------------------------------------------------------------ deeply nested JSON


def test_the_json_loader_refuses_deep_nesting_with_a_value_error():
    for text in (DEEP, DEEP_OBJECT, just_too_deep()):
        with pytest.raises(parsers.JSONTooDeep):
            parsers.loads(text)
    assert parsers.loads("[" * 50 + "]" * 50)  # nesting within the bound parses as usual
    assert parsers.loads('{"a": [1, {"b": 2}]}') == {"a": [1, {"b": 2}]}
    with pytest.raises(ValueError):
        parsers.loads("{not json")


@pytest.mark.parametrize("body", [DEEP, DEEP_OBJECT, just_too_deep()])
def test_a_deeply_nested_body_to_the_token_endpoint_is_a_400_without_logging_in(body):
    assert_too_deep(post_json(APIClient(), "/api/auth/token/", body))


@pytest.mark.parametrize(
    "role, url", [("researcher", "/api/jobs/"), ("laban_expert", "/api/annotations/")]
)
def test_a_deeply_nested_body_to_a_create_endpoint_is_a_400(client_for, role, url):
    assert_too_deep(post_json(client_for(role), url, DEEP))
    assert not Job.objects.exists() and not EffortAnnotation.objects.exists()


def test_a_deeply_nested_patch_of_a_take_is_a_400_and_changes_nothing(researcher, take):
    assert_too_deep(post_json(researcher, f"/api/takes/{take.pk}/", DEEP, method="patch"))
    body = json.dumps({"name": "renamed", "labels": json.loads(just_too_deep())})
    assert_too_deep(post_json(researcher, f"/api/takes/{take.pk}/", body, method="patch"))
    take.refresh_from_db()
    assert take.name == "synthetic punch"


def test_labels_nested_within_the_bound_still_save(researcher, take):
    labels = {"deep": [[[["fine"]]]]}
    response = researcher.patch(f"/api/takes/{take.pk}/", {"labels": labels}, format="json")
    assert response.status_code == 200, response.json()
    assert response.json()["labels"] == labels


def test_a_take_upload_whose_labels_field_is_deeply_nested_json_is_a_400(
    researcher, synthetic_bvh, no_new_files
):
    for labels in (DEEP, just_too_deep()):
        upload = io.BytesIO(synthetic_bvh)
        upload.name = "walk.bvh"
        response = researcher.post(
            "/api/takes/", {"file": upload, "labels": labels}, format="multipart"
        )
        error = assert_error_shape(response, 400)
        assert "labels" in error["fields"] and "nested" in error["message"], error
    assert not Take.objects.exists()
    no_new_files()


def test_a_job_submitted_as_a_form_with_deeply_nested_params_is_a_400(researcher):
    response = researcher.post("/api/jobs/", {"type": "bands", "params": DEEP}, format="multipart")
    error = assert_error_shape(response, 400)
    assert "params" in error["fields"] and "nested" in error["message"], error
    assert not Job.objects.exists()


def test_an_annotation_import_of_a_deeply_nested_json_file_is_a_400(client_for):
    for text in (DEEP, '{"annotations": ' + DEEP + "}"):
        upload = io.BytesIO(text.encode())
        upload.name = "annotations.json"
        response = client_for("laban_expert").post(
            "/api/annotations/import/", {"file": upload}, format="multipart"
        )
        error = assert_error_shape(response, 400)
        assert "nested" in error["message"], error
    assert not EffortAnnotation.objects.exists()


def test_malformed_json_is_still_a_400_parse_error(researcher):
    error = assert_error_shape(post_json(researcher, "/api/jobs/", "{nope"), 400)
    assert error["message"].startswith("JSON parse error")


# ------------------------------------------------------------------ trailing slashes


@pytest.fixture(params=[True, False], ids=["debug", "no-debug"])
def debug(request, settings):
    settings.DEBUG = request.param  # APPEND_SLASH raises with DEBUG on and redirects without
    return request.param


def test_api_urls_without_the_trailing_slash_take_writes(debug, users, take):
    make_user("laban_expert", "expert")
    client = APIClient()
    response = client.post(
        "/api/auth/token", {"username": "expert", "password": "x-Test-pw-9"}, format="json"
    )
    assert response.status_code == 200, response.content[:300]
    assert response.json()["token"]

    researcher = client_of(users["researcher"])
    response = researcher.post("/api/jobs", {"type": "no_such_type"}, format="json")
    error = assert_error_shape(response, 400)  # the view ran, with the body
    assert "type" in error["fields"]

    response = researcher.patch(f"/api/takes/{take.pk}", {"name": "renamed"}, format="json")
    assert response.status_code == 200 and response.json()["name"] == "renamed"
    assert researcher.get("/api/takes").json()["count"] == 1
    assert researcher.get(f"/api/takes/{take.pk}/agreement").status_code == 200
    assert researcher.delete(f"/api/takes/{take.pk}").status_code == 204
    assert not Take.objects.exists()


def test_the_slash_forms_still_answer_and_the_schema_lists_only_them(client_for):
    assert client_for("viewer").get("/api/takes/").status_code == 200
    schema = APIClient().get("/api/schema/", HTTP_ACCEPT="application/vnd.oai.openapi+json")
    assert schema.status_code == 200
    paths = [p for p in json.loads(schema.content)["paths"] if p.startswith("/api/")]
    assert paths and all(p.endswith("/") for p in paths), [p for p in paths if p[-1] != "/"]
    for path in ("/api/auth/token/", "/api/takes/", "/api/takes/{id}/", "/api/jobs/"):
        assert path in paths
    agreement = json.loads(schema.content)["paths"]["/api/takes/{id}/agreement/"]["get"]
    (take_id,) = [p for p in agreement["parameters"] if p["in"] == "path"]
    assert take_id["schema"]["type"] == "integer"


# ------------------------------------------------------------------ query parameters


def query_error(client, url: str, params: dict, param: str) -> dict:
    error = assert_error_shape(client.get(url, params), 400, "invalid")
    assert param in error["message"] and param in error["fields"], error
    return error


@pytest.mark.parametrize(
    "url", ["/api/takes/", "/api/jobs/", "/api/annotations/", "/api/performers/"]
)
def test_an_unknown_ordering_field_is_a_400_naming_the_fields(client_for, url):
    error = query_error(client_for("admin"), url, {"ordering": "no_such_field"}, "ordering")
    assert "no_such_field" in error["message"]
    # and a known field with an unknown one beside it: not silently half-applied
    query_error(client_for("admin"), url, {"ordering": "-id,bogus"}, "ordering")


def test_the_ordering_error_lists_what_the_endpoint_orders_by(client_for):
    error = query_error(client_for("viewer"), "/api/takes/", {"ordering": "labels"}, "ordering")
    for field in ("name", "created_at", "frame_count", "source"):
        assert field in error["message"]


def test_known_ordering_fields_still_order(client_for, take):
    client = client_for("viewer")
    for ordering in ("name", "-frame_count", "source,-created_at", "name,"):
        assert client.get("/api/takes/", {"ordering": ordering}).status_code == 200


@pytest.mark.parametrize("value", ["abc", "-5", "0", "1.5", " 3", "9" * 30])
def test_an_unreadable_page_size_is_a_400(client_for, value):
    error = query_error(client_for("viewer"), "/api/takes/", {"page_size": value}, "page_size")
    assert "500" in error["message"]  # says what it takes


@pytest.mark.parametrize("value", ["abc", "0", "-1", "1e3"])
def test_an_unreadable_page_number_is_a_400(client_for, value):
    error = query_error(client_for("viewer"), "/api/takes/", {"page": value}, "page")
    assert "whole number" in error["message"]


def test_page_and_page_size_still_page(client_for, take):
    client = client_for("viewer")
    body = client.get("/api/takes/", {"page": 1, "page_size": 1}).json()
    assert body["count"] == 1 and len(body["results"]) == 1
    assert client.get("/api/takes/", {"page": "last"}).status_code == 200
    assert client.get("/api/takes/", {"page_size": 100_000}).status_code == 200  # cut to 500
    assert client.get("/api/takes/", {"page": "", "page_size": ""}).status_code == 200
    error = assert_error_shape(client.get("/api/takes/", {"page": 7}), 404, "not_found")
    assert "page 7" in error["message"] and error["fields"] == {}


@pytest.mark.parametrize(
    "url, param, allowed",
    [
        ("/api/takes/", "intensity", ["neutral", "low", "high"]),
        ("/api/takes/", "kind", ["skeleton", "markers"]),
        ("/api/takes/", "source", ["captured", "generated", "synthetic"]),
        ("/api/jobs/", "state", ["queued", "running", "succeeded", "failed", "cancelled"]),
        ("/api/jobs/", "type", ["bands", "interpolate"]),
        ("/api/annotations/", "body_region", ["whole_body", "left_arm"]),
    ],
)
def test_a_bogus_choice_filter_is_a_400_naming_the_allowed_values(client_for, url, param, allowed):
    error = query_error(client_for("admin"), url, {param: "bogus"}, param)
    assert "bogus" in error["message"]
    for value in allowed:
        assert value in error["message"] and value in error["fields"][param][0]


def test_valid_choice_filters_still_filter(client_for, take):
    client = client_for("viewer")
    assert client.get("/api/takes/", {"source": "synthetic"}).json()["count"] == 1
    assert client.get("/api/takes/", {"source": "captured"}).json()["count"] == 0
    assert client.get("/api/takes/", {"intensity": ""}).json()["count"] == 1  # blank: no filter
    assert client.get("/api/jobs/", {"state": "queued"}).status_code == 200


def test_the_agreement_endpoint_refuses_an_unknown_body_region(client_for, take):
    client = client_for("viewer")
    url = f"/api/takes/{take.pk}/agreement/"
    error = query_error(client, url, {"body_region": "bogus"}, "body_region")
    assert "whole_body" in error["message"]
    assert client.get(url, {"body_region": "left_arm"}).status_code == 200
    assert client.get(url).status_code == 200


# ------------------------------------------------------------------ the error shape


@pytest.fixture
def broken_takes(monkeypatch):
    from motions import selectors

    def broken(params):
        raise RuntimeError("boom")

    monkeypatch.setattr(selectors, "takes", broken)


def test_every_error_status_carries_fields_even_when_empty(users, take, settings):
    viewer, researcher = client_of(users["viewer"]), client_of(users["researcher"])
    answers = {
        401: APIClient().get("/api/takes/"),
        403: viewer.post("/api/jobs/", {"type": "bands"}, format="json"),
        404: viewer.get("/api/takes/999999/"),
        405: researcher.put(f"/api/takes/{take.pk}/", {}, format="json"),
        415: researcher.post("/api/jobs/", "x", content_type="text/plain"),
    }
    for status, response in answers.items():
        error = assert_error_shape(response, status)
        assert error["fields"] == {}, (status, error)


@pytest.mark.parametrize("debug_on", [True, False])
def test_errors_outside_drf_carry_fields_too(users, settings, broken_takes, debug_on):
    settings.DEBUG = debug_on
    client = Client(raise_request_exception=False)
    client.force_login(users["viewer"])
    for url, status in (("/api/takes/", 500), ("/api/no-such-thing/", 404)):
        error = assert_error_shape(client.get(url), status)
        assert error["fields"] == {}, (url, error)
    error = assert_error_shape(client.get("/api/performers/?q=a%00b"), 400)
    assert error["fields"] == {}


def test_the_error_body_helpers_always_include_fields():
    from common.exception_handlers import error_body, json_not_found, json_server_error

    assert error_body("conflict", "no")["error"]["fields"] == {}
    assert error_body("invalid", "no", {"a": ["b"]})["error"]["fields"] == {"a": ["b"]}
    for response in (json_not_found(None), json_server_error(None)):
        assert json.loads(response.content)["error"]["fields"] == {}


def test_the_schema_documents_fields_as_always_present():
    from common.schema import ERROR_SCHEMA

    assert "fields" in ERROR_SCHEMA["properties"]["error"]["required"]


def test_the_schema_documents_the_list_filters_and_each_job_types_params():
    """The filters the views read and the params each job type takes, as the code has them."""
    from learning.job_types import JOB_TYPES, describe_job_types
    from learning.models import Job

    schema = json.loads(
        APIClient().get("/api/schema/", HTTP_ACCEPT="application/vnd.oai.openapi+json").content
    )
    paths = schema["paths"]

    def query(path: str) -> dict[str, dict]:
        return {p["name"]: p for p in paths[path]["get"]["parameters"] if p["in"] == "query"}

    assert "search" in query("/api/takes/")
    assert query("/api/segments/")["take"]["schema"]["type"] == "integer"
    jobs = query("/api/jobs/")
    assert set(jobs["state"]["schema"]["enum"]) == set(Job.State.values)
    assert set(jobs["type"]["schema"]["enum"]) == set(JOB_TYPES)
    assert {"take", "panel", "body_region", "annotator", "mine"} <= set(query("/api/annotations/"))

    submit = paths["/api/jobs/"]["post"]
    ref = submit["requestBody"]["content"]["application/json"]["schema"]["$ref"]
    body = schema["components"]["schemas"][ref.rsplit("/", 1)[1]]
    type_ref = body["properties"]["type"]["$ref"].rsplit("/", 1)[1]
    assert set(schema["components"]["schemas"][type_ref]["enum"]) == set(JOB_TYPES)
    for entry in describe_job_types():
        line = next(x for x in submit["description"].splitlines() if f"**{entry['type']}**" in x)
        for field in entry["fields"]:
            assert f"`{field['name']}`" in line, (entry["type"], field["name"])
    assert "**positions**" in submit["description"]
    assert "`take` (take, required): the take" in submit["description"]
