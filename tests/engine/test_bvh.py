"""Specification of the BVH reader and writer (motionlab.io.bvh)."""

from __future__ import annotations

import csv
import io
import itertools
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab.io import bvh as bvh_module
from motionlab.io import parse_bvh_bytes, read_bvh, write_bvh
from motionlab.kinematics import Motion
from tests.conftest import data_files, skip_or_fail

TWO_JOINTS = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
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


def bvh_text(
    hierarchy: str,
    rows: np.ndarray | list[list[float]],
    frames: int | None = None,
    frame_time: str = "0.0333333",
    newline: str = "\n",
) -> str:
    """A BVH file from a HIERARCHY section and frame rows, the way exporters lay it out."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n = rows.shape[0] if frames is None else frames
    body = "\n".join(" ".join(f"{v:.9g}" for v in row) for row in rows)
    text = f"{hierarchy}MOTION\nFrames: {n}\nFrame Time: {frame_time}\n{body}\n"
    return text.replace("\n", newline)


def two_joint_rows(n: int = 4, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rows = rng.uniform(-170, 170, (n, 9))
    rows[:, :3] = rng.normal(0, 50, (n, 3))
    return np.round(rows, 4)  # exactly representable in the text, so tests compare exactly


def assert_same_motion(a: Motion, b: Motion, tol: float = 1e-6) -> None:
    assert a.skeleton.names == b.skeleton.names
    assert a.skeleton.channels == b.skeleton.channels
    assert_allclose(a.skeleton.parents, b.skeleton.parents)
    assert_allclose(a.skeleton.offsets, b.skeleton.offsets, atol=1e-9)
    assert_allclose(a.skeleton.end_sites, b.skeleton.end_sites, atol=1e-9)
    assert_allclose(a.skeleton.end_site_parents, b.skeleton.end_site_parents)
    assert a.frame_time == pytest.approx(b.frame_time, rel=1e-9)
    assert a.n_frames == b.n_frames
    assert rot.distance(a.rotations, b.rotations).max(initial=0.0) < tol
    assert_allclose(a.translations, b.translations, atol=tol)


# ------------------------------------------------------------------------------ reading


def test_it_reads_joints_channels_offsets_end_sites_and_frame_time() -> None:
    m = read_bvh(bvh_text(TWO_JOINTS, two_joint_rows()))
    s = m.skeleton
    assert s.names == ("Hips", "Spine")
    assert s.parents.tolist() == [-1, 0]
    assert_allclose(s.offsets, [[0, 0, 0], [0, 10, 0]])
    assert s.channels[1] == ("Zrotation", "Xrotation", "Yrotation")
    assert_allclose(s.end_sites, [[0, 5, 0]])
    assert s.end_site_parents.tolist() == [1]
    assert m.frame_time == pytest.approx(0.0333333)
    assert m.rotations.shape == (4, 2, 4)
    assert m.translations.shape == (4, 2, 3)


def test_it_reads_rotation_channels_as_intrinsic_rotations_in_file_order() -> None:
    rows = two_joint_rows(3)
    m = read_bvh(bvh_text(TWO_JOINTS, rows))
    expected = rot.from_euler(rows[:, 6:9], "ZXY", degrees=True)
    assert rot.distance(m.rotations[:, 1], expected).max() < 1e-12
    quarter_turn_z = read_bvh(bvh_text(TWO_JOINTS, [[0, 0, 0, 90, 0, 0, 0, 0, 0]]))
    assert_allclose(quarter_turn_z.rotations[0, 0], [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-12)


def test_position_channels_replace_the_offset_and_other_joints_keep_it() -> None:
    rows = two_joint_rows(5)
    m = read_bvh(bvh_text(TWO_JOINTS, rows))
    assert_allclose(m.translations[:, 0], rows[:, :3])
    assert_allclose(m.translations[:, 1], np.tile([0, 10, 0], (5, 1)))


AXIS_ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]


@pytest.mark.parametrize("n_rot", [3, 2, 1])
@pytest.mark.parametrize("order", AXIS_ORDERS)
@pytest.mark.parametrize("positions_first", [True, False])
def test_every_axis_order_reads_and_round_trips(
    order: str, n_rot: int, positions_first: bool
) -> None:
    axes = order[:n_rot]
    rot_ch = [f"{a}rotation" for a in axes]
    pos_ch = ["Xposition", "Yposition", "Zposition"]
    chans = pos_ch + rot_ch if positions_first else rot_ch + pos_ch
    hierarchy = (
        "HIERARCHY\nROOT A\n{\n OFFSET 1 2 3\n"
        f" CHANNELS {len(chans)} {' '.join(chans)}\n"
        f" JOINT B\n {{\n  OFFSET 0 1 0\n  CHANNELS {n_rot} {' '.join(rot_ch)}\n"
        "  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
    )
    rng = np.random.default_rng(len(order) * 7 + n_rot)
    rows = np.round(rng.uniform(-89, 89, (6, len(chans) + n_rot)), 4)
    m = read_bvh(bvh_text(hierarchy, rows))
    rot_cols = [chans.index(c) for c in rot_ch]
    angles = np.zeros((6, 3))
    angles[:, :n_rot] = rows[:, rot_cols]
    padded = axes + "".join(a for a in "XYZ" if a not in axes)
    expected = rot.from_euler(angles, padded, degrees=True)
    assert rot.distance(m.rotations[:, 0], expected).max() < 1e-12
    pos_cols = [chans.index(c) for c in pos_ch]
    assert_allclose(m.translations[:, 0], rows[:, pos_cols])
    again = read_bvh(write_bvh(m))
    assert_same_motion(m, again)
    assert write_bvh(again) == write_bvh(m)


def test_non_root_joints_may_have_six_channels_as_in_bandai_namco_files() -> None:
    hierarchy = TWO_JOINTS.replace(
        "CHANNELS 3 Zrotation Xrotation Yrotation",
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
    )
    rows = np.random.default_rng(1).uniform(-90, 90, (4, 12))
    m = read_bvh(bvh_text(hierarchy, rows))
    assert_allclose(m.translations[:, 1], rows[:, 6:9])
    assert_same_motion(m, read_bvh(write_bvh(m)))


def test_joints_may_have_position_only_or_partial_channels() -> None:
    hierarchy = (
        "HIERARCHY\nROOT A\n{\n OFFSET 1 2 3\n CHANNELS 3 Xposition Yposition Zposition\n"
        " JOINT B\n {\n  OFFSET 4 5 6\n  CHANNELS 2 Yposition Xrotation\n"
        "  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
    )
    m = read_bvh(bvh_text(hierarchy, [[7, 8, 9, 50, 30]]))
    assert_allclose(m.rotations[0, 0], [1, 0, 0, 0])
    assert_allclose(m.translations[0], [[7, 8, 9], [4, 50, 6]])
    assert_allclose(m.rotations[0, 1], rot.from_euler([30, 0, 0], "XYZ", degrees=True))
    assert_same_motion(m, read_bvh(write_bvh(m)))


def test_it_reads_several_root_hierarchies() -> None:
    second = TWO_JOINTS.replace("HIERARCHY\n", "").replace("Hips", "Prop").replace("Spine", "Lid")
    rows = np.random.default_rng(2).uniform(-90, 90, (3, 18))
    m = read_bvh(bvh_text(TWO_JOINTS + second, rows))
    assert m.skeleton.names == ("Hips", "Spine", "Prop", "Lid")
    assert m.skeleton.parents.tolist() == [-1, 0, -1, 2]
    assert m.skeleton.end_site_parents.tolist() == [1, 3]
    assert_allclose(m.translations[:, 2], rows[:, 9:12])
    text = write_bvh(m)
    assert text.count("ROOT") == 2
    assert_same_motion(m, read_bvh(text))


def test_it_accepts_crlf_tabs_blank_lines_a_bom_and_odd_spacing() -> None:
    rows = two_joint_rows(3)
    plain = read_bvh(bvh_text(TWO_JOINTS, rows))
    messy = bvh_text(TWO_JOINTS.replace("  ", "\t \t"), rows, newline="\r\n")
    messy = messy.replace("Frames: 3", "Frames:\t3").replace(" -", "   -")
    messy = "\ufeff" + messy + "\r\n\r\n  \r\n"
    assert_same_motion(plain, read_bvh(messy.encode()), tol=1e-12)


def test_it_accepts_end_site_in_lower_case_as_other_tools_do() -> None:
    rows = two_joint_rows(3)
    plain = read_bvh(bvh_text(TWO_JOINTS, rows))
    lower = read_bvh(bvh_text(TWO_JOINTS.replace("End Site", "End site"), rows))
    assert_same_motion(plain, lower, tol=1e-12)
    assert "End Site" in write_bvh(lower)


def test_it_accepts_any_frame_time() -> None:
    for ft in ["0.008333", "1", "2.5e-3", "0.041667"]:
        m = read_bvh(bvh_text(TWO_JOINTS, two_joint_rows(2), frame_time=ft))
        assert m.frame_time == pytest.approx(float(ft))


def test_it_reads_paths_strings_text_and_bytes_alike(tmp_path: Path) -> None:
    text = bvh_text(TWO_JOINTS, two_joint_rows())
    path = tmp_path / "take.bvh"
    path.write_text(text)
    reference = read_bvh(text)
    for source in (path, str(path), text, text.encode(), bytearray(text.encode())):
        assert_same_motion(reference, read_bvh(source), tol=1e-12)


def test_a_missing_path_raises_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_bvh(tmp_path / "nope.bvh")


def test_the_numpy_fallback_and_the_parallel_path_give_the_same_values(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Big enough (> 2 MB of rows) to be split across threads.
    rows = np.random.default_rng(3).uniform(-180, 180, (30_000, 9))
    data = bvh_text(TWO_JOINTS, rows).encode()
    fast = parse_bvh_bytes(data)  # the compiled tokenizer where it is built
    monkeypatch.setattr(bvh_module, "_compiled_reader", lambda: None)
    pandas = parse_bvh_bytes(data)
    monkeypatch.setattr(bvh_module, "_pandas_reader", lambda: None)
    fallback = parse_bvh_bytes(data)
    monkeypatch.setattr(bvh_module, "_fast_chunks", lambda data, start, n: None)
    slow = parse_bvh_bytes(data)
    for other in (pandas, fallback, slow):
        assert_same_motion(fast, other, tol=1e-12)
        assert np.array_equal(fast.rotations, other.rotations)  # the same floats, bit for bit
        assert np.array_equal(fast.translations, other.translations)


def compiled_reader():
    reader = bvh_module._compiled_reader()
    if reader is None:
        skip_or_fail("the optional BVH tokenizer is not built (make setup builds it with cc)")
    return reader


def test_the_compiled_tokenizer_rounds_every_number_as_python_float_does() -> None:
    reader = compiled_reader()
    rng = np.random.default_rng(11)
    bits = rng.integers(0, 2**63, 20_000, dtype=np.uint64).view(np.float64)
    tokens = [repr(float(x)) for x in bits if np.isfinite(x)][:20_000]
    tokens += [
        f"{x:.{d}f}" for x, d in zip(rng.uniform(-360, 360, 20_000), itertools.cycle(range(10)))
    ]
    tokens += [f"{x:.{d}e}" for x, d in zip(rng.uniform(-1, 1, 10_000), itertools.cycle(range(17)))]
    tokens += ["0", "-0", "+1", ".5", "5.", "-.5e-3", "1e22", "1e23", "9007199254740993",
               "123456789012345678901234567890", "0.1", "1e-22", "1e-23", "4.9e-324",
               "2.2250738585072014e-308", "1.7976931348623157e308", "00012.50"]  # fmt: skip
    tokens = tokens[: len(tokens) // 10 * 10]
    text = "\n".join(" ".join(tokens[i : i + 10]) for i in range(0, len(tokens), 10)).encode()
    values = reader(text, 0, len(text), 10)
    expected = np.array([float(t) for t in tokens])
    assert values is not None
    assert np.array_equal(values.ravel().view(np.uint64), expected.view(np.uint64))


@pytest.mark.parametrize(
    "row",
    [b"1 2 x", b"1 2", b"1 2 3 4", b"0x10 1 1", b"1e 1 1", b"1 2 inf", b"1 2 nan", b"1 2 1e999",
     b"1_0 1 1", b"- 1 1", b"1,0 1 1", b"1 2 3-"],
)  # fmt: skip
def test_the_compiled_tokenizer_refuses_what_the_grammar_refuses(row: bytes) -> None:
    reader = compiled_reader()
    assert reader(row, 0, len(row), 3) is None
    assert reader(b"\n\n1 2 3\r\n \t\n4 5 6", 0, 17, 3).tolist() == [[1, 2, 3], [4, 5, 6]]


# ------------------------------------------------------------------------------ writing


def test_write_then_read_reproduces_rotations_and_translations(tmp_path: Path) -> None:
    rows = two_joint_rows(50, seed=4)
    m = read_bvh(bvh_text(TWO_JOINTS, rows))
    text = write_bvh(m)
    assert_same_motion(m, read_bvh(text))
    path = tmp_path / "out.bvh"
    assert write_bvh(m, path) == text
    assert path.read_text() == text
    buf = io.StringIO()
    write_bvh(m, buf)
    assert buf.getvalue() == text


def test_written_text_keeps_the_skeleton_channel_order_and_end_sites() -> None:
    text = write_bvh(read_bvh(bvh_text(TWO_JOINTS, two_joint_rows())))
    assert "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" in text
    assert "CHANNELS 3 Zrotation Xrotation Yrotation" in text
    assert "End Site" in text
    assert "Frames: 4" in text


def test_write_round_trips_rotations_near_gimbal_lock() -> None:
    rows = two_joint_rows(4)
    rows[:, 7] = [90, -90, 89.9999999, -90]  # middle (X) angle of the ZXY joint
    m = read_bvh(bvh_text(TWO_JOINTS, rows))
    assert_same_motion(m, read_bvh(write_bvh(m)))


def motion_rows(text: str) -> np.ndarray:
    """The MOTION section's frame rows of a BVH text as a (T, C) array."""
    body = text.split("Frame Time:", 1)[1].split("\n", 1)[1]
    return np.loadtxt(io.StringIO(body), ndmin=2)


