"""Importing the formats and vendor quirks of issue 23 through the API and ``import_motions``:
C3D quirks (Optotrak frame count, MIPS, long parameter sections) checked against ezc3d, TRC as
marker takes and ASF/AMC as skeleton takes round-tripped through export, and malformed files
refused naming the line with nothing stored. Every file is written by the tests."""

from __future__ import annotations

import io
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.core.management import call_command
from numpy.testing import assert_allclose

from motionlab import io as mio
from motionlab import synthetic
from motionlab.io.asfamc import parse_asf_amc
from motionlab.kinematics import motion_world_positions
from motions import frames, services
from motions.models import Skeleton, Take
from tests.engine.test_io_asfamc import amc_text, asf_text, motion_values
from tests.engine.test_io_c3d_quirks import take as marker_cloud
from tests.engine.test_io_c3d_quirks import with_last_frame, write_ezc3d, write_ieee_c3d
from tests.engine.test_io_trc import LABELS, marker_take, trc_text

from .conftest import assert_error_shape

pytestmark = [pytest.mark.django_db, pytest.mark.database]


def upload(client, data: bytes, name: str, **extra):
    form = {"file": SimpleUploadedFile(name, data), **extra}
    return client.post("/api/takes/", form, format="multipart")


def viewer_stream(client, take_id: int) -> tuple[dict, np.ndarray]:
    response = client.get(f"/api/takes/{take_id}/frames/")
    assert response.status_code == 200
    return frames.decode(b"".join(response.streaming_content))


def ezc3d_counts(path: Path) -> tuple[int, int]:
    _, markers, frames = np.asarray(ezc3d.c3d(str(path))["data"]["points"]).shape
    return frames, markers


# ------------------------------------------------------------------------------------ C3D


def test_an_optotrak_style_c3d_imports_with_ezc3ds_counts_and_the_warning(researcher, tmp_path):
    write_ezc3d(tmp_path / "good.c3d")
    quirky = with_last_frame((tmp_path / "good.c3d").read_bytes(), 1149)
    (tmp_path / "opto.c3d").write_bytes(quirky)
    response = upload(researcher, quirky, "opto.c3d")
    assert response.status_code == 201, response.json()
    body = response.json()
    assert (body["frame_count"], body["joint_count"]) == ezc3d_counts(tmp_path / "opto.c3d")
    assert body["frame_count"] == 29
    take = Take.objects.get(pk=body["id"])
    assert len(take.provenance["import_warnings"]) == 1
    assert "header says 1149 frames" in take.provenance["import_warnings"][0]


def test_a_mips_c3d_imports_like_its_intel_twin_read_by_ezc3d(researcher, tmp_path):
    positions = marker_cloud(frames=21)
    write_ieee_c3d(tmp_path / "intel.c3d", positions, ["LASI", "RASI", "LPSI", "RPSI"])
    mips = write_ieee_c3d(
        tmp_path / "sgi.c3d", positions, ["LASI", "RASI", "LPSI", "RPSI"], endian=">"
    )
    response = upload(researcher, mips, "sgi.c3d")
    assert response.status_code == 201, response.json()
    body = response.json()
    assert (body["frame_count"], body["joint_count"]) == ezc3d_counts(tmp_path / "intel.c3d")
    stored = services.load_markers(Take.objects.get(pk=body["id"]))
    assert_allclose(stored, mio.read_c3d(tmp_path / "intel.c3d").positions, equal_nan=True)


def test_a_c3d_whose_parameters_outrun_their_blocks_imports_with_the_warning(researcher, tmp_path):
    big = np.random.default_rng(1).normal(0, 1, size=(6, 160, 3))
    data = write_ieee_c3d(
        tmp_path / "big.c3d", big, [f"M{k}" for k in range(160)], declared_blocks=1
    )
    response = upload(researcher, data, "big.c3d")
    assert response.status_code == 201, response.json()
    body = response.json()
    assert (body["frame_count"], body["joint_count"]) == ezc3d_counts(tmp_path / "big.c3d")
    assert "declares 1 block(s)" in body["provenance"]["import_warnings"][0]


# ------------------------------------------------------------------------------------ TRC


