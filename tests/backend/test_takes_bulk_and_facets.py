"""Editing many takes at once (all or none) and the takes list's facets (suggestions for
every filter from the whole database, narrowed by the other filters)."""

from __future__ import annotations

import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext

from motionlab import synthetic
from motions import services
from motions.models import CaptureSession, Performer, Take

from .conftest import assert_error_shape, client_of, make_user

# Transactions, rollbacks, locks, aggregates and query counts: run on PostgreSQL too.
pytestmark = [pytest.mark.django_db, pytest.mark.database]


def make(name: str, **meta) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase("walk", seconds=0.3),
        meta=services.TakeMeta(name=name, **meta),
        source=Take.Source.SYNTHETIC,
    )


@pytest.fixture
def three(db) -> list[Take]:
    return [
        make("walk a", content="walk", style="proud", performer="Ann"),
        make("walk b", content="walk", style="sad", performer="Ann", session="day 1"),
        make("run c", content="run", style="proud", intensity="high"),
    ]


def bulk(client, ids, **changes):
    return client.post("/api/takes/bulk-update/", {"ids": ids, "set": changes}, format="json")


def snapshot() -> list[tuple]:
    return list(
        Take.objects.order_by("pk").values_list(
            "pk", "name", "content", "style", "intensity", "labels", "performer", "session"
        )
    )


# ---------------------------------------------------------------------------- bulk update


def test_a_bulk_update_sets_the_fields_on_every_selected_take(researcher, three):
    a, b, c = three
    response = bulk(researcher, [a.pk, b.pk], intensity="high", style="active", labels={"x": 1})
    assert response.status_code == 200, response.json()
    body = response.json()
    assert body["updated"] == 2
    assert [t["id"] for t in body["takes"]] == [a.pk, b.pk]
    assert all(t["intensity"] == "high" and t["style"] == "active" for t in body["takes"])
    for take in (a, b):
        take.refresh_from_db()
        assert (take.intensity, take.style, take.labels) == ("high", "active", {"x": 1})
    c.refresh_from_db()
    assert (c.style, c.labels) == ("proud", {})  # not selected: untouched


def test_a_bulk_update_links_a_performer_by_id_or_name_and_a_session_by_name(researcher, three):
    a, b, c = three
    bob = Performer.objects.create(name="Bob")
    assert bulk(researcher, [a.pk, c.pk], performer=str(bob.pk), session="day 2").status_code == 200
    for take in (a, c):
        take.refresh_from_db()
        assert take.performer == bob and take.session.name == "day 2"
        assert take.session.performer == bob  # a session belongs to the take's performer
    assert bulk(researcher, [a.pk], performer="Cleo").status_code == 200
    a.refresh_from_db()
    assert a.performer.name == "Cleo"
    assert bulk(researcher, [a.pk, b.pk], performer="", session=None).status_code == 200
    b.refresh_from_db()
    assert (b.performer, b.session) == (None, None)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"intensity": "extreme"}, "intensity"),
        ({"labels": [1, 2]}, "labels"),
        ({"fps": 10}, "fps"),
        ({"name": "same for all"}, "name"),
        ({"content": "x" * 101}, "content"),
    ],
)
def test_a_bad_field_is_a_400_naming_it_with_nothing_written(researcher, three, changes, field):
    before = snapshot()
    error = assert_error_shape(bulk(researcher, [t.pk for t in three], **changes), 400, "invalid")
    assert field in error["fields"]["set"], error
    assert snapshot() == before


def test_an_unknown_performer_id_is_a_400_with_nothing_written(researcher, three):
    before, performers = snapshot(), Performer.objects.count()
    error = assert_error_shape(
        bulk(researcher, [t.pk for t in three], performer="999999", intensity="low"), 400
    )
    assert "999999" in error["message"] and "performer" in error["fields"]
    assert snapshot() == before and Performer.objects.count() == performers


def test_an_unknown_take_id_is_a_400_naming_it_with_nothing_written(researcher, three):
    before = snapshot()
    sessions = CaptureSession.objects.count()
    error = assert_error_shape(
        bulk(researcher, [three[0].pk, 999998, three[1].pk, 999999], intensity="low",
             session="new session"),
        400,
    )  # fmt: skip
    assert "999998" in error["message"] and "999999" in error["message"]
    assert error["fields"]["missing"] == [999998, 999999]
    assert snapshot() == before and CaptureSession.objects.count() == sessions


def test_researchers_edit_survey_clips_too(researcher, three):
    """Survey clips are hidden from whoever is not a researcher (who may not write anyway);
    researchers and admins see and edit them."""
    clip = make("clip", labels={"survey": {"campaign": 1}})
    assert bulk(researcher, [clip.pk], intensity="low").status_code == 200


def test_an_empty_or_malformed_request_is_a_400(researcher, three):
    assert_error_shape(bulk(researcher, [three[0].pk]), 400)  # nothing to set
    assert_error_shape(bulk(researcher, [], intensity="low"), 400)
    assert_error_shape(bulk(researcher, ["abc"], intensity="low"), 400)
    response = researcher.post("/api/takes/bulk-update/", {"set": {}}, format="json")
    assert "ids" in assert_error_shape(response, 400)["fields"]


