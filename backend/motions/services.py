"""Writes to the motion database. Keyword-only, typed, atomic.

The order of every write is: parse and validate everything in memory, write the arrays to
media storage under a fresh folder, then create the rows in one transaction; if the transaction
fails the folder is removed. So a bad file creates no row and no file, and a failing disk
creates no row.
"""

from __future__ import annotations

import contextvars
import errno
import hashlib
import io
import json
import logging
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from django.db import transaction
from django.db.models import ProtectedError

from common import parsers as client_json
from common.errors import ServiceError
from common.roles import ADMIN, RESEARCHER, has_role, role_names
from motionlab import io as mio
from motionlab import kinematics
from motionlab.io import asfamc as asfamc_io
from motionlab.io import trc as trc_io
from motionlab.spine.markersets import vertical_axis

from . import frames, storage
from .models import CaptureSession, MarkerData, Performer, Segment, Skeleton, Take
from .selectors import find_performer

log = logging.getLogger(__name__)

BVH_EXTENSIONS = (".bvh",)
C3D_EXTENSIONS = (".c3d",)
TRC_EXTENSIONS = (".trc",)
#: An AMC (motion) is read with its ASF (skeleton): two files, one take.
AMC_EXTENSIONS = (".amc",)
ASF_EXTENSIONS = (".asf",)


class StorageUnavailable(ServiceError):
    """Media storage cannot take the file: full (507) or not writable (503)."""

    @classmethod
    def from_os_error(cls, exc: OSError) -> StorageUnavailable:
        if exc.errno == errno.ENOSPC:
            return cls(
                "media storage is full; nothing was saved",
                code="insufficient_storage",
                status_code=507,
            )
        return cls(
            f"media storage is not writable ({exc.strerror or exc}); nothing was saved",
            code="storage_unavailable",
            status_code=503,
        )

    @classmethod
    def for_read(cls, exc: OSError) -> StorageUnavailable:
        """Media storage (an object store) cannot be read right now."""
        return cls(
            f"media storage cannot be read right now ({exc.strerror or exc}); try again shortly",
            code="storage_unavailable",
            status_code=503,
        )


@dataclass
class TakeMeta:
    """Descriptive fields a user (or a sidecar file) gives for a new take."""

    name: str = ""
    performer: str | None = None
    session: str | None = None
    content: str = ""
    style: str = ""
    #: "" when nobody said: neutral, unless a Bandai Namco sidecar's style names one
    #: (:data:`STYLE_INTENSITY`).
    intensity: str = ""
    labels: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> None:
        limits = {
            "performer": Performer._meta.get_field("name").max_length,
            "session": CaptureSession._meta.get_field("name").max_length,
            "content": Take._meta.get_field("content").max_length,
            "style": Take._meta.get_field("style").max_length,
        }
        for key, most in limits.items():
            value = getattr(self, key) or ""
            if most is not None and len(str(value)) > most:
                raise ServiceError.invalid_file(
                    f"{key} is longer than {most} characters", field=key
                )
        if self.intensity and self.intensity not in Take.Intensity.values:
            allowed = ", ".join(Take.Intensity.values)
            raise ServiceError.invalid_file(
                f"intensity must be one of {allowed}, not {self.intensity!r}", field="intensity"
            )
        # An id must name a performer now, before any file is parsed or written.
        find_performer(self.performer)


# ---------------------------------------------------------------------------- skeletons


def offsets_in_use(skel: kinematics.Skeleton) -> np.ndarray:
    """The skeleton's offsets with every component a position channel replaces set to 0.

    Position channels replace the offset (:mod:`motionlab.io.bvh`), so a take's root OFFSET
    (Bandai Namco files hold each capture's start place there, metres apart) or any joint's
    offset under six channels says nothing about the rig.
    """
    offsets = np.array(skel.offsets, dtype=np.float64).reshape(-1, 3)
    for j, channels in enumerate(skel.channels):
        for axis, name in enumerate(kinematics.POSITION_CHANNELS):
            if name in channels:
                offsets[j, axis] = 0.0
    return offsets


def skeleton_signature(skel: kinematics.Skeleton) -> str:
    """The hash that makes identical rigs share one :class:`Skeleton` row.

    Names, parents, channels, end sites and the offsets in use (:func:`offsets_in_use`):
    two files of one rig whose only difference is an offset their position channels replace
    share a row, so jobs that need "one skeleton" (interpolate, band_mix, timenorm) take them.
    """
    h = hashlib.sha256()
    h.update(json.dumps([list(skel.names), [int(p) for p in skel.parents]]).encode())
    h.update(json.dumps([list(c) for c in skel.channels]).encode())
    h.update(np.round(offsets_in_use(skel), 9).tobytes())
    h.update(np.round(np.asarray(skel.end_sites, dtype=np.float64), 9).tobytes())
    h.update(np.asarray(skel.end_site_parents, dtype=np.int64).tobytes())
    return h.hexdigest()


def get_or_create_skeleton(*, skeleton: kinematics.Skeleton, name: str = "") -> Skeleton:
    sig = skeleton_signature(skeleton)
    existing = Skeleton.objects.filter(signature=sig).first()
    if existing:
        return existing
    rig = ""
    detect = getattr(kinematics, "detect_rig", None)
    if detect is not None:
        rig = detect(skeleton) or ""
    row, _ = Skeleton.objects.get_or_create(
        signature=sig,
        defaults={
            "name": (name or (skeleton.names[0] if skeleton.names else "skeleton"))[
                : Skeleton._meta.get_field("name").max_length
            ],
            "joint_names": list(skeleton.names),
            "parents": [int(p) for p in skeleton.parents],
            "offsets": np.asarray(skeleton.offsets, dtype=float).tolist(),
            "channels": [list(c) for c in skeleton.channels],
            "end_sites": np.asarray(skeleton.end_sites, dtype=float).reshape(-1, 3).tolist(),
            "end_site_parents": [int(p) for p in skeleton.end_site_parents],
            "rig": rig,
        },
    )
    return row


