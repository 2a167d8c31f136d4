"""Specification of the C3D marker reader (motionlab.io.c3d)."""

from __future__ import annotations

import csv
import struct
from functools import cache
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab.io import MarkerData, read_c3d, read_c3d_bytes
from motionlab.spine.markersets import CMU_41, DART_53, vertical_axis
from tests.conftest import data_files


def write_synthetic_c3d(path: Path) -> np.ndarray:
    """A 5-frame, 2-marker C3D written by ezc3d; marker B is lost (0, 0, 0) in frame 2."""
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("Sub:A", "Sub:B")
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["m"]
    points = np.ones((4, 2, 5))
    points[:3] = np.arange(30, dtype=float).reshape(3, 2, 5) + 1.0
    points[:3, 1, 2] = 0.0
    c3d["data"]["points"] = points
    c3d.write(str(path))
    return points


def test_it_reads_labels_rate_units_and_positions_with_gaps_as_nan(tmp_path: Path) -> None:
    path = tmp_path / "synthetic.c3d"
    points = write_synthetic_c3d(path)
    data = read_c3d(path)
    assert isinstance(data, MarkerData)
    assert data.labels == ("A", "B")
    assert data.raw_labels == ("Sub:A", "Sub:B")
    assert data.rate == 100.0
    assert data.units == "m"
    assert data.first_frame == 1
    assert data.positions.shape == (5, 2, 3)
    assert np.isnan(data.positions[2, 1]).all()
    assert_allclose(data.positions[:, 0], points[:3, 0].T)
    assert data.gap_fraction == pytest.approx(0.1)
    assert_allclose(data.marker("Sub:A"), data.marker("A"))


def test_it_reads_c3d_bytes_like_a_file(tmp_path: Path) -> None:
    path = tmp_path / "synthetic.c3d"
    write_synthetic_c3d(path)
    from_bytes = read_c3d_bytes(path.read_bytes())
    assert_allclose(from_bytes.positions, read_c3d(path).positions, equal_nan=True)


def test_asking_for_an_unknown_marker_names_the_labels(tmp_path: Path) -> None:
    path = tmp_path / "synthetic.c3d"
    write_synthetic_c3d(path)
    with pytest.raises(ValueError, match="no marker labelled 'C7'"):
        read_c3d(path).marker("C7")


