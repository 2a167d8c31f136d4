"""C3D marker-capture reader (raw optical motion capture, dissertation 5.1.1) via ``ezc3d``.

The result is a :class:`MarkerData`: marker positions ``(T, M, 3)`` with every gap as NaN, so
later steps (gap filling, frame fitting) see missing data explicitly instead of markers sitting
at the lab origin. A point is a gap when C3D marks it invalid (negative residual) or when it is
exactly ``(0, 0, 0)``, which many exporters write for a lost marker.

The header is checked here before ``ezc3d`` sees the file: ezc3d raises assorted exception types
on bad input, and a user deserves "not a C3D file" rather than a traceback. Any remaining failure
inside ezc3d is turned into ``ValueError``.

Where ezc3d and BTK accept a common vendor quirk, so does this reader, and it says so in
``MarkerData.warnings`` (one sentence each): a header whose first frame is 0 (C3D numbers
frames from 1; ezc3d then reads the frames from 1, as here); a header whose frame count
disagrees with the parameters and the data section (Optotrak writes a wrong last frame: the
count is derived as ezc3d and BTK derive it, :func:`motionlab.io._c3draw.frame_count`); a
parameter section longer than the block count it declares (BTK reads on). MIPS (SGI,
big-endian) files, which ezc3d does not read, are read by the project's own IEEE reader
(:mod:`motionlab.io._c3draw`).

ezc3d is C++ and a fuzzer found files that pass every header check yet crash it (SIGSEGV). So
by default the file is read in a child process (``isolated=True``): a crash there becomes a
``ValueError`` here instead of taking the web server or worker down with it. It costs a process
start (about half a second), which C3D uploads can afford.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionlab.io import _c3draw

__all__ = ["MarkerData", "read_c3d", "read_c3d_bytes", "validate_c3d_header"]

FloatArray = NDArray[np.float64]

_BLOCK = 512
_PARAM_SIGNATURE = 0x50  # byte 2 of every C3D file
# Parameter-section byte 4 is 83 + processor type: 1 Intel, 2 DEC (both little-endian
# integers), 3 MIPS (big-endian).
_PROCESSORS = {84: "<", 85: "<", 86: ">"}


@dataclass(frozen=True, eq=False)
class MarkerData:
    """Marker trajectories of one C3D take.

    ``positions[t, m]`` is marker ``m`` at frame ``t`` in ``units``; NaN marks a gap.
    ``labels`` drop a ``Subject:`` prefix when that keeps them unique (Vicon writes
    ``"Nick01:LFHD"``); ``raw_labels`` are exactly as stored. ``first_frame`` is the 1-based
    frame number of row 0, as the C3D header and capture software number frames.
    ``warnings`` say what was read leniently (a vendor quirk the peer readers accept).
    """

    labels: tuple[str, ...]
    rate: float
    units: str
    positions: FloatArray
    first_frame: int
    raw_labels: tuple[str, ...] = ()
    analog_labels: tuple[str, ...] = ()
    analog_rate: float = 0.0
    analogs: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    warnings: tuple[str, ...] = ()

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_markers(self) -> int:
        return int(self.positions.shape[1])

    @property
    def gap_fraction(self) -> float:
        """Share of marker samples that are gaps (NaN)."""
        if self.positions.size == 0:
            return 0.0
        return float(np.isnan(self.positions[..., 0]).mean())

    def marker(self, label: str) -> FloatArray:
        """The ``(T, 3)`` trajectory of the marker called ``label`` (short or raw label)."""
        for names in (self.labels, self.raw_labels):
            if label in names:
                return self.positions[:, names.index(label)]
        raise ValueError(f"no marker labelled {label!r}; labels are {list(self.labels)}")


def validate_c3d_header(
    data: bytes, size: int | None = None, *, warnings: list[str] | None = None
) -> None:
    """Raise ``ValueError`` unless ``data`` (the file's first bytes) starts like a C3D file.

    ``data`` must cover the header block and the parameter-section start it points to;
    ``size`` is the whole file's length when ``data`` is only its beginning. A quirk that is
    accepted is said in ``warnings`` when a list is passed.
    """
    total = len(data) if size is None else size
    if total < 2 * _BLOCK:
        raise ValueError(
            f"not a C3D file: {total} bytes, but a C3D file has at least a 512-byte header "
            "and a 512-byte parameter block"
        )
    if data[1] != _PARAM_SIGNATURE:
        raise ValueError(
            f"not a C3D file: byte 2 is 0x{data[1]:02x}, a C3D file has 0x50 there; "
            "check that the right file was uploaded"
        )
    param_block = data[0]
    if param_block < 2 or (param_block - 1) * _BLOCK + 4 > total:
        raise ValueError(
            f"corrupt C3D header: the parameter section is said to start at block {param_block}, "
            f"outside the {total}-byte file"
        )
    start = (param_block - 1) * _BLOCK
    if len(data) < start + 4:
        raise ValueError("corrupt C3D header: the parameter section could not be read")
    processor = data[start + 3]
    if processor not in _PROCESSORS:
        raise ValueError(
            f"corrupt C3D file: processor type byte is {processor}, expected 84, 85 or 86 "
            "(Intel, DEC, MIPS)"
        )
    header = _c3draw.read_header(data, _PROCESSORS[processor], processor)
    # A common vendor quirk; ezc3d and BTK read such a file from frame 1, and so do we.
    if header.first == 0 and warnings is not None:
        warnings.append(
            "the C3D header gives the first frame as 0, but C3D numbers frames from 1; "
            "read it as starting at frame 1 (as ezc3d and BTK do)"
        )
    first = header.first or 1
    if header.last + 1 < first:
        raise ValueError(
            f"corrupt C3D header: frames run from {first} to {header.last}; the last frame is "
            "before the first"
        )
    data_block = header.data_block
    if data_block < param_block + 1 or (data_block - 1) * _BLOCK > total:
        raise ValueError(
            f"corrupt C3D header: point data is said to start at block {data_block}, outside "
            f"the {total}-byte file or before the parameters"
        )
    try:
        params: _c3draw.Parameters | None = _c3draw.parse_parameters(data, header)
    except ValueError:
        if processor == 86:  # read by the project's own reader: its parameters must parse
            raise
        params = None  # ezc3d reads parameters more ways than this parser; let it try
    count = _c3draw.frame_count(header, params, total)
    if warnings is not None:
        warnings.extend(params.warnings if params is not None else [])
        if count.warning:
            warnings.append(count.warning)


def read_c3d(path: str | os.PathLike[str], *, isolated: bool = True) -> MarkerData:
    """Read marker positions (and analog channels) of a C3D file.

    ``isolated`` (the default) runs ezc3d in a child process, so a file that crashes it is
    reported as a ``ValueError`` instead of killing this process.
    """
    p = Path(path)
    with p.open("rb") as fh:
        head = fh.read(256 * _BLOCK)  # the parameter pointer is one byte: block <= 255
        size = os.fstat(fh.fileno()).st_size
    found: list[str] = []
    validate_c3d_header(head, size, warnings=found)
    if _is_mips(head):
        return _with_warnings(_read_mips(p.read_bytes()), found)
    return _with_warnings(_read_isolated(p) if isolated else _read_validated(p), found)


def read_c3d_bytes(data: bytes, *, isolated: bool = True) -> MarkerData:
    """Read a C3D file held in memory (e.g. an upload); ezc3d needs a path, so via a temp file."""
    found: list[str] = []
    validate_c3d_header(data, warnings=found)
    if _is_mips(data):
        return _with_warnings(_read_mips(data), found)
    with tempfile.TemporaryDirectory(prefix="motionlab-c3d-") as tmp:
        path = Path(tmp) / "upload.c3d"
        path.write_bytes(data)
        return _with_warnings(_read_isolated(path) if isolated else _read_validated(path), found)


def _is_mips(data: bytes) -> bool:
    """Processor type 3 (SGI/MIPS: big-endian IEEE), once the header has been validated."""
    return data[(data[0] - 1) * _BLOCK + 3] == 86


def _read_mips(data: bytes) -> MarkerData:
    """ezc3d does not read MIPS files; the project's own IEEE reader does (pure numpy, so no
    child process is needed). The caller has validated the header."""
    header = _c3draw.read_header(data, ">", 86)
    fields = _c3draw.read_ieee(data, header)
    raw = fields.pop("raw_labels")
    return MarkerData(labels=_short_labels(raw), raw_labels=raw, **fields)


def _with_warnings(markers: MarkerData, found: list[str]) -> MarkerData:
    return replace(markers, warnings=(*markers.warnings, *found)) if found else markers


_CHILD_MEMORY_LIMIT = 8 * 1024**3  # a hostile file must not exhaust the machine either


def _child_timeout() -> float:
    """ezc3d reads a real 5 MB capture in well under a second; some garbage makes it spin."""
    return float(os.environ.get("MOTIONLAB_C3D_TIMEOUT", "60"))


_CHILD = "import sys; from motionlab.io.c3d import _child_main; _child_main(sys.argv[1:])"
_ARRAYS = ("positions", "analogs")
_FIELDS = ("labels", "rate", "units", "first_frame", "raw_labels", "analog_labels", "analog_rate")


def _limit_child() -> None:  # pragma: no cover - runs in the child before exec
    resource.setrlimit(resource.RLIMIT_AS, (_CHILD_MEMORY_LIMIT, _CHILD_MEMORY_LIMIT))


def _read_isolated(path: Path) -> MarkerData:
    package_root = str(Path(__file__).resolve().parents[2])
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [package_root, *filter(None, [os.environ.get("PYTHONPATH")])]
        ),
    }
    with tempfile.TemporaryDirectory(prefix="motionlab-c3d-out-") as tmp:
        out = Path(tmp) / "markers.npz"
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _CHILD, str(path), str(out)],
                capture_output=True,
                text=True,
                env=env,
                timeout=_child_timeout(),
                preexec_fn=_limit_child,
            )
        except subprocess.TimeoutExpired:
            raise ValueError(
                f"corrupt C3D file: the C3D reader did not finish within {_child_timeout():g} s"
            ) from None
        if proc.returncode < 0:
            raise ValueError(
                f"corrupt C3D file: the C3D reader crashed on it (signal {-proc.returncode})"
            )
        if proc.returncode != 0:
            lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
            raise ValueError(
                lines[-1]
                if proc.returncode == 2 and lines
                else f"corrupt C3D file: the reader failed ({lines[-1] if lines else ''})"
            )
        with np.load(out, allow_pickle=False) as data:
            meta = {k: data[k] for k in _FIELDS}
            arrays = {k: data[k] for k in _ARRAYS}
    return MarkerData(
        labels=tuple(str(x) for x in meta["labels"]),
        rate=float(meta["rate"]),
        units=str(meta["units"]),
        positions=arrays["positions"],
        first_frame=int(meta["first_frame"]),
        raw_labels=tuple(str(x) for x in meta["raw_labels"]),
        analog_labels=tuple(str(x) for x in meta["analog_labels"]),
        analog_rate=float(meta["analog_rate"]),
        analogs=arrays["analogs"],
    )


def _child_main(argv: list[str]) -> None:  # pragma: no cover - runs in the child process
    try:
        m = _read_validated(Path(argv[0]))
    except ValueError as exc:
        print(str(exc), file=sys.stderr)
        sys.exit(2)
    np.savez(
        argv[1],
        labels=np.array(m.labels, dtype=str),
        rate=m.rate,
        units=np.array(m.units),
        positions=m.positions,
        first_frame=m.first_frame,
        raw_labels=np.array(m.raw_labels, dtype=str),
        analog_labels=np.array(m.analog_labels, dtype=str),
        analog_rate=m.analog_rate,
        analogs=m.analogs,
    )


def _read_validated(path: Path) -> MarkerData:
    import ezc3d  # imported late: importing it loads a C++ library the BVH path never needs

    try:
        c3d = ezc3d.c3d(str(path), extract_forceplat_data=False)
    except Exception as exc:  # ezc3d raises RuntimeError, IndexError, ... on bad content
        raise ValueError(f"corrupt C3D file: {_in_words(exc)}") from None
    try:
        return _to_marker_data(c3d)
    except (KeyError, IndexError, TypeError) as exc:
        raise ValueError(f"corrupt C3D file: missing or malformed parameter ({exc})") from None


#: ezc3d messages that speak C++ or of its own API rather than of the file.
_INTERNAL_WORDS = ("::", "std", "iostream", "bad_alloc", "ignore this error", "method is trying")


def _in_words(exc: BaseException) -> str:
    """What ezc3d's refusal says, when it says it of the file; else a plain sentence."""
    text = str(exc).strip()
    if isinstance(exc, MemoryError) or "bad_alloc" in text:
        return "its counts ask for more memory than any capture needs"
    if "not standard" in text:
        return "its parameter section is not laid out as the C3D standard says"
    if not text or any(word in text for word in _INTERNAL_WORDS) or len(text) > 200:
        return "its parameter section or data could not be read"
    return f"the C3D reader could not read it ({text})"


