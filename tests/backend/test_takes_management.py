"""Managing takes: one file is one take (duplicates by content hash), deleting a take removes
its rows and files, and ``performer`` means one thing on upload, on edit and in the filter."""

from __future__ import annotations

import hashlib
import io

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.core.management import call_command

from laban.models import EffortAnnotation
from learning.models import Job
from motionlab import io as mio
from motionlab import synthetic
from motions import storage
from motions.models import MarkerData, Performer, Segment, Take

from .conftest import assert_error_shape, media_files

pytestmark = pytest.mark.django_db


def upload(client, data: bytes, filename: str = "take.bvh", **fields):
    return client.post(
        "/api/takes/", {"file": SimpleUploadedFile(filename, data), **fields}, format="multipart"
    )


def run(job_id: int) -> Job:
    from jobs.tasks import run_job

    run_job(job_id)
    return Job.objects.get(pk=job_id)


# ---------------------------------------------------------------------------- duplicates


def test_uploading_the_same_bytes_twice_is_a_409_naming_the_first_take(
    researcher, synthetic_bvh, no_new_files
):
    first = upload(researcher, synthetic_bvh, "walk.bvh")
    assert first.status_code == 201, first.json()
    take = Take.objects.get(pk=first.json()["id"])
    assert take.file_sha256 == hashlib.sha256(synthetic_bvh).hexdigest()
    files_after_first = set(media_files())

    again = upload(researcher, synthetic_bvh, "walk again.bvh", name="another name")
    error = assert_error_shape(again, 409, "duplicate_take")
    assert f"take {take.pk}" in error["message"] and "allow_duplicate" in error["message"]
    assert error["fields"]["take"] == [take.pk]
    assert Take.objects.count() == 1
    assert set(media_files()) == files_after_first


def test_allow_duplicate_stores_the_same_bytes_as_a_second_take(researcher, synthetic_bvh):
    a = upload(researcher, synthetic_bvh).json()["id"]
    response = upload(researcher, synthetic_bvh, allow_duplicate="true")
    assert response.status_code == 201, response.json()
    b = response.json()["id"]
    assert a != b and Take.objects.count() == 2
    assert_error_shape(upload(researcher, synthetic_bvh, allow_duplicate="false"), 409)


def test_different_bytes_of_the_same_motion_are_no_duplicate(researcher, synthetic_bvh):
    upload(researcher, synthetic_bvh)
    # One more trailing newline: other bytes, another take (a content hash, not a motion match).
    assert upload(researcher, synthetic_bvh + b"\n").status_code == 201


def test_a_large_duplicate_upload_is_refused_at_once_without_staging_a_job(
    researcher, synthetic_bvh, settings, no_new_files
):
    take = upload(researcher, synthetic_bvh).json()["id"]
    settings.SYNC_IMPORT_MAX_BYTES = 100
    before = set(media_files())
    error = assert_error_shape(upload(researcher, synthetic_bvh), 409, "duplicate_take")
    assert error["fields"]["take"] == [take]
    assert not Job.objects.exists() and set(media_files()) == before

    staged = upload(researcher, synthetic_bvh, allow_duplicate="true")
    assert staged.status_code == 202, staged.json()
    job = run(staged.json()["job"])
    assert job.state == "succeeded", job.error
    assert Take.objects.count() == 2


def test_an_import_job_whose_bytes_became_a_take_meanwhile_fails_naming_it(
    researcher, synthetic_bvh, settings
):
    settings.SYNC_IMPORT_MAX_BYTES = 100
    before = set(media_files())  # other tests' staged uploads may be there
    first = upload(researcher, synthetic_bvh).json()["job"]
    second = upload(researcher, synthetic_bvh).json()["job"]  # no take yet: both are staged
    assert run(first).state == "succeeded"
    take = Take.objects.get()
    failed = run(second)
    assert failed.state == "failed"
    assert f"take {take.pk}" in failed.error and "allow_duplicate" in failed.error
    assert Take.objects.count() == 1
    assert not [p for p in set(media_files()) - before if "uploads" in p.parts]  # both removed


