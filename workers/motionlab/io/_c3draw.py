"""The project's own C3D parsing: the parameter section, the frame count, IEEE sample data.

Three uses, none of which needs ezc3d:

* :func:`parse_parameters` reads the parameter section (for ``POINT:FRAMES`` and friends), as
  leniently as BTK: parameters running past the block count the section declares are read
  (BTK: "pointing outside the parameter section but not yet in the Data section"), and so is
  a section whose block-count byte is wrong; both are said in words.
* :func:`frame_count` derives the number of frames as ezc3d and BTK do: the parameters'
  ``POINT:FRAMES`` as far as the data section holds that many frames of the file's point and
  analog layout, not the header's last-frame word alone (Optotrak files get that word wrong).
* :func:`read_ieee` reads a whole IEEE-float file (Intel little-endian or MIPS big-endian).
  ezc3d does not read MIPS (SGI) files, so they come here; on Intel files it is the
  project's second code path, which the tests compare with ezc3d.

Everything raises ``ValueError`` in words; nothing here trusts a count before checking it
against the bytes that are there.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

BLOCK = 512
#: A parameter section may hold at most this many records (a real one has a few hundred).
_MAX_RECORDS = 20_000


@dataclass
class Header:
    """The header words this project uses, already decoded in the file's byte order."""

    endian: str
    processor: int
    param_block: int
    points: int
    analog_per_frame: int
    first: int
    last: int
    scale_negative: bool
    scale: float
    data_block: int
    analog_samples: int
    rate: float


