"""Panels: a closed panel's results are frozen; an open panel hides its other members."""

from __future__ import annotations

import pytest
from rest_framework.test import APIClient

from laban.models import EffortAnnotation
from motions.models import Take

from .conftest import assert_error_shape, client_of, expert_client, make_user

pytestmark = pytest.mark.django_db


def span(take: Take, **values) -> dict:
    return {"take": take.pk, "start_frame": 0, "end_frame": 10, **values}


def open_panel(researcher: APIClient, take: Take, experts: list[str], name: str = "p1") -> int:
    response = researcher.post(
        "/api/panels/", {"name": name, "takes": [take.pk], "experts": experts}
    )
    assert response.status_code == 201, response.json()
    return response.json()["id"]


def test_closing_a_panel_freezes_its_members_annotations_on_its_takes(take, researcher, users):
    ann, bob = expert_client("ann"), expert_client("bob")
    panel = open_panel(researcher, take, ["ann", "bob"])
    aid = ann.post("/api/annotations/", span(take, space=0.5)).json()["id"]
    bid = bob.post("/api/annotations/", span(take, space=-0.5)).json()["id"]
    assert ann.patch(f"/api/annotations/{aid}/", {"space": 0.6}).status_code == 200  # still open
    assert researcher.post(f"/api/panels/{panel}/close/").status_code == 200

    error = assert_error_shape(ann.patch(f"/api/annotations/{aid}/", {"space": 1.0}), 409)
    assert error["code"] == "panel_closed" and "closed" in error["message"]
    assert "p1" in error["message"] and "admin" in error["message"]
    assert_error_shape(bob.delete(f"/api/annotations/{bid}/"), 409, "panel_closed")
    assert EffortAnnotation.objects.get(pk=aid).space == 0.6
    assert EffortAnnotation.objects.filter(pk=bid).exists()
    # Members cannot add to the closed panel's take either (their view is no longer blind).
    assert_error_shape(ann.post("/api/annotations/", span(take, space=0.1)), 409, "panel_closed")
    assert EffortAnnotation.objects.count() == 2

    admin = client_of(users["admin"])
    assert admin.patch(f"/api/annotations/{aid}/", {"space": 0.7}).status_code == 200
    assert admin.delete(f"/api/annotations/{bid}/").status_code == 204


def test_a_closed_panel_leaves_other_annotations_and_later_panels_writable(take, researcher):
    ann, carol = expert_client("ann"), expert_client("carol")
    before = ann.post("/api/annotations/", span(take, weight=0.2)).json()["id"]  # no panel yet
    first = open_panel(researcher, take, ["ann"])
    assert researcher.post(f"/api/panels/{first}/close/").status_code == 200
    # Made before the panel opened: not part of its results.
    assert ann.patch(f"/api/annotations/{before}/", {"weight": 0.3}).status_code == 200
    # Not a member: free to annotate the take.
    cid = carol.post("/api/annotations/", span(take, weight=-0.2)).json()["id"]
    assert carol.patch(f"/api/annotations/{cid}/", {"weight": -0.3}).status_code == 200
    # A new panel on the same take takes the member's new annotations, editable while open.
    second = open_panel(researcher, take, ["ann"], name="p2")
    made = ann.post("/api/annotations/", span(take, weight=0.9))
    assert made.status_code == 201 and made.json()["panel"] == second
    assert ann.patch(f"/api/annotations/{made.json()['id']}/", {"weight": 0.8}).status_code == 200


def test_closing_twice_keeps_the_first_close_time(take, researcher):
    make_user("laban_expert", "ann")
    panel = open_panel(researcher, take, ["ann"])
    first = researcher.post(f"/api/panels/{panel}/close/").json()["closed_at"]
    assert researcher.post(f"/api/panels/{panel}/close/").json()["closed_at"] == first


