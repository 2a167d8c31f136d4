"""A take's reference video: what the file is (read from its bytes, never its name), storing it
beside the take's frame arrays, and the offset and rate that map take frames to video time.

Only what browsers play is accepted: MP4 (ISO base media: an ``ftyp`` box) whose video track is
H.264 (``avc1``/``avc3``), AV1 (``av01``) or VP9 (``vp09``), and WebM (an EBML header with
DocType ``webm``) whose video track is VP8, VP9 or AV1. The codec is read from the container's
track description: MP4's ``moov/trak/mdia/minf/stbl/stsd`` sample entry, WebM's
``Segment/Tracks/TrackEntry/CodecID``; a box or element is skipped by its size, so a 2 GB file
is probed by reading a few kilobytes.
"""

from __future__ import annotations

import math
import re
import struct
import uuid
from dataclasses import dataclass
from typing import IO, Any

from django.conf import settings
from django.db import IntegrityError, transaction

from common.errors import PayloadTooLarge, ServiceError

from . import storage
from .models import Take, TakeVideo

MP4_CODECS = {"avc1": "H.264", "avc3": "H.264", "av01": "AV1", "vp09": "VP9"}
WEBM_CODECS = {"V_VP8": "VP8", "V_VP9": "VP9", "V_AV1": "AV1"}
#: Offsets beyond an hour and rates outside 1/4..4 are typing mistakes, not a sync.
MAX_OFFSET_S = 3600.0
RATE_RANGE = (0.25, 4.0)


@dataclass(frozen=True)
class VideoInfo:
    mime_type: str
    codec: str
    duration_s: float | None


def _unsupported(message: str) -> ServiceError:
    return ServiceError(
        message,
        code="unsupported_file_type",
        status_code=415,
        fields={"file": [message]},
    )


def _unknown_codec(found: str, container: str) -> ServiceError:
    accepted = MP4_CODECS if container == "MP4" else WEBM_CODECS
    names = ", ".join(f"{v} ({k})" for k, v in accepted.items())
    message = (
        f"unknown or unsupported video codec {found!r} in this {container} file; browsers play "
        f"{names} here: re-encode it (e.g. ffmpeg -c:v libx264 for MP4, libvpx-vp9 for WebM)"
    )
    return ServiceError(
        message, code="unsupported_codec", status_code=415, fields={"file": [message]}
    )


# ---- MP4 ---------------------------------------------------------------------------------------


def _boxes(fh: IO[bytes], start: int, end: int) -> Any:
    """(type, payload start, payload end) of the ISO boxes in [start, end)."""
    pos = start
    while pos + 8 <= end:
        fh.seek(pos)
        head = fh.read(8)
        if len(head) < 8:
            return
        size, kind = struct.unpack(">I4s", head)
        body = pos + 8
        if size == 1:
            large = fh.read(8)
            if len(large) < 8:
                return
            size = struct.unpack(">Q", large)[0]
            body = pos + 16
        elif size == 0:
            size = end - pos
        if size < body - pos:
            return
        yield kind.decode("latin-1"), body, min(pos + size, end)
        pos += size


def _child(fh: IO[bytes], start: int, end: int, kind: str) -> tuple[int, int] | None:
    for k, s, e in _boxes(fh, start, end):
        if k == kind:
            return s, e
    return None


def _probe_mp4(fh: IO[bytes], size: int) -> VideoInfo:
    moov = _child(fh, 0, size, "moov")
    if moov is None:
        raise _unsupported("the MP4 file has no movie header (moov box): it is cut short")
    duration = None
    mvhd = _child(fh, *moov, "mvhd")
    if mvhd is not None:
        fh.seek(mvhd[0])
        version = fh.read(1)[0] if mvhd[1] > mvhd[0] else 0
        fh.seek(mvhd[0] + (20 if version == 1 else 12))
        raw = fh.read(12 if version == 1 else 8)
        if version == 1 and len(raw) == 12:
            scale, length = struct.unpack(">IQ", raw)
        elif len(raw) == 8:
            scale, length = struct.unpack(">II", raw)
        else:
            scale, length = 0, 0
        duration = length / scale if scale else None
    codecs: list[str] = []
    for kind, s, e in _boxes(fh, *moov):
        if kind != "trak":
            continue
        mdia = _child(fh, s, e, "mdia")
        if mdia is None:
            continue
        hdlr = _child(fh, *mdia, "hdlr")
        if hdlr is None:
            continue
        fh.seek(hdlr[0] + 8)
        if fh.read(4) != b"vide":
            continue
        path: tuple[int, int] | None = mdia
        for step in ("minf", "stbl", "stsd"):
            path = _child(fh, *path, step) if path else None
        if path is None:
            continue
        fh.seek(path[0] + 8)  # version/flags, entry count
        entry = fh.read(8)
        if len(entry) == 8:
            codecs.append(entry[4:8].decode("latin-1"))
    if not codecs:
        raise _unsupported("the MP4 file has no video track")
    for codec in codecs:
        if codec in MP4_CODECS:
            return VideoInfo("video/mp4", codec, duration)
    raise _unknown_codec(codecs[0], "MP4")