def test_a_failure_on_a_later_take_undoes_the_earlier_ones(researcher, three, monkeypatch):
    """All or none even past validation: a write that fails on the third take (a disk or
    database error) leaves the first two, and the performer made for them, as they were."""
    before, performers = snapshot(), Performer.objects.count()
    real_save = Take.save
    calls = []

    def failing_save(self, *args, **kwargs):
        calls.append(self.pk)
        if len(calls) == 3:
            raise RuntimeError("the database went away")
        return real_save(self, *args, **kwargs)

    monkeypatch.setattr(Take, "save", failing_save)
    with pytest.raises(RuntimeError):
        researcher.post(
            "/api/takes/bulk-update/",
            {"ids": [t.pk for t in three], "set": {"performer": "Dora", "intensity": "low"}},
            format="json",
        )
    monkeypatch.setattr(Take, "save", real_save)
    assert len(calls) == 3
    assert snapshot() == before and Performer.objects.count() == performers


@pytest.mark.parametrize("role", ["viewer", "laban_expert"])
def test_viewers_and_experts_cannot_bulk_update(role, client_for, three):
    before = snapshot()
    assert_error_shape(bulk(client_for(role), [three[0].pk], intensity="high"), 403)
    assert snapshot() == before


def test_an_admin_may_bulk_update(client_for, three):
    assert bulk(client_for("admin"), [three[0].pk], intensity="low").status_code == 200


def test_a_bulk_update_costs_the_same_few_queries_per_take(researcher, three):
    ids = [t.pk for t in three]
    bulk(researcher, ids[:1], intensity="neutral")  # warm the role lookup of this user
    with CaptureQueriesContext(connection) as one:
        assert bulk(researcher, ids[:1], intensity="low").status_code == 200
    with CaptureQueriesContext(connection) as many:
        assert bulk(researcher, ids, intensity="high").status_code == 200
    # One UPDATE per take; the reads and the response do not grow with the selection.
    assert len(many) - len(one) == len(ids) - 1


# ---------------------------------------------------------------------------- facets


def facets(client, **params):
    response = client.get("/api/takes/facets/", params)
    assert response.status_code == 200, response.json()
    return response.json()


def test_facets_count_every_value_of_every_filter_over_the_whole_database(client_for, three):
    body = facets(client_for("viewer"))
    assert body["content"] == [{"value": "walk", "count": 2}, {"value": "run", "count": 1}]
    assert body["style"] == [{"value": "proud", "count": 2}, {"value": "sad", "count": 1}]
    assert body["intensity"] == [{"value": "neutral", "count": 2}, {"value": "high", "count": 1}]
    assert body["kind"] == [{"value": "skeleton", "count": 3}]
    assert body["source"] == [{"value": "synthetic", "count": 3}]
    ann = Performer.objects.get(name="Ann")
    assert body["performer"] == [{"id": ann.pk, "name": "Ann", "count": 2}]
    day = CaptureSession.objects.get(name="day 1")
    assert body["session"] == [{"id": day.pk, "name": "day 1", "count": 1}]


def test_facets_narrow_by_the_other_filters_but_not_their_own(client_for, three):
    body = facets(client_for("viewer"), content="walk")
    # Other contents stay suggested (with what they would give), the rest narrow to walks.
    assert {r["value"] for r in body["content"]} == {"walk", "run"}
    assert body["style"] == [{"value": "proud", "count": 1}, {"value": "sad", "count": 1}]
    assert body["intensity"] == [{"value": "neutral", "count": 2}]
    body = facets(client_for("viewer"), search="run", performer="Ann")
    assert body["content"] == [] and body["style"] == []
    assert body["performer"] == []  # "run c" has no performer
    assert facets(client_for("viewer"), session="day 1")["content"] == [
        {"value": "walk", "count": 1}
    ]


def test_the_list_filters_by_session_and_kind_and_searches_names(client_for, three):
    viewer = client_for("viewer")
    day = CaptureSession.objects.get(name="day 1")
    for params, names in [
        ({"session": "day 1"}, ["walk b"]),
        ({"session": str(day.pk)}, ["walk b"]),
        ({"kind": "skeleton", "search": "WALK"}, ["walk a", "walk b"]),
        ({"kind": "markers"}, []),
    ]:
        rows = viewer.get("/api/takes/", {**params, "ordering": "name"}).json()["results"]
        assert [r["name"] for r in rows] == names, params


def test_facets_refuse_a_bad_filter_as_the_list_does(client_for, three):
    viewer = client_for("viewer")
    assert (
        "intensity"
        in assert_error_shape(viewer.get("/api/takes/facets/", {"intensity": "loud"}), 400)[
            "fields"
        ]
    )
    assert (
        "performer"
        in assert_error_shape(viewer.get("/api/takes/facets/", {"performer": "999999"}), 400)[
            "fields"
        ]
    )


def test_facets_hide_survey_clips_from_all_but_researchers(client_for, three):
    make("clip", content="secret", labels={"survey": {"campaign": 1}})
    assert "secret" not in {r["value"] for r in facets(client_for("laban_expert"))["content"]}
    assert "secret" in {r["value"] for r in facets(client_for("researcher"))["content"]}


def test_facets_need_a_role(client_for, three):
    assert_error_shape(client_for(None).get("/api/takes/facets/"), 401)
    nobody = client_of(make_user(None, "no-role"))
    assert_error_shape(nobody.get("/api/takes/facets/"), 403)


def test_facets_cost_one_query_per_facet_however_many_takes(client_for, three):
    viewer = client_for("viewer")
    facets(viewer)  # warm the role lookup of this client's user
    with CaptureQueriesContext(connection) as few:
        facets(viewer, content="walk")
    for i in range(5):
        make(f"more {i}", content=f"c{i}", style=f"s{i}", performer=f"P{i}", session=f"S{i}")
    with CaptureQueriesContext(connection) as more:
        facets(viewer, content="walk")
    assert len(more) == len(few) <= 8  # roles + 7 facets