def rotation_columns(motion: Motion) -> list[int]:
    cols = [
        c
        for chans in (motion.skeleton.channels[j] for j in bvh_module._depth_first(motion.skeleton))
        for c in chans
    ]
    return [i for i, c in enumerate(cols) if c.endswith("rotation")]


def test_written_euler_curves_neither_wrap_nor_flip_branch() -> None:
    """A root spinning past 180 degrees and a middle angle swinging past 90: the text keeps
    continuous curves (an "Euler filter"), and reading it back gives the same rotations."""
    t = np.linspace(0.0, 4.0, 241)
    rows = np.zeros((t.size, 9))
    rows[:, 3] = 200.0 * t  # Z: two turns over the take
    rows[:, 4] = 100.0 * np.sin(1.3 * t)  # X (the middle of ZXY): past +-90
    rows[:, 5] = 60.0 * np.cos(0.8 * t)
    rows[:, 6:] = np.column_stack([150 * np.sin(2 * t), 40 * np.sin(t), 170 + 30 * t])
    m = read_bvh(bvh_text(TWO_JOINTS, rows))
    text = write_bvh(m)
    out = motion_rows(text)[:, rotation_columns(m)]
    source_step = np.abs(np.diff(rows[:, 3:], axis=0)).max()
    assert np.abs(np.diff(out, axis=0)).max() <= source_step + 1e-6
    assert np.abs(np.diff(out, axis=0)).max() < 20.0
    assert_same_motion(m, read_bvh(text))