def test_experts_see_only_their_panels_and_no_other_member_while_open(take, researcher):
    ann = expert_client("ann")
    make_user("laban_expert", "bob")
    make_user("laban_expert", "carol")
    mine = open_panel(researcher, take, ["ann", "bob"], name="mine")
    open_panel(researcher, take, ["bob", "carol"], name="theirs")

    listed = ann.get("/api/panels/").json()["results"]
    assert [(p["name"], p["experts"], p["expert_count"]) for p in listed] == [("mine", ["ann"], 2)]
    assert ann.get(f"/api/panels/{mine}/").json()["experts"] == ["ann"]
    everything = researcher.get("/api/panels/").json()["results"]
    assert sorted(p["name"] for p in everything) == ["mine", "theirs"]
    assert {p["name"]: sorted(p["experts"]) for p in everything}["mine"] == ["ann", "bob"]
    assert researcher.post(f"/api/panels/{mine}/close/").status_code == 200
    assert sorted(ann.get(f"/api/panels/{mine}/").json()["experts"]) == ["ann", "bob"]


def test_viewers_see_no_panel(take, researcher, client_for):
    make_user("laban_expert", "ann")
    open_panel(researcher, take, ["ann"])
    assert client_for("viewer").get("/api/panels/").json()["results"] == []


def test_a_closed_panel_s_results_cannot_be_undone_by_editing_or_deleting_it(
    take, researcher, users
):
    """A researcher could delete a closed panel (its annotations became editable again),
    rewrite its experts and takes, or delete its take with every frozen annotation on it."""
    ann = expert_client("ann")
    make_user("laban_expert", "bob")
    panel = open_panel(researcher, take, ["ann"])
    aid = ann.post("/api/annotations/", span(take, space=0.5)).json()["id"]
    # Open: the researcher may still change the panel.
    assert researcher.patch(f"/api/panels/{panel}/", {"experts": ["ann", "bob"]}).status_code == 200
    assert researcher.post(f"/api/panels/{panel}/close/").status_code == 200

    for response in (
        researcher.delete(f"/api/panels/{panel}/"),
        researcher.patch(f"/api/panels/{panel}/", {"experts": ["bob"]}),
        researcher.put(
            f"/api/panels/{panel}/", {"name": "x", "takes": [take.pk], "experts": ["bob"]}
        ),
    ):
        error = assert_error_shape(response, 409, "panel_closed")
        assert "admin" in error["message"]
    error = assert_error_shape(researcher.delete(f"/api/takes/{take.pk}/"), 409, "panel_closed")
    assert "closed annotation panel" in error["message"]
    assert Take.objects.filter(pk=take.pk).exists()
    assert_error_shape(ann.patch(f"/api/annotations/{aid}/", {"space": 1.0}), 409)  # still frozen
    detail = researcher.get(f"/api/panels/{panel}/").json()
    assert sorted(detail["experts"]) == ["ann", "bob"] and detail["name"] == "p1"

    admin = client_of(users["admin"])
    assert admin.patch(f"/api/panels/{panel}/", {"name": "renamed"}).status_code == 200
    assert admin.delete(f"/api/panels/{panel}/").status_code == 204


def test_only_laban_experts_sit_on_a_panel(take, researcher):
    make_user("viewer", "vic")
    expert_client("ann")
    response = researcher.post(
        "/api/panels/", {"name": "p", "takes": [take.pk], "experts": ["ann", "vic"]}
    )
    error = assert_error_shape(response, 400)
    assert "vic" in error["fields"]["experts"][0] and "Laban experts" in error["message"]


def test_a_take_whose_closed_panel_made_nothing_on_it_can_still_be_deleted(take, researcher):
    """The guard looked at any closed panel and any annotation: a take with only open-panel
    or panel-less annotations could not be deleted, while frozen ones moved off a panel's
    take list were not protected."""
    ann = expert_client("ann")
    closed = open_panel(researcher, take, ["ann"], name="empty")
    assert researcher.post(f"/api/panels/{closed}/close/").status_code == 200
    other = expert_client("bob")  # not on the closed panel: annotates freely
    assert other.post("/api/annotations/", span(take, weight=0.3)).status_code == 201
    assert ann.get("/api/annotations/").status_code == 200
    assert researcher.delete(f"/api/takes/{take.pk}/").status_code == 204


def second_take(take: Take) -> Take:
    from motionlab import synthetic
    from motions import services as motion_services

    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("wave", seconds=2.0),
        meta=motion_services.TakeMeta(name="synthetic wave"),
        source=Take.Source.SYNTHETIC,
    )


