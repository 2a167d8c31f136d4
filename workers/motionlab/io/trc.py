"""TRC reader: OpenSim's (and Motion Analysis') tab-separated marker trajectories.

The layout, as OpenSim's TRC reader takes it::

    PathFileType  4  (X/Y/Z)  walk.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  ...
    100       100         240        41          mm     100           ...
    Frame#  Time  LASI        RASI ...
                  X1  Y1  Z1  X2  Y2  Z2 ...
    1       0.00  ...

Line 3 holds the values of line 2's keys (matched by name, so their order does not matter).
Line 4 names the markers (each over three columns), line 5 labels the coordinates; a blank
line may follow. Each row is ``Frame#``, ``Time`` and three numbers per marker; an empty cell
or ``NaN`` is a gap (NaN in :class:`MarkerData`, as C3D gaps are). Tabs separate cells;
trailing empty cells are ignored.

Problems raise ``ValueError`` naming the line: a row with the wrong number of cells, a frame
number that does not follow the previous one, a cell that is not a number, fewer rows than
``NumFrames``. More rows than ``NumFrames`` read the declared count with a warning, as the BVH
reader does for its ``Frames:`` line.
"""

from __future__ import annotations

import math

import numpy as np

from motionlab.io._text import decode_text
from motionlab.io.c3d import MarkerData

__all__ = ["parse_trc_bytes"]

_REQUIRED = ("DataRate", "NumFrames", "NumMarkers", "Units")
#: Most coordinates one TRC take may hold (1 GiB of float64): about 2.5 hours of 100 markers
#: at 120 Hz.
MAX_VALUES = 2**27


def _cells(line: str) -> list[str]:
    cells = [c.strip() for c in line.rstrip("\r\n").split("\t")]
    while cells and not cells[-1]:
        cells.pop()
    return cells


def _number(text: str, what: str, line: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"line {line}: {what} is {text[:40]!r}, not a number") from None
    return value


def parse_trc_bytes(data: bytes, *, warnings: list[str] | None = None) -> MarkerData:
    """Read a TRC file's bytes (UTF-8 or Latin-1 text) as marker trajectories."""
    lines = decode_text(data).splitlines()
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise ValueError(
            "not a TRC file: the first line must start with PathFileType and the file needs "
            "its five header lines (see OpenSim's TRC format)"
        )
    keys, values = _cells(lines[1]), _cells(lines[2])
    if len(values) < len(keys):
        raise ValueError(
            f"line 3: {len(values)} header values for the {len(keys)} keys of line 2 "
            f"({', '.join(keys)})"
        )
    header = dict(zip(keys, values, strict=False))
    missing = [k for k in _REQUIRED if k not in header]
    if missing:
        raise ValueError(f"line 2: the TRC header lacks {', '.join(missing)}")
    rate = _number(header["DataRate"], "DataRate", 3)
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"line 3: DataRate is {header['DataRate']}; it must be positive")
    n_frames_f = _number(header["NumFrames"], "NumFrames", 3)
    n_markers_f = _number(header["NumMarkers"], "NumMarkers", 3)
    if n_frames_f != int(n_frames_f) or n_frames_f < 1 or n_frames_f > 10_000_000:
        raise ValueError(f"line 3: NumFrames is {header['NumFrames']}; it must be a count >= 1")
    if n_markers_f != int(n_markers_f) or n_markers_f < 1 or n_markers_f > 10_000:
        raise ValueError(f"line 3: NumMarkers is {header['NumMarkers']}; it must be a count >= 1")
    n_frames, n_markers = int(n_frames_f), int(n_markers_f)
    units = header["Units"] or "mm"
    names = _cells(lines[3])
    if len(names) < 2 or names[0] != "Frame#":
        raise ValueError("line 4: the marker-name line must start with Frame# and Time")
    labels = [n for n in names[2:] if n]
    if len(labels) != n_markers:
        raise ValueError(
            f"line 4: {len(labels)} marker names but NumMarkers is {n_markers} on line 3"
        )
    if len(set(labels)) != len(labels):
        dupes = sorted({n for n in labels if labels.count(n) > 1})
        raise ValueError(f"line 4: marker names repeat: {', '.join(dupes)}")
    width = 2 + 3 * n_markers
    # The header's counts size the array: a few bytes of header must not reserve gigabytes.
    # Every frame needs a line of its own, and one take holds at most MAX_VALUES coordinates.
    if n_frames > len(lines) - 5:
        raise ValueError(
            f"the TRC header declares NumFrames {n_frames} but the file has only "
            f"{max(len(lines) - 5, 0)} lines after its header"
        )
    if n_frames * n_markers * 3 > MAX_VALUES:
        raise ValueError(
            f"line 3: NumFrames {n_frames} x NumMarkers {n_markers} is more than one take holds "
            f"({MAX_VALUES // 3:,} marker positions)"
        )
    positions = np.full((n_frames, n_markers, 3), np.nan)
    rows = 0
    previous: int | None = None
    first_frame = 1
    for index in range(5, len(lines)):
        line_no = index + 1
        cells = [c.strip() for c in lines[index].rstrip("\r\n").split("\t")]
        if not any(cells):
            continue
        while len(cells) > width and not cells[-1]:
            cells.pop()
        if len(cells) > width or len(cells) < 2:
            raise ValueError(
                f"line {line_no}: {len(cells)} columns; a row of {n_markers} markers has "
                f"{width} (Frame#, Time and X, Y, Z per marker)"
            )
        frame_f = _number(cells[0], "the frame number", line_no)
        if frame_f != int(frame_f):
            raise ValueError(f"line {line_no}: frame number {cells[0]} is not a whole number")
        frame = int(frame_f)
        if len(cells) > 1 and cells[1]:
            _number(cells[1], "the time", line_no)
        if previous is not None and frame != previous + 1:
            raise ValueError(
                f"line {line_no}: frame {frame} follows frame {previous}; TRC frames are "
                "numbered one after another"
            )
        if rows >= n_frames:
            rows += 1
            previous = frame
            continue  # counted for the warning, and still checked for order above
        cells += [""] * (width - len(cells))  # a row may stop early when its last cells are gaps
        row = np.full(3 * n_markers, np.nan)
        for k, cell in enumerate(cells[2:]):
            if cell and cell.lower() != "nan":
                row[k] = _number(cell, f"column {k + 3}", line_no)
        if not np.isfinite(row[~np.isnan(row)]).all():
            raise ValueError(f"line {line_no}: a coordinate is infinite")
        positions[rows] = row.reshape(n_markers, 3)
        if previous is None:
            first_frame = frame
        previous = frame
        rows += 1
    if rows < n_frames:
        raise ValueError(
            f"the TRC header declares NumFrames {n_frames} but the file has {rows} frame rows"
        )
    found: list[str] = []
    if rows > n_frames:
        found.append(
            f"the TRC file holds {rows} frame rows but declares NumFrames {n_frames}; read the "
            f"declared {n_frames}"
        )
    if warnings is not None:
        warnings.extend(found)
    return MarkerData(
        labels=tuple(labels),
        rate=float(rate),
        units=units,
        positions=positions,
        first_frame=first_frame,
        raw_labels=tuple(labels),
        warnings=tuple(found),
    )
