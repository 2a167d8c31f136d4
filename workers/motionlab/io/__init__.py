"""Readers and writers for motion files: BVH takes and C3D marker captures.

They take paths, text or bytes and return engine types (:class:`motionlab.kinematics.Motion`,
:class:`MarkerData`), raising ``ValueError`` with a message a user can act on for bad files.
"""

from motionlab.io.bvh import parse_bvh_bytes, parse_bvh_text, read_bvh, write_bvh
from motionlab.io.c3d import MarkerData, read_c3d, read_c3d_bytes, validate_c3d_header

__all__ = [
    "MarkerData",
    "parse_bvh_bytes",
    "parse_bvh_text",
    "read_bvh",
    "read_c3d",
    "read_c3d_bytes",
    "validate_c3d_header",
    "write_bvh",
]