@pytest.mark.parametrize("order", ["ZXY", "XYZ", "YZX", "ZYX", "XZY", "YXZ"])
def test_continuous_euler_keeps_each_rotation_and_the_smooth_curve(order: str) -> None:
    t = np.linspace(0.0, 20.0, 2000)
    smooth = np.stack([3 * np.sin(0.7 * t) + t, 2.0 * np.sin(0.3 * t), 4 * np.cos(0.5 * t)], -1)
    q = rot.from_euler(smooth, order)
    principal = rot.to_euler(q, order)
    assert np.abs(np.diff(principal, axis=0)).max() > 6.0  # wraps and flips to undo
    cont = rot.continuous_euler(principal, order)
    assert rot.distance(rot.from_euler(cont, order), q).max() < 1e-9
    # The smooth curve itself, up to whole turns fixed by the first frame.
    assert_allclose(cont - cont[0] + principal[0], smooth - smooth[0] + principal[0], atol=1e-9)
    assert_allclose(
        rot.continuous_euler(np.degrees(principal), order, degrees=True),
        np.degrees(cont),
        atol=1e-7,
    )


def test_write_bvh_rejects_something_that_is_not_a_motion() -> None:
    with pytest.raises(ValueError, match="needs a Motion"):
        write_bvh("HIERARCHY")  # type: ignore[arg-type]