def test_a_trc_imports_as_a_marker_take_and_exports_to_csv(researcher):
    positions = marker_take(frames=25)
    response = upload(researcher, trc_text(positions, LABELS, rate=50).encode(), "walk.trc")
    assert response.status_code == 201, response.json()
    body = response.json()
    assert (body["kind"], body["frame_count"], body["joint_count"]) == ("markers", 25, 3)
    assert (body["fps"], body["file_format"]) == (50.0, "trc")
    take = Take.objects.get(pk=body["id"])
    assert take.markers.labels == LABELS and take.markers.units == "mm"
    csv = b"".join(researcher.get(f"/api/takes/{take.pk}/export/?format=csv").streaming_content)
    table = np.genfromtxt(io.BytesIO(csv), delimiter=",", skip_header=1)
    assert_allclose(table[:, 2:].reshape(25, 3, 3), positions, equal_nan=True, atol=1e-6)
    meta, shown = viewer_stream(researcher, take.pk)  # what the viewer plays
    assert (meta["names"], meta["units"]) == (LABELS, "mm")
    assert_allclose(shown, positions, equal_nan=True, atol=1e-3)  # float32 stream


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda ls: ls.__setitem__(8, ls[8] + "\t1.0\t2.0"), "line 9: 13 columns"),
        (lambda ls: ls.__setitem__(9, "99" + ls[9][1:]), "line 10: frame 99 follows frame 3"),
    ],
    ids=["column count", "frame order"],
)
def test_a_malformed_trc_is_a_400_naming_the_line_with_nothing_stored(
    researcher, no_new_files, edit, message
):
    lines = trc_text(marker_take(), LABELS).split("\n")
    edit(lines)
    error = assert_error_shape(upload(researcher, "\n".join(lines).encode(), "bad.trc"), 400)
    assert error["message"].startswith(f"bad.trc: {message}"), error["message"]
    assert not Take.objects.exists()
    no_new_files()


# -------------------------------------------------------------------------------- ASF/AMC


def test_an_amc_with_its_asf_imports_as_a_skeleton_take_and_round_trips_through_bvh(researcher):
    asf, amc = asf_text().encode(), amc_text(motion_values()).encode()
    response = upload(researcher, amc, "07_01.amc", asf=SimpleUploadedFile("07.asf", asf))
    assert response.status_code == 201, response.json()
    body = response.json()
    expected = parse_asf_amc(asf, amc)
    assert (body["kind"], body["frame_count"], body["file_format"]) == ("skeleton", 15, "amc")
    assert body["joint_count"] == expected.n_joints == 7
    assert body["provenance"]["skeleton_file"] == "07.asf"
    meta, shown = viewer_stream(researcher, body["id"])  # what the viewer plays
    world = motion_world_positions(expected, include_end_sites=True)
    assert meta["names"][:7] == list(expected.skeleton.names)
    assert_allclose(shown, world, atol=1e-4 * np.ptp(world[..., 1], axis=1).max())
    exported = researcher.get(f"/api/takes/{body['id']}/export/?format=bvh").content.decode()
    again = upload(researcher, exported.encode(), "07_01.bvh")
    assert again.status_code == 201, again.json()
    before = motion_world_positions(expected, include_end_sites=True)
    after = motion_world_positions(
        services.load_motion(Take.objects.get(pk=again.json()["id"])), include_end_sites=True
    )
    height = np.ptp(before[..., 1], axis=1).max()
    assert np.abs(after - before).max() <= 1e-6 * height


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda ls: ls.__setitem__(6, ls[6] + " 4.0"), "line 7: ltibia has 2 values"),
        (lambda ls: ls.__setitem__(10, "5"), "line 11: frame 5 follows frame 1"),
        (lambda ls: ls.insert(5, "lradius 1 2 3"), "line 6: 'lradius' is not a bone"),
    ],
    ids=["undeclared dof", "frame order", "undeclared bone"],
)
def test_a_malformed_amc_is_a_400_naming_the_line_with_nothing_stored(
    researcher, no_new_files, edit, message
):
    lines = amc_text(motion_values()).split("\n")
    edit(lines)
    asf = SimpleUploadedFile("07.asf", asf_text().encode())
    error = assert_error_shape(
        upload(researcher, "\n".join(lines).encode(), "07_01.amc", asf=asf), 400
    )
    assert f"07_01.amc {message}" in error["message"], error["message"]
    assert not Take.objects.exists() and not Skeleton.objects.exists()
    no_new_files()


def test_an_amc_without_its_asf_is_a_400_that_says_so(researcher):
    amc = amc_text(motion_values()).encode()
    error = assert_error_shape(upload(researcher, amc, "07_01.amc"), 400)
    assert "send its skeleton, the .asf file" in error["message"]
    assert "asf" in error["fields"]


def test_an_asf_beside_a_file_that_is_not_an_amc_is_a_400(researcher, synthetic_bvh):
    asf = SimpleUploadedFile("07.asf", asf_text().encode())
    error = assert_error_shape(upload(researcher, synthetic_bvh, "walk.bvh", asf=asf), 400)
    assert error["message"].startswith("07.asf: a skeleton (the asf field) goes with an .amc")
    assert "asf" in error["fields"] and not Take.objects.exists()


def test_an_asf_sent_as_the_file_says_how_to_send_it(researcher):
    error = assert_error_shape(upload(researcher, asf_text().encode(), "07.asf"), 415)
    assert "upload .bvh, .c3d, .trc, or .amc with its .asf in the asf field" in error["message"]


