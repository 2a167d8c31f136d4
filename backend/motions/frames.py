"""The viewer's binary frame format ("EMSF", version 1), little-endian.

=========  ==========================================================================
bytes      content
=========  ==========================================================================
0..3       ASCII ``EMSF``
4..7       uint32 version (1)
8..11      uint32 ``H``: header length in bytes
12..12+H   UTF-8 JSON header, space-padded so that ``12 + H`` is a multiple of 4:
           ``frames`` T, ``points`` P, ``fps``, ``names`` [P], ``parents`` [P] (-1 for a
           root), ``end_site`` [P] booleans, ``units``, ``up`` ("y", or "z" for a Z-up capture),
           ``source``, ``layout`` ("positions")
12+H..     float32 world positions, T * P * 3 values, frame-major (t, p, xyz)
=========  ==========================================================================

Points are the skeleton's joints followed by its End Sites (for markers-only takes: the markers,
each its own root, with NaN where a marker is missing).
"""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np

MAGIC = b"EMSF"
VERSION = 1


def encode_header(meta: dict[str, Any]) -> bytes:
    text = json.dumps(meta, separators=(",", ":")).encode()
    text += b" " * ((-(12 + len(text))) % 4)
    return MAGIC + struct.pack("<II", VERSION, len(text)) + text


def decode(data: bytes) -> tuple[dict[str, Any], np.ndarray]:
    """Parse a frame stream back into (header, positions (T, P, 3)); used by tests and tools."""
    if len(data) < 12 or data[:4] != MAGIC:
        raise ValueError("not an EMSF frame stream (bad magic)")
    version, hlen = struct.unpack("<II", data[4:12])
    if version != VERSION:
        raise ValueError(f"unsupported EMSF version {version}")
    meta = json.loads(data[12 : 12 + hlen])
    positions = np.frombuffer(data, dtype="<f4", offset=12 + hlen)
    return meta, positions.reshape(meta["frames"], meta["points"], 3)