# ------------------------------------------------------------------------------ bad input

GOOD = bvh_text(TWO_JOINTS, two_joint_rows(3))


def rejects(text: str | bytes, *patterns: str) -> str:
    with pytest.raises(ValueError) as info:
        read_bvh(text.encode() if isinstance(text, str) else text)
    message = str(info.value)
    for p in patterns:
        assert p in message, message
    return message


def test_it_rejects_empty_input() -> None:
    rejects(b"", "empty")
    rejects(b"  \n\t\r\n", "empty")
    rejects("", "empty")


def test_it_rejects_binary_garbage_and_non_utf8_text() -> None:
    rejects(bytes(range(256)) * 4, "binary")
    rejects("HIERARCHY\nROOT H\xe9".encode("latin-1") + GOOD.encode()[18:], "line 2", "UTF-8")


def test_it_rejects_a_bvh_without_hierarchy() -> None:
    rejects(GOOD.replace("HIERARCHY", "HIERARCH"), "line 1", "HIERARCHY")
    rejects("hello world\n", "HIERARCHY")


def test_it_rejects_a_bvh_with_missing_motion_section() -> None:
    rejects(GOOD.split("MOTION")[0], "no MOTION section")


def test_it_rejects_a_bvh_with_missing_frames_or_frame_time() -> None:
    rejects(GOOD.replace("Frames: 3\n", ""), "line 16", "Frames:")
    rejects(GOOD.replace("Frame Time: 0.0333333\n", ""), "line 18", "Frame Time")
    rejects(GOOD.replace("Frames: 3", "Frames: three"), "line 17", "whole number")
    rejects(GOOD.replace("Frames: 3", "Frames: 0"), "at least one frame")