def _param(params: dict[str, Any], group: str, name: str, default: Any = None) -> Any:
    try:
        return params[group][name]["value"]
    except KeyError:
        return default


def _labels(params: dict[str, Any], group: str, count: int) -> tuple[str, ...]:
    return _c3draw.labels(lambda name: _param(params, group, name), group, count)


def _short_labels(raw: tuple[str, ...]) -> tuple[str, ...]:
    short = tuple(label.rsplit(":", 1)[-1] for label in raw)
    return short if len(set(short)) == len(short) else raw


def _to_marker_data(c3d: Any) -> MarkerData:
    params = c3d["parameters"]
    header = c3d["header"]
    points = np.asarray(c3d["data"]["points"], dtype=np.float64)  # (4, M, T)
    n_markers = points.shape[1] if points.ndim == 3 else 0
    if n_markers == 0:
        analog_shape = np.asarray(c3d["data"]["analogs"]).shape
        raise _c3draw.no_points_error(len(analog_shape) == 3 and analog_shape[1] > 0)
    xyz = np.ascontiguousarray(points[:3].transpose(2, 1, 0))  # (T, M, 3)
    residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=np.float64)
    per_point = residuals.reshape(n_markers, -1).T if residuals.size == xyz[..., 0].size else None
    xyz[_c3draw.gap_mask(xyz, per_point)] = np.nan
    rate = float(header["points"]["frame_rate"])
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"corrupt C3D file: point rate is {rate}, expected a positive number")
    units_v = _param(params, "POINT", "UNITS", ["mm"])
    units = str(units_v[0]).strip() if len(units_v) else "mm"
    raw = _labels(params, "POINT", n_markers)
    analogs = np.asarray(c3d["data"]["analogs"], dtype=np.float64)
    if analogs.ndim == 3 and analogs.shape[1] > 0:
        analog_data = np.ascontiguousarray(analogs[0].T)  # (samples, channels)
        analog_labels = _labels(params, "ANALOG", analog_data.shape[1])
        analog_rate = float(header["analogs"]["frame_rate"])
    else:
        analog_data, analog_labels, analog_rate = np.zeros((0, 0)), (), 0.0
    return MarkerData(
        labels=_short_labels(raw),
        rate=rate,
        units=units or "mm",
        positions=xyz,
        first_frame=int(header["points"]["first_frame"]) + 1,  # ezc3d reports it 0-based
        raw_labels=raw,
        analog_labels=analog_labels,
        analog_rate=analog_rate,
        analogs=analog_data,
    )
