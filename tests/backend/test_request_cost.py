"""The hot requests: what they cost, and that nothing they read about the caller goes stale.

Token authentication reads the user and their roles in one statement (common.authentication),
other requests read the roles with one fixed statement (common.roles), and the survey player's
endpoints read with fixed SQL (surveys.services). These tests pin the statement counts the
load benchmark relies on, and that a role granted or revoked, a user deactivated or a token
deleted counts from the very next request.
"""

from __future__ import annotations

import pytest
from django.contrib.auth.models import Group
from rest_framework.authtoken.models import Token
from rest_framework.test import APIClient

from common.authentication import RoleTokenAuthentication
from surveys.models import Question, Response, Serve

from .conftest import assert_error_shape, make_user
from .test_surveys import campaign, pair  # noqa: F401  (fixtures)


def token_client(user) -> tuple[APIClient, Token]:
    token = Token.objects.create(user=user)
    client = APIClient()
    client.credentials(HTTP_AUTHORIZATION=f"Token {token.key}")
    return client, token


def group(name: str) -> Group:
    return Group.objects.get_or_create(name=name)[0]


@pytest.mark.django_db
def test_role_changes_count_from_the_next_token_request():
    user = make_user("viewer", "changing")
    client, _ = token_client(user)
    assert client.get("/api/me/").json()["roles"] == ["viewer"]
    take_write = {"take": 1, "start_frame": 0, "end_frame": 1}
    assert_error_shape(client.post("/api/annotations/", take_write), 403)

    user.groups.add(group("laban_expert"))
    assert client.get("/api/me/").json()["roles"] == ["laban_expert", "viewer"]
    # past the permission check now: the unknown take is refused by validation instead
    assert_error_shape(client.post("/api/annotations/", take_write), 400)

    user.groups.clear()
    assert_error_shape(client.get("/api/me/"), 403)
    user.is_superuser = True
    user.save()
    assert client.get("/api/me/").json()["roles"] == ["admin"]


@pytest.mark.django_db
def test_role_changes_count_from_the_next_session_request():
    user = make_user("viewer", "browser")
    client = APIClient()
    client.force_login(user)  # a real session, as the pages use
    assert client.get("/api/me/").json()["roles"] == ["viewer"]
    user.groups.add(group("researcher"))
    assert client.get("/api/me/").json()["roles"] == ["researcher", "viewer"]
    user.groups.remove(group("viewer"), group("researcher"))
    assert_error_shape(client.get("/api/me/"), 403)


@pytest.mark.django_db
def test_deactivated_users_and_deleted_tokens_are_refused_at_once():
    user = make_user("viewer", "leaving")
    client, token = token_client(user)
    assert client.get("/api/me/").status_code == 200
    user.is_active = False
    user.save()
    assert_error_shape(client.get("/api/me/"), 401)
    user.is_active = True
    user.save()
    assert client.get("/api/me/").status_code == 200
    token.delete()
    assert_error_shape(client.get("/api/me/"), 401)


@pytest.mark.django_db
def test_bad_token_headers_are_refused_in_the_error_shape():
    make_user("viewer", "someone")
    for header in ("Token", "Token two parts", "Token no-such-key", "Token ' OR 1=1 --"):
        client = APIClient()
        client.credentials(HTTP_AUTHORIZATION=header)
        assert_error_shape(client.get("/api/me/"), 401)


@pytest.mark.django_db
def test_the_token_handed_on_is_the_stored_one():
    user = make_user("laban_expert", "holder")
    user.groups.add(group("researcher"))
    token = Token.objects.create(user=user)
    got_user, got_token = RoleTokenAuthentication().authenticate_credentials(token.key)
    assert got_user == user and got_user.username == "holder"
    assert got_user.date_joined == user.date_joined  # the ORM's conversions (aware datetimes)
    assert got_token.key == token.key and got_token.user is got_user
    assert got_token.created == token.created  # deferred, read on access
    assert got_user._ems_roles == {"laban_expert", "researcher"}


@pytest.mark.django_db
def test_a_token_request_spends_one_statement_before_the_view(django_assert_num_queries):
    client, _ = token_client(make_user("laban_expert", "cheap"))
    with django_assert_num_queries(1):  # /api/me/ itself reads nothing more
        assert client.get("/api/me/").status_code == 200


@pytest.mark.django_db(transaction=True)
def test_survey_requests_cost_a_fixed_number_of_statements(
    campaign,  # noqa: F811
    django_assert_num_queries,
):
    """In autocommit, as under gunicorn: no BEGIN/COMMIT around single inserts. An answer
    is the exception: its read of the campaign's state and its insert share a transaction,
    so that it never lands after a close (test_close_races): two statements more, its
    BEGIN (SQLite: BEGIN IMMEDIATE) and its COMMIT (or ROLLBACK)."""
    transaction_statements = 2
    client, _ = token_client(make_user("laban_expert", "counted"))
    url = f"/api/surveys/{campaign.pk}"
    with django_assert_num_queries(5):  # auth, campaign, order, question, insert of the side
        first = client.get(f"{url}/next/").json()
    with django_assert_num_queries(4):  # shown before: its stored side, no insert
        assert client.get(f"{url}/next/").json() == first
    # auth, campaign, question with side and the campaign's state (share-locked), insert
    with django_assert_num_queries(4 + transaction_statements):
        r = client.post(f"{url}/responses/", {"question": first["id"], "choice": "left"})
        assert r.status_code == 201
    # the duplicate: refused by the unique constraint, then rolled back
    with django_assert_num_queries(4 + transaction_statements):
        assert_error_shape(
            client.post(f"{url}/responses/", {"question": first["id"], "choice": "left"}), 409
        )
    assert Response.objects.filter(question_id=first["id"]).count() == 1


@pytest.mark.django_db
def test_the_stored_side_is_the_one_shown_and_scored(campaign):  # noqa: F811
    # An identical-pair attention check shows one clip on both sides, so its side cannot be
    # told apart: which question comes first depends on the SECRET_KEY-seeded serving order.
    Question.objects.filter(campaign=campaign, kind=Question.Kind.IDENTICAL).delete()
    user = make_user("laban_expert", "sided")
    client, _ = token_client(user)
    url = f"/api/surveys/{campaign.pk}"
    shown = client.get(f"{url}/next/").json()
    question = Question.objects.select_related("generated", "control").get(pk=shown["id"])
    serve = Serve.objects.get(question=question, expert=user)
    generated = question.generated.take_id
    assert (shown["left"] == generated) == serve.generated_on_left
    # whatever is stored wins over the side the server would pick now
    Serve.objects.filter(pk=serve.pk).update(generated_on_left=not serve.generated_on_left)
    again = client.get(f"{url}/next/").json()
    assert (again["left"], again["right"]) == (shown["right"], shown["left"])
    assert (
        client.post(f"{url}/responses/", {"question": shown["id"], "choice": "left"}).status_code
        == 201
    )
    stored = Response.objects.get(question=question, expert=user)
    assert stored.chose_generated == (again["left"] == generated)


@pytest.mark.django_db
def test_unknown_and_out_of_range_questions_are_refused(campaign):  # noqa: F811
    client, _ = token_client(make_user("laban_expert", "ranged"))
    url = f"/api/surveys/{campaign.pk}/responses/"
    for bad in (0, -5, 10**9, 2**63, 2**80):
        assert_error_shape(client.post(url, {"question": bad, "choice": "left"}), 400, "invalid")
    assert not Response.objects.exists()
