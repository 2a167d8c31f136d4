"""The admin role means everything; job tracebacks are for admins; every login form is throttled."""

from __future__ import annotations

import pytest
from django.contrib.auth.models import Group, User
from django.core.cache import cache
from django.test import Client
from rest_framework.test import APIClient
from rest_framework.throttling import ScopedRateThrottle

from learning import services as job_services
from learning.models import Job
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape, make_user

pytestmark = pytest.mark.django_db


def api_client(user: User) -> APIClient:
    client = APIClient()
    client.force_authenticate(user)
    return client


def admin_group_member(username: str = "lab-admin") -> User:
    """In the admin group, not a superuser: how a lab admin gets the role."""
    user = User.objects.create_user(username=username, password="x-Test-pw-9")
    user.groups.add(Group.objects.get(name="admin"))
    return user


@pytest.fixture
def take(db) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=1.0),
        meta=motion_services.TakeMeta(name="synthetic punch"),
        source=Take.Source.SYNTHETIC,
    )


@pytest.fixture
def expert_annotation(take) -> int:
    client = api_client(make_user("laban_expert", "ann"))
    response = client.post(
        "/api/annotations/", {"take": take.pk, "start_frame": 0, "end_frame": 5, "space": 0.5}
    )
    assert response.status_code == 201, response.json()
    return response.json()["id"]


# ------------------------------------------------------------------ annotations


@pytest.mark.parametrize("kind", ["group", "superuser"])
def test_an_admin_edits_and_deletes_anyones_annotation(expert_annotation, kind):
    admin = admin_group_member() if kind == "group" else make_user("admin", "root")
    client = api_client(admin)
    response = client.patch(f"/api/annotations/{expert_annotation}/", {"space": -0.5})
    assert response.status_code == 200, response.json()
    assert response.json()["space"] == -0.5 and response.json()["annotator"] == "ann"
    assert client.delete(f"/api/annotations/{expert_annotation}/").status_code == 204


def test_an_expert_still_edits_only_their_own_annotations(expert_annotation):
    other = api_client(make_user("laban_expert", "bob"))
    error = assert_error_shape(
        other.patch(f"/api/annotations/{expert_annotation}/", {"space": -0.5}), 403
    )
    assert "your own" in error["message"]
    assert_error_shape(other.delete(f"/api/annotations/{expert_annotation}/"), 403)


# ------------------------------------------------------------------ the admin site


def test_joining_the_admin_group_opens_the_admin_site_and_leaving_closes_it():
    user = admin_group_member()
    user.refresh_from_db()
    assert user.is_staff
    browser = Client()
    assert browser.login(username="lab-admin", password="x-Test-pw-9")
    assert browser.get("/admin/").status_code == 200
    assert browser.get("/admin/motions/take/").status_code == 200  # every admin permission
    assert browser.get("/admin/auth/user/").status_code == 200

    user.groups.remove(Group.objects.get(name="admin"))
    user.refresh_from_db()
    assert not user.is_staff
    assert browser.get("/admin/").status_code == 302  # back to the admin login


def test_the_admin_group_grants_staff_from_the_group_side_too():
    user = User.objects.create_user(username="u", password="x-Test-pw-9")
    group = Group.objects.get(name="admin")
    group.user_set.add(user)
    assert User.objects.get(pk=user.pk).is_staff
    group.user_set.clear()
    assert not User.objects.get(pk=user.pk).is_staff


def test_other_groups_leave_staff_alone():
    user = make_user("researcher", "r")
    assert not User.objects.get(pk=user.pk).is_staff
    superuser = make_user("admin", "root")  # superuser and staff, set by hand
    superuser.groups.remove(Group.objects.get(name="admin"))
    assert User.objects.get(pk=superuser.pk).is_staff


# ------------------------------------------------------------------ job errors


@pytest.fixture
def failed_job(take) -> Job:
    job = Job.objects.create(type="positions", params={"take": take.pk})
    job_services.start_job(job.pk)
    try:
        raise OSError("cannot read /srv/ems/media/takes/x.npz")
    except OSError as exc:
        message, detail = job_services.describe_exception(exc)
    job_services.fail_job(job.pk, error=message, detail=detail)
    job.refresh_from_db()
    return job


def test_a_failed_job_keeps_its_traceback(failed_job):
    assert "Traceback (most recent call last)" in failed_job.error
    assert failed_job.error.startswith("OSError: cannot read")


