"""BVH (Biovision Hierarchy) reader and writer (dissertation 5.1.3).

Reading gives a :class:`motionlab.kinematics.Motion`: local rotations as w, x, y, z quaternions
(``(T, J, 4)``) and local translations (``(T, J, 3)``). Everything the format allows is accepted:
any number of ``ROOT`` hierarchies, 0-6 channels on *any* joint (Bandai Namco files put 6 on
every joint), rotation channels in any axis order (also fewer than three), ``End Site`` blocks,
any frame time, tabs or spaces, LF or CRLF line ends.

Conventions:

* Rotation channels are intrinsic rotations applied in file order, so ``Zrotation Xrotation
  Yrotation`` gives ``q = qZ ∘ qX ∘ qY`` (:func:`motionlab.rotations.from_euler`). A joint with
  fewer than three rotation channels is read as if the missing axes were appended with angle 0,
  which is exact.
* Position channels *replace* the joint's offset in the translation (the usual BVH reading); a
  joint with only some position channels keeps the offset in the other components.
* ``Frames:`` is the take's length. Fewer rows means a truncated file, an error (inventing
  frames would hide a broken upload). More rows is a known exporter off-by-one that Blender,
  assimp and three.js read: the declared count is read, and a sentence saying so is appended
  to the caller's ``warnings`` list (the extra rows must still be valid rows). Lines holding
  only whitespace are not rows.

Every problem raises ``ValueError`` with the line number, so a user can fix the file; a
half-valid ``Motion`` is never returned.

Speed: the MOTION section is parsed in C: by the project's own tokenizer ``_bvhrows.c`` where
``make setup`` could build it (ctypes, ~4 MB chunks on a thread per core), else numpy's
``loadtxt`` when it fits in one chunk, else pandas' CSV reader on chunks in threads (plain
``np.fromstring`` when pandas is missing); all give the same floats. Then Euler angles are
converted per group of joints sharing an axis order, in cache-sized blocks of frames. Only when
that fast path fails or its result does not have the expected shape is the slow line-by-line
parser run, and its only job is to say exactly which row or value is wrong.
"""

from __future__ import annotations

import ctypes
import io
import os
import re
import warnings
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from motionlab import rotations as rot
from motionlab.kinematics import POSITION_CHANNELS, ROTATION_CHANNELS, Motion, Skeleton

__all__ = ["parse_bvh_bytes", "parse_bvh_text", "read_bvh", "write_bvh"]

FloatArray = NDArray[np.float64]

_KNOWN_CHANNELS = frozenset(POSITION_CHANNELS) | frozenset(ROTATION_CHANNELS)
_AXES = "XYZ"
_MOTION_RE = re.compile(rb"^[ \t]*MOTION[ \t]*\r?$", re.MULTILINE)
_COUNT_RE = re.compile(r"[0-9]{1,12}")
_NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
# Bytes of rows per tokenizer call and frames per conversion block: big enough to amortise the
# per-call cost, small enough to stay in cache (measured on 20k- and 100k-frame takes).
_CHUNK_BYTES = 4_000_000
_CONVERT_ROWS = 4096
# Formats for writing: enough digits that a write-then-read reproduces rotations to ~1e-8 rad
# (angles are in degrees, |a| <= 180) and translations to better than 1e-6 up to 1e5 units.
_ANGLE_FMT = "%.10g"
_POSITION_FMT = "%.12g"
# Rows formatted per ``%`` call when writing: one C-level format over many values is the
# fastest text formatting Python offers, and the chunk bounds the temporary tuple's memory.
_WRITE_CHUNK_ROWS = 2000


# ------------------------------------------------------------------------------------ input


def read_bvh(
    source: str | os.PathLike[str] | bytes | bytearray | memoryview,
    *,
    warnings: list[str] | None = None,
) -> Motion:
    """Read a BVH take from a path, from BVH text, or from the file's bytes.

    A ``str`` is taken as BVH text when it contains a line break or starts with ``HIERARCHY``
    (so an upload can be passed as text), otherwise as a path. A missing path raises
    ``FileNotFoundError``; anything wrong with the content raises ``ValueError``. What was
    read leniently (more frame rows than ``Frames:`` declares) is said, one sentence per
    finding, in ``warnings`` when a list is passed.
    """
    if isinstance(source, bytes | bytearray | memoryview):
        return parse_bvh_bytes(bytes(source), warnings=warnings)
    if isinstance(source, str):
        stripped = source.lstrip()
        if "\n" in source or "\r" in source or stripped.startswith("HIERARCHY") or not stripped:
            return parse_bvh_text(source, warnings=warnings)
        return parse_bvh_bytes(Path(source).read_bytes(), warnings=warnings)
    if isinstance(source, os.PathLike):
        return parse_bvh_bytes(Path(source).read_bytes(), warnings=warnings)
    raise TypeError(f"read_bvh takes a path, BVH text or bytes; got {type(source).__name__}")