def skeleton_from_row(row: Skeleton) -> kinematics.Skeleton:
    return kinematics.Skeleton(
        names=tuple(row.joint_names),
        parents=np.asarray(row.parents, dtype=np.int64),
        offsets=np.asarray(row.offsets, dtype=np.float64).reshape(-1, 3),
        channels=tuple(tuple(c) for c in row.channels),
        end_sites=np.asarray(row.end_sites, dtype=np.float64).reshape(-1, 3),
        end_site_parents=np.asarray(row.end_site_parents, dtype=np.int64),
    )


# ---------------------------------------------------------------------------- arrays


def motion_arrays(motion: kinematics.Motion) -> dict[str, np.ndarray]:
    """Rotations, plus translations only of joints whose translation varies (position channels)."""
    moving = [
        j for j, ch in enumerate(motion.skeleton.channels) if any("position" in c for c in ch)
    ]
    return {
        "rotations": np.ascontiguousarray(motion.rotations, dtype=np.float64),
        "translation_joints": np.asarray(moving, dtype=np.int64),
        "translations": np.ascontiguousarray(motion.translations[:, moving], dtype=np.float64),
    }


def load_motion(take: Take) -> kinematics.Motion:
    if take.kind != Take.Kind.SKELETON or take.skeleton is None:
        raise ValueError(f"take {take.pk} has no skeleton (it holds markers only)")
    skel = skeleton_from_row(take.skeleton)
    arrays = storage.read_arrays(take.data_path)
    rotations = arrays["rotations"]
    translations = np.broadcast_to(skel.offsets, (rotations.shape[0], skel.n_joints, 3)).copy()
    moving = arrays["translation_joints"]
    if moving.size:
        translations[:, moving] = arrays["translations"]
    return kinematics.Motion(
        skeleton=skel, frame_time=1.0 / take.fps, rotations=rotations, translations=translations
    )


def load_markers(take: Take) -> np.ndarray:
    return storage.read_arrays(take.data_path)["markers"]


# ---------------------------------------------------------------------------- parsing


#: Styles of the Bandai Namco datasets that are intensity levels of one movement, as the
#: datasets' notes put them (``../shared/data/bandai-namco-motiondataset-2``: "low- vs
#: high-intensity takes of the same movement: active vs exhausted, with normal in between";
#: dataset-1 holds ``active`` and ``normal`` too). Every other style (happy, proud, tired,
#: elderly, ...) is a manner, not a level, and stays neutral.
STYLE_INTENSITY = {
    "active": Take.Intensity.HIGH,
    "exhausted": Take.Intensity.LOW,
    "normal": Take.Intensity.NEUTRAL,
}


def intensity_of_style(style: str) -> str | None:
    """The intensity a Bandai Namco style stands for (:data:`STYLE_INTENSITY`), else None."""
    return STYLE_INTENSITY.get(style.strip().lower())


def _read_sidecar(path: Path) -> dict[str, Any]:
    """The Bandai Namco layout: ``x.json`` beside ``x.bvh`` with label indices into cfg/*.txt.

    Returns ``content`` and ``style`` when the file names them, and ``intensity`` when the
    style is an intensity level (:data:`STYLE_INTENSITY`)."""
    sidecar = path.with_suffix(".json")
    if not sidecar.is_file():
        return {}
    try:
        data = client_json.loads(sidecar.read_text())  # bounded nesting: never RecursionError
    except (OSError, ValueError) as exc:
        log.warning("ignoring unreadable sidecar %s: %s", sidecar, exc)
        return {}
    if not isinstance(data, dict):
        return {}
    out: dict[str, Any] = {}
    for key in ("content", "style"):
        value = data.get(key)
        if isinstance(value, int):
            value = _label_from_cfg(path, key, value)
        if isinstance(value, str) and value:
            out[key] = value
    intensity = intensity_of_style(out.get("style", ""))
    if intensity is not None:
        out["intensity"] = intensity
    return out


def _label_from_cfg(path: Path, key: str, index: int) -> str | None:
    for folder in (path.parent, path.parent.parent):
        cfg = folder / "cfg" / f"{key}_label.txt"
        if cfg.is_file():
            lines = [ln.strip() for ln in cfg.read_text().splitlines() if ln.strip()]
            if 0 <= index < len(lines):
                return re.sub(r"^dataset-\d+_", "", lines[index])
    return None


#: Joints a BVH skeleton may have. A 5,001-joint chain in a 379 KB upload exported as 63 MB.
MAX_BVH_JOINTS = 1000


#: Said on every ASF/AMC take: the format stores no frame rate.
AMC_RATE_WARNING = "the AMC has no frame rate; read at 120 Hz (the CMU database's rate)"


