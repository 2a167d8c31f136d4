"""The takes API: upload, list, detail, frames, export, and every kind of bad upload."""

from __future__ import annotations

import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from numpy.testing import assert_allclose

from learning.models import Job
from motionlab import io as mio
from motionlab import kinematics
from motions import frames as emsf
from motions import services
from motions.models import Skeleton, Take

from .conftest import angle_between, assert_error_shape

pytestmark = pytest.mark.django_db

GOOD_HIERARCHY = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
"""


def bvh(rows: list[str], frames: int | None = None, hierarchy: str = GOOD_HIERARCHY) -> bytes:
    n = len(rows) if frames is None else frames
    return (
        hierarchy + f"MOTION\nFrames: {n}\nFrame Time: 0.04\n" + "\n".join(rows) + "\n"
    ).encode()


GOOD_ROW = "0 90 0 0 0 0 10 20 30"


def upload(client, data: bytes, name: str = "take.bvh", **fields):
    return client.post(
        "/api/takes/", {"file": SimpleUploadedFile(name, data), **fields}, format="multipart"
    )


def test_it_creates_a_take_from_an_uploaded_bvh(researcher, synthetic_bvh):
    response = upload(
        researcher,
        synthetic_bvh,
        "walk.bvh",
        performer="Ann",
        intensity="high",
        content="walk",
        style="brisk",
    )
    assert response.status_code == 201, response.json()
    body = response.json()
    for key in (
        "id",
        "name",
        "fps",
        "frame_count",
        "joint_count",
        "joints",
        "content",
        "style",
        "intensity",
        "source",
        "performer",
        "provenance",
    ):
        assert key in body
    assert body["frame_count"] == 60
    assert body["joint_count"] == 20
    assert body["fps"] == pytest.approx(30.0)
    assert body["performer"] == "Ann"
    assert body["intensity"] == "high"
    assert body["source"] == "captured"
    assert body["joints"][0] == "Hips"
    take = Take.objects.get(pk=body["id"])
    assert take.skeleton.joint_count == 20


def test_identical_hierarchies_share_one_skeleton(researcher, synthetic_bvh):
    upload(researcher, synthetic_bvh, "a.bvh")
    upload(researcher, synthetic_bvh, "b.bvh", allow_duplicate="true")
    assert Take.objects.count() == 2
    assert Skeleton.objects.count() == 1


def test_files_differing_only_in_offsets_their_channels_replace_share_one_skeleton(researcher):
    """Bandai Namco files keep each capture's start place in the root OFFSET (metres apart);
    the root's position channels replace it, so the rig is the same and so is the row. An
    offset that is read (a joint without position channels) still tells rigs apart."""
    rows = ["1 90 2 0 0 0 10 0 0", "2 91 3 5 0 0 12 0 0"]
    moved = GOOD_HIERARCHY.replace("OFFSET 0 0 0", "OFFSET 0.85 93.9 -452.2", 1)
    longer = GOOD_HIERARCHY.replace("OFFSET 0 10 0", "OFFSET 0 12 0", 1)
    ids = [upload(researcher, bvh(rows, hierarchy=h), f"{i}.bvh").json()["id"]
           for i, h in enumerate([GOOD_HIERARCHY, moved, longer])]  # fmt: skip
    a, b, c = (Take.objects.get(pk=i) for i in ids)
    assert a.skeleton_id == b.skeleton_id != c.skeleton_id
    # Each take still reads as its own file: world positions from the shared row.
    for take, text in ((a, GOOD_HIERARCHY), (b, moved)):
        expected = kinematics.motion_world_positions(mio.read_bvh(bvh(rows, hierarchy=text)), True)
        got = kinematics.motion_world_positions(services.load_motion(take), True)
        assert_allclose(got, expected, atol=1e-9)
    from learning.job_types import validate_params

    cleaned = validate_params("interpolate", {"low_take": a.pk, "high_take": b.pk})
    assert (cleaned["low_take"], cleaned["high_take"]) == (a.pk, b.pk)


def test_the_signature_migration_merges_rows_that_differ_only_in_replaced_offsets(
    researcher,
):
    """Rows signed the old way (every offset hashed) are re-signed and merged, takes kept."""
    import importlib

    from django.apps import apps

    migration = importlib.import_module(
        "motions.migrations.0003_skeleton_signature_ignores_replaced_offsets"
    )
    rows = ["1 90 2 0 0 0 10 0 0", "2 91 3 5 0 0 12 0 0"]
    moved = GOOD_HIERARCHY.replace("OFFSET 0 0 0", "OFFSET 0.85 93.9 -452.2", 1)
    a = Take.objects.get(pk=upload(researcher, bvh(rows), "a.bvh").json()["id"])
    # A second row as the old signature made it: a copy with the file's root offset.
    old = Skeleton.objects.get(pk=a.skeleton_id)
    offsets = [list(o) for o in old.offsets]
    offsets[0] = [0.85, 93.9, -452.2]
    twin = Skeleton.objects.create(
        name=old.name, signature="old-style-" + "0" * 54, joint_names=old.joint_names,
        parents=old.parents, offsets=offsets, channels=old.channels, end_sites=old.end_sites,
        end_site_parents=old.end_site_parents,
    )  # fmt: skip
    b = Take.objects.get(pk=upload(researcher, bvh(rows, hierarchy=moved), "b.bvh").json()["id"])
    Take.objects.filter(pk=b.pk).update(skeleton=twin)
    migration.resign_and_merge(apps, None)
    a.refresh_from_db()
    b.refresh_from_db()
    assert a.skeleton_id == b.skeleton_id == old.pk
    assert not Skeleton.objects.filter(pk=twin.pk).exists()
    assert Skeleton.objects.get(pk=old.pk).signature == services.skeleton_signature(
        services.load_motion(a).skeleton
    )


def test_the_take_list_is_paginated_and_filtered(researcher, synthetic_bvh):
    for i, intensity in enumerate(["low", "high", "high"]):
        upload(
            researcher,
            synthetic_bvh,
            f"t{i}.bvh",
            intensity=intensity,
            content="walk",
            performer=f"P{i}",
            allow_duplicate="true",
        )
    page = researcher.get("/api/takes/", {"page_size": 2}).json()
    assert set(page) == {"count", "next", "previous", "results"}
    assert page["count"] == 3 and len(page["results"]) == 2 and page["next"]
    high = researcher.get("/api/takes/", {"intensity": "high"}).json()
    assert high["count"] == 2
    assert researcher.get("/api/takes/", {"performer": "P0"}).json()["count"] == 1
    assert researcher.get("/api/takes/", {"content": "run"}).json()["count"] == 0
    names = [
        t["name"] for t in researcher.get("/api/takes/", {"ordering": "name"}).json()["results"]
    ]
    assert names == sorted(names)
    # The job form's take picker asks for captured takes first, newest first within each
    # source: a family of generated takes made later does not push the originals down.
    Take.objects.filter(name="t1").update(source=Take.Source.GENERATED)
    rows = researcher.get("/api/takes/", {"ordering": "source,-created_at"}).json()["results"]
    assert [(t["source"], t["name"]) for t in rows] == [
        ("captured", "t2"),
        ("captured", "t0"),
        ("generated", "t1"),
    ]


def test_an_uploaded_bvh_gets_the_length_unit_its_body_size_tells(researcher, synthetic_bvh):
    """BVH has no unit field: a 1.7 m figure written in cm is read as cm (and said to be
    inferred); the frames carry it, so the viewer scales it beside C3D takes in mm."""
    take = Take.objects.get(pk=upload(researcher, synthetic_bvh).json()["id"])
    assert take.provenance["units"] == "cm" and take.provenance["units_inferred"] is True
    meta, _ = services.world_points(take)
    assert meta["units"] == "cm"


def test_bvh_takes_stored_before_units_were_inferred_get_theirs(researcher, synthetic_bvh):
    take = Take.objects.get(pk=upload(researcher, synthetic_bvh).json()["id"])
    Take.objects.filter(pk=take.pk).update(provenance={})
    services.ensure_frames(take=Take.objects.get(pk=take.pk), force=True)
    assert services.backfill_bvh_units() == 1
    take.refresh_from_db()
    assert take.provenance == {"units": "cm", "units_inferred": True}
    stream = b"".join(researcher.get(f"/api/takes/{take.pk}/frames/").streaming_content)
    assert emsf.decode(stream)[0]["units"] == "cm"
    assert services.backfill_bvh_units() == 0  # done once


def test_frames_endpoint_sends_world_positions_in_the_documented_format(researcher, synthetic_bvh):
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    response = researcher.get(
        f"/api/takes/{take_id}/frames/", HTTP_ACCEPT="application/octet-stream"
    )
    assert response.status_code == 200
    assert response["Content-Type"] == "application/octet-stream"
    data = b"".join(response.streaming_content)
    meta, positions = emsf.decode(data)
    assert (12 + len(data[12:]) - positions.nbytes) % 4 == 0
    motion = mio.read_bvh(synthetic_bvh)
    expected = kinematics.motion_world_positions(motion, include_end_sites=True)
    assert meta["frames"] == 60 and meta["points"] == expected.shape[1]
    assert meta["names"][:20] == list(motion.skeleton.names)
    assert meta["end_site"].count(True) == len(motion.skeleton.end_site_parents)
    assert meta["source"] == "captured"
    assert_allclose(positions, expected, atol=1e-3)
    # Only the root translates in this rig: every parent-child link is a bone.
    assert meta["free"] == [False] * meta["points"]


def test_frames_header_marks_a_child_whose_position_channels_move_as_free():
    """Bandai Namco rigs: joint_Root stays at the origin, Hips (six channels) walks away, and
    every other joint has six channels that only repeat its offset. Only Hips is free."""
    names = ("joint_Root", "Hips", "Spine")
    six = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    skel = kinematics.Skeleton(
        names=names,
        parents=np.array([-1, 0, 1]),
        offsets=np.array([[0.0, 0, 0], [0, 93.9, -3], [15.7, 0, 0]]),
        channels=(six, six, six),
        end_sites=np.array([[0.0, 10, 0]]),
        end_site_parents=np.array([2]),
    )
    T = 5
    rot = np.tile([1.0, 0, 0, 0], (T, 3, 1))
    trans = np.tile(skel.offsets, (T, 1, 1))
    trans[:, 1, 2] = np.linspace(0, 300, T)  # the hips walk 3 m
    motion = kinematics.Motion(skel, 1 / 30, rot, trans)
    assert emsf.free_points(motion, 1) == [False, True, False, False]


def test_bvh_export_reimports_to_the_same_local_rotations(researcher, synthetic_bvh):
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    response = researcher.get(f"/api/takes/{take_id}/export/", {"format": "bvh"})
    assert response.status_code == 200
    assert "attachment" in response["Content-Disposition"]
    again = mio.read_bvh(response.content)
    original = services.load_motion(Take.objects.get(pk=take_id))
    assert np.max(angle_between(again.rotations, original.rotations)) < 1e-6
    assert_allclose(again.translations, original.translations, atol=1e-6)


def test_export_names_the_file_after_the_take_also_when_the_name_is_not_ascii(
    researcher, synthetic_bvh
):
    """Generated takes are named like "walk alpha=1.5 -> high" in Greek letters and arrows;
    Django would wrap such a header in
    RFC 2047, which browsers ignore (the file came down as download.txt)."""
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    Take.objects.filter(pk=take_id).update(name='walk α=1.5 → "high"/x')
    for fmt in ("bvh", "csv"):
        response = researcher.get(f"/api/takes/{take_id}/export/", {"format": fmt})
        assert response.status_code == 200
        header = response["Content-Disposition"]
        # ASCII first, for shells and DCC tools; the exact name for clients reading filename*.
        assert header.startswith(f'attachment; filename="walk_alpha=1.5_to_high_x.{fmt}"; ')
        assert header.endswith(f"filename*=utf-8''walk%20%CE%B1%3D1.5%20%E2%86%92%20high_x.{fmt}")
    Take.objects.filter(pk=take_id).update(name="plain")
    response = researcher.get(f"/api/takes/{take_id}/export/", {"format": "bvh"})
    assert response["Content-Disposition"] == 'attachment; filename="plain.bvh"'
    Take.objects.filter(pk=take_id).update(name="walking_136_743.BVH")  # named after its file
    response = researcher.get(f"/api/takes/{take_id}/export/", {"format": "bvh"})
    assert response["Content-Disposition"] == 'attachment; filename="walking_136_743.bvh"'


BIDI = "\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069\u200e\u200f\u061c"


@pytest.mark.parametrize("control", list(BIDI))
def test_download_names_drop_bidirectional_controls(researcher, synthetic_bvh, control):
    """A take named "report\u202egpj.bvh" would show in a file dialog as "reportbvh.jpg"; no
    bidi control reaches ``filename`` or ``filename*`` (percent-encoded or not)."""
    from urllib.parse import unquote

    take_id = upload(researcher, synthetic_bvh).json()["id"]
    Take.objects.filter(pk=take_id).update(name=f"walk α{control}gpj.exe")
    for fmt in ("bvh", "csv"):
        header = researcher.get(f"/api/takes/{take_id}/export/", {"format": fmt})[
            "Content-Disposition"
        ]
        assert not set(unquote(header)) & set(BIDI), header
        assert header == (
            f'attachment; filename="walk_alphagpj.exe.{fmt}"; '
            f"filename*=utf-8''walk%20%CE%B1gpj.exe.{fmt}"
        )
    # A name that is a control and an extension only still downloads under a name.
    Take.objects.filter(pk=take_id).update(name=f"{control}.bvh")
    header = researcher.get(f"/api/takes/{take_id}/export/")["Content-Disposition"]
    assert header == f'attachment; filename="take-{take_id}.bvh"'


def test_takes_filter_by_the_take_they_were_made_from(researcher, synthetic_bvh):
    """The spine page of a rigid take finds its deformable versions through this filter."""
    rigid = Take.objects.get(pk=upload(researcher, synthetic_bvh).json()["id"])
    again = upload(researcher, synthetic_bvh, name="b.bvh", allow_duplicate="true")
    other = Take.objects.get(pk=again.json()["id"])
    made = services.create_take_from_motion(
        motion=services.load_motion(rigid),
        meta=services.TakeMeta(name="rigid (deformable spine)"),
        source=Take.Source.GENERATED,
        provenance={"type": "spine_reconstruct", "source_takes": [rigid.pk]},
        source_takes=[rigid],
    )
    response = researcher.get("/api/takes/", {"derived_from": rigid.pk})
    assert [t["id"] for t in response.json()["results"]] == [made.pk]
    assert researcher.get("/api/takes/", {"derived_from": other.pk}).json()["count"] == 0
    assert_error_shape(researcher.get("/api/takes/", {"derived_from": "x"}), 400)


def test_export_file_names_are_ascii_without_spaces_or_arrows():
    from motions.api import ascii_filename

    name = "walk_normal_001 → walk_active_001 α=-1.bvh"
    assert ascii_filename(name) == "walk_normal_001_to_walk_active_001_alpha=-1.bvh"
    assert ascii_filename("rig (spine c=1, stable).csv") == "rig_spine_c=1_stable.csv"
    assert ascii_filename("Café déjà.bvh") == "Cafe_deja.bvh"
    assert ascii_filename("日本.bvh") == "take.bvh"


def test_csv_export_has_a_row_per_frame_and_xyz_per_point(researcher, synthetic_bvh):
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    response = researcher.get(f"/api/takes/{take_id}/export/", {"format": "csv"})
    assert response.status_code == 200
    lines = b"".join(response.streaming_content).decode().strip().splitlines()
    header = lines[0].split(",")
    assert header[:2] == ["frame", "time"] and header[2] == "Hips_x"
    assert len(lines) == 61
    assert len(lines[1].split(",")) == len(header)


def test_an_unknown_export_format_is_a_400(researcher, synthetic_bvh):
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    assert_error_shape(researcher.get(f"/api/takes/{take_id}/export/", {"format": "fbx"}), 400)


def test_a_missing_take_is_a_404_in_the_error_shape(researcher):
    assert_error_shape(researcher.get("/api/takes/999999/"), 404, "not_found")
    missing = researcher.get("/api/takes/999999/frames/", HTTP_ACCEPT="application/octet-stream")
    assert_error_shape(missing, 404, "not_found")


def test_deleting_a_take_removes_its_files_after_commit(
    researcher, synthetic_bvh, no_new_files, django_capture_on_commit_callbacks
):
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    with django_capture_on_commit_callbacks(execute=True):
        assert researcher.delete(f"/api/takes/{take_id}/").status_code == 204
    assert not Take.objects.exists()
    no_new_files()


def test_metadata_can_be_corrected_after_import(researcher, synthetic_bvh):
    take_id = upload(researcher, synthetic_bvh).json()["id"]
    response = researcher.patch(f"/api/takes/{take_id}/", {"intensity": "low", "style": "tired"})
    assert response.status_code == 200 and response.json()["intensity"] == "low"
    assert_error_shape(researcher.patch(f"/api/takes/{take_id}/", {"intensity": "loud"}), 400)
    # A field PATCH cannot change is refused by name, not dropped with a 200.
    skeleton = Take.objects.get(pk=take_id).skeleton_id
    body = assert_error_shape(
        researcher.patch(f"/api/takes/{take_id}/", {"skeleton": 99, "style": "x"}), 400
    )
    assert "skeleton" in body["fields"] and "editable fields" in body["message"]
    take = Take.objects.get(pk=take_id)
    assert (take.skeleton_id, take.style) == (skeleton, "tired")


def test_a_take_is_linked_to_a_performer_and_session_after_import(researcher, synthetic_bvh):
    """Names, as on upload: a take uploaded without them (or with a typo) can be put right."""
    from motions.models import CaptureSession, Performer

    take_id = upload(researcher, synthetic_bvh).json()["id"]
    response = researcher.patch(
        f"/api/takes/{take_id}/", {"performer": "Alice", "session": "2026-03 studio"}
    )
    assert response.status_code == 200, response.json()
    assert (response.json()["performer"], response.json()["session"]) == ("Alice", "2026-03 studio")
    session = CaptureSession.objects.get(name="2026-03 studio")
    assert session.performer == Performer.objects.get(name="Alice")
    listed = researcher.get("/api/takes/?performer=Alice").json()
    assert [t["id"] for t in listed["results"]] == [take_id]
    # Renaming links to the existing performer; an empty name or null unlinks.
    researcher.patch(f"/api/takes/{take_id}/", {"performer": "Alice"})
    assert Performer.objects.filter(name="Alice").count() == 1
    response = researcher.patch(f"/api/takes/{take_id}/", {"performer": "", "session": None})
    assert (response.json()["performer"], response.json()["session"]) == (None, None)
    too_long = researcher.patch(f"/api/takes/{take_id}/", {"performer": "x" * 201})
    assert "performer" in assert_error_shape(too_long, 400)["fields"]


# ------------------------------------------------------------------ bad input: 4xx, no row, no file

BAD_BVH = {
    "empty file": b"",
    "binary garbage": bytes(range(256)) * 8,
    "no MOTION section": GOOD_HIERARCHY.encode(),
    "row shorter than the channel count": bvh([GOOD_ROW, "0 90 0 0 0 0 10 20"]),
    "row longer than the channel count": bvh([GOOD_ROW, GOOD_ROW + " 5"]),
    "NaN value": bvh([GOOD_ROW, "0 90 0 nan 0 0 10 20 30"]),
    "non-numeric value": bvh([GOOD_ROW, "0 90 0 abc 0 0 10 20 30"]),
    "unknown channel": bvh(
        [GOOD_ROW], hierarchy=GOOD_HIERARCHY.replace("Yrotation\n    End", "Wrotation\n    End")
    ),
    "Frames larger than the rows present": bvh([GOOD_ROW, GOOD_ROW], frames=5),
    "empty hierarchy": b"HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 0.04\n0\n",
    "duplicate joint names (a cycle by name)": bvh(
        ["0 90 0 0 0 0 10 20 30 1 2 3"],
        hierarchy=GOOD_HIERARCHY.replace(
            "    End Site\n    {\n      OFFSET 0 5 0\n    }",
            "    JOINT Hips\n    {\n      OFFSET 0 5 0\n"
            "      CHANNELS 3 Zrotation Xrotation Yrotation\n"
            "      End Site\n      {\n        OFFSET 0 1 0\n      }\n    }",
        ),
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_BVH))
def test_a_bad_bvh_is_refused_with_no_take_and_no_file(case, researcher, no_new_files):
    response = upload(researcher, BAD_BVH[case], "bad.bvh")
    error = assert_error_shape(response, 400)
    assert "file" in error.get("fields", {}), error
    assert not Take.objects.exists() and not Skeleton.objects.exists()
    no_new_files()


def test_a_c3d_with_a_corrupt_header_is_refused(researcher, no_new_files):
    data = b"\x02\x11" + b"\x00" * 700
    assert_error_shape(upload(researcher, data, "broken.c3d"), 400)
    assert not Take.objects.exists()
    no_new_files()


def test_an_upload_over_the_size_limit_is_a_413(researcher, settings, no_new_files):
    settings.MAX_UPLOAD_BYTES = 1000
    response = upload(researcher, b"x" * 5000, "big.bvh")
    assert_error_shape(response, 413, "file_too_large")
    assert not Take.objects.exists()
    no_new_files()


def test_a_skeleton_with_more_joints_than_any_rig_is_refused(researcher, no_new_files):
    """A 379 KB BVH holding a 5,001-joint chain was accepted, and exported as 63 MB."""
    from motions.services import MAX_BVH_JOINTS

    n = MAX_BVH_JOINTS + 1
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]  # fmt: skip
    for i in range(1, n):
        lines += [f"JOINT j{i}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    lines += ["MOTION", "Frames: 1", "Frame Time: 0.033333",
              " ".join(["0"] * (6 + 3 * (n - 1)))]  # fmt: skip
    error = assert_error_shape(upload(researcher, "\n".join(lines).encode(), "chain.bvh"), 400)
    assert f"{n} joints" in error["message"] and str(MAX_BVH_JOINTS) in error["message"]
    assert not Take.objects.exists()
    no_new_files()


def test_a_wrong_intensity_is_refused(researcher, synthetic_bvh, no_new_files):
    error = assert_error_shape(upload(researcher, synthetic_bvh, intensity="extreme"), 400)
    assert "intensity" in error["fields"]
    assert not Take.objects.exists()
    no_new_files()


def test_an_unsupported_file_type_is_a_415(researcher, no_new_files):
    assert_error_shape(upload(researcher, b"hello", "notes.txt"), 415, "unsupported_file_type")
    no_new_files()


def test_an_upload_without_a_file_is_a_400(researcher):
    error = assert_error_shape(
        researcher.post("/api/takes/", {"name": "x"}, format="multipart"), 400
    )
    assert "file" in error["fields"]


def test_a_large_upload_is_imported_by_a_job(researcher, synthetic_bvh, settings):
    settings.SYNC_IMPORT_MAX_BYTES = 100
    response = upload(researcher, synthetic_bvh, "walk.bvh")
    assert response.status_code == 202, response.json()
    job = Job.objects.get(pk=response.json()["job"])
    assert job.type == "import" and job.state == "queued"
    assert job.params["filename"] == "walk.bvh"
    assert not Take.objects.exists()


def test_cancelling_a_large_upload_before_it_ran_removes_its_staged_file(
    researcher, synthetic_bvh, settings, no_new_files
):
    """The import handler removes the staged file after reading it; a job cancelled while
    queued never runs, so the file stayed in uploads/ for good (and retry refuses it)."""
    settings.SYNC_IMPORT_MAX_BYTES = 100
    job_id = upload(researcher, synthetic_bvh, "walk.bvh").json()["job"]
    assert researcher.post(f"/api/jobs/{job_id}/cancel/").status_code == 200
    no_new_files()
    from jobs.tasks import run_job

    run_job(job_id)  # a worker that gets the message later does nothing
    assert Job.objects.get(pk=job_id).state == "cancelled" and not Take.objects.exists()


def test_unwritable_media_storage_gives_a_clear_error_and_no_row(
    researcher, synthetic_bvh, settings, tmp_path
):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("media cannot live under a file")
    settings.MEDIA_ROOT = str(blocker / "media")
    error = assert_error_shape(upload(researcher, synthetic_bvh), 503, "storage_unavailable")
    assert "nothing was saved" in error["message"]
    assert not Take.objects.exists() and not Skeleton.objects.exists()


def test_a_full_disk_is_a_507(researcher, synthetic_bvh, monkeypatch):
    import errno

    from motions import storage

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(storage, "atomic_write", full)  # the OS's ENOSPC, raised where it would be
    assert_error_shape(upload(researcher, synthetic_bvh), 507, "insufficient_storage")
    assert not Take.objects.exists()


def test_a_nul_character_in_a_query_parameter_is_a_400_not_a_500(researcher):
    assert_error_shape(researcher.get("/api/takes/", {"performer": "x\x00y"}), 400, "invalid")