def parse_bvh_text(text: str, *, warnings: list[str] | None = None) -> Motion:
    """Parse BVH text already in memory (e.g. a decoded upload)."""
    return parse_bvh_bytes(text.encode("utf-8", errors="surrogatepass"), warnings=warnings)


def parse_bvh_bytes(data: bytes, *, warnings: list[str] | None = None) -> Motion:
    """Parse the bytes of a BVH file; the core of :func:`read_bvh` (``warnings`` as there)."""
    if not data[:4096].strip() and not data.strip():  # the prefix check avoids copying
        raise ValueError("the BVH input is empty; expected text starting with HIERARCHY")
    if b"\x00" in data:
        raise ValueError(
            "the input contains NUL bytes, so it is binary data, not BVH text; "
            "check that the right file was uploaded"
        )
    if data.startswith(b"\xef\xbb\xbf"):  # UTF-8 byte order mark written by some editors
        data = data[3:]
    found = _MOTION_RE.search(data)
    if found is None:
        head = data[:1000].decode("utf-8", errors="replace").split()
        if not head or head[0] != "HIERARCHY":
            raise ValueError(
                "line 1: expected the keyword HIERARCHY; this is not a BVH file"
                + (f" (it starts with {head[0][:40]!r})" if head else "")
            )
        raise ValueError(
            "no MOTION section: the file has a HIERARCHY but no line 'MOTION' followed by "
            "'Frames:' and 'Frame Time:'; the file may be truncated"
        )
    header = _decode(data[: found.start()], first_line=1)
    skel_parts = _parse_hierarchy(header)
    motion_line = header.count("\n") + 1
    frames, frame_time, data_start, data_line = _parse_motion_header(data, found.end(), motion_line)
    skeleton = skel_parts.build()
    n_channels = sum(len(c) for c in skeleton.channels)
    if n_channels == 0:
        raise ValueError("the hierarchy declares no CHANNELS, so the MOTION rows carry nothing")
    rotations, translations, rows = _frames_to_local(
        data, data_start, frames, n_channels, data_line, skeleton
    )
    if rows > frames and warnings is not None:
        warnings.append(_extra_rows_warning(rows, frames))
    return Motion(
        skeleton=skeleton, frame_time=frame_time, rotations=rotations, translations=translations
    )


def _decode(raw: bytes, first_line: int) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = first_line + raw.count(b"\n", 0, exc.start)
        raise ValueError(
            f"line {line}: byte 0x{raw[exc.start]:02x} is not UTF-8 text; a BVH file is plain "
            "text, so this is probably a binary or differently encoded file"
        ) from None


# -------------------------------------------------------------------------------- hierarchy


@dataclass
class _Hierarchy:
    """Joints collected while parsing, turned into a validated Skeleton at the end."""

    names: list[str] = field(default_factory=list)
    lines: list[int] = field(default_factory=list)
    parents: list[int] = field(default_factory=list)
    offsets: list[tuple[float, float, float]] = field(default_factory=list)
    channels: list[tuple[str, ...]] = field(default_factory=list)
    end_sites: list[tuple[float, float, float]] = field(default_factory=list)
    end_site_parents: list[int] = field(default_factory=list)

    def build(self) -> Skeleton:
        return Skeleton(
            names=tuple(self.names),
            parents=np.asarray(self.parents, dtype=np.int64),
            offsets=np.asarray(self.offsets, dtype=np.float64).reshape(-1, 3),
            channels=tuple(self.channels),
            end_sites=np.asarray(self.end_sites, dtype=np.float64).reshape(-1, 3),
            end_site_parents=np.asarray(self.end_site_parents, dtype=np.int64),
        )


@dataclass
class _Open:
    """A ``{`` block being parsed: a joint (index >= 0) or an End Site (index -1)."""

    kind: str
    name: str
    line: int
    joint: int
    offset: tuple[float, float, float] | None = None
    channels: tuple[str, ...] | None = None