@pytest.mark.parametrize("ft", ["0", "-0.01", "nan", "inf", "fast"])
def test_it_rejects_a_non_positive_or_non_numeric_frame_time(ft: str) -> None:
    rejects(GOOD.replace("0.0333333", ft), "line 18", "Frame Time")


def test_it_rejects_rows_shorter_or_longer_than_the_channel_count() -> None:
    lines = GOOD.split("\n")
    short = lines.copy()
    short[19] = " ".join(short[19].split()[:-1])
    rejects("\n".join(short), "line 20", "frame row 2", "8 values", "expected 9")
    long = lines.copy()
    long[20] += " 1.5"
    rejects("\n".join(long), "line 21", "frame row 3", "10 values", "expected 9")


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "1e999", "abc", "1,5", "0x10", "1_0"])
def test_it_rejects_non_finite_or_non_numeric_values(bad: str) -> None:
    lines = GOOD.split("\n")
    vals = lines[19].split()
    vals[4] = bad
    lines[19] = " ".join(vals)
    rejects("\n".join(lines), "line 20", "frame row 2", "value 5", "Hips Xrotation")


def test_it_rejects_an_unknown_channel_name() -> None:
    rejects(
        GOOD.replace("Zrotation Xrotation Yrotation\n  JOINT", "Zrotation Xrot Yrotation\n  JOINT"),
        "line 5",
        "unknown channel 'Xrot'",
    )


def test_it_rejects_a_channel_listed_twice() -> None:
    rejects(
        GOOD.replace("3 Zrotation Xrotation Yrotation", "3 Zrotation Xrotation Zrotation"),
        "line 9",
        "appears twice",
    )


def test_it_rejects_a_frames_count_larger_than_the_rows_present() -> None:
    rejects(GOOD.replace("Frames: 3", "Frames: 5"), "'Frames: 5' but only 3", "truncated")
    rejects(GOOD.replace("Frames: 3", "Frames: 999999999999"), "only 3")


ROW_READERS = ["compiled", "pandas", "loadtxt", "numpy", "slow"]


