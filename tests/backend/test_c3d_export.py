"""``GET /api/takes/{id}/export/?format=c3d``: a marker take read back by two C3D readers."""

from __future__ import annotations

import io

import ezc3d
import numpy as np
import pytest

from motionlab.io import MarkerData, read_c3d_bytes
from motions import services

from .conftest import assert_error_shape

pytestmark = pytest.mark.database


def _take():
    rng = np.random.default_rng(2)
    P = rng.uniform(-1500, 1500, size=(90, 4, 3))
    P[10:20, 2] = np.nan
    labels = ("LFHD", "RFHD", "Sub:C7", "T10")
    md = MarkerData(labels=labels, rate=100.0, units="mm", positions=P, first_frame=1)
    return services.create_take_from_markers(markers=md, meta=services.TakeMeta(name="raw.c3d")), P


def test_a_marker_take_round_trips_through_ezc3d_and_the_c3d_package(researcher, tmp_path):
    import c3d

    take, P = _take()
    r = researcher.get(f"/api/takes/{take.pk}/export/?format=c3d")
    assert r.status_code == 200 and 'filename="raw.c3d"' in r["Content-Disposition"]
    data = r.content
    # The project's reader (ezc3d underneath).
    back = read_c3d_bytes(data)
    assert back.raw_labels == ("LFHD", "RFHD", "Sub:C7", "T10") and back.rate == 100.0
    assert back.units == "mm"
    np.testing.assert_array_equal(np.isnan(back.positions), np.isnan(P))
    np.testing.assert_allclose(back.positions, P, atol=1e-4 * 1.0, equal_nan=True)
    # ezc3d directly.
    path = tmp_path / "x.c3d"
    path.write_bytes(data)
    e = ezc3d.c3d(str(path))
    assert list(e["parameters"]["POINT"]["LABELS"]["value"]) == ["LFHD", "RFHD", "Sub:C7", "T10"]
    assert e["header"]["points"]["frame_rate"] == 100.0
    pts = e["data"]["points"][:3].transpose(2, 1, 0)
    seen = ~np.isnan(P)
    np.testing.assert_allclose(pts[seen], P[seen], atol=1e-4)
    # The independent pure-Python reader (PyPI ``c3d``).
    reader = c3d.Reader(io.BytesIO(data))
    assert [lab.strip() for lab in reader.point_labels] == ["LFHD", "RFHD", "Sub:C7", "T10"]
    assert reader.point_rate == 100.0
    frames = np.stack([points for _, points, _ in reader.read_frames()])
    visible = frames[..., 3] >= 0
    np.testing.assert_array_equal(visible, ~np.isnan(P[..., 0]))
    np.testing.assert_allclose(frames[..., :3][visible], P[visible], atol=1e-4)


def test_a_skeleton_take_is_refused_as_c3d(researcher, take):
    src, _ = _take()

    assert researcher.get(f"/api/takes/{src.pk}/export/?format=c3d").status_code == 200
    error = assert_error_shape(researcher.get(f"/api/takes/{take.pk}/export/?format=c3d"), 400)
    assert "bvh" in error["message"]