def _parse_hierarchy(header: str) -> _Hierarchy:
    tokens: list[tuple[str, int]] = [
        (tok, n) for n, line in enumerate(header.split("\n"), 1) for tok in line.split()
    ]
    if not tokens:
        raise ValueError("the BVH input has no content; expected text starting with HIERARCHY")
    if tokens[0][0] != "HIERARCHY":
        raise ValueError(
            f"line {tokens[0][1]}: expected the keyword HIERARCHY, found {tokens[0][0][:40]!r}; "
            "this is not a BVH file"
        )
    h = _Hierarchy()
    first_line: dict[str, int] = {}
    stack: list[_Open] = []
    i, n = 1, len(tokens)

    def take_name(kw_index: int) -> tuple[str, int]:
        kw, line = tokens[kw_index]
        j = kw_index + 1
        parts = []
        while j < n and tokens[j][1] == line and tokens[j][0] != "{":
            parts.append(tokens[j][0])
            j += 1
        if not parts:
            raise ValueError(f"line {line}: {kw} has no name")
        if j >= n or tokens[j][0] != "{":
            got = repr(tokens[j][0][:40]) if j < n else "the end of the hierarchy"
            raise ValueError(f"line {line}: expected '{{' after {kw} {' '.join(parts)}, got {got}")
        return " ".join(parts), j + 1

    def open_joint(kw_index: int, parent: int) -> int:
        name, nxt = take_name(kw_index)
        line = tokens[kw_index][1]
        if name in first_line:
            raise ValueError(
                f"line {line}: joint name {name!r} is used twice (first at line "
                f"{first_line[name]}); joint names must be unique or the hierarchy is ambiguous"
            )
        first_line[name] = line
        idx = len(h.names)
        h.names.append(name)
        h.lines.append(line)
        h.parents.append(parent)
        h.offsets.append((0.0, 0.0, 0.0))
        h.channels.append(())
        stack.append(_Open("joint", name, line, idx))
        return nxt

    def numbers(start: int, count: int, what: str, line: int) -> list[float]:
        out = []
        for k in range(count):
            if start + k >= n:
                raise ValueError(f"line {line}: {what} needs {count} numbers; the file ends")
            tok, tl = tokens[start + k]
            if not _NUMBER_RE.fullmatch(tok):
                raise ValueError(
                    f"line {tl}: {what} needs {count} numbers; {tok[:40]!r} is not a number"
                )
            value = float(tok)
            if not np.isfinite(value):
                raise ValueError(f"line {tl}: {what} value {tok[:40]!r} is not finite")
            out.append(value)
        return out

    while i < n:
        tok, line = tokens[i]
        if not stack:
            if tok == "ROOT":
                i = open_joint(i, -1)
            elif tok == "}":
                raise ValueError(f"line {line}: unbalanced braces: '}}' without a matching '{{'")
            else:
                raise ValueError(f"line {line}: expected ROOT or MOTION, found {tok[:40]!r}")
            continue
        top = stack[-1]
        if tok == "}":
            if top.offset is None:
                what = "End Site" if top.kind == "end" else f"joint {top.name!r}"
                raise ValueError(f"line {top.line}: {what} has no OFFSET")
            stack.pop()
            if top.kind == "end":
                h.end_sites.append(top.offset)
                h.end_site_parents.append(top.joint)
            else:
                h.offsets[top.joint] = top.offset
                h.channels[top.joint] = top.channels or ()
            i += 1
        elif tok == "OFFSET":
            if top.offset is not None:
                raise ValueError(f"line {line}: second OFFSET in {top.name!r}")
            x, y, z = numbers(i + 1, 3, "OFFSET", line)
            top.offset = (x, y, z)
            i += 4
        elif tok == "CHANNELS":
            if top.kind == "end":
                raise ValueError(f"line {line}: an End Site cannot have CHANNELS")
            if top.channels is not None:
                raise ValueError(f"line {line}: second CHANNELS in joint {top.name!r}")
            if i + 1 >= n or not _COUNT_RE.fullmatch(tokens[i + 1][0]):
                got = tokens[i + 1][0][:40] if i + 1 < n else "nothing"
                raise ValueError(f"line {line}: CHANNELS must be followed by a count, got {got!r}")
            count = int(tokens[i + 1][0])
            if count > 6:
                raise ValueError(f"line {line}: CHANNELS {count}: a joint has at most 6 channels")
            names = []
            for k in range(count):
                if i + 2 + k >= n:
                    raise ValueError(f"line {line}: CHANNELS {count} lists only {k} channel names")
                ch, cl = tokens[i + 2 + k]
                if ch not in _KNOWN_CHANNELS:
                    if ch in {"}", "JOINT", "End", "OFFSET", "CHANNELS"}:
                        raise ValueError(
                            f"line {line}: CHANNELS {count} lists only {k} channel names"
                        )
                    raise ValueError(
                        f"line {cl}: unknown channel {ch[:40]!r}; BVH channels are "
                        "Xposition Yposition Zposition Xrotation Yrotation Zrotation"
                    )
                if ch in names:
                    raise ValueError(f"line {cl}: channel {ch} appears twice in joint {top.name!r}")
                names.append(ch)
            top.channels = tuple(names)
            i += 2 + count
        elif tok == "JOINT":
            if top.kind == "end":
                raise ValueError(f"line {line}: an End Site cannot contain a JOINT; missing '}}'?")
            i = open_joint(i, top.joint)
        elif tok == "End":
            if top.kind == "end":
                raise ValueError(f"line {line}: End Site inside an End Site; missing '}}'?")
            # "End site" (lower case) is written by some exporters and read by other tools.
            if i + 2 >= n or tokens[i + 1][0].lower() != "site" or tokens[i + 2][0] != "{":
                raise ValueError(f"line {line}: expected 'End Site' followed by '{{'")
            stack.append(_Open("end", "End Site", line, top.joint))
            i += 3
        elif tok == "ROOT":
            raise ValueError(
                f"line {line}: ROOT inside {top.name!r} (opened at line {top.line}); "
                "unbalanced braces: a '}' is missing before it"
            )
        else:
            raise ValueError(f"line {line}: unexpected {tok[:40]!r} inside {top.name!r}")
    if stack:
        raise ValueError(
            f"line {stack[-1].line}: unbalanced braces: the '{{' of {stack[-1].name!r} is never "
            "closed before MOTION"
        )
    if not h.names:
        raise ValueError("the HIERARCHY is empty: it has no ROOT joint")
    return h


