"""C3D files that ezc3d or BTK open despite a vendor quirk (issue 23): read, with the quirk said.

Every file is built here: a valid C3D (by ezc3d, or by this module's small writer that can
write either byte order), then the quirk applied. Counts are compared with ezc3d, and for MIPS
files, which ezc3d cannot read, with ezc3d reading the same content written little-endian.
"""

from __future__ import annotations

import struct
from pathlib import Path

import ezc3d
import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab.io import read_c3d, read_c3d_bytes
from motionlab.io._c3draw import read_header, read_ieee
from tests.engine.test_c3d import C3D_FILES

PROCESSOR = {"<": 84, ">": 86}  # Intel, MIPS


def _record(endian: str, ident: int, name: str, kind: int, dims: list[int], raw: bytes) -> bytes:
    body = struct.pack("bB", kind, len(dims)) + bytes(dims) + raw + b"\x00"
    return (
        struct.pack("bb", len(name), ident)
        + name.encode()
        + struct.pack(endian + "H", 2 + len(body))
        + body
    )


def _chars(values: list[str], width: int) -> bytes:
    return b"".join(v.ljust(width)[:width].encode() for v in values)


def write_ieee_c3d(
    path: Path,
    positions: np.ndarray,
    labels: list[str],
    *,
    rate: float = 100.0,
    endian: str = "<",
    declared_blocks: int | None = None,
    analogs: np.ndarray | None = None,
    analog_scale: float = 1.0,
    frames_param: int | None = None,
) -> bytes:
    """SYNTHETIC: a minimal float C3D (``positions`` ``(T, M, 3)``, NaN = gap) in either byte
    order, written from the C3D specification with nothing but ``struct``. ``analogs``
    ``(T * n, C)`` adds C analog channels sampled n times per frame (stored unscaled:
    value / ``analog_scale``, offset 0)."""
    frames, markers, _ = positions.shape
    e = endian
    groups = [struct.pack("bb", 5, -1) + b"POINT" + struct.pack(e + "H", 3) + b"\x00"]
    params = [
        _record(e, 1, "USED", 2, [], struct.pack(e + "h", markers)),
        _record(e, 1, "SCALE", 4, [], struct.pack(e + "f", -1.0)),
        _record(e, 1, "RATE", 4, [], struct.pack(e + "f", rate)),
        _record(
            e,
            1,
            "FRAMES",
            2,
            [],
            struct.pack(e + "h", frames if frames_param is None else frames_param),
        ),
        _record(e, 1, "UNITS", -1, [2], b"mm"),
        _record(e, 1, "LABELS", -1, [4, markers], _chars(labels, 4)),
    ]
    channels, per_frame = 0, 0
    if analogs is not None:
        per_frame, channels = analogs.shape[0] // frames, analogs.shape[1]
        groups.append(struct.pack("bb", 6, -2) + b"ANALOG" + struct.pack(e + "H", 3) + b"\x00")
        params += [
            _record(e, 2, "USED", 2, [], struct.pack(e + "h", channels)),
            _record(e, 2, "RATE", 4, [], struct.pack(e + "f", rate * per_frame)),
            _record(e, 2, "GEN_SCALE", 4, [], struct.pack(e + "f", 1.0)),
            _record(
                e,
                2,
                "SCALE",
                4,
                [channels],
                struct.pack(f"{e}{channels}f", *[analog_scale] * channels),
            ),
            _record(e, 2, "OFFSET", 2, [channels], struct.pack(f"{e}{channels}h", *[0] * channels)),
            _record(
                e, 2, "LABELS", -1, [4, channels], _chars([f"F{k}" for k in range(channels)], 4)
            ),
        ]
    last = params[-1]
    at = 2 + last[0]  # the last record's offset word: 0 ends the section
    params[-1] = last[:at] + struct.pack(e + "H", 0) + last[at + 2 :]
    body = b"".join(groups) + b"".join(params) + b"\x00"
    n_blocks = -(-(4 + len(body)) // 512)
    section = bytes([0, 0, declared_blocks or n_blocks, PROCESSOR[e]]) + body
    section = section.ljust(n_blocks * 512, b"\x00")
    data_block = 2 + n_blocks
    header = bytearray(512)
    header[0], header[1] = 2, 0x50
    last_frame = min(frames, 0xFFFF)  # 16 bits: a longer take says 65535 by convention
    struct.pack_into(e + "5H", header, 2, markers, channels * per_frame, 1, last_frame, 10)
    struct.pack_into(e + "f", header, 12, -1.0)
    struct.pack_into(e + "2H", header, 16, data_block, per_frame)
    struct.pack_into(e + "f", header, 20, rate)
    table = np.zeros((frames, 4 * markers + channels * per_frame), dtype=e + "f4")
    samples = table[:, : 4 * markers].reshape(frames, markers, 4)
    samples[..., :3] = np.nan_to_num(positions, nan=0.0)
    samples[..., 3] = np.where(np.isnan(positions[..., 0]), -1.0, 0.0)
    if analogs is not None:
        table[:, 4 * markers :] = (analogs / analog_scale).reshape(frames, per_frame * channels)
    data = table.tobytes()
    data = data.ljust(-(-len(data) // 512) * 512, b"\x00")
    out = bytes(header) + section + data
    path.write_bytes(out)
    return out


def take(frames: int = 12, markers: int = 4, seed: int = 3) -> np.ndarray:
    positions = np.random.default_rng(seed).normal(500.0, 100.0, size=(frames, markers, 3))
    positions[3, 1] = np.nan
    return positions.astype(np.float32).astype(np.float64)


LABELS = ["LASI", "RASI", "LPSI", "RPSI"]


def test_the_little_endian_writer_makes_a_file_ezc3d_reads_as_written(tmp_path: Path) -> None:
    positions = take()
    write_ieee_c3d(tmp_path / "intel.c3d", positions, LABELS)
    c3d = ezc3d.c3d(str(tmp_path / "intel.c3d"))
    points = np.asarray(c3d["data"]["points"])[:3].transpose(2, 1, 0)
    assert points.shape == positions.shape
    assert_allclose(points[~np.isnan(positions)], positions[~np.isnan(positions)])
    assert [s.strip() for s in c3d["parameters"]["POINT"]["LABELS"]["value"]] == LABELS


def test_the_projects_ieee_reader_agrees_with_ezc3d_on_an_intel_file(tmp_path: Path) -> None:
    positions = take()
    data = write_ieee_c3d(tmp_path / "intel.c3d", positions, LABELS)
    ours = read_ieee(data, read_header(data, "<", 84))
    theirs = read_c3d(tmp_path / "intel.c3d")
    assert_allclose(ours["positions"], theirs.positions, equal_nan=True)
    assert ours["raw_labels"] == theirs.raw_labels
    assert (ours["rate"], ours["units"], ours["first_frame"]) == (100.0, "mm", 1)


def test_a_mips_file_reads_as_ezc3d_reads_the_same_take_written_for_intel(
    tmp_path: Path,
) -> None:
    positions = take(frames=17, markers=4)
    write_ieee_c3d(tmp_path / "intel.c3d", positions, LABELS)
    mips = write_ieee_c3d(tmp_path / "sgi.c3d", positions, LABELS, endian=">")
    with pytest.raises(RuntimeError):  # why the project reads MIPS itself
        ezc3d.c3d(str(tmp_path / "sgi.c3d"))
    reference = read_c3d(tmp_path / "intel.c3d")
    for markers in (read_c3d(tmp_path / "sgi.c3d"), read_c3d_bytes(mips)):
        assert markers.positions.shape == reference.positions.shape == (17, 4, 3)
        assert_allclose(markers.positions, reference.positions, equal_nan=True)
        assert markers.labels == reference.labels
        assert (markers.rate, markers.units, markers.warnings) == (100.0, "mm", ())


def test_a_mips_file_reads_its_analog_channels_as_ezc3d_reads_the_intel_twin(
    tmp_path: Path,
) -> None:
    positions = take(frames=10)
    analogs = np.random.default_rng(8).normal(0.0, 3.0, size=(10 * 4, 2))
    kwargs = {"analogs": analogs, "analog_scale": 0.5}
    write_ieee_c3d(tmp_path / "intel.c3d", positions, LABELS, **kwargs)
    mips = write_ieee_c3d(tmp_path / "sgi.c3d", positions, LABELS, endian=">", **kwargs)
    reference = read_c3d(tmp_path / "intel.c3d")
    ours = read_c3d_bytes(mips)
    assert ours.analogs.shape == reference.analogs.shape == (40, 2)
    assert_allclose(ours.analogs, reference.analogs, rtol=1e-6)
    assert_allclose(ours.analogs, analogs, rtol=1e-5)
    assert (ours.analog_labels, ours.analog_rate) == (reference.analog_labels, 400.0)
    assert_allclose(ours.positions, reference.positions, equal_nan=True)


def with_last_frame(good: bytes, last: int) -> bytes:
    """The Optotrak quirk: the header's last-frame word (word 5) is not the take's length."""
    return good[:8] + struct.pack("<H", last) + good[10:]


def write_ezc3d(path: Path, frames: int = 29, markers: int = 54) -> None:
    """SYNTHETIC: a C3D written by ezc3d (100 Hz)."""
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(f"M{k}" for k in range(markers))
    points = np.ones((4, markers, frames))
    points[:3] = np.random.default_rng(7).normal(500.0, 100.0, size=(3, markers, frames))
    c3d["data"]["points"] = points
    c3d.write(str(path))


def test_an_optotrak_style_header_reads_ezc3ds_frame_count_with_a_warning(
    tmp_path: Path,
) -> None:
    write_ezc3d(tmp_path / "good.c3d")
    quirky = with_last_frame((tmp_path / "good.c3d").read_bytes(), 1149)
    (tmp_path / "opto.c3d").write_bytes(quirky)
    _, n_markers, n_frames = np.asarray(
        ezc3d.c3d(str(tmp_path / "opto.c3d"))["data"]["points"]
    ).shape
    markers = read_c3d_bytes(quirky)
    assert markers.positions.shape == (n_frames, n_markers, 3) == (29, 54, 3)
    assert markers.warnings == (
        "the C3D header says 1149 frames (frames 1 to 1149) but POINT:FRAMES and the data "
        "section hold 29; read 29 (as ezc3d and BTK do)",
    )


def test_a_header_that_under_counts_reads_what_the_parameters_and_data_hold(
    tmp_path: Path,
) -> None:
    write_ezc3d(tmp_path / "good.c3d", frames=20, markers=3)
    quirky = with_last_frame((tmp_path / "good.c3d").read_bytes(), 8)
    (tmp_path / "short.c3d").write_bytes(quirky)
    shape = np.asarray(ezc3d.c3d(str(tmp_path / "short.c3d"))["data"]["points"]).shape
    markers = read_c3d_bytes(quirky)
    assert markers.n_frames == shape[2] == 20
    assert "header says 8 frames" in markers.warnings[0]


def test_a_file_cut_short_of_both_header_and_parameters_stays_refused(tmp_path: Path) -> None:
    write_ezc3d(tmp_path / "good.c3d")
    good = (tmp_path / "good.c3d").read_bytes()
    with pytest.raises(ValueError, match="truncated C3D file: the header promises 29 frames"):
        read_c3d_bytes(good[: len(good) - 5000])


def test_parameters_running_past_their_declared_blocks_read_as_btk_reads_them(
    tmp_path: Path,
) -> None:
    many = [f"M{k}" for k in range(160)]
    big = np.random.default_rng(1).normal(0, 1, size=(5, len(many), 3))
    data = write_ieee_c3d(tmp_path / "big.c3d", big, many, declared_blocks=1)
    assert data[512 + 2] == 1 and (data[16] - 2) > 1  # the section really spans more blocks
    markers = read_c3d_bytes(data)
    theirs = ezc3d.c3d(str(tmp_path / "big.c3d"))
    assert markers.positions.shape == (5, len(many), 3)
    assert np.asarray(theirs["data"]["points"]).shape[1:] == (len(many), 5)
    assert markers.warnings == (
        "the C3D parameter section declares 1 block(s) but its parameters run over 2; all of "
        "them were read (as BTK does)",
    )


def test_a_parameter_section_after_a_gap_block_reads_like_the_original(tmp_path: Path) -> None:
    write_ezc3d(tmp_path / "good.c3d", frames=10, markers=3)
    good = bytearray((tmp_path / "good.c3d").read_bytes())
    moved = bytearray(good[:512]) + bytes(512) + good[512:]
    moved[0] = 3
    struct.pack_into("<H", moved, 16, struct.unpack_from("<H", good, 16)[0] + 1)
    (tmp_path / "moved.c3d").write_bytes(moved)
    shape = np.asarray(ezc3d.c3d(str(tmp_path / "moved.c3d"))["data"]["points"]).shape
    markers = read_c3d_bytes(bytes(moved))
    assert markers.positions.shape == (shape[2], shape[1], 3) == (10, 3, 3)
    assert_allclose(markers.positions, read_c3d(tmp_path / "good.c3d").positions)
    assert markers.warnings == ()


@pytest.mark.data
@pytest.mark.parametrize("path", C3D_FILES, ids=lambda p: p.name)
def test_the_projects_ieee_reader_agrees_with_ezc3d_on_every_real_c3d(path: Path) -> None:
    data = path.read_bytes()
    processor = data[(data[0] - 1) * 512 + 3]
    if processor != 84:
        pytest.skip(f"processor type {processor}: the project's reader reads IEEE files only")
    ours = read_ieee(data, read_header(data, "<", processor))
    theirs = read_c3d(path)
    assert ours["positions"].shape == theirs.positions.shape
    assert ours["raw_labels"] == theirs.raw_labels
    both = ~np.isnan(ours["positions"]) & ~np.isnan(theirs.positions)
    assert both.mean() > 0.5
    assert_allclose(ours["positions"][both], theirs.positions[both], atol=1e-4)
    assert ours["rate"] == pytest.approx(theirs.rate)


def test_a_take_longer_than_the_headers_16_bits_reads_every_frame(tmp_path: Path) -> None:
    """Over 65,535 frames the header says 65535 and POINT:FRAMES (16-bit signed) says -1: the
    data section holds the count. Read by the project's reader (MIPS) and through ezc3d
    (Intel), both give all 70,016 frames and no warning (a whole number of 512-byte blocks:
    without a count anywhere, the padding of the last block would read as frames too)."""
    frames = 70_016
    positions = np.zeros((frames, 1, 3))
    positions[:, 0, 0] = np.arange(frames)
    for endian in ("<", ">"):
        data = write_ieee_c3d(
            tmp_path / f"long{endian == '>'}.c3d", positions, ["A"], endian=endian, frames_param=-1
        )
        markers = read_c3d_bytes(data)
        assert markers.positions.shape == (frames, 1, 3), endian
        assert markers.positions[-1, 0, 0] == frames - 1 and markers.warnings == ()


def test_a_mips_file_keeps_the_warnings_its_header_check_found(tmp_path: Path) -> None:
    """The project's own reader serves MIPS files; the header's quirks are said as for Intel."""
    for endian in ("<", ">"):
        data = bytearray(
            write_ieee_c3d(tmp_path / "f.c3d", take(), ["A", "B", "C", "D"], endian=endian)
        )
        struct.pack_into(endian + "H", data, 6, 0)  # first frame 0
        markers = read_c3d_bytes(bytes(data))
        assert markers.positions.shape == (12, 4, 3)
        assert any("first frame as 0" in w for w in markers.warnings), endian