def use_row_reader(monkeypatch: pytest.MonkeyPatch, reader: str) -> None:
    """Send parse_bvh_bytes through one of its row readers (a small chunk size makes the
    pandas and numpy readers, which only serve multi-chunk files, take part)."""
    if reader == "compiled":
        compiled_reader()
        return
    monkeypatch.setattr(bvh_module, "_compiled_reader", lambda: None)
    if reader in ("pandas", "numpy"):
        monkeypatch.setattr(bvh_module, "_CHUNK_BYTES", 150)
    if reader == "numpy":
        monkeypatch.setattr(bvh_module, "_pandas_reader", lambda: None)
    if reader == "slow":
        monkeypatch.setattr(bvh_module, "_fast_chunks", lambda data, start, n: None)


def with_extra_rows(text: str, extra: int) -> str:
    """``text`` (ending in a row and a newline) with its last ``extra`` rows repeated,
    ``Frames:`` left as it was, and trailing whitespace-only lines."""
    rows = text.rstrip("\n").split("\n")
    return text + "\n".join(rows[-extra:]) + "\n  \n\t\n\n"


@pytest.mark.parametrize("reader", ROW_READERS)
def test_more_rows_than_declared_reads_the_declared_count_with_a_warning(
    monkeypatch: pytest.MonkeyPatch, reader: str
) -> None:
    original = write_bvh(read_bvh(bvh_text(TWO_JOINTS, two_joint_rows(12, seed=4))))
    reference = read_bvh(original)  # read before the reader is switched
    use_row_reader(monkeypatch, reader)
    for extra, expected in [
        (1, "the file holds 13 frame rows but declares Frames: 12; read the declared 12 "
            "(a known exporter off-by-one)"),
        (5, "the file holds 17 frame rows but declares Frames: 12; read the declared 12; "
            "the 5 rows after them were not read"),
    ]:  # fmt: skip
        found: list[str] = []
        motion = parse_bvh_bytes(with_extra_rows(original, extra).encode(), warnings=found)
        assert found == [expected]
        assert motion.n_frames == 12
        assert np.array_equal(motion.rotations, reference.rotations)  # bit for bit
        assert np.array_equal(motion.translations, reference.translations)
        again: list[str] = []
        read_bvh(with_extra_rows(original, extra), warnings=again)  # text, as an upload
        assert again == [expected]
    # Whitespace-only lines after the declared rows are not rows: no warning.
    quiet: list[str] = []
    motion = parse_bvh_bytes((original + "   \n\t\n\r\n\n").encode(), warnings=quiet)
    assert quiet == []
    assert np.array_equal(motion.rotations, reference.rotations)
    # Fewer rows than declared stays an error, and so does a broken extra row.
    rejects(original.replace("Frames: 12", "Frames: 13"), "'Frames: 13' but only 12")
    rejects(original + "1 2 3\n", "line", "frame row 13", "3 values", "expected 9")


def test_a_caller_that_passes_no_list_still_reads_extra_rows() -> None:
    text = with_extra_rows(GOOD, 1)
    assert read_bvh(text).n_frames == 3


def test_it_rejects_an_empty_hierarchy() -> None:
    rejects("HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3\n", "empty", "no ROOT")


def test_it_rejects_unbalanced_braces() -> None:
    rejects(GOOD.replace("    }\n  }\n}\n", "    }\n  }\n"), "line 2", "unbalanced", "'Hips'")
    rejects(GOOD.replace("}\nMOTION", "}\n}\nMOTION"), "line 16", "unbalanced")
    rejects(GOOD.replace("JOINT Spine\n  {", "JOINT Spine\n"), "line 6", "expected '{'")


def test_it_rejects_duplicate_joint_names() -> None:
    rejects(GOOD.replace("JOINT Spine", "JOINT Hips"), "line 6", "'Hips' is used twice")


def test_it_rejects_a_joint_or_end_site_without_offset() -> None:
    rejects(GOOD.replace("    OFFSET 0 10 0\n", ""), "line 6", "'Spine' has no OFFSET")
    rejects(GOOD.replace("      OFFSET 0 5 0\n", ""), "line 10", "End Site has no OFFSET")
    rejects(GOOD.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), "line 8", "not a number")


def test_it_rejects_a_hierarchy_with_no_channels_at_all() -> None:
    text = "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n"
    rejects(text, "no CHANNELS")