def _parse_motion_header(data: bytes, pos: int, motion_line: int) -> tuple[int, float, int, int]:
    """Read ``Frames:`` and ``Frame Time:``; return them and where the rows start."""
    line_no = motion_line
    frames_line = motion_line + 1
    found: list[str] = []
    while len(found) < 2:
        nl = data.find(b"\n", pos + 1)
        if nl < 0 and pos + 1 >= len(data):
            break
        end = len(data) if nl < 0 else nl
        line_no += 1
        text = _decode(data[pos + 1 : end], line_no).strip()
        pos = end
        if text:
            found.append(text)
            if len(found) == 1:
                frames_line = line_no
        if nl < 0:
            break
    if not found or not found[0].startswith("Frames:"):
        raise ValueError(
            f"line {motion_line}: MOTION must be followed by a 'Frames: <count>' line"
            + (f"; found {found[0][:40]!r}" if found else "")
        )
    count_text = found[0][len("Frames:") :].strip()
    if not _COUNT_RE.fullmatch(count_text):
        raise ValueError(f"line {frames_line}: 'Frames:' needs a whole number, got {count_text!r}")
    frames = int(count_text)
    if frames == 0:
        raise ValueError(f"line {frames_line}: 'Frames: 0'; a take needs at least one frame")
    if len(found) < 2 or not found[1].startswith("Frame Time:"):
        raise ValueError(
            f"line {frames_line + 1}: 'Frames:' must be followed by a 'Frame Time: <seconds>' line"
        )
    ft_text = found[1][len("Frame Time:") :].strip()
    if not _NUMBER_RE.fullmatch(ft_text):
        raise ValueError(f"line {line_no}: 'Frame Time:' needs a number, got {ft_text[:40]!r}")
    frame_time = float(ft_text)
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise ValueError(
            f"line {line_no}: 'Frame Time: {ft_text}' must be a positive number of seconds "
            "(e.g. 0.0333333 for 30 fps)"
        )
    return frames, frame_time, pos + 1, line_no + 1


# ----------------------------------------------------------------------------- frame values


def _extra_rows_warning(rows: int, frames: int) -> str:
    extra = rows - frames
    why = (
        " (a known exporter off-by-one)"
        if extra == 1
        else f"; the {extra} rows after them were not read"
    )
    return (
        f"the file holds {rows} frame rows but declares Frames: {frames}; "
        f"read the declared {frames}{why}"
    )


def _first_rows(chunks: list[FloatArray], frames: int) -> list[FloatArray]:
    """The chunks cut to their first ``frames`` rows in all (views, no copies)."""
    out: list[FloatArray] = []
    left = frames
    for c in chunks:
        if left <= 0:
            break
        out.append(c[:left])
        left -= out[-1].shape[0]
    return out