@pytest.mark.parametrize("role", ["viewer", "laban_expert"])
def test_only_researchers_upload_an_amc(client_for, role):
    asf = SimpleUploadedFile("07.asf", asf_text().encode())
    response = upload(client_for(role), amc_text(motion_values()).encode(), "07_01.amc", asf=asf)
    assert_error_shape(response, 403)
    assert not Take.objects.exists()


def test_import_motions_pairs_amc_files_with_their_asf_and_reads_trc(tmp_path):
    (tmp_path / "07.asf").write_text(asf_text())
    (tmp_path / "07_01.amc").write_text(amc_text(motion_values(seed=1)))
    (tmp_path / "07_02.amc").write_text(amc_text(motion_values(seed=2)))
    (tmp_path / "walk.trc").write_text(trc_text(marker_take(), LABELS))
    out = io.StringIO()
    call_command("import_motions", str(tmp_path), "--no-progress", stdout=out)
    assert "Imported 3 of 3 file(s)" in out.getvalue()
    takes = {t.original_filename: t for t in Take.objects.all()}
    assert set(takes) == {"07_01.amc", "07_02.amc", "walk.trc"}
    assert takes["07_01.amc"].provenance["skeleton_file"] == "07.asf"
    assert takes["07_01.amc"].provenance["import_warnings"] == [services.AMC_RATE_WARNING]
    assert takes["walk.trc"].kind == Take.Kind.MARKERS


def test_an_amc_paired_with_a_folder_s_only_asf_by_fallback_says_so(tmp_path):
    (tmp_path / "subject.asf").write_text(asf_text())
    (tmp_path / "07_01.amc").write_text(amc_text(motion_values(seed=1)))
    call_command("import_motions", str(tmp_path), "--no-progress", stdout=io.StringIO())
    take = Take.objects.get()
    assert take.provenance["skeleton_file"] == "subject.asf"
    assert take.provenance["import_warnings"] == [
        "no .asf is named like 07_01.amc; paired it with subject.asf, the only .asf in its folder",
        services.AMC_RATE_WARNING,
    ]


def test_import_motions_says_per_file_what_happened(tmp_path):
    text = mio.write_bvh(synthetic.phrase("walk", seconds=0.5))
    last = text.rstrip("\n").rsplit("\n", 1)[1]
    (tmp_path / "clean.bvh").write_text(text)
    (tmp_path / "offbyone.bvh").write_text(
        mio.write_bvh(synthetic.phrase("walk", seconds=0.6)).rstrip("\n") + "\n" + last + "\n"
    )
    (tmp_path / "bad.trc").write_text("PathFileType\t4\n")
    out = io.StringIO()
    with pytest.raises(SystemExit):
        call_command("import_motions", str(tmp_path), "--no-progress", stdout=out)
    lines = out.getvalue().splitlines()
    clean = Take.objects.get(original_filename="clean.bvh")
    lenient = Take.objects.get(original_filename="offbyone.bvh")
    assert f"  imported    {tmp_path / 'clean.bvh'} (take {clean.pk})" in lines
    warned = [
        ln
        for ln in lines
        if ln.startswith(f"  warnings    {tmp_path / 'offbyone.bvh'} (take {lenient.pk}): ")
    ]
    assert len(warned) == 1 and "declares Frames:" in warned[0], lines
    refused = [ln for ln in lines if ln.startswith(f"  refused     {tmp_path / 'bad.trc'}: ")]
    assert len(refused) == 1 and "not a TRC file" in refused[0], lines
    assert "Imported 2 of 3 file(s) from" in out.getvalue()
    assert ", 1 with warnings." in out.getvalue()
    report = services.import_folder(root=tmp_path, meta=services.TakeMeta(), allow_duplicate=True)
    assert [(Path(w["file"]).name, len(w["warnings"])) for w in report["warnings"]] == [
        ("offbyone.bvh", 1)
    ]


def test_an_asf_field_that_is_not_an_asf_or_is_too_large_is_refused_before_reading(
    researcher, settings, no_new_files
):
    amc = amc_text(motion_values()).encode()
    error = assert_error_shape(
        upload(researcher, amc, "07_01.amc", asf=SimpleUploadedFile("07.txt", b"x")), 400
    )
    assert "is not an .asf file" in error["message"] and "asf" in error["fields"]
    settings.MAX_ASF_BYTES = 100
    big = SimpleUploadedFile("07.asf", asf_text().encode())
    error = assert_error_shape(upload(researcher, amc, "07_01.amc", asf=big), 413)
    assert "the ASF is" in error["message"]
    assert not Take.objects.exists()
    no_new_files()


def test_an_amc_over_the_synchronous_limit_is_a_413_that_names_the_import_command(
    researcher, settings, no_new_files
):
    settings.SYNC_IMPORT_MAX_BYTES = 100
    asf = SimpleUploadedFile("07.asf", asf_text().encode())
    error = assert_error_shape(
        upload(researcher, amc_text(motion_values()).encode(), "07_01.amc", asf=asf), 413
    )
    assert "import_motions" in error["message"]
    assert not Take.objects.exists()
    no_new_files()
