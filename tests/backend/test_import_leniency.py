"""Files the peer readers open despite a known quirk: imported, with the quirk said in the
take's provenance (issue 23). The refusals that stay refusals are checked here too."""

from __future__ import annotations

import struct
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile

from motionlab import io as mio
from motionlab import synthetic
from motions import services
from motions.models import Skeleton, Take
from tests.engine.test_c3d import write_analog_only_c3d

from .conftest import assert_error_shape

pytestmark = pytest.mark.django_db


def upload(client, data: bytes, name: str):
    return client.post("/api/takes/", {"file": SimpleUploadedFile(name, data)}, format="multipart")


def walk_bvh() -> str:
    return mio.write_bvh(synthetic.phrase("walk", seconds=1.0))


def with_extra_row(text: str) -> str:
    """The last frame row once more, ``Frames:`` unchanged, and trailing blank lines."""
    last = text.rstrip("\n").rsplit("\n", 1)[1]
    return text + last + "\n   \n\t\n"


def test_a_bvh_with_one_row_more_than_declared_imports_with_a_warning(researcher):
    text = walk_bvh()
    original = mio.read_bvh(text)
    response = upload(researcher, with_extra_row(text).encode(), "offbyone.bvh")
    assert response.status_code == 201, response.json()
    body = response.json()
    n = original.n_frames
    expected = (
        f"the file holds {n + 1} frame rows but declares Frames: {n}; read the declared {n} "
        "(a known exporter off-by-one)"
    )
    assert body["provenance"]["import_warnings"] == [expected]
    assert body["frame_count"] == n
    take = Take.objects.get(pk=body["id"])
    assert take.provenance["import_warnings"] == [expected]
    stored = services.load_motion(take)
    assert np.array_equal(stored.rotations, original.rotations)
    assert np.array_equal(stored.translations, original.translations)
    # The detail endpoint shows it too (the take page reads it from there).
    detail = researcher.get(f"/api/takes/{take.pk}/").json()
    assert detail["provenance"]["import_warnings"] == [expected]


def test_a_bvh_read_exactly_has_no_import_warnings(researcher):
    response = upload(researcher, (walk_bvh() + "  \n\n").encode(), "clean.bvh")
    assert response.status_code == 201, response.json()
    assert "import_warnings" not in response.json()["provenance"]


def test_a_bvh_with_fewer_rows_than_declared_is_still_a_400_with_nothing_written(
    researcher, no_new_files
):
    text = walk_bvh()
    n = mio.read_bvh(text).n_frames
    short = text.replace(f"Frames: {n}\n", f"Frames: {n + 1}\n", 1)
    error = assert_error_shape(upload(researcher, short.encode(), "short.bvh"), 400)
    assert f"'Frames: {n + 1}' but only {n} frame rows" in error["message"]
    assert "file" in error["fields"]
    assert not Take.objects.exists() and not Skeleton.objects.exists()
    no_new_files()


# ------------------------------------------------------------------------------------ C3D


def write_c3d(path: Path, frames: int = 30, markers: int = 3) -> None:
    """SYNTHETIC: a C3D written by ezc3d (100 Hz, mm)."""
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(f"M{k}" for k in range(markers))
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, markers, frames))
    points[:3] = np.random.default_rng(5).normal(500.0, 100.0, size=(3, markers, frames))
    c3d["data"]["points"] = points
    c3d.write(str(path))


def test_a_c3d_whose_header_says_first_frame_0_imports_with_a_warning(researcher, tmp_path):
    write_c3d(tmp_path / "good.c3d")
    good = (tmp_path / "good.c3d").read_bytes()
    assert struct.unpack_from("<H", good, 6)[0] == 1  # the first-frame word, 1-based
    quirky = good[:6] + struct.pack("<H", 0) + good[8:]
    path = tmp_path / "first0.c3d"
    path.write_bytes(quirky)
    _, n_markers, n_frames = np.asarray(ezc3d.c3d(str(path))["data"]["points"]).shape
    response = upload(researcher, quirky, "first0.c3d")
    assert response.status_code == 201, response.json()
    body = response.json()
    assert (body["frame_count"], body["joint_count"]) == (n_frames, n_markers) == (30, 3)
    warnings = body["provenance"]["import_warnings"]
    assert len(warnings) == 1 and "first frame as 0" in warnings[0], warnings
    take = Take.objects.get(pk=body["id"])
    assert take.provenance["import_warnings"] == warnings
    assert take.markers.marker_count == n_markers
    assert services.load_markers(take).shape == (n_frames, n_markers, 3)


def test_a_c3d_with_analog_channels_only_is_a_400_in_words_with_nothing_written(
    researcher, tmp_path, no_new_files
):
    path = tmp_path / "forceplates.c3d"
    write_analog_only_c3d(path)
    error = assert_error_shape(upload(researcher, path.read_bytes(), "forceplates.c3d"), 400)
    assert error["message"] == (
        "forceplates.c3d: this C3D has no 3D points (analog channels only): "
        "nothing to import as markers"
    )
    assert "file" in error["fields"]
    assert "reshape" not in error["message"]
    assert not Take.objects.exists()
    no_new_files()


def test_a_large_upload_imported_by_a_job_reports_the_warning_in_its_result(researcher, settings):
    """Over the synchronous limit the upload is staged and a job imports it: the job's result
    says the same words the take stores (the upload page shows them when the job ends)."""
    from jobs.tasks import run_job
    from learning.models import Job

    settings.SYNC_IMPORT_MAX_BYTES = 100
    response = upload(researcher, with_extra_row(walk_bvh()).encode(), "offbyone.bvh")
    assert response.status_code == 202, response.json()
    run_job(response.json()["job"])
    job = Job.objects.get(pk=response.json()["job"])
    assert job.state == "succeeded", job.error
    take = Take.objects.get(pk=job.result["takes"][0])
    assert (
        take.provenance["import_warnings"]
        and job.result["warnings"] == (take.provenance["import_warnings"])
    )
    assert "declares Frames" in job.result["warnings"][0]