def _corruptions(good: bytes) -> dict[str, bytes]:
    proc = (good[0] - 1) * 512 + 3  # processor-type byte of the parameter section
    return {
        "empty": b"",
        "tiny": b"\x02\x50abc",
        "text": b"HIERARCHY\nROOT Hips\n{\n" * 100,
        "wrong signature": good[:1] + b"\x51" + good[2:],
        "parameter pointer zero": b"\x00" + good[1:],
        "parameter pointer past the end": b"\xff" + good[1:],
        "bad processor byte": good[:proc] + b"\x01" + good[proc + 1 :],
        "truncated": good[: len(good) // 2],
        "random": np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes(),
    }


@pytest.mark.parametrize(
    "case",
    [
        "empty",
        "tiny",
        "text",
        "wrong signature",
        "parameter pointer zero",
        "parameter pointer past the end",
        "bad processor byte",
        "truncated",
        "random",
    ],
)
def test_it_rejects_a_corrupt_or_non_c3d_file_with_value_error(case: str, tmp_path: Path) -> None:
    good_path = tmp_path / "good.c3d"
    write_synthetic_c3d(good_path)
    good = good_path.read_bytes()
    bad = _corruptions(good)[case]
    path = tmp_path / "bad.c3d"
    path.write_bytes(bad)
    with pytest.raises(ValueError, match="C3D"):
        read_c3d(path)
    with pytest.raises(ValueError, match="C3D"):
        read_c3d_bytes(bad)


# ------------------------------------------------------------------------------ real data


@cache
def _manifest_rows() -> dict[Path, dict[str, str]]:
    rows: dict[Path, dict[str, str]] = {}
    for manifest in data_files("**/MANIFEST.tsv"):
        with manifest.open(newline="") as fh:
            for row in csv.DictReader(fh, delimiter="\t"):
                name = row.get("file") or row.get("local_path")
                if name:
                    rows[(manifest.parent / name).resolve()] = row
    return rows


C3D_FILES = data_files("**/*.c3d")


def test_the_data_folder_has_c3d_takes(motion_data_dir: Path) -> None:
    assert C3D_FILES, f"no .c3d files under {motion_data_dir}"


@pytest.mark.data
@pytest.mark.parametrize("path", C3D_FILES, ids=lambda p: p.name)
def test_every_real_c3d_reads_and_matches_its_manifest(path: Path, motion_data_dir: Path) -> None:
    data = read_c3d(path)
    assert data.positions.ndim == 3 and data.positions.shape[2] == 3
    assert data.n_markers == len(data.labels)
    assert np.isfinite(data.positions[~np.isnan(data.positions)]).all()
    row = _manifest_rows().get(path.resolve(), {})
    if row.get("frames"):
        assert data.n_frames == int(row["frames"])
    if row.get("rate_hz"):
        assert data.rate == pytest.approx(float(row["rate_hz"]))
    if row.get("n_point_labels"):
        assert data.n_markers == int(row["n_point_labels"])
    if row.get("point_labels"):
        assert " ".join(data.labels) == row["point_labels"]
    if row.get("units"):
        assert data.units == row["units"]
    if row.get("all_marker_gap_fraction"):
        assert data.gap_fraction == pytest.approx(float(row["all_marker_gap_fraction"]), abs=6e-5)


@pytest.mark.data
def test_a_real_c3d_with_a_corrupt_header_is_rejected(
    motion_data_dir: Path, tmp_path: Path
) -> None:
    assert C3D_FILES, f"no .c3d files under {motion_data_dir}"
    good = C3D_FILES[0].read_bytes()
    for name, bad in _corruptions(good).items():
        with pytest.raises(ValueError, match="C3D"):
            read_c3d_bytes(bad)
        path = tmp_path / f"{name.replace(' ', '_')}.c3d"
        path.write_bytes(bad)
        with pytest.raises(ValueError, match="C3D"):
            read_c3d(path)


# --------------------------------------------------------------------------- up axis


def _standing_cloud(up: int, frames: int = 30, seed: int = 0) -> np.ndarray:
    """Markers of a 1.7 m tall, 0.5 m wide, 0.3 m deep body walking along the first axis."""
    rng = np.random.default_rng(seed)
    body = rng.uniform([-0.25, -0.15, 0.0], [0.25, 0.15, 1.7], size=(40, 3))
    walk = np.linspace(0.0, 1.2, frames)[:, None, None] * np.array([1.0, 0.0, 0.0])
    cloud = body[None] + walk  # (T, M, 3), height on the third axis
    if up == 1:
        cloud = cloud[..., [0, 2, 1]]
    return cloud


@pytest.mark.parametrize("up", ["y", "z"])
def test_vertical_axis_reads_the_height_off_unknown_markers(up: str) -> None:
    cloud = _standing_cloud(1 if up == "y" else 2)
    cloud[3:6, :20] = np.nan  # gaps do not matter
    labels = [f"m{i}" for i in range(cloud.shape[1])]
    assert vertical_axis(labels, cloud) == up
    assert vertical_axis(labels, np.full((4, 3, 3), np.nan)) == "y"  # nothing to go by


def test_vertical_axis_trusts_a_known_marker_set_over_the_data() -> None:
    labels = sorted(CMU_41.markers)
    lying = _standing_cloud(1)[:, : len(labels)]  # tallest along y, but CMU captures are Z-up
    assert vertical_axis(labels, lying) == "z"
    assert vertical_axis(sorted(DART_53.markers), lying) == "y"
    with pytest.raises(ValueError, match=r"\(T, M, 3\)"):
        vertical_axis(["a"], np.zeros((3, 3)))


@pytest.mark.data
@pytest.mark.parametrize("path", C3D_FILES, ids=lambda p: p.name)
def test_vertical_axis_agrees_with_the_manifests_on_every_real_capture(
    path: Path, motion_data_dir: Path
) -> None:
    """Also with the labels withheld, so the data alone decide (breakdance included)."""
    row = _manifest_rows().get(path.resolve(), {})
    # CMU 01_01's manifest has no up_axis column and the pyomeca one says "?": both are Z-up
    # (CMU's protocol; pyomeca's T1 sits 0.43 m above its ASIS markers along z).
    expected = row.get("up_axis", "").lstrip("+").lower()
    if expected not in ("y", "z"):
        expected = "z"
    data = read_c3d(path)
    anonymous = [f"m{i}" for i in range(data.n_markers)]
    assert vertical_axis(data.labels, data.positions) == expected
    assert vertical_axis(anonymous, data.positions) == expected


def with_first_frame_zero(good: bytes) -> bytes:
    """The header's first-frame word (bytes 7-8, little-endian as ezc3d writes) set to 0."""
    assert struct.unpack_from("<H", good, 6)[0] == 1
    return good[:6] + struct.pack("<H", 0) + good[8:]


def test_a_header_whose_first_frame_is_0_reads_as_ezc3d_reads_it_with_a_warning(
    tmp_path: Path,
) -> None:
    good_path = tmp_path / "good.c3d"
    write_synthetic_c3d(good_path)
    quirky = with_first_frame_zero(good_path.read_bytes())
    path = tmp_path / "first0.c3d"
    path.write_bytes(quirky)
    independent = ezc3d.c3d(str(path))
    expected_shape = np.asarray(independent["data"]["points"]).shape  # (4, M, T)
    reference = read_c3d(good_path)
    for data in (read_c3d(path), read_c3d_bytes(quirky)):
        assert (data.n_frames, data.n_markers) == (expected_shape[2], expected_shape[1]) == (5, 2)
        assert data.first_frame == 1
        assert_allclose(data.positions, reference.positions)
        assert len(data.warnings) == 1
        assert "first frame as 0" in data.warnings[0] and "ezc3d" in data.warnings[0]
    assert reference.warnings == ()
    # A last frame before the first stays an error.
    backwards = quirky[:6] + struct.pack("<HH", 7, 3) + quirky[10:]
    with pytest.raises(ValueError, match="last frame is before the first"):
        read_c3d_bytes(backwards)


def write_analog_only_c3d(path: Path) -> None:
    """A C3D written by ezc3d with two analog channels (1 kHz) and no 3D points."""
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["ANALOG"]["RATE"]["value"] = [1000]
    c3d["parameters"]["ANALOG"]["LABELS"]["value"] = ("Fz1", "Fz2")
    c3d["data"]["points"] = np.zeros((4, 0, 30))
    c3d["data"]["analogs"] = np.random.default_rng(2).normal(size=(1, 2, 300))
    c3d.write(str(path))


def test_a_c3d_without_3d_points_is_refused_in_words(tmp_path: Path) -> None:
    path = tmp_path / "analogs.c3d"
    write_analog_only_c3d(path)
    assert np.asarray(ezc3d.c3d(str(path))["data"]["points"]).shape[1] == 0  # as intended
    expected = "this C3D has no 3D points (analog channels only): nothing to import as markers"
    for read in (
        lambda: read_c3d(path),
        lambda: read_c3d(path, isolated=False),
        lambda: read_c3d_bytes(path.read_bytes()),
    ):
        with pytest.raises(ValueError) as info:
            read()
        assert str(info.value) == expected