def _frames_to_local(
    data: bytes, start: int, frames: int, n_channels: int, first_line: int, skeleton: Skeleton
) -> tuple[FloatArray, FloatArray, int]:
    """Parse the rows from ``data[start:]`` and convert them to local rotations/translations.

    Returns them and the number of frame rows the file holds: more than ``frames`` means the
    first ``frames`` were read (the caller says so); fewer raises.

    Rows are parsed in chunks of a few MB and converted in blocks of a few thousand frames, on
    a thread per core (the C tokenizer and numpy release the GIL). Small pieces keep every
    temporary in cache; converting a 100,000-frame take in one piece was several times slower.
    """
    chunks = _fast_chunks(data, start, n_channels)
    rows = -1 if chunks is None else sum(c.shape[0] for c in chunks)
    if chunks is None or rows < frames:
        values, rows = _checked_values(data[start:], frames, n_channels, first_line, skeleton)
        chunks = [values]
    elif rows > frames:
        chunks = _first_rows(chunks, frames)
    J = skeleton.n_joints
    lay = _layout(skeleton)
    rotations = np.empty((frames, J, 4))
    translations = np.empty((frames, J, 3))
    tasks: list[tuple[FloatArray, int]] = []
    row = 0
    for values in chunks:
        for s in range(0, values.shape[0], _CONVERT_ROWS):
            tasks.append((values[s : s + _CONVERT_ROWS], row + s))
        row += values.shape[0]

    def convert(task: tuple[FloatArray, int]) -> None:
        values, at = task
        n = values.shape[0]
        _convert_into(skeleton, lay, values, rotations[at : at + n], translations[at : at + n])

    _run(convert, tasks)
    return rotations, translations, rows


def _workers(n_tasks: int) -> int:
    return max(1, min(os.cpu_count() or 1, 8, n_tasks))


def _run(fn: Callable[[Any], Any], tasks: list[Any]) -> list[Any]:
    if _workers(len(tasks)) == 1:
        return [fn(t) for t in tasks]
    with ThreadPoolExecutor(_workers(len(tasks))) as pool:
        return list(pool.map(fn, tasks))


@cache
def _pandas_reader() -> Callable[[bytes], FloatArray] | None:
    try:
        import pandas as pd
    except ImportError:  # pandas is optional: numpy's parser is the fallback
        return None

    def read(chunk: bytes) -> FloatArray:
        frame = pd.read_csv(
            io.BytesIO(chunk),
            sep=r"\s+",
            header=None,
            engine="c",
            dtype=np.float64,
            na_filter=False,  # "NA" etc. must fail (and reach the slow path), not become NaN
            low_memory=False,  # one pass per chunk: ~25% faster on small takes
        )
        return frame.to_numpy(dtype=np.float64)

    return read


def _chunk_bounds(data: bytes, start: int) -> list[tuple[int, int]]:
    """Split ``data[start:]`` at line ends into pieces of about ``_CHUNK_BYTES``."""
    bounds = []
    pos = start
    while pos < len(data):
        nl = data.find(b"\n", pos + _CHUNK_BYTES)
        end = len(data) if nl < 0 else nl + 1
        bounds.append((pos, end))
        pos = end
    return bounds


def _loadtxt_reader(chunk: bytes) -> FloatArray:
    # numpy's C text reader: no per-column objects to build, so on one small chunk it beats
    # pandas (2.6 vs 3.7 ms on a 481-frame Bandai take); it holds the GIL, so pandas keeps
    # the multi-chunk case, where its threads run in parallel.
    return np.loadtxt(io.BytesIO(chunk), dtype=np.float64, comments=None, ndmin=2)


@cache
def _compiled_reader() -> Callable[[bytes, int, int, int], FloatArray | None] | None:
    """The optional C tokenizer ``_bvhrows.c`` (built by ``make setup`` when a compiler is
    present), or ``None``. ``EMS_BVH_COMPILED=0`` turns it off, e.g. to compare the paths."""
    if os.environ.get("EMS_BVH_COMPILED", "1") == "0":
        return None
    path = Path(__file__).with_name("_bvhrows.so")
    try:
        fn = ctypes.CDLL(str(path)).emsf_parse_rows
    except (OSError, AttributeError):  # not built, or built for another platform
        return None
    fn.restype = ctypes.c_long
    fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_long]

    def read(data: bytes, start: int, end: int, n_channels: int) -> FloatArray | None:
        max_rows = data.count(b"\n", start, end) + 1
        out = np.empty((max_rows, n_channels))
        base = ctypes.cast(ctypes.c_char_p(data), ctypes.c_void_p).value or 0
        rows = fn(base + start, end - start, n_channels, out.ctypes.data, max_rows)
        return None if rows < 0 else out[:rows]

    return read


def _fast_chunks(data: bytes, start: int, n_channels: int) -> list[FloatArray] | None:
    """Rows parsed in C, per chunk; ``None`` sends the caller to the exact slow path."""
    bounds = _chunk_bounds(data, start)
    compiled = _compiled_reader()
    reader = _pandas_reader() if len(bounds) > 1 else _loadtxt_reader

    def parse(bounds: tuple[int, int]) -> FloatArray | None:
        if compiled is not None:  # checks the grammar and finiteness itself, without copies
            return compiled(data, bounds[0], bounds[1], n_channels)
        chunk = data[bounds[0] : bounds[1]]
        if chunk.isspace() or not chunk:  # isspace stops at the first digit; strip copies
            return np.empty((0, n_channels))
        values = _numpy_values(chunk, n_channels) if reader is None else reader(chunk)
        if values is None or values.ndim != 2 or values.shape[1] != n_channels:
            return None
        return values if np.isfinite(values).all() else None

    try:
        chunks = _run(parse, bounds)
    except Exception:  # any tokenizer complaint: the slow path names the exact problem
        return None
    if not chunks or any(c is None for c in chunks):
        return None
    return chunks


