"""Frame arrays in media storage.

Each take owns a folder ``takes/<uuid>/`` under MEDIA_ROOT holding ``motion.npz`` (local
rotations, translations of the joints that have position channels, marker positions) and, once
computed, ``frames.emsf``: the viewer's binary frame stream, stored exactly as the API sends it so
the frames endpoint is a plain file response.

Writes go to a temporary name in the same folder and are renamed into place, so a crash or a
full disk never leaves a half-written array under a name the database points to.
"""

from __future__ import annotations

import io
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

import numpy as np
from django.conf import settings

MOTION_FILE = "motion.npz"
FRAMES_FILE = "frames.emsf"


def media_path(relpath: str) -> Path:
    root = Path(settings.MEDIA_ROOT).resolve()
    path = (root / relpath).resolve()
    if root not in path.parents and path != root:
        raise ValueError(f"path {relpath!r} escapes the media folder")
    return path


def new_take_dir() -> str:
    return f"takes/{uuid.uuid4().hex}"


def atomic_write(path: Path, payload: bytes | None = None, chunks: Any = None) -> int:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        with open(tmp, "wb") as fh:
            if payload is not None:
                fh.write(payload)
            for chunk in chunks or ():
                fh.write(chunk)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path.stat().st_size


def write_arrays(take_dir: str, arrays: dict[str, np.ndarray]) -> int:
    """Store named arrays as ``motion.npz``; returns the byte size."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # numpy stubs type **kwds as bool
    return atomic_write(media_path(f"{take_dir}/{MOTION_FILE}"), buf.getvalue())


def read_arrays(take_dir: str) -> dict[str, np.ndarray]:
    path = media_path(f"{take_dir}/{MOTION_FILE}")
    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def write_frames(take_dir: str, header: bytes, positions: np.ndarray) -> int:
    body = np.ascontiguousarray(positions, dtype="<f4")
    return atomic_write(media_path(f"{take_dir}/{FRAMES_FILE}"), header, [body.data])


def frames_path(take_dir: str) -> Path:
    return media_path(f"{take_dir}/{FRAMES_FILE}")


def remove_take_dir(take_dir: str) -> None:
    if take_dir:
        shutil.rmtree(media_path(take_dir), ignore_errors=True)


def folder_bytes(take_dir: str) -> int:
    path = media_path(take_dir)
    return sum(p.stat().st_size for p in path.glob("*") if p.is_file()) if path.is_dir() else 0