def test_progress_counts_each_expert_s_annotated_takes_under_the_panel(take, researcher):
    ann, bob = expert_client("ann"), expert_client("bob")
    other = second_take(take)
    response = researcher.post(
        "/api/panels/", {"name": "study", "takes": [take.pk, other.pk], "experts": ["ann", "bob"]}
    )
    panel = response.json()["id"]
    assert ann.post("/api/annotations/", span(take, space=0.5)).status_code == 201
    assert ann.post("/api/annotations/", {**span(take, time=0.2), "start_frame": 10,
                                          "end_frame": 20}).status_code == 201  # fmt: skip
    assert bob.post("/api/annotations/", span(other, weight=-0.4)).status_code == 201

    body = researcher.get(f"/api/panels/{panel}/").json()
    assert body["take_list"] == [
        {"id": take.pk, "name": take.name},
        {"id": other.pk, "name": other.name},
    ]
    rows = {r["expert"]: r for r in body["progress"]}
    assert rows["ann"] == {"expert": "ann", "takes": [take.pk], "annotated_takes": 1,
                           "annotations": 2}  # fmt: skip
    assert rows["bob"]["takes"] == [other.pk] and rows["bob"]["annotations"] == 1
    assert body["created_by"] == "user-researcher"
    # Blind while open: an expert sees their own row only, and all of them once it closes.
    mine = ann.get(f"/api/panels/{panel}/").json()["progress"]
    assert [r["expert"] for r in mine] == ["ann"]
    researcher.post(f"/api/panels/{panel}/close/")
    assert len(ann.get(f"/api/panels/{panel}/").json()["progress"]) == 2


def test_a_page_of_panels_counts_progress_in_a_bounded_number_of_queries(
    take, researcher, django_assert_max_num_queries
):
    expert_client("ann")
    for i in range(6):
        open_panel(researcher, take, ["ann"], name=f"p{i}")
    with django_assert_max_num_queries(12):
        listed = researcher.get("/api/panels/").json()["results"]
    assert len(listed) == 6 and all(p["progress"][0]["expert"] == "ann" for p in listed)


def test_a_panel_needs_experts_and_takes_and_nothing_is_written(take, researcher):
    from laban.models import Panel

    make_user("laban_expert", "ann")
    no_experts = researcher.post("/api/panels/", {"name": "x", "takes": [take.pk], "experts": []})
    error = assert_error_shape(no_experts, 400)
    assert "at least one Laban expert" in error["fields"]["experts"][0]
    no_takes = researcher.post("/api/panels/", {"name": "x", "takes": [], "experts": ["ann"]})
    assert "at least one take" in assert_error_shape(no_takes, 400)["fields"]["takes"][0]
    unknown = researcher.post(
        "/api/panels/", {"name": "x", "takes": [take.pk], "experts": ["nobody"]}
    )
    assert_error_shape(unknown, 400)
    assert not Panel.objects.exists()


def test_only_the_panel_s_maker_or_an_admin_changes_closes_or_deletes_it(take, researcher, users):
    from laban.models import Panel

    make_user("laban_expert", "ann")
    panel = open_panel(researcher, take, ["ann"])
    colleague = client_of(make_user("researcher", "colleague"))
    error = assert_error_shape(colleague.delete(f"/api/panels/{panel}/"), 403, "not_panel_owner")
    assert "user-researcher" in error["message"]
    assert_error_shape(colleague.patch(f"/api/panels/{panel}/", {"name": "mine"}), 403)
    assert_error_shape(colleague.post(f"/api/panels/{panel}/close/"), 403, "not_panel_owner")
    assert Panel.objects.get(pk=panel).is_open and Panel.objects.get(pk=panel).name == "p1"
    assert_error_shape(expert_client("eve").delete(f"/api/panels/{panel}/"), 403)
    assert (
        client_of(users["admin"]).patch(f"/api/panels/{panel}/", {"name": "a"}).status_code == 200
    )
    assert researcher.delete(f"/api/panels/{panel}/").status_code == 204
    assert not Panel.objects.exists()


def test_researchers_list_the_laban_experts_for_the_panel_form(researcher, client_for):
    make_user("laban_expert", "ann")
    make_user("laban_expert", "bob")
    make_user("viewer", "vic")
    listed = [e["username"] for e in researcher.get("/api/experts/").json()]
    assert listed == sorted(listed) and {"ann", "bob"} <= set(listed) and "vic" not in listed
    assert_error_shape(client_for("laban_expert").get("/api/experts/"), 403)
    assert_error_shape(client_for("viewer").get("/api/experts/"), 403)