def _numpy_values(block: bytes, n_channels: int) -> FloatArray | None:
    """Fallback without pandas: one ``np.fromstring`` plus a vectorised row-length check."""
    a = np.frombuffer(block, dtype=np.uint8)
    filled = a > 32
    starts = np.flatnonzero(filled[1:] & ~filled[:-1]) + 1
    if a.size and filled[0]:
        starts = np.concatenate([[0], starts])
    newlines = np.flatnonzero(a == 10)
    per_line = np.diff(np.searchsorted(starts, np.concatenate([[0], newlines + 1, [a.size]])))
    per_line = per_line[per_line > 0]
    if per_line.size == 0 or np.any(per_line != n_channels):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # fromstring only *warns* when it stops at bad text
        flat = np.fromstring(block.decode("ascii"), sep=" ")
    if flat.size != per_line.size * n_channels:
        return None
    return flat.reshape(-1, n_channels)


def _channel_label(skeleton: Skeleton, column: int) -> str:
    for name, chans in zip(skeleton.names, skeleton.channels, strict=True):
        if column < len(chans):
            return f"{name} {chans[column]}"
        column -= len(chans)
    return "?"


def _checked_values(
    block: bytes, frames: int, n_channels: int, first_line: int, skeleton: Skeleton
) -> tuple[FloatArray, int]:
    """Line-by-line parse that raises the precise error the fast path could not name.

    Returns the first ``frames`` rows and the number of rows present; rows beyond the
    declared count are checked like the others (a broken one is an error) but not kept.
    """
    # Never trust Frames: for the allocation: a corrupt count must not exhaust memory.
    out = np.empty((min(frames, block.count(b"\n") + 1), n_channels))
    row = 0
    for k, raw in enumerate(block.split(b"\n")):
        line = first_line + k
        toks = raw.split()
        if not toks:
            continue
        if len(toks) != n_channels:
            raise ValueError(
                f"line {line}: frame row {row + 1} has {len(toks)} values; expected "
                f"{n_channels} (one per channel in the HIERARCHY)"
            )
        for c, tok_b in enumerate(toks):
            tok = tok_b.decode("utf-8", errors="replace")
            if not _NUMBER_RE.fullmatch(tok):
                raise ValueError(
                    f"line {line}: frame row {row + 1}, value {c + 1} "
                    f"({_channel_label(skeleton, c)}) is {tok[:40]!r}, not a number"
                )
            v = float(tok)
            if not np.isfinite(v):
                raise ValueError(
                    f"line {line}: frame row {row + 1}, value {c + 1} "
                    f"({_channel_label(skeleton, c)}) is {tok[:40]!r}, not a finite number"
                )
            if row < frames:
                out[row, c] = v
        row += 1
    if row < frames:
        raise ValueError(
            f"'Frames: {frames}' but only {row} frame rows follow (line {first_line} onwards); "
            "the file is probably truncated"
        )
    return out, row


# --------------------------------------------------------------------- channels <-> motion


@dataclass(frozen=True)
class _Layout:
    """Where each joint's channels sit in a frame row, grouped for vectorised conversion."""

    pos_joint: NDArray[np.int64]
    pos_axis: NDArray[np.int64]
    pos_col: NDArray[np.int64]
    # order -> (joint indices, (Jg, 3) column per angle, -1 where the axis has no channel)
    rot_groups: dict[str, tuple[NDArray[np.int64], NDArray[np.int64]]]


def _layout(skeleton: Skeleton) -> _Layout:
    pos_joint, pos_axis, pos_col = [], [], []
    groups: dict[str, tuple[list[int], list[list[int]]]] = {}
    col = 0
    for j, chans in enumerate(skeleton.channels):
        rot_axes: list[str] = []
        rot_cols: list[int] = []
        for ch in chans:
            if ch in POSITION_CHANNELS:
                pos_joint.append(j)
                pos_axis.append(_AXES.index(ch[0]))
                pos_col.append(col)
            else:
                rot_axes.append(ch[0])
                rot_cols.append(col)
            col += 1
        if rot_axes:
            missing = [a for a in _AXES if a not in rot_axes]
            order = "".join(rot_axes + missing)
            cols = rot_cols + [-1] * len(missing)
            groups.setdefault(order, ([], []))
            groups[order][0].append(j)
            groups[order][1].append(cols)
    return _Layout(
        pos_joint=np.asarray(pos_joint, dtype=np.int64),
        pos_axis=np.asarray(pos_axis, dtype=np.int64),
        pos_col=np.asarray(pos_col, dtype=np.int64),
        rot_groups={
            order: (np.asarray(js, dtype=np.int64), np.asarray(cs, dtype=np.int64).reshape(-1, 3))
            for order, (js, cs) in groups.items()
        },
    )


