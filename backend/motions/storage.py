"""Frame arrays and other media, through Django's storage API.

Each take owns a folder ``takes/<uuid>/`` holding ``motion.npz`` (local rotations, translations of
the joints that have position channels, marker positions) and, once computed, ``frames.emsf``:
the viewer's binary frame stream, stored exactly as the API sends it. Models (``models/``), job
plots (``jobs/<id>/``) and staged uploads (``uploads/``) live beside them. Every name here is a
relative POSIX name such as ``takes/ab12/motion.npz``.

Where the files live is ``STORAGES["default"]``:

* the default, Django's ``FileSystemStorage`` under ``MEDIA_ROOT``: writes go to a temporary name
  in the same folder, are fsynced and renamed into place, so a crash or a full disk never leaves
  a half-written array under a name the database points to; the frames endpoint sends the file;
* ``EMS_MEDIA_STORAGE=s3`` (see ``config.settings.base``): django-storages' ``S3Storage`` on any
  S3-protocol server. An object appears whole or not at all (a single PUT, or a multipart upload
  that is only visible once completed), so no temporary name is needed; a folder is a key prefix,
  its size comes from listing it. Only temporary files touch the local disk then.

Failures of the object store (unreachable endpoint, missing bucket, refused request) are raised
as :class:`StorageError`, an ``OSError``, so callers treat them like a disk that cannot be
written: no row is created and the API answers 503.
"""

from __future__ import annotations

import errno
import io
import logging
import os
import posixpath
import re
import shutil
import tempfile
import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path, PurePath, PurePosixPath
from typing import Any

import numpy as np
from django.conf import settings
from django.core.files import File
from django.core.files.storage import FileSystemStorage, Storage, storages

log = logging.getLogger(__name__)

MOTION_FILE = "motion.npz"
FRAMES_FILE = "frames.emsf"
CHUNK_BYTES = 256 * 1024
# A remote write is staged in memory up to this size, then in a temporary file.
SPOOL_BYTES = 16 * 1024 * 1024

Name = str | PurePath


class StorageError(OSError):
    """The object store failed a request (unreachable, no such bucket, access denied...)."""


# ---------------------------------------------------------------------------- names and backend


def backend() -> Storage:
    """The media storage in force (read on each call, so settings overrides take effect)."""
    return storages["default"]


def is_local() -> bool:
    """True for the filesystem under MEDIA_ROOT, False for an object store."""
    return isinstance(backend(), FileSystemStorage)


def media_path(relpath: str) -> Path:
    """The local path of a media file; meaningful for the filesystem storage only."""
    root = Path(settings.MEDIA_ROOT).resolve()
    path = (root / relpath).resolve()
    if root not in path.parents and path != root:
        raise ValueError(f"path {relpath!r} escapes the media folder")
    return path


def media_name(relpath: Name) -> str:
    """The storage name of a media file: relative, POSIX, no ``..``; ValueError otherwise.

    An absolute local path under MEDIA_ROOT (as :func:`media_path` returns) is accepted too.
    """
    if isinstance(relpath, PurePath) and relpath.is_absolute():
        root = Path(settings.MEDIA_ROOT).resolve()
        path = Path(relpath).resolve()
        if root not in path.parents:
            raise ValueError(f"path {str(relpath)!r} escapes the media folder")
        text = path.relative_to(root).as_posix()
    else:
        text = str(relpath).replace("\\", "/")
    parts = [p for p in text.split("/") if p not in ("", ".")]
    if text.startswith("/") or not parts or ".." in parts:
        raise ValueError(f"path {str(relpath)!r} escapes the media folder")
    return "/".join(parts)


def key(relpath: str) -> PurePosixPath:
    """A media name as a path object (``.name``, ``.parent``), for :func:`atomic_write`."""
    return PurePosixPath(media_name(relpath))


def new_take_dir() -> str:
    return f"takes/{uuid.uuid4().hex}"


#: A staged upload's name as :func:`staged_upload_name` makes it: ``POST /api/takes/`` stages a
#: large file there and its ``import`` job reads and then deletes it. Nothing else may be named
#: as an upload, or a job could be made to read and delete any media file.
STAGED_UPLOAD = re.compile(r"uploads/[0-9a-f]{32}\.(bvh|c3d)")


def staged_upload_name(filename: str) -> str:
    """A fresh staged-upload name keeping ``filename``'s (lower-cased) extension."""
    return f"uploads/{uuid.uuid4().hex}{PurePosixPath(filename).suffix.lower()}"


def frames_name(take_dir: str) -> str:
    return media_name(f"{take_dir}/{FRAMES_FILE}")


# ---------------------------------------------------------------------------- object-store errors


