"""ASF/AMC reader: the Acclaim skeleton and motion files of the CMU motion capture database.

The ASF declares the bones (``direction``, ``length``, ``axis`` with its Euler order, ``dof``)
and the hierarchy; the AMC gives, per numbered frame, one line per bone with a value for each
of that bone's dofs (the root's per ``:root order``). The reading follows the Acclaim
specification as the AMC parsers CMU users rely on apply it (column vectors):

* ``C`` is the bone's ``axis`` rotation (angles applied about X, Y, Z in the order written,
  ``axis 0 0 -20 XYZ`` -> ``C = Rz Ry Rx``), ``M`` the frame's dof rotation built the same way
  in the ``dof`` order; the bone's world rotation is ``W = W_parent C M C^-1``.
* A bone starts where its parent ends and ends at ``start + W (direction * length)``.
* Lengths and root translations are divided by ``:units length`` (CMU writes 0.45, so the
  result is in inches); angles are degrees unless ``:units angle rad`` / ``:RADIANS``.

The result is a :class:`motionlab.kinematics.Motion` like a BVH take's: one joint per bone
(placed at the bone's start, its local rotation ``C M C^-1``, so its frame is the ASF's world
frame at rest), an End Site at the end of every leaf bone, and the root with six channels. Its
forward kinematics give exactly the ASF/AMC bone positions, so it exports to BVH and back.

Problems raise ``ValueError`` naming the file and line: in the AMC a bone the ASF does not
declare, a line with more or fewer values than the bone's dofs, a frame number that does not
follow the previous one, a frame that misses a bone.
"""

from __future__ import annotations

import math
import re

import numpy as np

from motionlab import rotations as rot
from motionlab.io._text import decode_text
from motionlab.kinematics import Motion, Skeleton

__all__ = ["parse_asf_amc"]

_ROT_DOFS = ("rx", "ry", "rz")
_ROOT_DOFS = ("tx", "ty", "tz", "rx", "ry", "rz")
_MAX_BONES = 1000
_FRAME_RE = re.compile(r"^\s*(\d+)\s*$")


class _Bone:
    def __init__(self, name: str, line: int) -> None:
        self.name = name
        self.line = line
        self.direction = np.zeros(3)
        self.length = 0.0
        self.axis = np.zeros(3)
        self.axis_order = "XYZ"
        self.dofs: tuple[str, ...] = ()


def _floats(parts: list[str], n: int, where: str) -> np.ndarray:
    if len(parts) < n:
        raise ValueError(f"{where}: expected {n} numbers, found {len(parts)}")
    try:
        values = np.array([float(p) for p in parts[:n]])
    except ValueError:
        raise ValueError(f"{where}: {' '.join(parts[:n])[:60]!r} are not {n} numbers") from None
    if not np.isfinite(values).all():
        raise ValueError(f"{where}: a value is not finite")
    return values


def _axis_order(token: str, where: str) -> str:
    order = token.upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise ValueError(f"{where}: axis order {token!r} must be a permutation of XYZ")
    return order


def _euler(angles: np.ndarray, order: str) -> np.ndarray:
    """Rotations about the axes of ``order`` applied in that order (so ``XYZ`` is
    ``Rz Ry Rx``): the intrinsic rotation of the reversed order."""
    return rot.from_euler(angles[..., ::-1], order[::-1])


class _Asf:
    def __init__(self) -> None:
        self.length_unit = 1.0
        self.degrees = True  # the ASF's angles (axis, orientation): ``:units angle``
        self.amc_degrees = True  # the AMC's: ``:DEGREES`` (the default) or ``:RADIANS``
        self.root_order: tuple[str, ...] = _ROOT_DOFS
        self.root_axis = "XYZ"
        self.root_position = np.zeros(3)
        self.root_orientation = np.zeros(3)
        self.bones: dict[str, _Bone] = {}
        self.parent: dict[str, str] = {}