def parse_motion_bytes(
    data: bytes,
    filename: str,
    *,
    warnings: list[str] | None = None,
    asf: tuple[bytes, str] | None = None,
) -> tuple[str, Any]:
    """Parse an uploaded file by its extension; a ServiceError says why one cannot be read.

    An ``.amc`` needs its skeleton: ``asf`` is the ``.asf`` file's bytes and name.
    What the reader accepted leniently (a vendor quirk) is appended to ``warnings``, one
    sentence each, when a list is passed."""
    ext = Path(filename).suffix.lower()
    if not data:
        raise ServiceError.invalid_file("the file is empty")
    if ext in ASF_EXTENSIONS:
        raise ServiceError.invalid_file(
            f"{filename}: an .asf holds a skeleton without motion; upload its .amc as the file "
            "and the .asf beside it (the asf field)"
        )
    if asf is not None and ext not in AMC_EXTENSIONS:
        raise ServiceError.invalid_file(
            f"{asf[1]}: a skeleton (the asf field) goes with an .amc motion file only, and "
            f"{filename} is not one",
            field="asf",
        )
    try:
        if ext in BVH_EXTENSIONS:
            motion = mio.read_bvh(data, warnings=warnings)
            if motion.n_joints > MAX_BVH_JOINTS:
                raise ServiceError.invalid_file(
                    f"{filename}: {motion.n_joints} joints; a skeleton may have at most "
                    f"{MAX_BVH_JOINTS} (the largest production rigs, with fingers and face, "
                    "have a few hundred)"
                )
            return "bvh", motion
        if ext in C3D_EXTENSIONS:
            markers = mio.read_c3d_bytes(data)
            if warnings is not None:
                warnings.extend(markers.warnings)
            return "c3d", markers
        if ext in TRC_EXTENSIONS:
            return "trc", trc_io.parse_trc_bytes(data, warnings=warnings)
        if ext in AMC_EXTENSIONS:
            if asf is None or not asf[0]:
                raise ServiceError.invalid_file(
                    f"{filename}: an .amc holds motion only; send its skeleton, the .asf file, "
                    "with it (the asf field)",
                    field="asf",
                )
            if Path(asf[1]).suffix.lower() not in ASF_EXTENSIONS:
                raise ServiceError.invalid_file(
                    f"{asf[1]}: the skeleton of an .amc must be an .asf file", field="asf"
                )
            try:
                motion = asfamc_io.parse_asf_amc(
                    asf[0], data, asf_name=Path(asf[1]).name, amc_name=Path(filename).name
                )
            except ValueError as exc:  # the reader names the file (the ASF's or the AMC's)
                raise ServiceError.invalid_file(str(exc)) from exc
            if warnings is not None:
                warnings.append(AMC_RATE_WARNING)
            return "amc", motion
    except ServiceError:
        raise
    except (ValueError, UnicodeDecodeError) as exc:
        raise ServiceError.invalid_file(f"{filename}: {exc}") from exc
    raise ServiceError.invalid_file(
        f"{filename}: unsupported file type {ext or '(none)'}; use .bvh, .c3d, .trc or "
        ".amc with its .asf"
    )


# ---------------------------------------------------------------------------- creation


def _performer(value: str | int | None) -> Performer | None:
    """The performer ``value`` names (:func:`find_performer`); a new name makes one."""
    performer = find_performer(value)
    text = "" if value is None else str(value).strip()
    if performer is None and text:
        performer, _ = Performer.objects.get_or_create(name=text)
    return performer


def _session(name: str | None, performer: Performer | None) -> CaptureSession | None:
    if not name:
        return None
    session, _ = CaptureSession.objects.get_or_create(name=name.strip(), performer=performer)
    return session


def link_take(take: Take, **names: str | None) -> None:
    """Set a take's ``performer`` (an id, or a name: :func:`find_performer`) and/or
    ``session`` (a name), as an upload names them (a new name makes one; a session belongs to
    the take's performer); an empty value unlinks. Not saved."""
    if "performer" in names:
        take.performer = _performer(names["performer"])
    if "session" in names:
        take.session = _session(names["session"], take.performer)


#: The take folders written inside the innermost :func:`atomic_takes` block, if any.
_PENDING_DIRS: contextvars.ContextVar[list[str] | None] = contextvars.ContextVar(
    "ems_pending_take_dirs", default=None
)


@contextmanager
def atomic_takes() -> Iterator[None]:
    """A transaction for several takes at once (a generated family): if it rolls back, at
    its end or at commit (SQLite and PostgreSQL check foreign keys then), the folders of
    the takes created inside it are removed too, so no file outlives its row.

    Use it as the outermost transaction (nested in another ``atomic_takes`` is fine: the
    outer one takes over the folders). Inside a plain ``transaction.atomic()`` the real
    commit happens outside it, where a rollback cannot be seen, so the guarantee holds
    only for failures inside the block."""
    created: list[str] = []
    parent = _PENDING_DIRS.get()
    token = _PENDING_DIRS.set(created)
    try:
        with transaction.atomic():
            yield
    except BaseException:
        for take_dir in created:
            storage.remove_take_dir(take_dir)
        raise
    finally:
        _PENDING_DIRS.reset(token)
    if parent is not None:  # still inside an outer block that may roll back
        parent.extend(created)


def _store_then_create(arrays: dict[str, np.ndarray], create: Any) -> Take:
    take_dir = storage.new_take_dir()
    try:
        try:
            nbytes = storage.write_arrays(take_dir, arrays)
        except OSError as exc:
            raise StorageUnavailable.from_os_error(exc) from exc
        with transaction.atomic():
            take = create(take_dir, nbytes)
    except BaseException:
        storage.remove_take_dir(take_dir)
        raise
    pending = _PENDING_DIRS.get()
    if pending is not None:
        pending.append(take_dir)
    return take


