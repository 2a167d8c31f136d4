"""Every endpoint, present and future, checked for every role, from the URL configuration.

Walking the resolver (instead of listing URLs by hand) means a new endpoint is covered the day
it is added: anonymous users get 401 everywhere but the public allow-list, users without a role
get 403, viewers never write.
"""

from __future__ import annotations

import re

import pytest
from django.urls import URLPattern, URLResolver, get_resolver
from rest_framework.test import APIClient

from .conftest import make_user

pytestmark = pytest.mark.django_db

PUBLIC = {
    "/api/auth/token/",
    "/api/schema/",
    "/api/docs/",
    "/api/redoc/",
    "/healthz",
    "/readyz",
}
# Reads that only some roles may make (every other read is open to every role).
RESTRICTED_READS = {
    "/api/surveys/1/next/": {"laban_expert", "admin"},
    "/api/surveys/1/analysis/": {"researcher", "admin"},
    "/api/surveys/1/export/": {"researcher", "admin"},
    "/api/dashboard/": {"researcher", "admin"},
    # who may sit on a panel: for the researchers who make panels
    "/api/experts/": {"researcher", "admin"},
    # the knobs' live preview computes an edit: for whoever may run the job that makes it
    "/api/takes/1/effort/preview/": {"researcher", "admin"},
}
# Writes by role (admin may write everything): full-path patterns.
WRITES = {
    "laban_expert": (
        r"/api/annotations/(1/|import/)?",
        r"/api/segments/(1/)?",
        r"/api/surveys/1/responses/",
        r"/api/takes/1/annotations/eaf/",  # their own ELAN tiers (issue 21)
        r"/api/takes/1/video/",  # the reference video they annotate beside
    ),
    "researcher": (
        r"/api/takes/(1/|bulk-update/)?",
        r"/api/jobs/(1/(cancel|retry)/)?",
        r"/api/performers/(1/)?",
        r"/api/sessions/(1/)?",
        r"/api/segments/(1/)?",
        r"/api/panels/(1/(close/)?)?",
        r"/api/annotations/import/",  # a study's data, credited to the annotators it names
        r"/api/surveys/(1/close/)?",
        r"/api/takes/1/annotations/eaf/",
        r"/api/takes/1/video/",
    ),
}
UNSAFE = ("post", "put", "patch", "delete")


def api_routes() -> list[tuple[str, object]]:
    routes: list[tuple[str, object]] = []

    def walk(patterns, prefix: str) -> None:
        for p in patterns:
            text = prefix + str(p.pattern).lstrip("^").rstrip("$")
            if isinstance(p, URLResolver):
                walk(p.url_patterns, text)
            elif isinstance(p, URLPattern):
                if "format" in text:
                    continue  # DRF's .json suffix twins of the same views
                routes.append(("/" + text, p.callback))

    walk(get_resolver().url_patterns, "")
    out = []
    for path, callback in routes:
        concrete = re.sub(r"\(\?P<\w+>[^)]*\)|<[^>]+>", "1", path).replace("\\", "")
        concrete = concrete.replace("/?", "/")  # API routes take an optional trailing slash
        if concrete.startswith("/api/") or concrete in PUBLIC:
            out.append((concrete, callback))
    return sorted(set(out), key=lambda r: r[0])


def allowed_methods(callback) -> list[str]:
    actions = getattr(callback, "actions", None)
    if actions:
        return sorted(m for m in actions if m != "head")  # DRF adds head lazily
    cls = getattr(callback, "cls", None) or getattr(callback, "view_class", None)
    return [m for m in ("get", "post", "put", "patch", "delete") if cls and hasattr(cls, m)]


ROUTES = api_routes()


def test_the_walk_finds_the_known_endpoints():
    paths = {p for p, _ in ROUTES}
    for expected in (
        "/api/takes/",
        "/api/takes/1/",
        "/api/takes/1/frames/",
        "/api/jobs/",
        "/api/jobs/1/cancel/",
        "/api/auth/token/",
    ):
        assert expected in paths


