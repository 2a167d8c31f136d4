"""Request plumbing every endpoint shares: JSON nesting, trailing slashes, query parameters
and the error shape's ``fields``."""

from __future__ import annotations

import io
import json

import pytest
from django.test import Client
from rest_framework.test import APIClient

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
    from common.errors import error_body, json_not_found, json_server_error

    assert error_body("conflict", "no")["error"]["fields"] == {}
    assert error_body("invalid", "no", {"a": ["b"]})["error"]["fields"] == {"a": ["b"]}
    for response in (json_not_found(None), json_server_error(None)):
        assert json.loads(response.content)["error"]["fields"] == {}


def test_the_schema_documents_fields_as_always_present():
    from common.schema import ERROR_SCHEMA

    assert "fields" in ERROR_SCHEMA["properties"]["error"]["required"]