def create_take_from_motion(
    *,
    motion: kinematics.Motion,
    meta: TakeMeta,
    source: str = Take.Source.CAPTURED,
    provenance: dict[str, Any] | None = None,
    file_format: str = "",
    original_filename: str = "",
    file_sha256: str = "",
    source_takes: list[Take] | None = None,
    source_job: Any = None,
    created_by: Any = None,
) -> Take:
    meta.validate()
    if motion.n_frames < 1:
        raise ServiceError.invalid_file("the motion has no frames")
    arrays = motion_arrays(motion)

    def create(take_dir: str, nbytes: int) -> Take:
        performer = _performer(meta.performer)
        take = Take.objects.create(
            name=meta.name or original_filename or "take",
            kind=Take.Kind.SKELETON,
            skeleton=get_or_create_skeleton(skeleton=motion.skeleton, name=meta.name),
            performer=performer,
            session=_session(meta.session, performer),
            fps=float(motion.fps),
            frame_count=motion.n_frames,
            joint_count=motion.n_joints,
            content=meta.content,
            style=meta.style,
            intensity=meta.intensity or Take.Intensity.NEUTRAL,
            labels=meta.labels,
            source=source,
            provenance=provenance or {},
            source_job=source_job,
            file_format=file_format,
            original_filename=original_filename,
            file_sha256=file_sha256,
            data_path=take_dir,
            data_bytes=nbytes,
            created_by=created_by,
        )
        if source_takes:
            take.source_takes.set(source_takes)
        return take

    take = _store_then_create(arrays, create)
    _precompute_frames(take, motion)
    return take