def _remote_error_types() -> tuple[type[BaseException], ...]:
    try:  # boto3 is imported only where S3 storage is in use
        from boto3.exceptions import Boto3Error
        from botocore.exceptions import BotoCoreError, ClientError
    except ImportError:  # pragma: no cover - django-storages[s3] is a main dependency
        return ()
    return (BotoCoreError, ClientError, Boto3Error)


def _describe(exc: BaseException) -> str:
    response = getattr(exc, "response", None)
    if isinstance(response, dict) and "Error" in response:
        err = response["Error"]
        return f"{err.get('Code', 'error')}: {err.get('Message', '')}".strip()
    return str(exc) or exc.__class__.__name__


@contextmanager
def _remote(action: str, name: str) -> Iterator[None]:
    """Turn the object store's exceptions into FileNotFoundError or StorageError."""
    try:
        yield
    except OSError:
        raise
    except _remote_error_types() as exc:
        response = getattr(exc, "response", None)
        code = str(response.get("Error", {}).get("Code", "")) if isinstance(response, dict) else ""
        if code in ("404", "NoSuchKey", "NotFound"):
            raise FileNotFoundError(errno.ENOENT, f"no such media file: {name}") from exc
        raise StorageError(
            errno.EIO, f"object storage could not {action} {name} ({_describe(exc)})"
        ) from exc


# ---------------------------------------------------------------------------- writing


def atomic_write(path: Name, payload: bytes | None = None, chunks: Any = None) -> int:
    """Store ``payload`` then ``chunks`` under a media name, whole or not at all; returns bytes."""
    name = media_name(path)
    if is_local():
        target = media_path(name)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}.tmp")
        try:
            with open(tmp, "wb") as fh:
                if payload is not None:
                    fh.write(payload)
                for chunk in chunks or ():
                    fh.write(chunk)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, target)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return target.stat().st_size
    temp_dir = getattr(settings, "FILE_UPLOAD_TEMP_DIR", None)
    with tempfile.SpooledTemporaryFile(max_size=SPOOL_BYTES, dir=temp_dir) as spool:
        if payload is not None:
            spool.write(payload)
        for chunk in chunks or ():
            spool.write(chunk)
        size = spool.tell()
        spool.seek(0)
        with _remote("write", name):
            saved = backend().save(name, File(spool, name=posixpath.basename(name)))
    if saved != name:  # a storage that renames instead of overwriting would lose the link
        delete(saved)
        raise StorageError(errno.EIO, f"object storage stored {name} as {saved}; set overwrite on")
    return size


def write_bytes(relpath: str, payload: bytes) -> int:
    return atomic_write(key(relpath), payload)