def _parse_asf(text: str, name: str) -> _Asf:
    asf = _Asf()
    section = ""
    bone: _Bone | None = None
    in_limits = False
    seen_bonedata = seen_hierarchy = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{name} line {number}"
        if line.startswith(":"):
            keyword = line.split()[0]
            section = keyword[1:].lower()
            seen_bonedata |= section == "bonedata"
            seen_hierarchy |= section == "hierarchy"
            continue
        parts = line.split()
        key = parts[0].lower()
        if section == "units":
            if key == "length" and len(parts) > 1:
                value = _floats(parts[1:], 1, where)[0]
                if value <= 0:
                    raise ValueError(f"{where}: the length unit must be positive")
                asf.length_unit = float(value)
            elif key == "angle" and len(parts) > 1:
                asf.degrees = parts[1].lower().startswith("deg")
        elif section == "root":
            if key == "order":
                order = tuple(p.lower() for p in parts[1:])
                if sorted(order) != sorted(set(order)) or not set(order) <= set(_ROOT_DOFS):
                    raise ValueError(f"{where}: root order {' '.join(parts[1:])} is not dofs")
                asf.root_order = order
            elif key == "axis" and len(parts) > 1:
                asf.root_axis = _axis_order(parts[1], where)
            elif key == "position":
                asf.root_position = _floats(parts[1:], 3, where)
            elif key == "orientation":
                asf.root_orientation = _floats(parts[1:], 3, where)
        elif section == "bonedata":
            if key == "begin":
                bone, in_limits = _Bone("", number), False
            elif bone is None:
                raise ValueError(f"{where}: bone data outside a begin ... end block")
            elif key == "end":
                if not bone.name:
                    raise ValueError(f"{name} line {bone.line}: a bone without a name")
                if bone.name in asf.bones or bone.name == "root":
                    raise ValueError(f"{where}: bone {bone.name!r} is declared twice")
                asf.bones[bone.name] = bone
                if len(asf.bones) > _MAX_BONES:
                    raise ValueError(f"{where}: more than {_MAX_BONES} bones")
                bone = None
            elif key == "name" and len(parts) > 1:
                bone.name = parts[1]
            elif key == "direction":
                bone.direction = _floats(parts[1:], 3, where)
            elif key == "length":
                bone.length = float(_floats(parts[1:], 1, where)[0])
            elif key == "axis":
                bone.axis = _floats(parts[1:], 3, where)
                bone.axis_order = _axis_order(parts[4] if len(parts) > 4 else "XYZ", where)
            elif key == "dof":
                dofs = tuple(p.lower() for p in parts[1:])
                bad = [d for d in dofs if d not in _ROT_DOFS]
                if bad or len(set(dofs)) != len(dofs):
                    raise ValueError(
                        f"{where}: dof {' '.join(parts[1:])}: a bone may have rx, ry, rz "
                        "(each once); translation and length dofs are not read"
                    )
                bone.dofs = dofs
                in_limits = False
            elif key == "limits" or in_limits:
                in_limits = True  # limits are advice for editors; the motion is read as given
        elif section == "hierarchy":
            if key in ("begin", "end"):
                continue
            parent = parts[0]
            if parent != "root" and parent not in asf.bones:
                raise ValueError(f"{where}: {parent!r} is not a bone of this ASF")
            for child in parts[1:]:
                if child not in asf.bones:
                    raise ValueError(f"{where}: {child!r} is not a bone of this ASF")
                if child in asf.parent:
                    raise ValueError(f"{where}: bone {child!r} has two parents")
                asf.parent[child] = parent
    if not seen_bonedata or not seen_hierarchy:
        raise ValueError(f"{name}: not an ASF file (it needs :bonedata and :hierarchy sections)")
    orphans = [b for b in asf.bones if b not in asf.parent]
    if orphans:
        raise ValueError(f"{name}: bones not in the :hierarchy: {', '.join(orphans[:10])}")
    return asf


def _order_bones(asf: _Asf, name: str) -> list[str]:
    """Bones depth-first from the root, children in the order the hierarchy lists them."""
    children: dict[str, list[str]] = {}
    for child, parent in asf.parent.items():  # dicts keep the :hierarchy order
        children.setdefault(parent, []).append(child)
    ordered: list[str] = []
    stack = list(reversed(children.get("root", [])))
    while stack:
        bone = stack.pop()
        ordered.append(bone)
        stack.extend(reversed(children.get(bone, [])))
    unreached = [b for b in asf.bones if b not in set(ordered)]
    if unreached:
        raise ValueError(
            f"{name}: the :hierarchy does not reach {', '.join(unreached[:8])} from the root "
            "(a cycle)"
        )
    return ordered


def _parse_amc(text: str, name: str, asf: _Asf) -> tuple[list[int], dict[str, np.ndarray]]:
    dofs = {b: len(asf.bones[b].dofs) for b in asf.bones}
    dofs["root"] = len(asf.root_order)
    wanted = {b for b, n in dofs.items() if n}
    frames: list[int] = []
    values: dict[str, list[np.ndarray]] = {b: [] for b in wanted}
    current: dict[str, np.ndarray] = {}
    frame_line = 0

    def close(line: int) -> None:
        missing = sorted(wanted - set(current))
        if missing:
            raise ValueError(
                f"{name} line {frame_line}: frame {frames[-1]} gives no values for "
                f"{', '.join(missing[:8])}"
            )
        for b in wanted:
            values[b].append(current[b])

    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith(":"):
            if line.upper().startswith(":RADIANS"):
                asf.amc_degrees = False
            elif line.upper().startswith(":DEGREES"):
                asf.amc_degrees = True
            continue
        match = _FRAME_RE.match(line)
        if match:
            frame = int(match.group(1))
            if frames:
                close(number)
                if frame != frames[-1] + 1:
                    raise ValueError(
                        f"{name} line {number}: frame {frame} follows frame {frames[-1]}; AMC "
                        "frames are numbered one after another"
                    )
            frames.append(frame)
            current, frame_line = {}, number
            continue
        parts = line.split()
        if not frames:
            raise ValueError(f"{name} line {number}: bone values before the first frame number")
        bone = parts[0]
        if bone not in dofs:
            raise ValueError(f"{name} line {number}: {bone!r} is not a bone of the ASF")
        if len(parts) - 1 != dofs[bone]:
            declared = " ".join(asf.root_order if bone == "root" else asf.bones[bone].dofs)
            raise ValueError(
                f"{name} line {number}: {bone} has {len(parts) - 1} values but the ASF declares "
                f"{dofs[bone]} dof(s) for it ({declared or 'none'})"
            )
        if bone in current:
            raise ValueError(f"{name} line {number}: {bone} appears twice in frame {frames[-1]}")
        current[bone] = _floats(parts[1:], dofs[bone], f"{name} line {number}")
    if not frames:
        raise ValueError(f"{name}: not an AMC file (no numbered frames)")
    close(0)
    return frames, {b: np.stack(v) for b, v in values.items()}