def create_take_from_markers(
    *,
    markers: Any,
    meta: TakeMeta,
    original_filename: str = "",
    file_sha256: str = "",
    created_by: Any = None,
    provenance: dict[str, Any] | None = None,
    source: str = Take.Source.CAPTURED,
    source_takes: list[Take] | None = None,
    source_job: Any = None,
    file_format: str = "c3d",
) -> Take:
    meta.validate()
    positions = np.asarray(markers.positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[0] < 1:
        raise ServiceError.invalid_file(f"the {file_format.upper()} file holds no marker frames")
    gap_fraction = float(np.isnan(positions[..., 0]).mean()) if positions.size else 0.0

    def create(take_dir: str, nbytes: int) -> Take:
        performer = _performer(meta.performer)
        take = Take.objects.create(
            name=meta.name or original_filename or "markers",
            kind=Take.Kind.MARKERS,
            performer=performer,
            session=_session(meta.session, performer),
            fps=float(markers.rate),
            frame_count=positions.shape[0],
            joint_count=positions.shape[1],
            content=meta.content,
            style=meta.style,
            intensity=meta.intensity or Take.Intensity.NEUTRAL,
            labels=meta.labels,
            source=source,
            provenance=provenance or {},
            source_job=source_job,
            file_format=file_format,
            original_filename=original_filename,
            file_sha256=file_sha256,
            data_path=take_dir,
            data_bytes=nbytes,
            created_by=created_by,
        )
        MarkerData.objects.create(
            take=take,
            labels=list(markers.labels),
            rate=float(markers.rate),
            units=str(getattr(markers, "units", "mm") or "mm"),
            marker_count=positions.shape[1],
            gap_fraction=gap_fraction,
        )
        if source_takes:
            take.source_takes.set(source_takes)
        return take

    take = _store_then_create({"markers": positions}, create)
    _precompute_frames(take, None)
    return take


def _precompute_frames(take: Take, motion: kinematics.Motion | None) -> None:
    """The viewer stream, computed now when possible; the frames endpoint retries lazily."""
    try:
        ensure_frames(take=take, motion=motion)
    except OSError as exc:
        log.warning("frames of take %s not precomputed: %s", take.pk, exc)


def import_motion_bytes(
    *,
    data: bytes,
    filename: str,
    meta: TakeMeta,
    sidecar_from: Path | None = None,
    created_by: Any = None,
    allow_duplicate: bool = False,
    asf: tuple[bytes, str] | None = None,
    warnings: Sequence[str] = (),
) -> Take:
    """Parse and store one BVH, C3D or TRC file, or an AMC with its ASF (``asf``: bytes and
    name). Raises ServiceError for a file that is not valid, and 409 ``duplicate_take`` for
    bytes already stored as a take (:func:`check_duplicate`) unless ``allow_duplicate``."""
    meta.validate()
    digest = upload_digest(data, asf)
    if not allow_duplicate:
        check_duplicate(digest, filename)
    import_warnings: list[str] = list(warnings)  # the caller's (how the files were paired)
    kind, parsed = parse_motion_bytes(data, filename, warnings=import_warnings, asf=asf)
    noted: dict[str, Any] = {}
    if import_warnings:
        # Said in the take itself (and so in the upload response), as the peer readers warn.
        noted["import_warnings"] = import_warnings
    if sidecar_from is not None and kind == "bvh":
        sidecar = _read_sidecar(sidecar_from)
        filled = [key for key in sidecar if not getattr(meta, key)]
        for key in filled:
            setattr(meta, key, sidecar[key])
        if "intensity" in filled:
            # Said in the take itself, so whoever trains on it sees where the level came from.
            noted["intensity_from_style"] = {
                "style": sidecar["style"],
                "intensity": meta.intensity,
                "rule": "Bandai Namco style (motions.services.STYLE_INTENSITY)",
            }
    # The name columns hold 255 characters (SQLite would store more, PostgreSQL would refuse):
    # a longer file name is shortened, keeping its extension, rather than failing the import.
    original_filename = _fit_filename(Path(filename).name)
    meta.name = (meta.name or Path(original_filename).stem)[:_NAME_MAX]
    if kind in ("bvh", "amc"):
        # BVH carries no unit; a body's size tells cm from m from mm (else the viewer says
        # "file units" and cannot scale the take beside a C3D capture in mm).
        ranges = kinematics.AMC_HEIGHT_RANGES if kind == "amc" else kinematics.HUMAN_HEIGHT_RANGES
        unit = kinematics.infer_length_unit(parsed, ranges=ranges)
        provenance: dict[str, Any] = {"units": unit, "units_inferred": True} if unit else {}
        if asf is not None:
            provenance["skeleton_file"] = _fit_filename(Path(asf[1]).name)
        return create_take_from_motion(
            motion=parsed,
            meta=meta,
            provenance={**provenance, **noted} or None,
            file_format=kind,
            original_filename=original_filename,
            file_sha256=digest,
            created_by=created_by,
        )
    return create_take_from_markers(
        markers=parsed,
        meta=meta,
        original_filename=original_filename,
        file_sha256=digest,
        created_by=created_by,
        provenance=noted or None,
        file_format=kind,
    )


def upload_digest(data: bytes, asf: tuple[bytes, str] | None = None) -> str:
    """The sha256 a take keeps of its source: the file's bytes (an AMC's with its ASF's)."""
    digest = hashlib.sha256(data)
    if asf is not None:
        digest.update(b"\0asf\0" + asf[0])
    return digest.hexdigest()


class DuplicateTake(ServiceError):
    """The bytes of an upload are those of a stored take (409, naming it)."""

    status_code = 409
    default_code = "duplicate_take"

    def __init__(self, take: Take, filename: str) -> None:
        self.take_id = take.pk
        super().__init__(
            f"{Path(filename).name}: the same bytes are already stored as take {take.pk} "
            f"({take.name!r}); pass allow_duplicate=true to import them again",
            fields={"file": [f"identical to take {take.pk}"], "take": [take.pk]},
        )


def check_duplicate(digest: str, filename: str) -> None:
    """Raise :class:`DuplicateTake` when a take was imported from bytes of this sha256.

    Takes stored before the hash was kept (and generated takes) have none and match nothing.
    Two uploads of one file at the same instant may both pass: this is a check, not a
    constraint, since ``allow_duplicate`` stores the same bytes twice on purpose."""
    first = Take.objects.filter(file_sha256=digest).order_by("pk").first()
    if first is not None:
        raise DuplicateTake(first, filename)


_NAME_MAX = Take._meta.get_field("name").max_length or 255
_FILENAME_MAX = Take._meta.get_field("original_filename").max_length or 255


def _fit_filename(name: str) -> str:
    if len(name) <= _FILENAME_MAX:
        return name
    suffix = Path(name).suffix[:16]
    return name[: _FILENAME_MAX - len(suffix)] + suffix


def import_motion_path(
    *, path: Path, meta: TakeMeta, created_by: Any = None, allow_duplicate: bool = False
) -> Take:
    asf = None
    paired: list[str] = []
    if path.suffix.lower() in AMC_EXTENSIONS:
        skeleton, by_name = asf_for(path)
        if skeleton is None:
            raise ServiceError.invalid_file(
                f"{path.name}: no .asf skeleton beside it (looked for {path.stem}.asf, the "
                "part of the name before '_' (CMU: 01_02.amc -> 01.asf), or a folder's only .asf)"
            )
        if not by_name:
            paired.append(
                f"no .asf is named like {path.name}; paired it with {skeleton.name}, the only "
                ".asf in its folder"
            )
        asf = (skeleton.read_bytes(), skeleton.name)
    return import_motion_bytes(
        data=path.read_bytes(),
        filename=path.name,
        meta=meta,
        sidecar_from=path,
        created_by=created_by,
        allow_duplicate=allow_duplicate,
        asf=asf,
        warnings=paired,
    )


def asf_for(amc: Path) -> tuple[Path | None, bool]:
    """The ASF of an AMC in a folder and whether its name matched: same stem, else the stem
    before ``_`` (CMU's ``01_02.amc`` with ``01.asf``), else the folder's only ``.asf``
    (matched by name: False, and the import says so)."""
    by_stem = _asfs_in(amc.parent)
    for stem in (amc.stem.lower(), amc.stem.lower().split("_", 1)[0]):
        if stem in by_stem:
            return by_stem[stem], True
    return (next(iter(by_stem.values())), False) if len(by_stem) == 1 else (None, False)


def _asfs_in(folder: Path) -> dict[str, Path]:
    """The ``.asf`` files of a folder by lower-case stem, listed once per folder state (a
    CMU subject folder holds one ASF and dozens of AMCs)."""
    try:
        stamp = folder.stat().st_mtime_ns
    except OSError:
        return {}
    cached = _ASF_LISTINGS.get(folder)
    if cached is None or cached[0] != stamp:
        asfs = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in ASF_EXTENSIONS]
        cached = (stamp, {p.stem.lower(): p for p in sorted(asfs)})
        if len(_ASF_LISTINGS) > 256:
            _ASF_LISTINGS.clear()
        _ASF_LISTINGS[folder] = cached
    return cached[1]


_ASF_LISTINGS: dict[Path, tuple[int, dict[str, Path]]] = {}


# ---------------------------------------------------------------------------- frames