def write_arrays(take_dir: str, arrays: dict[str, np.ndarray]) -> int:
    """Store named arrays as ``motion.npz``; returns the byte size."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]  # numpy stubs type **kwds as bool
    return atomic_write(key(f"{take_dir}/{MOTION_FILE}"), buf.getvalue())


def write_frames(take_dir: str, header: bytes, positions: np.ndarray) -> int:
    body = np.ascontiguousarray(positions, dtype="<f4")
    return atomic_write(key(f"{take_dir}/{FRAMES_FILE}"), header, [body.data])


# ---------------------------------------------------------------------------- reading


def read_bytes(relpath: Name) -> bytes:
    """The whole content of a media file; FileNotFoundError when there is none."""
    name = media_name(relpath)
    if is_local():
        return media_path(name).read_bytes()
    with _remote("read", name), backend().open(name, "rb") as fh:
        return fh.read()


def read_arrays(take_dir: str) -> dict[str, np.ndarray]:
    name = media_name(f"{take_dir}/{MOTION_FILE}")
    source: Any = media_path(name) if is_local() else io.BytesIO(read_bytes(name))
    with np.load(source, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


class _Chunks:
    """Chunks of a media file for a streaming response; ``close()`` releases the source."""

    def __init__(self, chunks: Iterable[bytes], close: Callable[[], None], name: str) -> None:
        self._chunks, self._close, self.name = chunks, close, name

    def __iter__(self) -> Iterator[bytes]:
        with _remote("read", self.name):
            yield from self._chunks

    def close(self) -> None:
        self._close()


def stream(relpath: Name, chunk_size: int = CHUNK_BYTES) -> tuple[_Chunks, int]:
    """The content of a media file as chunks, and its length, without reading it all first.

    On S3 this is one GET whose body is relayed as it arrives; FileNotFoundError if absent.
    """
    name = media_name(relpath)
    if is_local():
        fh = open(media_path(name), "rb")  # noqa: SIM115  # closed by the chunks
        size = os.fstat(fh.fileno()).st_size
        return _Chunks(iter(lambda: fh.read(chunk_size), b""), fh.close, name), size
    with _remote("read", name):
        handle = backend().open(name, "rb")
        obj = getattr(handle, "obj", None)  # django-storages' S3File: its boto3 Object
        if obj is not None and hasattr(obj, "get"):
            response = obj.get()
            body = response["Body"]
            length = int(response["ContentLength"])

            def close() -> None:
                body.close()
                handle.close()

            return _Chunks(body.iter_chunks(chunk_size), close, name), length
        size = int(handle.size)
        chunks = iter(lambda: handle.read(chunk_size), b"")
        return _Chunks(chunks, handle.close, name), size


def _limited(read: Callable[[int], bytes], length: int, chunk_size: int) -> Iterator[bytes]:
    """Chunks from ``read(n)`` until ``length`` bytes came (or the source ends)."""
    left = length
    while left > 0:
        data = read(min(chunk_size, left))
        if not data:
            return
        left -= len(data)
        yield data


def stream_range(relpath: Name, start: int, length: int, chunk_size: int = CHUNK_BYTES) -> _Chunks:
    """``length`` bytes of a media file from byte ``start``, as chunks (an HTTP range request:
    a seek on the filesystem, one ranged GET on S3); FileNotFoundError if absent."""
    name = media_name(relpath)
    if is_local():
        fh = open(media_path(name), "rb")  # noqa: SIM115  # closed by the chunks
        fh.seek(start)
        return _Chunks(_limited(fh.read, length, chunk_size), fh.close, name)
    with _remote("read", name):
        handle = backend().open(name, "rb")
        obj = getattr(handle, "obj", None)
        if obj is not None and hasattr(obj, "get"):
            body = obj.get(Range=f"bytes={start}-{start + length - 1}")["Body"]

            def close() -> None:
                body.close()
                handle.close()

            return _Chunks(body.iter_chunks(chunk_size), close, name)
        handle.seek(start)
        return _Chunks(_limited(handle.read, length, chunk_size), handle.close, name)


def exists(relpath: Name) -> bool:
    name = media_name(relpath)
    if is_local():
        return media_path(name).is_file()
    with _remote("look up", name):
        return bool(backend().exists(name))


def size(relpath: Name) -> int:
    name = media_name(relpath)
    if is_local():
        return media_path(name).stat().st_size
    with _remote("look up", name):
        return int(backend().size(name))


# ---------------------------------------------------------------------------- deleting, sizes


def delete(relpath: Name) -> None:
    """Remove one media file; a missing file is not an error."""
    name = media_name(relpath)
    if is_local():
        media_path(name).unlink(missing_ok=True)
        return
    with _remote("delete", name):
        backend().delete(name)


def list_files(prefix: str = "") -> list[tuple[str, int]]:
    """(name, bytes) of every media file under a folder (``""``: all), from a listing."""
    folder = media_name(prefix) if prefix else ""
    if is_local():
        root = media_path(folder) if folder else Path(settings.MEDIA_ROOT).resolve()
        if not root.is_dir():
            return []
        base = Path(settings.MEDIA_ROOT).resolve()
        return [
            (p.relative_to(base).as_posix(), p.stat().st_size)
            for p in sorted(root.rglob("*"))
            if p.is_file()
        ]
    store: Any = backend()
    with _remote("list", folder or "the bucket"):
        bucket = getattr(store, "bucket", None)
        if bucket is not None:  # S3: one paginated listing, sizes included
            location = str(getattr(store, "location", "") or "").strip("/")
            start = "/".join(p for p in (location, folder) if p)
            out = []
            for obj in bucket.objects.filter(Prefix=f"{start}/" if start else ""):
                rel = obj.key[len(location) + 1 :] if location else obj.key
                out.append((rel, int(obj.size)))
            return sorted(out)
        return sorted(_walk(store, folder))


def _walk(store: Storage, folder: str) -> Iterator[tuple[str, int]]:
    dirs, files = store.listdir(folder)
    for f in files:
        name = posixpath.join(folder, f) if folder else f
        yield name, int(store.size(name))
    for d in dirs:
        yield from _walk(store, posixpath.join(folder, d) if folder else d)


def remove_take_dir(take_dir: str) -> None:
    """Remove a take's folder (its key prefix on S3); failures are logged, never raised."""
    if not take_dir:
        return
    if is_local():
        shutil.rmtree(media_path(take_dir), ignore_errors=True)
        return
    try:
        for name, _ in list_files(take_dir):
            delete(name)
    except (OSError, ValueError) as exc:
        log.warning("could not remove media folder %s: %s", take_dir, exc)


def folder_bytes(take_dir: str) -> int:
    if is_local():
        path = media_path(take_dir)
        return sum(p.stat().st_size for p in path.glob("*") if p.is_file()) if path.is_dir() else 0
    return sum(n for _, n in list_files(take_dir))


def total_bytes() -> int:
    """Bytes of all media (the dashboard's "storage used")."""
    return sum(n for _, n in list_files(""))