# ---- WebM (EBML) -----------------------------------------------------------------------------

EBML_HEADER, DOCTYPE = 0x1A45DFA3, 0x4282
SEGMENT, TRACKS, TRACK_ENTRY, CODEC_ID, TRACK_TYPE = 0x18538067, 0x1654AE6B, 0xAE, 0x86, 0x83
INFO, DURATION, TIMECODE_SCALE, CLUSTER = 0x1549A966, 0x4489, 0x2AD7B1, 0x1F43B675
UNKNOWN = -1


def _vint(fh: IO[bytes], keep_marker: bool) -> int | None:
    first = fh.read(1)
    if not first:
        return None
    b = first[0]
    length = next((i + 1 for i in range(8) if b & (0x80 >> i)), 0)
    if length == 0:
        return None
    rest = fh.read(length - 1)
    if len(rest) < length - 1:
        return None
    value = b if keep_marker else b & (0xFF >> length)
    for x in rest:
        value = (value << 8) | x
    if not keep_marker and value == (1 << (7 * length)) - 1:
        return UNKNOWN
    return value


def _elements(fh: IO[bytes], start: int, end: int) -> Any:
    """(id, data start, data end) of the EBML elements in [start, end)."""
    pos = start
    while pos < end:
        fh.seek(pos)
        eid = _vint(fh, keep_marker=True)
        size = _vint(fh, keep_marker=False)
        if eid is None or size is None:
            return
        data = fh.tell()
        stop = end if size == UNKNOWN else min(data + size, end)
        yield eid, data, stop
        if size == UNKNOWN:
            return  # only a master element of unknown size, read into by the caller
        pos = stop


def _read(fh: IO[bytes], start: int, end: int) -> bytes:
    fh.seek(start)
    return fh.read(max(0, min(end - start, 1 << 16)))


def _probe_webm(fh: IO[bytes], size: int) -> VideoInfo:
    doctype = None
    segment = None
    for eid, s, e in _elements(fh, 0, size):
        if eid == EBML_HEADER:
            for cid, cs, ce in _elements(fh, s, e):
                if cid == DOCTYPE:
                    doctype = _read(fh, cs, ce).rstrip(b"\0").decode("latin-1")
        elif eid == SEGMENT:
            segment = (s, e)
            break
    if doctype != "webm":
        raise _unsupported(
            f"a Matroska file of DocType {doctype!r}, not WebM; upload MP4 or WebM"
            if doctype
            else "the file has an EBML header but no WebM DocType"
        )
    if segment is None:
        raise _unsupported("the WebM file has no Segment: it is cut short")
    codecs: list[str] = []
    scale, duration = 1_000_000, None
    for eid, s, e in _elements(fh, *segment):
        if eid == INFO:
            for cid, cs, ce in _elements(fh, s, e):
                raw = _read(fh, cs, ce)
                if cid == TIMECODE_SCALE:
                    scale = int.from_bytes(raw, "big") or scale
                elif cid == DURATION and len(raw) in (4, 8):
                    duration = struct.unpack(">f" if len(raw) == 4 else ">d", raw)[0]
        elif eid == TRACKS:
            for tid, ts, te in _elements(fh, s, e):
                if tid != TRACK_ENTRY:
                    continue
                kind, codec = None, None
                for cid, cs, ce in _elements(fh, ts, te):
                    if cid == TRACK_TYPE:
                        kind = int.from_bytes(_read(fh, cs, ce), "big")
                    elif cid == CODEC_ID:
                        codec = _read(fh, cs, ce).rstrip(b"\0").decode("latin-1")
                if kind == 1 and codec:
                    codecs.append(codec)
            break
        elif eid == CLUSTER:
            break  # media data before the track list: nothing to read the codec from
    if not codecs:
        raise _unsupported("the WebM file has no video track")
    seconds = duration * scale / 1e9 if duration is not None and math.isfinite(duration) else None
    for codec in codecs:
        if codec in WEBM_CODECS:
            return VideoInfo("video/webm", codec, seconds)
    raise _unknown_codec(codecs[0], "WebM")


def probe(fh: IO[bytes], size: int) -> VideoInfo:
    """What the file is, from its content: a 415 for anything but a playable MP4 or WebM."""
    fh.seek(0)
    head = fh.read(12)
    if len(head) >= 8 and head[4:8] == b"ftyp":
        return _probe_mp4(fh, size)
    if head[:4] == b"\x1a\x45\xdf\xa3":
        return _probe_webm(fh, size)
    raise _unsupported(
        "the file is not an MP4 or WebM video (its content, not its name, decides: it starts "
        f"with {head[:8].hex(' ')}); upload an .mp4 (H.264, AV1, VP9) or .webm (VP8, VP9, AV1)"
    )


