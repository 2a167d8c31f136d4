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
           ``source``, ``layout`` ("positions"); optional ``free`` [P] booleans (see below)
12+H..     float32 world positions, T * P * 3 values, frame-major (t, p, xyz)
=========  ==========================================================================

Points are the skeleton's joints followed by its End Sites (for markers-only takes: the markers,
each its own root, with NaN where a marker is missing).

``free[p]`` is true when joint ``p`` is a child whose own position channels move over the take,
so the link from its parent is not a fixed-length bone: the Bandai Namco rigs have a
``joint_Root`` that stays at the floor origin while ``Hips`` (its child, with position
channels) walks away. Position channels that only repeat the offset (Bandai writes six channels
on every joint) are not free. Roots and End Sites are false. The field was added within
version 1: readers treat a stream without it as "unknown" (see the viewer's skeletonLinks).
"""

from __future__ import annotations

import json
import struct
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from motionlab.kinematics import Motion

MAGIC = b"EMSF"
VERSION = 1


def encode_header(meta: dict[str, Any]) -> bytes:
    text = json.dumps(meta, separators=(",", ":")).encode()
    text += b" " * ((-(12 + len(text))) % 4)
    return MAGIC + struct.pack("<II", VERSION, len(text)) + text


def free_points(motion: Motion, n_end_sites: int = 0) -> list[bool]:
    """The header's ``free`` list: one entry per joint, then ``n_end_sites`` False entries."""
    skel = motion.skeleton
    t = np.asarray(motion.translations, dtype=np.float64)
    # Relative to the rig's size, so cm, m and inch captures behave alike; float noise in a
    # channel that repeats the offset stays far below it.
    scale = max(float(np.abs(skel.offsets).max(initial=0.0)), 1e-9)
    moving = np.ptp(t, axis=0).max(axis=-1) > 1e-4 * scale if t.shape[0] else np.zeros(0, bool)
    flags = [
        bool(skel.parents[j] >= 0 and skel.has_position_channels(j) and moving[j])
        for j in range(skel.n_joints)
    ]
    return flags + [False] * n_end_sites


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