def test_a_folder_import_job_lists_the_files_it_already_holds(researcher, settings, tmp_path):
    settings.EMS_IMPORT_ROOTS = [str(tmp_path)]
    walk = mio.write_bvh(synthetic.phrase("walk", seconds=1.0))
    (tmp_path / "walk.bvh").write_text(walk)
    (tmp_path / "copy.bvh").write_text(walk)
    (tmp_path / "punch.bvh").write_text(mio.write_bvh(synthetic.phrase("punch", seconds=1.0)))
    response = researcher.post(
        "/api/jobs/", {"type": "import", "params": {"path": str(tmp_path)}}, format="json"
    )
    assert response.status_code == 202, response.json()
    job = run(response.json()["id"])
    assert job.state == "succeeded", job.error
    assert job.result["imported"] == 2 and job.result["failed"] == []
    (dup,) = job.result["duplicates"]
    kept = Take.objects.get(original_filename="copy.bvh")  # sorted: copy.bvh comes first
    assert dup["file"].endswith("walk.bvh") and dup["take"] == kept.pk

    again = researcher.post(
        "/api/jobs/",
        {"type": "import", "params": {"path": str(tmp_path), "allow_duplicate": True}},
        format="json",
    )
    job = run(again.json()["id"])
    assert job.result["imported"] == 3 and job.result["duplicates"] == []


def test_the_import_command_skips_files_already_imported_and_says_which_take_holds_them(
    tmp_path,
):
    (tmp_path / "walk.bvh").write_text(mio.write_bvh(synthetic.phrase("walk", seconds=1.0)))
    call_command("import_motions", str(tmp_path), "--no-progress", stdout=io.StringIO())
    take = Take.objects.get()
    out = io.StringIO()
    call_command("import_motions", str(tmp_path), "--no-progress", stdout=out)  # exit 0
    text = out.getvalue()
    assert "Imported 0 of 1" in text and "Skipped 1 duplicate" in text
    assert f"same bytes as take {take.pk}" in text
    assert Take.objects.count() == 1
    call_command(
        "import_motions", str(tmp_path), "--no-progress", "--allow-duplicate", stdout=io.StringIO()
    )
    assert Take.objects.count() == 2


# ---------------------------------------------------------------------------- deleting


def take_with_rows(client, data: bytes) -> Take:
    take = Take.objects.get(pk=upload(client, data).json()["id"])
    Segment.objects.create(take=take, name="all", start_frame=0, end_frame=take.frame_count)
    return take


@pytest.mark.parametrize("role", ["viewer", "laban_expert"])
def test_viewers_and_experts_cannot_delete_a_take(role, client_for, researcher, synthetic_bvh):
    take = take_with_rows(researcher, synthetic_bvh)
    folder = storage.media_path(take.data_path)
    assert_error_shape(client_for(role).delete(f"/api/takes/{take.pk}/"), 403, "permission_denied")
    assert Take.objects.filter(pk=take.pk).exists() and Segment.objects.filter(take=take).exists()
    assert folder.is_dir() and any(folder.iterdir())


@pytest.mark.parametrize("role", ["researcher", "admin"])
def test_deleting_a_take_removes_its_rows_and_its_files_on_disk(
    role, client_for, researcher, synthetic_bvh, users, django_capture_on_commit_callbacks
):
    take = take_with_rows(researcher, synthetic_bvh)
    EffortAnnotation.objects.create(
        take=take, annotator=users["laban_expert"], start_frame=0, end_frame=take.frame_count
    )
    folder = storage.media_path(take.data_path)
    assert any(folder.iterdir())  # the arrays and the viewer's frame stream
    with django_capture_on_commit_callbacks(execute=True):
        assert client_for(role).delete(f"/api/takes/{take.pk}/").status_code == 204
    assert not Take.objects.filter(pk=take.pk).exists()
    assert not Segment.objects.filter(take_id=take.pk).exists()
    assert not EffortAnnotation.objects.filter(take_id=take.pk).exists()
    assert not folder.exists()
    # Its bytes are free again: the same file uploads as a new take.
    assert upload(researcher, synthetic_bvh).status_code == 201


