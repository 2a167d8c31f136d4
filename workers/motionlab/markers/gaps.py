"""Where a marker capture has no data: the gaps per marker (5.1.2's first clean-up question).

A gap is a run of frames in which a marker is missing (``NaN`` in any coordinate; the C3D
reader turns invalid and ``(0, 0, 0)`` samples into ``NaN``). Gaps touching the first or last
frame are *edge* gaps: no fill can interpolate them, only extrapolate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Gap", "find_gaps", "gap_report", "missing_mask"]


@dataclass(frozen=True)
class Gap:
    """Frames ``[start, start + length)`` of one marker are missing."""

    marker: int
    start: int
    length: int
    edge: bool

    @property
    def stop(self) -> int:
        return self.start + self.length


def missing_mask(positions: ArrayLike) -> NDArray[np.bool_]:
    """``(T, M)``: True where marker ``m`` is missing at frame ``t`` (any coordinate NaN)."""
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"positions must have shape (T, M, 3); got {p.shape}")
    return np.asarray(np.isnan(p).any(axis=-1), dtype=bool)


def _runs(mask: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.diff(padded)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def find_gaps(positions: ArrayLike) -> list[Gap]:
    """Every gap of every marker, ordered by marker then start frame."""
    miss = missing_mask(positions)
    T = miss.shape[0]
    out: list[Gap] = []
    for m in range(miss.shape[1]):
        starts, stops = _runs(miss[:, m])
        for s, e in zip(starts, stops, strict=True):
            out.append(Gap(m, int(s), int(e - s), bool(s == 0 or e == T)))
    return out


def gap_report(
    positions: ArrayLike, labels: list[str] | tuple[str, ...], rate: float
) -> dict[str, Any]:
    """The gap report of a capture, as JSON: per marker its gaps and the fraction missing.

    ``{"frame_count", "rate", "fraction_missing", "markers": [{"label", "fraction_missing",
    "gap_count", "longest_s", "gaps": [{"start", "length", "start_s", "length_s", "edge"}]}]}``;
    seconds are frames divided by ``rate`` (``start_s`` is the time of the gap's first frame,
    frame 0 at 0 s).
    """
    miss = missing_mask(positions)
    if len(labels) != miss.shape[1]:
        raise ValueError(f"{len(labels)} labels for {miss.shape[1]} markers")
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a positive number; got {rate!r}")
    T = miss.shape[0]
    per: list[dict[str, Any]] = [
        {"label": str(lab), "fraction_missing": 0.0, "gap_count": 0, "longest_s": 0.0, "gaps": []}
        for lab in labels
    ]
    for g in find_gaps(positions):
        per[g.marker]["gaps"].append(
            {
                "start": g.start,
                "length": g.length,
                "start_s": g.start / rate,
                "length_s": g.length / rate,
                "edge": g.edge,
            }
        )
    for m, entry in enumerate(per):
        entry["fraction_missing"] = float(miss[:, m].mean()) if T else 0.0
        entry["gap_count"] = len(entry["gaps"])
        entry["longest_s"] = max((g["length_s"] for g in entry["gaps"]), default=0.0)
    return {
        "frame_count": int(T),
        "rate": float(rate),
        "fraction_missing": float(miss.mean()) if miss.size else 0.0,
        "markers": per,
    }