def _convert_into(
    skeleton: Skeleton,
    lay: _Layout,
    values: FloatArray,
    rotations: FloatArray,
    translations: FloatArray,
) -> None:
    """Fill ``rotations`` (n, J, 4) and ``translations`` (n, J, 3) from channel rows (n, C)."""
    n = values.shape[0]
    translations[:] = skeleton.offsets
    translations[:, lay.pos_joint, lay.pos_axis] = values[:, lay.pos_col]
    rotations[:] = (1.0, 0.0, 0.0, 0.0)  # joints without rotation channels stay at identity
    for order, (joints, cols) in lay.rot_groups.items():
        half: list[FloatArray | None] = []
        for k in range(3):
            present = cols[:, k] >= 0
            if not present.any():
                half.append(None)
                continue
            h = np.zeros((n, joints.size))
            h[:, present] = values[:, cols[present, k]]
            half.append(np.multiply(h, np.pi / 360.0, out=h))  # degrees -> half-angle radians
        quat = _euler_half_angles_to_quat(half, order)
        for comp in range(4):
            rotations[:, joints, comp] = quat[comp]


def _euler_half_angles_to_quat(half: list[FloatArray | None], order: str) -> list[FloatArray]:
    """``qA(a0) ∘ qB(a1) ∘ qC(a2)`` from half angles, as w, x, y, z component arrays.

    Same result as :func:`motionlab.rotations.from_euler` (the tests check all orders), but
    written out for three distinct axes on contiguous component arrays: most products vanish,
    and it is about three times faster, which matters when reading long takes.
    An angle of ``None`` is zero (a missing channel).
    """
    a, b, c = (_AXES.index(ch) for ch in order)
    shape = next(h.shape for h in half if h is not None)

    def cos_sin(h: FloatArray | None) -> tuple[FloatArray | float, FloatArray | float]:
        return (1.0, 0.0) if h is None else (np.cos(h), np.sin(h))

    c1, s1 = cos_sin(half[0])
    c2, s2 = cos_sin(half[1])
    c3, s3 = cos_sin(half[2])
    # qA ∘ qB for a != b: w = c1 c2, v = s1 c2 e_a + c1 s2 e_b + s1 s2 (e_a x e_b)
    sign_ab = 1.0 if (b - a) % 3 == 1 else -1.0
    third = 3 - a - b
    w = c1 * c2
    v: list[FloatArray | float] = [0.0, 0.0, 0.0]
    v[a] = s1 * c2
    v[b] = c1 * s2
    v[third] = sign_ab * (s1 * s2)
    # (w, v) ∘ (c3, s3 e_c): w' = w c3 - s3 v_c, v' = c3 v + w s3 e_c + s3 (v x e_c)
    out_w = w * c3 - s3 * v[c]
    out_v = [c3 * v[i] for i in range(3)]
    out_v[c] = out_v[c] + w * s3
    for i in range(3):
        if i != c:
            k = 3 - i - c
            sign = 1.0 if (c - i) % 3 == 1 else -1.0  # e_i x e_c = sign e_k
            out_v[k] = out_v[k] + sign * (s3 * v[i])
    return [np.broadcast_to(np.asarray(x, dtype=np.float64), shape) for x in (out_w, *out_v)]


def _local_to_channels(motion: Motion, order_of_joints: list[int]) -> tuple[FloatArray, list[str]]:
    """Channel values ``(T, C)`` in the written joint order, and a format per column."""
    skel = motion.skeleton
    T = motion.n_frames
    per_joint: dict[int, FloatArray] = {}
    lay = _layout(skel)
    for order, (joints, _cols) in lay.rot_groups.items():
        angles = rot.to_euler(motion.rotations[:, joints], order, degrees=True)
        # Curves without 360-degree wraps or branch flips (an "Euler filter"), as a curve
        # editor or a resampling tool expects. A joint with fewer than three rotation channels
        # can only take whole turns: the other branch would need the axes it lacks.
        full = np.array(
            [sum(c in ROTATION_CHANNELS for c in skel.channels[j]) == 3 for j in joints]
        )
        if full.any():
            angles[:, full] = rot.continuous_euler(angles[:, full], order, degrees=True)
        if (~full).any():
            angles[:, ~full] = np.unwrap(angles[:, ~full], axis=0, period=360.0)
        for g, j in enumerate(joints):
            per_joint[int(j)] = angles[:, g]
    columns: list[FloatArray] = []
    fmts: list[str] = []
    for j in order_of_joints:
        rot_k = 0
        for ch in skel.channels[j]:
            if ch in POSITION_CHANNELS:
                columns.append(motion.translations[:, j, _AXES.index(ch[0])])
                fmts.append(_POSITION_FMT)
            else:
                columns.append(per_joint[j][:, rot_k])
                fmts.append(_ANGLE_FMT)
                rot_k += 1
    if not columns:
        return np.zeros((T, 0)), fmts
    return np.stack(columns, axis=1), fmts