# ---- services ----------------------------------------------------------------------------------


def check_sync(offset_s: Any = None, rate: Any = None) -> dict[str, float]:
    """Valid ``offset_s`` / ``rate`` values (those given), or a 400 naming the bad one."""
    out: dict[str, float] = {}
    for name, value in (("offset_s", offset_s), ("rate", rate)):
        if value in (None, ""):
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = math.nan
        ok = math.isfinite(number) and (
            abs(number) <= MAX_OFFSET_S
            if name == "offset_s"
            else RATE_RANGE[0] <= number <= RATE_RANGE[1]
        )
        if not ok:
            rule = (
                f"seconds within ±{MAX_OFFSET_S:g}"
                if name == "offset_s"
                else f"a number from {RATE_RANGE[0]:g} to {RATE_RANGE[1]:g}"
            )
            raise ServiceError(f"{name} must be {rule}; got {value!r}", fields={name: [rule]})
        out[name] = number
    return out


def store_video(
    *, take: Take, upload: Any, user: Any = None, offset_s: Any = None, rate: Any = None
) -> TakeVideo:
    """Check and store an uploaded video as the take's reference video (replacing one it had).

    The size limit (``settings.VIDEO_MAX_BYTES``), the content type and the codec are checked
    before anything is written; the file is stored whole before its row points at it, and the
    row is written in one transaction, so a refusal or a failure leaves nothing behind.
    """
    limit = settings.VIDEO_MAX_BYTES
    if upload.size > limit:
        raise PayloadTooLarge(
            f"the video is {upload.size} bytes; the limit is {limit} bytes (EMS_VIDEO_MAX_BYTES)"
        )
    sync = check_sync(offset_s, rate)
    upload.seek(0)
    info = probe(upload, upload.size)
    ext = "mp4" if info.mime_type == "video/mp4" else "webm"
    name = f"{take.data_path}/video-{uuid.uuid4().hex[:12]}.{ext}"
    upload.seek(0)
    written = storage.atomic_write(storage.key(name), chunks=upload.chunks())
    try:
        with transaction.atomic():
            # Two first uploads at once: the take's row lock puts them one after the other
            # (PostgreSQL), so the second replaces the first instead of adding a second row.
            Take.objects.select_for_update().filter(pk=take.pk).first()
            old = TakeVideo.objects.select_for_update().filter(take=take).first()
            values = {
                "file_name": name,
                "original_name": str(getattr(upload, "name", "") or "")[:255],
                "mime_type": info.mime_type,
                "codec": info.codec,
                "size": written,
                "duration_s": info.duration_s,
                "uploaded_by": user if getattr(user, "pk", None) else None,
            }
            if old is None:
                video = TakeVideo.objects.create(take=take, **values, **sync)
                old_name = None
            else:
                old_name = old.file_name
                for k, v in {**values, **sync}.items():
                    setattr(old, k, v)
                old.save()
                video = old
    except IntegrityError as exc:  # a database without row locks (SQLite) raced another
        storage.delete(name)
        raise ServiceError(
            "another upload of this take's video finished at the same time; upload again to "
            "replace it",
            code="conflict",
            status_code=409,
        ) from exc
    except BaseException:
        storage.delete(name)
        raise
    if old_name and old_name != name:
        transaction.on_commit(lambda: storage.delete(old_name))
    return video


def update_sync(*, video: TakeVideo, data: dict[str, Any]) -> TakeVideo:
    fields = check_sync(data.get("offset_s"), data.get("rate"))
    for k, v in fields.items():
        setattr(video, k, v)
    if fields:
        video.save(update_fields=[*fields, "updated_at"])
    return video


def delete_video(*, video: TakeVideo) -> None:
    name = video.file_name
    video.delete()
    transaction.on_commit(lambda: storage.delete(name))


_RANGE = re.compile(r"([0-9]*)\s*-\s*([0-9]*)")


def parse_range(header: str | None, size: int) -> tuple[int, int] | str | None:
    """``Range: bytes=a-b`` as (start, end inclusive); None to send the whole file (no
    header, another unit, several ranges); "unsatisfiable" for a range past the end."""
    if not header or not header.strip().lower().startswith("bytes="):
        return None
    spec = header.split("=", 1)[1].strip()
    # One range of digits only (RFC 9110: "a-b", "a-" or "-n"); anything else, several ranges
    # included, is ignored and the whole file is sent.
    match = _RANGE.fullmatch(spec)
    if match is None:
        return None
    first, last = match.group(1), match.group(2)
    if first == "":
        if last == "":
            return None
        n = int(last)
        if n <= 0:
            return "unsatisfiable"
        return max(size - n, 0), size - 1
    start = int(first)
    end = int(last) if last else size - 1
    if start >= size:
        return "unsatisfiable"
    if start < 0 or end < start:
        return None
    return start, min(end, size - 1)
