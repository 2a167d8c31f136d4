"""Plot data for job result pages, in the shape ``GET /api/jobs/{id}/plots/`` serves.

A plot is ``{"id", "title", "kind": line|scatter|bar|heatmap, "x_label", "y_label", "series":
[{"name", "x", "y", "band"?}], "z"?, "x_ticks"?, "y_ticks"?, "note"?}``. Long series are thinned
to at most ``MAX_POINTS`` samples so a page stays light; NaN becomes null.
"""

from __future__ import annotations

from typing import Any

import numpy as np

MAX_POINTS = 2000


def _clean(values: Any) -> list[float | None]:
    arr = np.asarray(values, dtype=np.float64).ravel()
    return [None if not np.isfinite(v) else round(float(v), 6) for v in arr]


def series(
    name: str,
    x: Any,
    y: Any,
    *,
    band: tuple[Any, Any] | None = None,
    color: str | None = None,
    dash: str | None = None,
) -> dict[str, Any]:
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    step = max(1, int(np.ceil(x.size / MAX_POINTS)))
    out: dict[str, Any] = {"name": name, "x": _clean(x[::step]), "y": _clean(y[::step])}
    if band is not None:
        lo, hi = (np.asarray(b, dtype=np.float64).ravel()[::step] for b in band)
        out["band"] = {"lower": _clean(lo), "upper": _clean(hi)}
    if color:
        out["color"] = color
    if dash:  # an SVG dash pattern, e.g. "5 4"
        out["dash"] = dash
    return out


def plot(
    plot_id: str,
    title: str,
    kind: str,
    x_label: str,
    y_label: str,
    series_list: list[dict[str, Any]],
    **extra: Any,
) -> dict[str, Any]:
    return {
        "id": plot_id,
        "title": title,
        "kind": kind,
        "x_label": x_label,
        "y_label": y_label,
        "series": series_list,
        **extra,
    }


def heatmap(
    plot_id: str,
    title: str,
    z: Any,
    x_ticks: list[str],
    y_ticks: list[str],
    x_label: str = "",
    y_label: str = "",
    note: str = "",
) -> dict[str, Any]:
    rows = [_clean(row) for row in np.asarray(z, dtype=np.float64)]
    out = plot(
        plot_id, title, "heatmap", x_label, y_label, [], z=rows, x_ticks=x_ticks, y_ticks=y_ticks
    )
    if note:
        out["note"] = note
    return out