def inherited_units(sources: list[Take]) -> dict[str, str]:
    """``{"units": u}`` for a take generated from ``sources`` that all share known units ``u``.

    Generated motions keep their sources' coordinates, so they keep their length unit too;
    without it the viewer cannot scale them like their sources and draws the two side by side
    at different sizes. Empty when the sources disagree or do not know theirs.
    """
    units = {str(t.provenance.get("units") or "") for t in sources}
    if len(units) != 1 or "" in units or "unknown" in units:
        return {}
    return {"units": units.pop()}


def backfill_bvh_units() -> int:
    """Give BVH takes imported before units were inferred the unit their body size tells.

    :func:`import_motion_bytes` stores ``kinematics.infer_length_unit``'s answer for every new
    BVH file; older takes read "file units" in the viewer and could not be scaled beside C3D
    captures. Takes whose size names no unit are left alone. Rewrites the frame streams of
    the takes it changes; returns how many.
    """
    fixed = 0
    todo = Take.objects.filter(kind=Take.Kind.SKELETON, file_format="bvh")
    for take in todo.exclude(provenance__has_key="units"):
        unit = kinematics.infer_length_unit(load_motion(take))
        if unit is None:
            continue
        take.provenance = {**take.provenance, "units": unit, "units_inferred": True}
        Take.objects.filter(pk=take.pk).update(provenance=take.provenance)
        ensure_frames(take=take, force=True)
        fixed += 1
    return fixed


def backfill_generated_units() -> int:
    """Give generated takes stored without a unit their sources' (:func:`inherited_units`).

    Takes generated before units were inherited are drawn at the wrong scale beside their
    sources; this sets the unit and rewrites their frame streams. Returns how many changed.
    """
    fixed = 0
    for take in Take.objects.filter(source=Take.Source.GENERATED).prefetch_related("source_takes"):
        if take.provenance.get("units"):
            continue
        units = inherited_units(list(take.source_takes.all()))
        if not units:
            continue
        take.provenance = {**take.provenance, **units}
        Take.objects.filter(pk=take.pk).update(provenance=take.provenance)
        ensure_frames(take=take, force=True)
        fixed += 1
    return fixed


def world_points(take: Take, motion: kinematics.Motion | None = None) -> tuple[dict, np.ndarray]:
    """World positions of all drawable points (joints then End Sites) and their description."""
    if take.kind == Take.Kind.MARKERS:
        positions = load_markers(take)
        labels = list(take.markers.labels)
        meta = {
            "names": labels,
            "parents": [-1] * len(labels),
            "end_site": [False] * len(labels),
            "units": take.markers.units,
            "up": vertical_axis(labels, positions),
        }
        return meta, positions
    motion = motion or load_motion(take)
    positions = kinematics.motion_world_positions(motion, include_end_sites=True)
    skel = motion.skeleton
    n_end = len(skel.end_site_parents)
    meta = {
        "names": list(skel.names) + [f"{skel.names[p]}_end" for p in skel.end_site_parents],
        "parents": [int(p) for p in skel.parents] + [int(p) for p in skel.end_site_parents],
        "end_site": [False] * skel.n_joints + [True] * n_end,
        "free": frames.free_points(motion, n_end),
        "units": str(take.provenance.get("units") or "unknown"),
        "up": "y",  # the engine's convention for skeletons (BVH)
    }
    return meta, positions


def frames_bytes(take: Take, motion: kinematics.Motion, **extra: Any) -> bytes:
    """An EMSF v1 stream of ``motion`` drawn as ``take`` (a preview of an edit of it), with
    ``extra`` keys in the header, built in memory and never stored."""
    meta, positions = world_points(take, motion)
    meta.update(
        frames=int(positions.shape[0]),
        points=int(positions.shape[1]),
        fps=float(motion.fps),
        source="preview",
        layout="positions",
        **extra,
    )
    body = np.ascontiguousarray(positions, dtype="<f4").tobytes()
    return frames.encode_header(meta) + body


def ensure_frames(
    *, take: Take, motion: kinematics.Motion | None = None, force: bool = False
) -> str:
    """Precompute the viewer's frame stream for a take (the ``positions`` job does this too).

    Returns its media name (see :mod:`motions.storage`).
    """
    name = storage.frames_name(take.data_path)
    if not force and storage.exists(name):
        return name
    meta, positions = world_points(take, motion)
    meta.update(
        frames=int(positions.shape[0]),
        points=int(positions.shape[1]),
        fps=float(take.fps),
        source=take.source,
        layout="positions",
    )
    storage.write_frames(take.data_path, frames.encode_header(meta), positions)
    size = storage.folder_bytes(take.data_path)
    Take.objects.filter(pk=take.pk).update(data_bytes=size)
    return name


# ---------------------------------------------------------------------------- export


def export_bvh(*, take: Take) -> str:
    return mio.write_bvh(load_motion(take))


def export_c3d(*, take: Take) -> bytes:
    """A marker take (raw or cleaned) as a C3D file: its labels, rate, units and values."""
    from motionlab.markers.c3d_export import c3d_bytes

    if take.kind != Take.Kind.MARKERS:
        message = f"take {take.pk} holds joint rotations, not markers: export it as bvh"
        raise ServiceError(message, fields={"format": [message]})
    info = take.markers
    positions = load_markers(take)
    markers = mio.MarkerData(
        labels=tuple(info.labels), rate=float(info.rate), units=info.units or "mm",
        positions=positions, first_frame=1,
    )  # fmt: skip
    try:
        return c3d_bytes(markers)
    except ValueError as exc:
        raise ServiceError(str(exc), fields={"format": [str(exc)]}) from exc


