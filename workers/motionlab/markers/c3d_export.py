"""Writing a marker take as a C3D file (issue 20, item 4), with ``ezc3d``.

Points are stored as floats (``POINT:SCALE`` negative), so the values read back are the
values written, up to float32 rounding (far below 1e-4 of a millimetre for captures of a
few metres). A missing sample is written as the C3D convention has it: coordinates ``0`` and
a residual of ``-1``; a visible one has residual ``0``. Labels, units and rate are the take's.
"""

from __future__ import annotations

import os
import tempfile

import ezc3d
import numpy as np

from motionlab.io.c3d import MarkerData

__all__ = ["c3d_bytes"]

#: C3D labels are at most 30 characters in most readers' eyes (Vicon's limit).
MAX_LABEL = 30


def c3d_bytes(markers: MarkerData) -> bytes:
    """The C3D file of ``markers`` (positions ``(T, M, 3)``, NaN = missing) as bytes."""
    P = np.asarray(markers.positions, dtype=np.float64)
    if P.ndim != 3 or P.shape[-1] != 3 or P.shape[0] < 1:
        raise ValueError(f"positions must have shape (T >= 1, M, 3); got {P.shape}")
    if not (np.isfinite(markers.rate) and markers.rate > 0):
        raise ValueError(f"rate must be a positive number; got {markers.rate!r}")
    long = [lab for lab in markers.labels if len(lab) > MAX_LABEL]
    if long:
        raise ValueError(f"C3D labels are at most {MAX_LABEL} characters; too long: {long}")
    missing = np.asarray(~np.isfinite(P).all(axis=-1), dtype=bool)  # (T, M)
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(markers.rate)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(markers.labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = [markers.units or "mm"]
    points = np.ones((4, P.shape[1], P.shape[0]))
    points[:3] = np.where(missing[..., None], 0.0, P).transpose(2, 1, 0)
    c3d["data"]["points"] = points
    residuals = np.where(missing, -1.0, 0.0).T[None]  # (1, M, T)
    c3d["data"]["meta_points"]["residuals"] = residuals
    c3d["data"]["meta_points"]["camera_masks"] = np.zeros((7, P.shape[1], P.shape[0]), dtype=bool)
    fd, path = tempfile.mkstemp(suffix=".c3d")
    os.close(fd)
    try:
        c3d.write(path)
        with open(path, "rb") as fh:
            return fh.read()
    finally:
        os.unlink(path)