def test_it_rejects_misplaced_keywords_with_their_line() -> None:
    rejects(GOOD.replace("JOINT Spine", "ROOT Spine"), "line 6", "ROOT inside")
    rejects(GOOD.replace("CHANNELS 3", "CHANNELS x"), "line 9", "count")
    rejects(GOOD.replace("CHANNELS 3 Z", "CHANNELS 7 Z"), "at most 6")
    rejects(
        GOOD.replace("      OFFSET 0 5 0", "      OFFSET 0 5 0\n CHANNELS 1 Xrotation"),
        "line 13",
        "End Site cannot have CHANNELS",
    )


# ------------------------------------------------------------------------------ fuzzing

_FUZZ_BASE = bvh_text(TWO_JOINTS, two_joint_rows(3))
_GARBAGE = st.sampled_from(
    [
        "{",
        "}",
        "nan",
        "-",
        "1e",
        "\x00",
        "\xff",
        "JOINT",
        "End Site",
        "\n",
        "OFFSET",
        "CHANNELS 2",
        "ROOT X",
        "MOTION",
        "Frames: 2",
        "\t",
        "9" * 400,
        "é",
        "\r",
    ]
)


@st.composite
def mutated_bvh(draw: st.DrawFn) -> bytes:
    text = _FUZZ_BASE
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["truncate", "delete", "insert", "swap"]))
        toks = text.split(" ")
        if kind == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        elif kind == "delete" and len(toks) > 1:
            i = draw(st.integers(0, len(toks) - 1))
            text = " ".join(toks[:i] + toks[i + 1 :])
        elif kind == "insert":
            pos = draw(st.integers(0, len(text)))
            text = text[:pos] + draw(_GARBAGE | st.text(max_size=5)) + text[pos:]
        elif len(toks) > 1:
            i = draw(st.integers(0, len(toks) - 2))
            toks[i], toks[i + 1] = toks[i + 1], toks[i]
            text = " ".join(toks)
    return text.encode("utf-8", errors="surrogatepass")


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_bvh())
def test_mutated_bvh_text_is_either_a_valid_motion_or_a_value_error(data: bytes) -> None:
    try:
        m = parse_bvh_bytes(data)
    except ValueError as exc:
        assert str(exc)
        return
    assert isinstance(m, Motion)
    assert m.n_frames >= 1
    assert np.isfinite(m.rotations).all() and np.isfinite(m.translations).all()
    assert m.rotations.shape == (m.n_frames, m.n_joints, 4)


# ------------------------------------------------------------------------------ real data


@cache
def _manifest_rows() -> dict[Path, dict[str, str]]:
    rows: dict[Path, dict[str, str]] = {}
    for manifest in data_files("**/MANIFEST.tsv"):
        with manifest.open(newline="") as fh:
            for row in csv.DictReader(fh, delimiter="\t"):
                name = row.get("local_path") or row.get("file")
                if name:
                    rows[(manifest.parent / name).resolve()] = row
    return rows


BVH_FILES = data_files("**/*.bvh")


def test_the_data_folder_has_bvh_takes(motion_data_dir: Path) -> None:
    assert BVH_FILES, f"no .bvh files under {motion_data_dir}"


@pytest.mark.data
@pytest.mark.parametrize("path", BVH_FILES, ids=lambda p: p.name)
def test_every_real_bvh_reads_with_manifest_counts_and_round_trips(
    path: Path, motion_data_dir: Path
) -> None:
    m = read_bvh(path)
    row = _manifest_rows().get(path.resolve(), {})
    if row.get("bvh_joints"):
        assert m.n_joints == int(row["bvh_joints"])
    if row.get("bvh_frames"):
        assert m.n_frames == int(row["bvh_frames"])
    if row.get("bvh_frame_time_s"):
        assert m.frame_time == pytest.approx(float(row["bvh_frame_time_s"]), rel=1e-4)
    text = write_bvh(m)
    assert_same_motion(m, read_bvh(text))
    # The exported curves do not jump by half a turn or more between frames (no wraps, no
    # branch flips), as no real capture's own curves do.
    written = motion_rows(text)[:, rotation_columns(m)]
    assert (np.abs(np.diff(written, axis=0)) < 180.0).all()