@pytest.mark.parametrize(("path", "callback"), ROUTES, ids=[p for p, _ in ROUTES])
def test_anonymous_users_reach_only_the_public_endpoints(path, callback):
    client = APIClient()
    for method in allowed_methods(callback):
        response = getattr(client, method)(path)
        if path in PUBLIC:
            assert response.status_code not in (401, 403), (method, path)
        else:
            assert response.status_code == 401, (method, path, response.status_code)
            assert response.content.startswith(b'{"error"'), (method, path, response.content)


@pytest.mark.parametrize(("path", "callback"), ROUTES, ids=[p for p, _ in ROUTES])
def test_a_user_without_a_role_is_refused(path, callback):
    if path in PUBLIC or path == "/api/me/":
        return
    client = APIClient()
    client.force_authenticate(make_user(None))
    for method in allowed_methods(callback):
        assert getattr(client, method)(path).status_code == 403, (method, path)


@pytest.mark.parametrize(("path", "callback"), ROUTES, ids=[p for p, _ in ROUTES])
def test_viewers_can_read_but_never_write(path, callback):
    if path in PUBLIC:
        return
    client = APIClient()
    client.force_authenticate(make_user("viewer"))
    for method in allowed_methods(callback):
        status = getattr(client, method)(path).status_code
        if method in UNSAFE or "viewer" not in RESTRICTED_READS.get(path, {"viewer"}):
            assert status == 403, (method, path, status)
        else:
            assert status not in (401, 403), (method, path, status)


def _may_write(role: str, path: str) -> bool:
    return any(re.fullmatch(p, path) for p in WRITES.get(role, ()))


@pytest.mark.parametrize("role", ["laban_expert", "researcher"])
@pytest.mark.parametrize(("path", "callback"), ROUTES, ids=[p for p, _ in ROUTES])
def test_each_role_reaches_exactly_its_endpoints(role, path, callback):
    if path in PUBLIC or path == "/api/me/":
        return
    client = APIClient()
    client.force_authenticate(make_user(role))
    for method in allowed_methods(callback):
        status = getattr(client, method)(path).status_code
        if method in UNSAFE:
            expected_ok = _may_write(role, path)
        else:
            expected_ok = role in RESTRICTED_READS.get(path, {role})
        assert (status != 403) == expected_ok, (role, method, path, status)


def test_laban_experts_cannot_upload_or_run_jobs():
    client = APIClient()
    client.force_authenticate(make_user("laban_expert"))
    assert client.post("/api/takes/", {}, format="multipart").status_code == 403
    assert client.post("/api/jobs/", {"type": "positions", "params": {}}).status_code == 403


def test_browser_pages_redirect_anonymous_users_to_login(client):
    for page in ("/takes/", "/viewer/"):
        response = client.get(page)
        assert response.status_code == 302 and response["Location"].startswith("/login/")


def test_session_writes_need_a_csrf_token():
    user = make_user("researcher", "csrf-user")
    client = APIClient(enforce_csrf_checks=True)
    client.force_login(user)
    response = client.post("/api/jobs/", {"type": "positions", "params": {}}, format="json")
    assert response.status_code == 403
    assert "CSRF" in response.json()["error"]["message"]


def test_a_token_is_issued_for_good_credentials_only():
    make_user("viewer", "tok")
    client = APIClient()
    bad = client.post("/api/auth/token/", {"username": "tok", "password": "wrong"})
    assert bad.status_code == 400 and set(bad.json()) == {"error"}
    good = client.post("/api/auth/token/", {"username": "tok", "password": "x-Test-pw-9"})
    assert good.status_code == 200
    token = good.json()["token"]
    client.credentials(HTTP_AUTHORIZATION=f"Token {token}")
    assert client.get("/api/takes/").status_code == 200
