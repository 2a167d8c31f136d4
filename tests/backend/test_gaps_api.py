"""``GET /api/takes/{id}/gaps/``: the gap report of a marker take."""

from __future__ import annotations

import numpy as np
import pytest

from motionlab.io import MarkerData
from motions import services

from .conftest import assert_error_shape

pytestmark = pytest.mark.database


def _marker_take():
    rng = np.random.default_rng(1)
    p = rng.normal(size=(120, 2, 3)) * 100
    p[30:42, 1] = np.nan
    md = MarkerData(labels=("LFHD", "RFHD"), rate=60.0, units="mm", positions=p, first_frame=1)
    return services.create_take_from_markers(markers=md, meta=services.TakeMeta(name="raw"))


@pytest.mark.parametrize("role", ["viewer", "laban_expert", "researcher", "admin"])
def test_every_role_reads_the_gaps_of_a_marker_take(client_for, role):
    take = _marker_take()
    r = client_for(role).get(f"/api/takes/{take.pk}/gaps/")
    assert r.status_code == 200, r.content
    body = r.json()
    assert body["take"] == take.pk and body["frame_count"] == 120 and body["rate"] == 60.0
    lfhd, rfhd = body["markers"]
    assert lfhd["label"] == "LFHD" and lfhd["gaps"] == [] and lfhd["fraction_missing"] == 0
    assert rfhd["gaps"] == [
        {"start": 30, "length": 12, "start_s": 0.5, "length_s": 0.2, "edge": False}
    ]
    assert rfhd["fraction_missing"] == pytest.approx(0.1)


def test_a_skeleton_take_has_no_gap_report(researcher, take):
    error = assert_error_shape(researcher.get(f"/api/takes/{take.pk}/gaps/"), 400, "invalid")
    assert "skeleton take" in error["message"]


def test_anonymous_users_and_unknown_takes_are_refused(client_for, db):
    take = _marker_take()
    assert client_for(None).get(f"/api/takes/{take.pk}/gaps/").status_code in (401, 403)
    assert_error_shape(client_for("viewer").get("/api/takes/999999/gaps/"), 404)