def test_deleting_a_marker_take_removes_its_marker_row(
    researcher, django_capture_on_commit_callbacks
):
    from motions import services

    markers = synthetic_markers()
    take = services.create_take_from_markers(markers=markers, meta=services.TakeMeta(name="m"))
    folder = storage.media_path(take.data_path)
    assert MarkerData.objects.filter(take=take).exists() and folder.is_dir()
    with django_capture_on_commit_callbacks(execute=True):
        assert researcher.delete(f"/api/takes/{take.pk}/").status_code == 204
    assert not MarkerData.objects.exists() and not folder.exists()


def synthetic_markers():
    import numpy as np

    class Markers:  # the shape motionlab.io.read_c3d returns, made here (synthetic)
        labels = ["A", "B"]
        rate = 100.0
        units = "mm"
        positions = np.random.default_rng(0).normal(size=(20, 2, 3))

    return Markers()


# ---------------------------------------------------------------------------- performer


def test_performer_is_an_id_or_a_name_on_upload_and_in_the_filter(researcher, synthetic_bvh):
    ann = Performer.objects.create(name="Ann")
    by_id = upload(researcher, synthetic_bvh, "a.bvh", performer=str(ann.pk))
    assert by_id.status_code == 201, by_id.json()
    assert by_id.json()["performer"] == "Ann"  # linked to Ann, no performer named "1"
    assert Performer.objects.count() == 1

    by_name = upload(researcher, synthetic_bvh + b"\n", "b.bvh", performer="Bob")
    assert by_name.json()["performer"] == "Bob"
    bob = Performer.objects.get(name="Bob")

    for value, expected in (
        (ann.pk, "a.bvh"),
        ("Ann", "a.bvh"),
        (bob.pk, "b.bvh"),
        ("Bob", "b.bvh"),
    ):
        rows = researcher.get("/api/takes/", {"performer": value}).json()["results"]
        assert [t["original_filename"] for t in rows] == [expected], value
    assert researcher.get("/api/takes/", {"performer": "nobody"}).json()["count"] == 0


def test_an_unknown_performer_id_is_a_400_on_upload_edit_and_filter_with_nothing_written(
    researcher, synthetic_bvh, no_new_files
):
    missing = 987654
    error = assert_error_shape(upload(researcher, synthetic_bvh, performer=str(missing)), 400)
    assert "performer" in error["fields"] and str(missing) in error["message"]
    assert not Take.objects.exists() and not Performer.objects.exists()
    no_new_files()

    error = assert_error_shape(researcher.get("/api/takes/", {"performer": missing}), 400)
    assert "performer" in error["fields"]

    take = upload(researcher, synthetic_bvh, performer="Ann").json()["id"]
    error = assert_error_shape(
        researcher.patch(f"/api/takes/{take}/", {"performer": str(missing)}, format="json"), 400
    )
    assert "performer" in error["fields"]
    assert Take.objects.get(pk=take).performer.name == "Ann"


def test_an_edit_names_the_performer_by_id_or_by_name(researcher, synthetic_bvh):
    cy = Performer.objects.create(name="Cy")
    take = upload(researcher, synthetic_bvh).json()["id"]
    response = researcher.patch(f"/api/takes/{take}/", {"performer": cy.pk}, format="json")
    assert response.status_code == 200, response.json()
    assert response.json()["performer"] == "Cy"
    response = researcher.patch(f"/api/takes/{take}/", {"performer": "Dee"}, format="json")
    assert response.json()["performer"] == "Dee"
    assert sorted(Performer.objects.values_list("name", flat=True)) == ["Cy", "Dee"]


def test_the_import_command_takes_a_performer_id_and_refuses_an_unknown_one(tmp_path):
    from django.core.management import CommandError

    ann = Performer.objects.create(name="Ann")
    (tmp_path / "walk.bvh").write_text(mio.write_bvh(synthetic.phrase("walk", seconds=1.0)))
    with pytest.raises(CommandError, match="no performer has id 999"):
        call_command("import_motions", str(tmp_path), "--performer", "999", "--no-progress")
    assert not Take.objects.exists()
    call_command(
        "import_motions", str(tmp_path), "--performer", str(ann.pk), "--no-progress",
        stdout=io.StringIO(),
    )  # fmt: skip
    assert Take.objects.get().performer == ann and Performer.objects.count() == 1
