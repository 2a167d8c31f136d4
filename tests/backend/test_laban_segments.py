"""Segments: researchers design them; an expert keeps to their own, and to none in a panel.

Segments are the units that annotations, agreement and surveys share, so an expert must not
rename, move or delete a segment someone else made, and nobody but the researcher may change
them while the take is in an open (blind) panel. An expert may still split a take for their
own annotation work outside a panel; viewers only read.
"""

from __future__ import annotations

import pytest

from laban.models import Panel
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Segment, Take

from .conftest import assert_error_shape, make_user

pytestmark = pytest.mark.django_db


@pytest.fixture
def segment(db, users) -> Segment:
    take = motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0),
        meta=motion_services.TakeMeta(name="synthetic punch"),
        source=Take.Source.SYNTHETIC,
    )
    return Segment.objects.create(
        take=take, name="prep", start_frame=0, end_frame=20, created_by=users["researcher"]
    )


def new_segment(segment: Segment, start: int = 20) -> dict:
    return {"take": segment.take_id, "name": "mine", "start_frame": start, "end_frame": start + 10}


@pytest.mark.parametrize("role", ["researcher", "admin"])
def test_researchers_and_admins_edit_any_segment(segment, role, client_for):
    client = client_for(role)
    assert client.patch(f"/api/segments/{segment.pk}/", {"name": "x"}).status_code == 200
    assert client.delete(f"/api/segments/{segment.pk}/").status_code == 204


def test_viewers_only_read_segments(segment, client_for):
    client = client_for("viewer")
    assert client.get(f"/api/segments/{segment.pk}/").status_code == 200
    assert_error_shape(client.post("/api/segments/", new_segment(segment)), 403)
    assert_error_shape(client.patch(f"/api/segments/{segment.pk}/", {"name": "x"}), 403)
    assert_error_shape(client.delete(f"/api/segments/{segment.pk}/"), 403)


def test_an_expert_edits_their_own_segments_but_not_the_researchers(segment, client_for):
    client = client_for("laban_expert")
    mine = client.post("/api/segments/", new_segment(segment))
    assert mine.status_code == 201, mine.json()
    assert client.patch(f"/api/segments/{mine.json()['id']}/", {"name": "x"}).status_code == 200
    body = assert_error_shape(client.patch(f"/api/segments/{segment.pk}/", {"name": "x"}), 403)
    assert "who made" in body["message"]
    assert_error_shape(client.delete(f"/api/segments/{segment.pk}/"), 403)
    assert Segment.objects.get(pk=segment.pk).name == "prep"
    assert client.delete(f"/api/segments/{mine.json()['id']}/").status_code == 204


def test_in_an_open_panel_only_the_researcher_changes_segments(segment, users, client_for):
    expert = client_for("laban_expert")
    own = Segment.objects.create(
        take=segment.take, name="own", start_frame=30, end_frame=40,
        created_by=users["laban_expert"],
    )  # fmt: skip
    panel = Panel.objects.create(name="p", created_by=users["researcher"])
    panel.takes.add(segment.take)
    panel.experts.add(users["laban_expert"], make_user("laban_expert", "other"))
    body = assert_error_shape(expert.post("/api/segments/", new_segment(segment, 45)), 403)
    assert "open panel" in body["message"]
    assert_error_shape(expert.patch(f"/api/segments/{own.pk}/", {"name": "x"}), 403)
    assert_error_shape(expert.delete(f"/api/segments/{own.pk}/"), 403)
    assert (
        client_for("researcher").patch(f"/api/segments/{segment.pk}/", {"name": "x"}).status_code
        == 200
    )
    panel.is_open = False
    panel.save()
    assert expert.patch(f"/api/segments/{own.pk}/", {"name": "y"}).status_code == 200
