"""Nothing lands after a close: answers racing a campaign's close and annotation edits racing
a panel's close are stored before it or refused (409), never stored after it.

A database-behaviour module (``tests/conftest.py`` DATABASE_MODULES): ``make test`` runs it on
SQLite and again on PostgreSQL, where the row locks (``FOR SHARE`` on the write paths, ``FOR
UPDATE`` in the closes) are what keeps it true. Each round starts the writers and the close
together at a barrier, many rounds, each writer on its own connection.
"""

from __future__ import annotations

import random
import threading
from collections.abc import Callable

import pytest
from django.contrib.auth.models import Group
from django.db import connection
from rest_framework.test import APIClient

from laban.models import EffortAnnotation, Panel
from surveys.models import Campaign, Question, Response, Serve

from .conftest import make_user
from .test_surveys import campaign, pair  # noqa: F401  (fixtures)

ROUNDS = 12
WRITERS = 3


def client_of(user) -> APIClient:
    client = APIClient()
    client.force_authenticate(user)
    return client


def race(writers: list[Callable[[], None]], close: Callable[[], None], seed: int) -> None:
    """Run every writer and the close at once (after a barrier), the close a little late or
    early by a seeded random delay, each on its own database connection."""
    barrier = threading.Barrier(len(writers) + 1)
    errors: list[BaseException] = []
    delay = random.Random(seed).uniform(0.0, 0.03)

    def wrap(fn: Callable[[], None], wait: float) -> Callable[[], None]:
        def target() -> None:
            try:
                barrier.wait()
                if wait:
                    threading.Event().wait(wait)
                fn()
            except BaseException as exc:  # reported below, in the test's thread
                errors.append(exc)
            finally:
                connection.close()

        return target

    threads = [threading.Thread(target=wrap(w, 0.0)) for w in writers]
    threads.append(threading.Thread(target=wrap(close, delay)))
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert not errors, errors


@pytest.mark.django_db(transaction=True)
def test_no_answer_is_stored_after_its_campaign_closes(campaign, users):  # noqa: F811
    for name in ("viewer", "laban_expert", "researcher", "admin"):
        Group.objects.get_or_create(name=name)
    experts = [make_user("laban_expert", f"racer{i}") for i in range(WRITERS)]
    questions = list(Question.objects.filter(campaign=campaign).values_list("pk", flat=True))
    assert len(questions) >= 4
    Serve.objects.bulk_create(
        [Serve(question_id=q, expert=e, generated_on_left=True) for q in questions for e in experts]
    )
    url = f"/api/surveys/{campaign.pk}"
    stored = refused = 0
    for round_ in range(ROUNDS):
        Response.objects.filter(question__campaign=campaign).delete()
        Campaign.objects.filter(pk=campaign.pk).update(state=Campaign.State.READY, closed_at=None)
        statuses: list[tuple[int, str]] = []

        def answer(expert, statuses=statuses) -> Callable[[], None]:
            def run() -> None:
                client = client_of(expert)
                for q in questions:
                    r = client.post(f"{url}/responses/", {"question": q, "choice": "left"})
                    code = r.json()["error"]["code"] if r.status_code >= 400 else ""
                    statuses.append((r.status_code, code))
                    if r.status_code != 201:
                        return

            return run

        def close() -> None:
            response = client_of(users["researcher"]).post(f"{url}/close/")
            assert response.status_code == 200, response.json()

        race([answer(e) for e in experts], close, seed=round_)
        closed = Campaign.objects.get(pk=campaign.pk)
        assert closed.state == Campaign.State.CLOSED and closed.closed_at is not None
        answers = Response.objects.filter(question__campaign=campaign)
        late = list(answers.filter(created_at__gt=closed.closed_at).values_list("pk", "created_at"))
        assert not late, f"round {round_}: answers stored after the close at {closed.closed_at}"
        # Every refusal is the close's own code, never a 500.
        assert {s for s in statuses if s[0] != 201} <= {(409, "campaign_closed")}, statuses
        stored += answers.count()
        refused += sum(1 for s in statuses if s[0] == 409)
    assert stored and refused, (stored, refused)  # the race was run, not won by one side


@pytest.mark.django_db(transaction=True)
def test_no_annotation_is_made_or_changed_after_its_panel_closes(take, users):
    for name in ("viewer", "laban_expert", "researcher", "admin"):
        Group.objects.get_or_create(name=name)
    experts = [make_user("laban_expert", f"annotator{i}") for i in range(WRITERS)]
    stored = refused = 0
    for round_ in range(ROUNDS):
        panel = Panel.objects.create(name=f"round {round_}")
        panel.takes.set([take])
        panel.experts.set(experts)
        # One annotation of each expert exists before the race: edits race the close too.
        mine = {
            e.pk: EffortAnnotation.objects.create(
                annotator=e, take=take, panel=panel, start_frame=0, end_frame=10
            ).pk
            for e in experts
        }
        statuses: list[tuple[int, str]] = []

        def annotate(expert, statuses=statuses, mine=mine) -> Callable[[], None]:
            def run() -> None:
                client = client_of(expert)
                for i in range(6):
                    if i % 2:
                        r = client.patch(
                            f"/api/annotations/{mine[expert.pk]}/",
                            {"space": 0.1 * i},
                            format="json",
                        )
                    else:
                        r = client.post(
                            "/api/annotations/",
                            {"take": take.pk, "start_frame": i, "end_frame": i + 5, "weight": 0.5},
                            format="json",
                        )
                    code = r.json()["error"]["code"] if r.status_code >= 400 else ""
                    statuses.append((r.status_code, code))
                    if r.status_code >= 400:
                        return

            return run

        def close(panel=panel) -> None:
            response = client_of(users["researcher"]).post(f"/api/panels/{panel.pk}/close/")
            assert response.status_code == 200, response.json()

        race([annotate(e) for e in experts], close, seed=round_)
        panel.refresh_from_db()
        assert not panel.is_open and panel.closed_at is not None
        rows = EffortAnnotation.objects.filter(take=take, annotator__in=experts)
        after = rows.filter(created_at__gt=panel.closed_at)
        assert not after.filter(panel=panel).exists(), f"round {round_}: stored under it after"
        assert not after.filter(panel__isnull=True).exists()  # nor outside it, on its take
        frozen = rows.filter(panel=panel)
        edited = list(frozen.filter(updated_at__gt=panel.closed_at).values_list("pk", flat=True))
        assert not edited, f"round {round_}: annotations {edited} changed after the close"
        assert {s for s in statuses if s[0] >= 400} <= {(409, "panel_closed")}, statuses
        stored += sum(1 for s in statuses if s[0] < 400)
        refused += sum(1 for s in statuses if s[0] == 409)
        # The next round's panel is a new one: this round's annotations stay frozen under it.
        EffortAnnotation.objects.filter(take=take).delete()
    assert stored and refused, (stored, refused)