def export_glb(*, takes: list[Take]) -> bytes:
    """Binary glTF 2.0 of ``takes``, one animation each on one skin, in metres, Y up.

    A marker-only take, takes on different rigs or in different length units are a 400
    naming them. A take of unknown unit is scaled to a person's height and the file says so
    in ``asset.extras`` (see :func:`motionlab.io.gltf.metres_per_unit`).
    """
    from motionlab.io import gltf

    markers = [t.pk for t in takes if t.kind != Take.Kind.SKELETON or t.skeleton_id is None]
    if markers:
        shown = ", ".join(str(pk) for pk in markers)
        message = f"take {shown} holds markers only; glTF needs a skeleton: export it as csv"
        raise ServiceError(message, fields={"format": [message]})
    units = {str(t.provenance.get("units") or "unknown") for t in takes}
    if len(units) > 1:
        message = f"the takes are in different length units ({', '.join(sorted(units))})"
        raise ServiceError(message, fields={"ids": [message]})
    unit = units.pop()
    motions = [load_motion(t) for t in takes]
    scale, fitted = gltf.metres_per_unit(motions[0], unit)
    extras = {
        "units": unit,
        "metres_per_unit": scale,
        "size": f"fitted to {gltf.FITTED_HEIGHT_M} m (units unknown)" if fitted else "measured",
        "takes": [{"id": t.pk, "name": t.name, "source": t.source} for t in takes],
    }
    try:
        return gltf.write_glb(
            [(t.name, m) for t, m in zip(takes, motions, strict=True)],
            metres_per_unit=scale,
            extras=extras,
        )
    except gltf.RigMismatch as exc:  # anything else is the server's fault, not the request's
        raise ServiceError(str(exc), fields={"ids": [str(exc)]}) from exc


def export_csv(*, take: Take) -> Iterator[str]:
    """World joint positions, one row per frame: frame, time, then name_x, name_y, name_z..."""
    meta, positions = world_points(take)
    names = meta["names"]
    yield ",".join(["frame", "time"] + [f"{n}_{a}" for n in names for a in "xyz"]) + "\n"
    flat = positions.reshape(positions.shape[0], -1)
    step = 2000
    for start in range(0, flat.shape[0], step):
        block = flat[start : start + step]
        idx = np.arange(start, start + block.shape[0])
        table = np.column_stack([idx, idx / take.fps, block])
        buf = io.StringIO()
        fmt = ["%d", "%.6f"] + ["%.6f"] * block.shape[1]
        np.savetxt(buf, table, fmt=fmt, delimiter=",")
        yield buf.getvalue().replace("nan", "")


# ---------------------------------------------------------------------------- other writes

#: Takes one bulk edit may change (the takes list selects at most a few pages of them).
BULK_UPDATE_MAX = 1000


def bulk_update_takes(*, takes: Any, ids: list[int], changes: dict[str, Any]) -> list[Take]:
    """Apply one set of validated edits (``TakeUpdateSerializer``'s fields but the name) to
    every take of ``ids``, all or none: ``takes`` is the queryset the user may edit, and an
    id outside it, or a performer id that names nobody, is a 400 naming it with nothing
    written. Returns the takes in the order of ``ids``."""
    wanted = list(dict.fromkeys(ids))
    links = {k: changes[k] for k in ("performer", "session") if k in changes}
    plain = {k: v for k, v in changes.items() if k not in links}
    with transaction.atomic():
        # Locked, so two bulk edits of overlapping selections apply one after the other.
        rows = takes.select_related(None).prefetch_related(None).filter(pk__in=wanted)
        found = {t.pk: t for t in rows.select_for_update()}
        missing = [pk for pk in wanted if pk not in found]
        if missing:
            shown = ", ".join(str(pk) for pk in missing[:20])
            more = f" and {len(missing) - 20} more" if len(missing) > 20 else ""
            message = f"no take you may edit has id {shown}{more}; nothing was changed"
            raise ServiceError(message, fields={"ids": [message], "missing": missing})
        # Once for all: an unknown id is a 400 before any take changes; a new name is made.
        performer = _performer(links["performer"]) if "performer" in links else None
        for take in found.values():
            if "performer" in links:
                take.performer = performer
            if "session" in links:
                take.session = _session(links["session"], take.performer)
            for key, value in plain.items():
                setattr(take, key, value)
            take.save(update_fields=[*plain, *links])
    fresh = {t.pk: t for t in takes.filter(pk__in=wanted)}
    return [fresh[pk] for pk in wanted if pk in fresh]


def delete_take(*, take: Take, user: Any = None) -> None:
    """Delete a take and its files; 409 naming what still uses it (a survey's controls or
    clips are protected: deleting them would break the campaign's questions and answers).

    A take that a closed annotation panel holds results for is refused too (409) unless
    ``user`` is an admin: deleting it would delete the frozen annotations with it.
    """
    if user is not None and ADMIN not in role_names(user):
        frozen = take.annotations.filter(panel__is_open=False).select_related("panel").first()
        closed = frozen.panel if frozen is not None else None
        if closed is not None:
            raise ServiceError(
                f"take {take.pk} holds the frozen results of closed annotation panel "
                f"{closed.name!r} (id {closed.pk}); only an admin may delete it",
                code="panel_closed",
                status_code=409,
                fields={"take": [f"in closed panel {closed.pk}"]},
            )
    take_dir = take.data_path
    try:
        with transaction.atomic():
            take.delete()
    except ProtectedError as exc:
        users = _describe_protectors(exc.protected_objects)
        raise ServiceError(
            f"take {take.pk} is used by {users}; delete or change that first",
            code="conflict",
            status_code=409,
            fields={"take": [f"used by {users}"]},
        ) from exc
    transaction.on_commit(lambda: storage.remove_take_dir(take_dir))


