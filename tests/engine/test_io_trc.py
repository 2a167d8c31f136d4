"""TRC (OpenSim marker trajectories) reader: header, units, rate, names, NaN gaps, and the
malformed files it refuses naming the line (issue 23). Every file is written here."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab.io.trc import parse_trc_bytes


def trc_text(
    positions: np.ndarray,
    labels: list[str],
    *,
    rate: float = 60.0,
    units: str = "mm",
    first_frame: int = 1,
    declared: int | None = None,
) -> str:
    """SYNTHETIC: a TRC file as OpenSim writes one; NaN positions are written as empty cells."""
    frames, markers, _ = positions.shape
    n = frames if declared is None else declared
    lines = [
        "PathFileType\t4\t(X/Y/Z)\tsynthetic.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
        "\tOrigNumFrames",
        f"{rate:g}\t{rate:g}\t{n}\t{markers}\t{units}\t{rate:g}\t{first_frame}\t{n}",
        "Frame#\tTime\t" + "\t\t\t".join(labels) + "\t\t",
        "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(markers) for a in "XYZ"),
        "",
    ]
    for t in range(frames):
        cells = ["" if np.isnan(v) else f"{v:.6f}" for v in positions[t].ravel()]
        lines.append(f"{first_frame + t}\t{t / rate:.6f}\t" + "\t".join(cells))
    return "\n".join(lines) + "\n"


def marker_take(frames: int = 20, markers: int = 3, seed: int = 4) -> np.ndarray:
    positions = np.random.default_rng(seed).normal(800.0, 200.0, size=(frames, markers, 3))
    positions[5, 1] = np.nan
    return np.round(positions, 6)


LABELS = ["LASI", "RASI", "SACR"]


def test_it_reads_rate_units_names_positions_and_gaps() -> None:
    positions = marker_take()
    m = parse_trc_bytes(trc_text(positions, LABELS, rate=60, units="m", first_frame=7).encode())
    assert m.labels == tuple(LABELS)
    assert (m.rate, m.units, m.first_frame) == (60.0, "m", 7)
    assert m.positions.shape == (20, 3, 3)
    assert np.isnan(m.positions[5, 1]).all() and not np.isnan(m.positions[5, 0]).any()
    assert_allclose(m.positions, positions, equal_nan=True)
    assert m.warnings == ()


def test_crlf_line_ends_and_nan_cells_read_the_same() -> None:
    positions = marker_take()
    text = trc_text(positions, LABELS).replace("\t\t\t\n", "\tNaN\tNaN\tNaN\n")
    m = parse_trc_bytes(text.replace("\n", "\r\n").encode())
    assert_allclose(m.positions, positions, equal_nan=True)


def test_more_rows_than_declared_read_the_declared_count_with_a_warning() -> None:
    positions = marker_take()
    found: list[str] = []
    m = parse_trc_bytes(trc_text(positions, LABELS, declared=18).encode(), warnings=found)
    assert m.n_frames == 18
    assert (
        found
        == list(m.warnings)
        == ["the TRC file holds 20 frame rows but declares NumFrames 18; read the declared 18"]
    )


def _lines(text: str) -> list[str]:
    return text.split("\n")


@pytest.mark.parametrize(
    ("break_it", "message"),
    [
        (lambda ls: ls.__setitem__(8, ls[8] + "\t1.0\t2.0"), "line 9: 13 columns; a row of 3"),
        (lambda ls: ls.__setitem__(9, "99" + ls[9][1:]), "line 10: frame 99 follows frame 3"),
        (lambda ls: ls.__setitem__(7, "x" + ls[7]), "line 8: the frame number is"),
        (lambda ls: ls.__setitem__(7, ls[7].replace("\t", "\tabc", 1)), "line 8: the time is"),
        (lambda ls: ls.__setitem__(8, ls[8][:-4] + "x1.5"), "line 9: column 11 is"),
        (lambda ls: ls.__setitem__(2, ls[2].replace("\t3\t", "\t4\t")), "line 4: 3 marker"),
        (lambda ls: ls.__setitem__(2, ls[2].replace("\t20\t", "\t30\t")), "NumFrames 30"),
        (lambda ls: ls.__setitem__(0, "hello"), "not a TRC file"),
    ],
    ids=[
        "column count",
        "frame order",
        "frame number",
        "time",
        "value",
        "markers",
        "short",
        "magic",
    ],
)
def test_a_malformed_trc_is_refused_naming_the_line(break_it, message) -> None:
    lines = _lines(trc_text(marker_take(), LABELS))
    break_it(lines)
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        parse_trc_bytes("\n".join(lines).encode())


def test_header_counts_cannot_reserve_more_memory_than_the_file_can_fill() -> None:
    """A few hundred bytes that declare ten million frames (or frames x markers beyond one
    take) are refused in words before any array is made (it was a MemoryError, a 500)."""
    lines = _lines(trc_text(marker_take(), LABELS))
    lines[2] = lines[2].replace("\t20\t3\t", "\t10000000\t3\t", 1)
    with pytest.raises(ValueError, match="declares NumFrames 10000000 but the file has only"):
        parse_trc_bytes("\n".join(lines).encode())
    names = [f"M{k}" for k in range(10_000)]
    wide = _lines(trc_text(np.zeros((1, 10_000, 3)), names))
    wide[2] = wide[2].replace("\t1\t10000\t", "\t5000\t10000\t", 1)
    wide += ["1"] * 5000  # a line per declared frame, each a frame number alone
    with pytest.raises(ValueError, match="more than one take holds"):
        parse_trc_bytes("\n".join(wide).encode())