@dataclass
class Parameters:
    """``values[GROUP][NAME]``: a list of numbers or strings, as the file stores them."""

    values: dict[str, dict[str, Any]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def get(self, group: str, name: str, default: Any = None) -> Any:
        return self.values.get(group, {}).get(name, default)

    def first_int(self, group: str, name: str) -> int | None:
        value = self.get(group, name)
        if isinstance(value, list) and value and isinstance(value[0], (int, float)):
            return int(value[0])
        return None


def read_header(data: bytes, endian: str, processor: int) -> Header:
    points, analog_per_frame, first, last = struct.unpack_from(endian + "4H", data, 2)
    data_block, analog_samples = struct.unpack_from(endian + "2H", data, 16)
    if processor == 85:
        # DEC floats: the sign is the top bit of the first 16-bit word (byte 1, little-endian);
        # the value itself is not needed here.
        scale_negative, scale, rate = bool(data[13] & 0x80), float("nan"), float("nan")
    else:
        scale, rate = struct.unpack_from(endian + "f", data, 12)[0], 0.0
        rate = struct.unpack_from(endian + "f", data, 20)[0]
        scale_negative = not scale >= 0  # negative (or NaN) scale: 4-byte float samples
    return Header(
        endian=endian,
        processor=processor,
        param_block=data[0],
        points=points,
        analog_per_frame=analog_per_frame,
        first=first,
        last=last,
        scale_negative=scale_negative,
        scale=scale,
        data_block=data_block,
        analog_samples=analog_samples,
        rate=rate,
    )


def _need(data: bytes, end: int, what: str) -> None:
    if end > len(data):
        raise ValueError(f"corrupt C3D parameter section: {what} runs past the end of the file")


def parse_parameters(data: bytes, header: Header) -> Parameters:
    """The parameter section of ``data`` (the file, or at least its parameter blocks)."""
    endian = header.endian
    start = (header.param_block - 1) * BLOCK
    _need(data, start + 4, "the section header")
    declared_blocks = data[start + 2]
    data_start = (header.data_block - 1) * BLOCK
    pos = start + 4
    groups: dict[int, str] = {}
    pending: list[tuple[int, str, Any]] = []
    out = Parameters()
    end = pos
    for _ in range(_MAX_RECORDS):
        _need(data, pos + 1, "a parameter record")
        nchars = struct.unpack_from("b", data, pos)[0]
        if nchars == 0:
            end = pos + 1
            break
        _need(data, pos + 2 + abs(nchars) + 2, "a parameter name")
        ident = struct.unpack_from("b", data, pos + 1)[0]
        if ident == 0:
            raise ValueError("corrupt C3D parameter section: a record has group id 0")
        name = data[pos + 2 : pos + 2 + abs(nchars)].decode("latin-1").strip().upper()
        off_pos = pos + 2 + abs(nchars)
        offset = struct.unpack_from(endian + "H", data, off_pos)[0]
        if ident < 0:
            groups[-ident] = name
            record_end = off_pos + 3 + (data[off_pos + 2] if off_pos + 2 < len(data) else 0)
        else:
            value, record_end = _parameter_value(data, off_pos + 2, endian, name)
            pending.append((ident, name, value))
        if offset == 0:  # the last record
            end = record_end
            break
        pos = off_pos + offset
        end = pos
        if data_start > start and pos > data_start:
            out.warnings.append(
                "the C3D parameter section points into the data section; the parameters "
                "before that point were read (as BTK does)"
            )
            break
    else:
        raise ValueError(f"corrupt C3D parameter section: more than {_MAX_RECORDS} records")
    for ident, name, value in pending:
        group = groups.get(ident)
        if group is not None:
            out.values.setdefault(group, {})[name] = value
    used_blocks = -(-(end - start) // BLOCK)
    if used_blocks > max(declared_blocks, 1):
        out.warnings.append(
            f"the C3D parameter section declares {declared_blocks} block(s) but its "
            f"parameters run over {used_blocks}; all of them were read (as BTK does)"
        )
    return out


def _parameter_value(data: bytes, pos: int, endian: str, name: str) -> tuple[Any, int]:
    """A parameter's value and where its record ends (after the description)."""
    _need(data, pos + 2, f"parameter {name}")
    kind, ndims = struct.unpack_from("bB", data, pos)
    _need(data, pos + 2 + ndims, f"parameter {name}")
    dims = list(data[pos + 2 : pos + 2 + ndims])
    pos += 2 + ndims
    size = {-1: 1, 1: 1, 2: 2, 4: 4}.get(kind)
    if size is None:
        raise ValueError(f"corrupt C3D parameter section: parameter {name} has type {kind}")
    count = int(np.prod(dims)) if dims else 1
    _need(data, pos + count * size, f"parameter {name}")
    raw = data[pos : pos + count * size]
    pos += count * size
    end = pos + 1 + (data[pos] if pos < len(data) else 0)
    if kind == -1:
        width = dims[0] if dims else 1
        text = raw.decode("latin-1")
        return [text[i : i + width].strip() for i in range(0, len(text), max(width, 1))], end
    code = {1: "B", 2: "h", 4: "f"}[kind]
    return list(struct.unpack(f"{endian}{count}{code}", raw)), end


@dataclass
class FrameCount:
    frames: int
    header_frames: int
    warning: str = ""


def frame_count(header: Header, params: Parameters | None, total: int) -> FrameCount:
    """Frames to read, derived as ezc3d and BTK derive them (see the module docstring).

    Raises ``ValueError`` when the data section holds fewer frames than both the header and
    the parameters promise (a truncated file)."""
    bytes_per = 4 if header.scale_negative else 2
    per_frame = (4 * header.points + header.analog_per_frame) * bytes_per
    first = header.first or 1
    header_frames = header.last - first + 1
    data_start = (header.data_block - 1) * BLOCK
    in_data = (total - data_start) // per_frame if per_frame else header_frames
    from_params = params.first_int("POINT", "FRAMES") if params is not None else None
    if from_params is not None and from_params <= 0:
        from_params = None  # -1 (or 0): a take longer than 16 bits; the data section decides
    declared = header_frames if from_params is None else from_params
    if from_params is None and header.last == 0xFFFF:
        # The header counts frames in 16 bits and a longer take says 65535 there by
        # convention; with no POINT:FRAMES either, the data section decides.
        declared = max(in_data, header_frames)
    if in_data < min(declared, header_frames) or in_data <= 0:
        raise ValueError(
            f"truncated C3D file: the header promises {header_frames} frames "
            f"({data_start + header_frames * per_frame} bytes) but the file has {total} bytes"
        )
    frames = min(declared, in_data)
    # The header counts frames in 16 bits: a long take says 65535 there by convention.
    if frames == header_frames or (header.last == 0xFFFF and frames > header_frames):
        return FrameCount(frames, header_frames)
    source = "POINT:FRAMES and the data section" if from_params is not None else "the data section"
    return FrameCount(
        frames,
        header_frames,
        f"the C3D header says {header_frames} frames (frames {first} to {header.last}) but "
        f"{source} hold {frames}; read {frames} (as ezc3d and BTK do)",
    )


def labels(get: Callable[[str], Any], group: str, count: int) -> tuple[str, ...]:
    """``count`` labels of a group: LABELS, then LABELS2, LABELS3... (files with more than 255
    points split them), stripped; unlabelled channels are named ``group_k``. ``get(name)`` is
    the group's parameter value (a list) or None, from whichever parser read the file."""
    out: list[str] = []
    for name in ["LABELS"] + [f"LABELS{k}" for k in range(2, 100)]:
        value = get(name)
        if len(out) >= count or not isinstance(value, (list, tuple)):
            break
        out.extend(str(v).strip() for v in value)
    out = out[:count]
    return tuple(out + [f"{group.lower()}_{k}" for k in range(len(out), count)])


def _labels(params: Parameters, group: str, count: int) -> tuple[str, ...]:
    return labels(lambda name: params.get(group, name), group, count)


def no_points_error(has_analogs: bool) -> ValueError:
    """A C3D with no 3D points, in words (ezc3d's arrays would fail to reshape)."""
    only = "analog channels only" if has_analogs else "and no analog channels either"
    return ValueError(f"this C3D has no 3D points ({only}): nothing to import as markers")


def gap_mask(xyz: np.ndarray, residual: np.ndarray | None) -> np.ndarray:
    """Frames x markers that are gaps: a negative residual (the C3D convention), a
    non-finite coordinate, or all three coordinates exactly 0 (what many writers store)."""
    gap = ~np.isfinite(xyz).all(axis=-1) | np.all(xyz == 0.0, axis=-1)
    return gap | (residual < 0) if residual is not None else gap


def _scalar(params: Parameters, group: str, name: str, default: float) -> float:
    value = params.get(group, name)
    if isinstance(value, list) and value and isinstance(value[0], (int, float)):
        return float(value[0])
    return default


def read_ieee(data: bytes, header: Header) -> dict[str, Any]:
    """The fields of a :class:`motionlab.io.c3d.MarkerData` read from an IEEE-float file."""
    params = parse_parameters(data, header)
    count = frame_count(header, params, len(data))
    n_points = header.points
    if n_points == 0:
        raise no_points_error(bool(header.analog_per_frame))
    float_data = header.scale_negative
    dtype = np.dtype(header.endian + ("f4" if float_data else "i2"))
    per_frame = 4 * n_points + header.analog_per_frame
    start = (header.data_block - 1) * BLOCK
    flat = np.frombuffer(data, dtype=dtype, count=count.frames * per_frame, offset=start)
    table = flat.reshape(count.frames, per_frame).astype(np.float64)
    points = table[:, : 4 * n_points].reshape(count.frames, n_points, 4)
    scale = abs(_scalar(params, "POINT", "SCALE", header.scale))
    xyz = points[..., :3] * (1.0 if float_data else (scale if np.isfinite(scale) else 1.0))
    residual = points[..., 3]
    xyz[gap_mask(xyz, residual)] = np.nan
    rate = _scalar(params, "POINT", "RATE", header.rate)
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"corrupt C3D file: point rate is {rate}, expected a positive number")
    units_v = params.get("POINT", "UNITS")
    units = str(units_v[0]).strip() if isinstance(units_v, list) and units_v else "mm"
    samples = max(header.analog_samples, 1)
    channels = header.analog_per_frame // samples
    if channels:
        raw = table[:, 4 * n_points : 4 * n_points + channels * samples]
        analogs = raw.reshape(count.frames * samples, channels)
        analogs = _scaled_analogs(analogs, params, channels)
        analog_labels = _labels(params, "ANALOG", channels)
        analog_rate = _scalar(params, "ANALOG", "RATE", rate * samples)
    else:
        analogs, analog_labels, analog_rate = np.zeros((0, 0)), (), 0.0
    return {
        "raw_labels": _labels(params, "POINT", n_points),
        "rate": float(rate),
        "units": units or "mm",
        "positions": np.ascontiguousarray(xyz),
        "first_frame": header.first or 1,
        "analog_labels": analog_labels,
        "analog_rate": float(analog_rate),
        "analogs": analogs,
        "warnings": tuple(params.warnings + ([count.warning] if count.warning else [])),
    }


def _scaled_analogs(raw: np.ndarray, params: Parameters, channels: int) -> np.ndarray:
    """(raw - ANALOG:OFFSET) * ANALOG:SCALE * ANALOG:GEN_SCALE, per channel (C3D spec)."""

    def per_channel(name: str, default: float) -> np.ndarray:
        value = params.get("ANALOG", name)
        out = np.full(channels, default)
        if isinstance(value, list):
            given = [float(v) for v in value[:channels] if isinstance(v, (int, float))]
            out[: len(given)] = given
        return out

    gen = _scalar(params, "ANALOG", "GEN_SCALE", 1.0)
    return np.ascontiguousarray(
        (raw - per_channel("OFFSET", 0.0)) * per_channel("SCALE", 1.0) * gen
    )