def parse_asf_amc(
    asf_data: bytes,
    amc_data: bytes,
    *,
    fps: float = 120.0,
    asf_name: str = "the ASF",
    amc_name: str = "the AMC",
) -> Motion:
    """Read a skeleton (ASF) and its motion (AMC) as one :class:`Motion` (see the module
    docstring). The AMC has no frame rate; CMU captured at 120 Hz, the default."""
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"{amc_name}: the frame rate must be a positive number; got {fps}")
    asf = _parse_asf(decode_text(asf_data), asf_name)
    frames, values = _parse_amc(decode_text(amc_data), amc_name, asf)
    order = _order_bones(asf, asf_name)
    names = ["root", *order]
    index = {n: k for k, n in enumerate(names)}
    T, J = len(frames), len(names)
    scale = 1.0 / asf.length_unit
    to_rad = math.pi / 180.0 if asf.degrees else 1.0
    amc_to_rad = math.pi / 180.0 if asf.amc_degrees else 1.0

    def zero_dofs(dofs: tuple[str, ...]) -> np.ndarray:
        return np.zeros((T, len(dofs)))

    local = np.zeros((T, J, 4))
    translations = np.zeros((T, J, 3))
    # Root: its axis (orientation) frame C, its dofs in the file's order.
    root_vals = values.get("root", zero_dofs(asf.root_order))
    root_c = _euler(asf.root_orientation * to_rad, asf.root_axis)
    root_rot = [d for d in asf.root_order if d.startswith("r")]
    root_m = _dof_rotation(root_vals, asf.root_order, root_rot, amc_to_rad)
    local[:, 0] = rot.multiply(rot.multiply(root_c, root_m), rot.conjugate(root_c))
    translations[:, 0] = asf.root_position * scale
    for axis, dof in enumerate(("tx", "ty", "tz")):
        if dof in asf.root_order:
            translations[:, 0, axis] = root_vals[:, asf.root_order.index(dof)] * scale
    offsets = np.zeros((J, 3))
    offsets[0] = asf.root_position * scale
    parents = [-1]
    channels: list[tuple[str, ...]] = [
        ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    ]
    end_sites: list[np.ndarray] = []
    end_parents: list[int] = []
    has_child = {asf.parent[b] for b in order}
    for b in order:
        bone, j = asf.bones[b], index[b]
        parent = asf.parent[b]
        parents.append(index[parent])
        if parent != "root":
            pb = asf.bones[parent]
            offsets[j] = pb.direction * pb.length * scale
        translations[:, j] = offsets[j]
        if bone.dofs:
            c = _euler(bone.axis * to_rad, bone.axis_order)
            m = _dof_rotation(values[b], bone.dofs, list(bone.dofs), amc_to_rad)
            local[:, j] = rot.multiply(rot.multiply(c, m), rot.conjugate(c))
            channels.append(("Zrotation", "Xrotation", "Yrotation"))
        else:
            local[:, j] = rot.identity()
            channels.append(())
        if b not in has_child:
            end_sites.append(bone.direction * bone.length * scale)
            end_parents.append(j)
    skeleton = Skeleton(
        names=tuple(names),
        parents=np.array(parents),
        offsets=offsets,
        channels=tuple(channels),
        end_sites=np.array(end_sites).reshape(-1, 3),
        end_site_parents=np.array(end_parents, dtype=np.int64),
    )
    return Motion(
        skeleton=skeleton,
        frame_time=1.0 / fps,
        rotations=rot.normalize(local),
        translations=translations,
    )


def _dof_rotation(
    vals: np.ndarray, dof_order: tuple[str, ...], rot_dofs: list[str], to_rad: float
) -> np.ndarray:
    """``M``: the dof rotations applied in the order the dofs are listed (``rx ry rz`` is
    ``Rz Ry Rx``, as the AMC parsers build it)."""
    q = rot.identity((vals.shape[0],))
    for dof in rot_dofs:
        angle = vals[:, dof_order.index(dof)] * to_rad
        axis = np.zeros(3)
        axis["xyz".index(dof[1])] = 1.0
        q = rot.multiply(rot.from_axis_angle(axis, angle), q)
    return q