# ----------------------------------------------------------------------------------- output


def _depth_first(skel: Skeleton) -> list[int]:
    children: list[list[int]] = [[] for _ in range(skel.n_joints)]
    for j, p in enumerate(skel.parents.tolist()):
        if p >= 0:
            children[p].append(j)
    out: list[int] = []
    todo = [r for r in reversed(skel.roots)]
    while todo:
        j = todo.pop()
        out.append(j)
        todo.extend(reversed(children[j]))
    return out


def _fmt_vec(v: Any) -> str:
    return " ".join(_POSITION_FMT % float(x) for x in v)


def _hierarchy_text(skel: Skeleton) -> list[str]:
    children: list[list[int]] = [[] for _ in range(skel.n_joints)]
    for j, p in enumerate(skel.parents.tolist()):
        if p >= 0:
            children[p].append(j)
    sites: list[list[int]] = [[] for _ in range(skel.n_joints)]
    for e, p in enumerate(skel.end_site_parents.tolist()):
        sites[p].append(e)
    lines = ["HIERARCHY"]

    # An explicit stack instead of recursion: a deep chain must not hit the recursion limit.
    todo: list[tuple[str, int, int]] = [("open", r, 0) for r in reversed(skel.roots)]
    while todo:
        action, j, depth = todo.pop()
        pad = "\t" * depth
        if action == "close":
            for e in sites[j]:
                lines += [
                    f"{pad}\tEnd Site",
                    f"{pad}\t{{",
                    f"{pad}\t\tOFFSET {_fmt_vec(skel.end_sites[e])}",
                    f"{pad}\t}}",
                ]
            lines.append(f"{pad}}}")
            continue
        kw = "ROOT" if skel.parents[j] < 0 else "JOINT"
        lines += [f"{pad}{kw} {skel.names[j]}", f"{pad}{{"]
        lines.append(f"{pad}\tOFFSET {_fmt_vec(skel.offsets[j])}")
        chans = skel.channels[j]
        if chans:
            lines.append(f"{pad}\tCHANNELS {len(chans)} {' '.join(chans)}")
        todo.append(("close", j, depth))
        todo.extend(("open", c, depth + 1) for c in reversed(children[j]))
    return lines


def write_bvh(motion: Motion, path_or_file: str | os.PathLike[str] | IO[str] | None = None) -> str:
    """Write a Motion as BVH text in its skeleton's channel order; return the text.

    Joints are written depth-first (the order :func:`read_bvh` produces, so a skeleton read
    from a file is written back unchanged). Angles use 10 significant digits and positions 12,
    so a write-then-read reproduces rotations within ~1e-8 rad and translations within 1e-6.
    A joint with fewer than three rotation channels can only carry rotations about those axes;
    any other component is dropped, as the format cannot hold it.
    """
    if not isinstance(motion, Motion):
        raise ValueError(f"write_bvh needs a Motion; got {type(motion).__name__}")
    skel = motion.skeleton
    order = _depth_first(skel)
    values, fmts = _local_to_channels(motion, order)
    lines = _hierarchy_text(skel)
    lines += ["MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {motion.frame_time:.10g}"]
    body = _format_rows(values, fmts)
    text = "\n".join(lines) + "\n" + body
    if path_or_file is None:
        return text
    if isinstance(path_or_file, str | os.PathLike):
        Path(path_or_file).write_text(text, encoding="utf-8", newline="\n")
    else:
        path_or_file.write(text)
    return text


def _format_rows(values: FloatArray, fmts: list[str]) -> str:
    if values.shape[1] == 0:
        return "\n" * values.shape[0]
    row_fmt = " ".join(fmts) + "\n"
    parts = []
    for start in range(0, values.shape[0], _WRITE_CHUNK_ROWS):
        chunk = values[start : start + _WRITE_CHUNK_ROWS]
        parts.append((row_fmt * chunk.shape[0]) % tuple(chunk.ravel().tolist()))
    return "".join(parts)