@pytest.mark.parametrize("role", ["viewer", "laban_expert", "researcher"])
def test_only_admins_see_a_failed_jobs_traceback(client_for, failed_job, role):
    for body in (
        client_for(role).get(f"/api/jobs/{failed_job.pk}/").json(),
        client_for(role).get("/api/jobs/").json()["results"][0],
    ):
        assert body["error"] == "OSError: cannot read /srv/ems/media/takes/x.npz"
        assert "Traceback" not in body["error"] and ".py" not in body["error"]
    admin = client_for("admin").get(f"/api/jobs/{failed_job.pk}/").json()
    assert "Traceback (most recent call last)" in admin["error"]
    group_admin = api_client(admin_group_member()).get(f"/api/jobs/{failed_job.pk}/").json()
    assert "Traceback (most recent call last)" in group_admin["error"]


def test_an_error_stored_before_the_marker_still_hides_its_traceback(client_for, take):
    job = Job.objects.create(
        type="positions",
        state=Job.State.FAILED,
        error='boom\n\nTraceback (most recent call last):\n  File "/srv/x.py", line 1\n',
    )
    assert client_for("viewer").get(f"/api/jobs/{job.pk}/").json()["error"] == "boom"


# ------------------------------------------------------------------ login throttling


@pytest.fixture
def three_logins_a_minute(monkeypatch):
    monkeypatch.setattr(ScopedRateThrottle, "THROTTLE_RATES", {"login": "3/min"})
    cache.clear()
    yield
    cache.clear()


@pytest.mark.parametrize("url", ["/login/", "/admin/login/"])
def test_the_browser_login_forms_are_throttled(three_logins_a_minute, url):
    make_user("viewer", "v")
    browser = Client()
    codes = [
        browser.post(url, {"username": "v", "password": "wrong"}).status_code for _ in range(4)
    ]
    assert codes == [200, 200, 200, 429]
    response = browser.post(url, {"username": "v", "password": "x-Test-pw-9"})
    assert response.status_code == 429 and int(response["Retry-After"]) >= 1
    assert "Too many login attempts" in response.content.decode()
    assert browser.get(url).status_code == 200  # the form itself still shows


def test_the_login_form_and_the_token_endpoint_share_one_budget(three_logins_a_minute):
    browser = Client()
    for _ in range(3):
        browser.post("/login/", {"username": "v", "password": "wrong"})
    response = APIClient().post("/api/auth/token/", {"username": "v", "password": "wrong"})
    assert_error_shape(response, 429, "throttled")


def test_a_forged_x_forwarded_for_gets_no_fresh_login_budget(three_logins_a_minute):
    """The budget is per client address; a header the client writes itself is not one."""
    api = APIClient()
    codes = [
        api.post(
            "/api/auth/token/",
            {"username": "v", "password": "wrong"},
            HTTP_X_FORWARDED_FOR=f"10.0.0.{i}",
        ).status_code
        for i in range(4)
    ]
    assert codes == [400, 400, 400, 429]
    response = Client().post(
        "/login/", {"username": "v", "password": "wrong"}, HTTP_X_FORWARDED_FOR="10.9.9.9"
    )
    assert response.status_code == 429


def test_behind_a_proxy_the_budget_is_per_forwarded_client(three_logins_a_minute, monkeypatch):
    """EMS_NUM_PROXIES=1: the address the proxy appended counts, not what the client sent."""
    from rest_framework.settings import api_settings

    monkeypatch.setattr(api_settings, "NUM_PROXIES", 1)
    api = APIClient()

    def attempt(forwarded: str) -> int:
        return api.post(
            "/api/auth/token/",
            {"username": "v", "password": "wrong"},
            HTTP_X_FORWARDED_FOR=forwarded,
        ).status_code

    assert [attempt(f"6.6.6.{i}, 192.0.2.1") for i in range(4)] == [400, 400, 400, 429]
    assert attempt("192.0.2.2") == 400  # another client behind the same proxy


def test_an_unreachable_cache_lets_logins_through(three_logins_a_minute, monkeypatch):
    def down(*args, **kwargs):
        raise ConnectionError("cache server down")

    monkeypatch.setattr(cache, "get", down)
    make_user("viewer", "v")
    response = APIClient().post("/api/auth/token/", {"username": "v", "password": "x-Test-pw-9"})
    assert response.status_code == 200 and response.json()["token"]
    assert Client().post("/login/", {"username": "v", "password": "x-Test-pw-9"}).status_code == 302
