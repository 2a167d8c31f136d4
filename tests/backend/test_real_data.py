"""Every BVH and C3D file in the third-party data folder imports, with matching counts.

The data is never committed; these tests find it through MOTION_DATA_DIR (default
../shared/data) and skip cleanly where it is absent (fail under CI=true).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.core.management import call_command

from motionlab import io as mio
from motions import frames, services
from motions.models import Take
from tests.conftest import data_files

from .conftest import angle_between

pytestmark = pytest.mark.django_db

BVH_FILES = data_files("**/*.bvh")
C3D_FILES = data_files("**/*.c3d")


def manifest_row(path: Path) -> dict[str, str]:
    for folder in [path.parent, *path.parents]:
        manifest = folder / "MANIFEST.tsv"
        if manifest.is_file():
            rel = str(path.relative_to(folder))
            with open(manifest, newline="") as fh:
                for row in csv.DictReader(fh, delimiter="\t"):
                    # BVH manifests name the file in "local_path", C3D manifests in "file".
                    if rel in (row.get("local_path"), row.get("file")):
                        return row
            return {}
    return {}


def test_the_data_folder_has_files(motion_data_dir):
    assert BVH_FILES and C3D_FILES


@pytest.mark.parametrize("path", BVH_FILES, ids=[p.name for p in BVH_FILES])
def test_every_bvh_imports_through_the_api_with_matching_counts(path, researcher, motion_data_dir):
    response = researcher.post(
        "/api/takes/",
        {"file": SimpleUploadedFile(path.name, path.read_bytes())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    body = response.json()
    row = manifest_row(path)
    if row.get("bvh_frames"):
        assert body["frame_count"] == int(row["bvh_frames"])
    if row.get("bvh_joints"):
        assert body["joint_count"] == int(row["bvh_joints"])
    take = Take.objects.get(pk=body["id"])
    exported = researcher.get(f"/api/takes/{take.pk}/export/", {"format": "bvh"})
    again = mio.read_bvh(exported.content)
    original = services.load_motion(take)
    assert again.n_frames == original.n_frames
    assert np.max(angle_between(again.rotations, original.rotations)) < 1e-6


@pytest.mark.parametrize("path", C3D_FILES, ids=[p.name for p in C3D_FILES])
def test_every_c3d_imports_through_the_api(path, researcher, motion_data_dir):
    response = researcher.post(
        "/api/takes/",
        {"file": SimpleUploadedFile(path.name, path.read_bytes())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    body = response.json()
    assert body["kind"] == "markers"
    row = manifest_row(path)
    assert row, f"{path.name} is not listed in its folder's MANIFEST.tsv"
    if row.get("frames"):  # every C3D manifest but the CMU 01_01 one gives the frame count
        assert body["frame_count"] == int(row["frames"])
    frames_response = researcher.get(f"/api/takes/{body['id']}/frames/")
    assert frames_response.status_code == 200
    meta, _ = frames.decode(b"".join(frames_response.streaming_content))
    up = row.get("up_axis", "").lstrip("+").lower()
    # Every capture here is Z-up but DART's (its manifest says +Y; CMU 01_01 and pyomeca give
    # no axis): the viewer stands the markers up by this header.
    assert meta["up"] == (up if up in ("y", "z") else "z")


def test_the_whole_folder_imports_through_the_command(motion_data_dir):
    call_command("import_motions", str(motion_data_dir), "--no-progress")
    assert Take.objects.count() == len(BVH_FILES) + len(C3D_FILES)