def _describe_protectors(objects: Any) -> str:
    names: list[str] = []
    for obj in objects:
        campaign = getattr(getattr(obj, "segment", None), "campaign", None)  # a survey clip
        if obj._meta.label == "surveys.Campaign":
            label = f"survey campaign {obj.name!r} (id {obj.pk}) as its low or high take"
        elif campaign is not None:
            label = f"a clip of survey campaign {campaign.name!r} (id {campaign.pk})"
        else:
            label = f"{obj._meta.verbose_name} {obj.pk}"
        if label not in names:
            names.append(label)
    shown = ", ".join(names[:5])
    return shown + (f" and {len(names) - 5} more" if len(names) > 5 else "")


def _check_segment_write(take_id: int, user: Any, owner_id: int | None = None) -> None:
    """Researchers and admins design segments. A Laban expert may split a take for their own
    work and change the segments they made, but never another's, and nothing while the take is
    in an open (blind) panel, whose units every member must share."""
    if user is None or has_role(user, RESEARCHER, ADMIN):
        return
    # The panels are the annotation app's; the take's reverse relation reads them.
    if Take.objects.filter(pk=take_id, panels__is_open=True).exists():
        raise ServiceError(
            "this take is in an open panel: its segments are fixed for the panel; "
            "ask the researcher running it",
            code="permission_denied",
            status_code=403,
        )
    if owner_id is not None and owner_id != user.pk:
        raise ServiceError(
            "only the researcher or the expert who made a segment may change it",
            code="permission_denied",
            status_code=403,
        )


def _check_segment_range(take: Take, start_frame: int, end_frame: int) -> None:
    if not 0 <= start_frame < end_frame <= take.frame_count:
        message = (
            f"segment range [{start_frame}, {end_frame}) must lie within [0, {take.frame_count})"
        )
        raise ServiceError(message, fields={"end_frame": [message]})


def create_segment(
    *,
    take: Take,
    name: str,
    start_frame: int,
    end_frame: int,
    notes: str = "",
    created_by: Any = None,
) -> Segment:
    """A named frame range of ``take`` (``created_by`` acts; rules of ``_check_segment_write``)."""
    _check_segment_write(take.pk, created_by)
    _check_segment_range(take, start_frame, end_frame)
    return Segment.objects.create(
        take=take,
        name=name,
        start_frame=start_frame,
        end_frame=end_frame,
        notes=notes,
        created_by=created_by,
    )


def update_segment(*, segment: Segment, data: dict[str, Any], user: Any) -> Segment:
    _check_segment_write(segment.take_id, user, segment.created_by_id or -1)
    take = data.get("take")
    if take is not None and take.pk != segment.take_id:
        _check_segment_write(take.pk, user)
    for key in ("take", "name", "start_frame", "end_frame", "notes"):
        if key in data:
            setattr(segment, key, data[key])
    _check_segment_range(segment.take, segment.start_frame, segment.end_frame)
    segment.save()
    return segment


def delete_segment(*, segment: Segment, user: Any) -> None:
    _check_segment_write(segment.take_id, user, segment.created_by_id or -1)
    segment.delete()


def motion_files(root: Path) -> list[Path]:
    """BVH, C3D, TRC and AMC files under ``root`` (or ``root`` itself), sorted, extensions
    case-blind (an AMC's ASF is found beside it: :func:`asf_for`)."""
    if root.is_file():
        return [root]
    exts = BVH_EXTENSIONS + C3D_EXTENSIONS + TRC_EXTENSIONS + AMC_EXTENSIONS
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in exts)


def import_folder(
    *,
    root: Path,
    meta: TakeMeta,
    created_by: Any = None,
    progress: Any = None,
    allow_duplicate: bool = False,
) -> dict[str, Any]:
    """Import every motion file under ``root``; a bad file is reported and skipped, and so
    is a file whose bytes a take already holds (``duplicates``: file and take id), unless
    ``allow_duplicate``. ``warnings`` lists the files imported with warnings (file, take id
    and what was read leniently).

    Each file is its own transaction, so one failure never undoes the others.
    """
    files = motion_files(root)
    imported: list[int] = []
    failed: list[dict[str, str]] = []
    duplicates: list[dict[str, Any]] = []
    warned: list[dict[str, Any]] = []
    for i, path in enumerate(files):
        if progress is not None:
            progress(i / max(len(files), 1), f"importing {path.name} ({i + 1}/{len(files)})")
        file_meta = TakeMeta(**{**meta.__dict__, "labels": dict(meta.labels)})
        try:
            take = import_motion_path(
                path=path, meta=file_meta, created_by=created_by, allow_duplicate=allow_duplicate
            )
        except DuplicateTake as exc:
            duplicates.append({"file": str(path), "take": exc.take_id, "error": str(exc)})
            continue
        except (ServiceError, OSError) as exc:
            failed.append({"file": str(path), "error": str(exc)})
            continue
        imported.append(take.pk)
        if take.provenance.get("import_warnings"):
            warned.append(
                {"file": str(path), "take": take.pk, "warnings": take.provenance["import_warnings"]}
            )
    return {
        "takes": imported,
        "imported": len(imported),
        "failed": failed,
        "duplicates": duplicates,
        "warnings": warned,
        "files": len(files),
    }
