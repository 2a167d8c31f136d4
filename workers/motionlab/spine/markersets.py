"""Declared marker sets and the training data of the spine learner (dissertation 5.1, 5.2, 8.1.1).

8.1.1 splits the markers into *skeleton* markers, fitted to the rigid 17-joint hierarchy of 5.2,
and *deformable* markers glued to the trunk, kept as raw control points of the spine. A
:class:`MarkerSet` declares both for one marker protocol:

* ``centres``: for every joint of :data:`~motionlab.kinematics.STANDARD_JOINTS` and every chain
  end of :data:`~motionlab.kinematics.STANDARD_ENDS`, the marker group whose centroid is the joint
  centre (the hips are the exception: they are placed from the pelvis markers, see
  :func:`hip_centres`);
* ``frames``: for every joint a :class:`FrameSpec`, two marker-group vectors from which a
  right-handed joint frame is built (Gram-Schmidt), so the local rotations measure the segment
  orientation and not just its direction;
* ``chain`` / ``chain_parents``: the trunk control points (pelvis centre, T10, C7, head centre,
  STRN, CLAV, RBAC/RBAK) and the tree they form, the deformable skeleton of 8.1.2.

Conventions: the engine is Y-up (BVH); C3D captures are usually Z-up, so :func:`to_y_up` turns
them (``(x, y, z) -> (x, z, -y)``, a rotation) and converts to metres. At rest the body's left is
+X and it faces +Z, matching :func:`motionlab.kinematics.normalize_root`.

The rigid skeleton uses only skeleton markers plus C7 and CLAV for the thorax orientation (the
rigid model of a VICON export also has a thorax); T10, STRN and RBAC never enter it, so the
learner cannot read the spine shape off its input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motionlab import rotations as rot
from motionlab.io.c3d import MarkerData
from motionlab.kinematics import (
    STANDARD_END_PARENTS,
    STANDARD_ENDS,
    STANDARD_JOINTS,
    STANDARD_PARENTS,
    Motion,
    global_to_local,
    standard_skeleton,
)
from motionlab.signal.cleaning import fill_gaps

__all__ = [
    "CMU_41",
    "DART_53",
    "MARKER_SETS",
    "PLUG_IN_GAIT",
    "FrameSpec",
    "MarkerSet",
    "detect_marker_set",
    "fit_rigid_skeleton",
    "frame_from_vectors",
    "hip_centres",
    "marker_positions",
    "mirror_markers",
    "spine_chain",
    "to_y_up",
    "vertical_axis",
]

FloatArray = NDArray[np.float64]
Group = tuple[str, ...]

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class FrameSpec:
    """A joint frame from two marker vectors: ``primary`` and ``secondary`` (``(from, to)``).

    ``primary_axis`` (``"x"``, ``"y"`` or ``"z"``) is aligned exactly with the primary vector;
    ``secondary_axis`` with the part of the secondary vector orthogonal to it. The third axis
    completes a right-handed frame.
    """

    primary_axis: str
    primary: tuple[Group, Group]
    secondary_axis: str
    secondary: tuple[Group, Group]


@dataclass(frozen=True)
class MarkerSet:
    """Marker groups of one capture protocol (8.1.1): joint centres, joint frames, trunk chain.

    ``pelvis_front`` / ``pelvis_back`` (left marker first) are the ASIS-like and PSIS-like
    pelvis markers used to place the hip joint centres (:func:`hip_centres`). ``up_axis`` is the
    protocol's usual vertical axis (``"z"`` or ``"y"``); ``chain_names`` name the control points.
    """

    name: str
    centres: dict[str, Group]
    frames: dict[str, FrameSpec]
    pelvis_front: tuple[str, str]
    pelvis_back: tuple[str, str]
    chain: tuple[Group, ...]
    chain_names: tuple[str, ...]
    chain_parents: tuple[int, ...]
    up_axis: str = "z"

    def __post_init__(self) -> None:
        missing = [j for j in STANDARD_JOINTS if j not in self.frames]
        if missing:
            raise ValueError(f"marker set {self.name!r} lacks frames for {missing}")
        needs_centre = [j for j in (*STANDARD_JOINTS, *STANDARD_ENDS) if not j.endswith("FEMUR")]
        missing = [j for j in needs_centre if j not in self.centres]
        if missing:
            raise ValueError(f"marker set {self.name!r} lacks joint centres for {missing}")
        if not (len(self.chain) == len(self.chain_names) == len(self.chain_parents)):
            raise ValueError("chain, chain_names and chain_parents must have the same length")
        if self.chain_parents[0] != -1 or any(
            not 0 <= p < i for i, p in enumerate(self.chain_parents) if i
        ):
            raise ValueError("chain_parents must be -1 then earlier indices (a tree rooted at 0)")
        if self.up_axis not in ("y", "z"):
            raise ValueError(f"up_axis must be 'y' or 'z'; got {self.up_axis!r}")

    @property
    def markers(self) -> frozenset[str]:
        """Every marker label the set refers to."""
        out: set[str] = set(self.pelvis_front) | set(self.pelvis_back)
        for g in self.centres.values():
            out |= set(g)
        for f in self.frames.values():
            for a, b in (f.primary, f.secondary):
                out |= set(a) | set(b)
        for g in self.chain:
            out |= set(g)
        return frozenset(m for m in out if not m.startswith("#"))


def _limb_frames(
    L: dict[str, str], R: dict[str, str], thorax_fwd: tuple[Group, Group]
) -> dict[str, FrameSpec]:
    """Arm and leg frames of one side; ``L``/``R`` map roles (SHO, ELB, ...) to marker names."""
    out: dict[str, FrameSpec] = {}
    for side, m, sign in (("LEFT", L, 1), ("RIGHT", R, -1)):
        # Lateral is +X on the left and -X on the right; every lateral vector below points
        # away from the body, so the right side's secondary axis is flipped by swapping ends.
        def lat(inner: Group, outer: Group, s: int = sign) -> tuple[Group, Group]:
            return (inner, outer) if s > 0 else (outer, inner)

        wrist = (m["WRA"], m["WRB"])
        # The clavicle runs from the neck base to the shoulder, its X towards the body's left.
        neck = m["NECK"].split("+")
        clav = ((m["SHO"],), tuple(neck)) if s_right(sign) else (tuple(neck), (m["SHO"],))
        out[f"{side}_CLAVICLE"] = FrameSpec("x", clav, "z", thorax_fwd)
        out[f"{side}_HUMERUS"] = FrameSpec(
            "y", ((m["ELB"],), (m["SHO"],)), "x", lat((m["SHO"], m["ELB"]), (m["UPA"],))
        )
        out[f"{side}_RADIUS"] = FrameSpec(
            "y", (wrist, (m["ELB"],)), "x", lat((m["WRB"],), (m["WRA"],))
        )
        out[f"{side}_HAND"] = FrameSpec(
            "y", ((m["FIN"],), wrist), "x", lat((m["WRB"],), (m["WRA"],))
        )
        out[f"{side}_FEMUR"] = FrameSpec(
            "y", ((m["KNE"],), (m["HIP"],)), "x", lat((m["HIP"], m["KNE"]), (m["THI"],))
        )
        out[f"{side}_TIBIA"] = FrameSpec(
            "y", ((m["ANK"],), (m["KNE"],)), "x", lat((m["KNE"], m["ANK"]), (m["SHN"],))
        )
        out[f"{side}_FOOT"] = FrameSpec(
            "z", ((m["HEE"],), (m["TOE"],)), "y", ((m["HEE"], m["TOE"]), (m["ANK"],))
        )
    return out


def s_right(sign: int) -> bool:
    return sign < 0


def _sided_roles(prefix: str, roles: dict[str, str]) -> dict[str, str]:
    return {k: (v if v.startswith("#") else prefix + v) for k, v in roles.items()}


def _standard_set(
    name: str,
    front: tuple[str, str],
    back: tuple[str, str],
    head: Group,
    head_front: Group,
    head_back: Group,
    head_left: Group,
    head_right: Group,
    roles: dict[str, str],
    back_marker: str,
    up_axis: str,
) -> MarkerSet:
    """A CMU-like full-body set: 4 pelvis, 4 head, C7/T10/CLAV/STRN, a back marker, limbs."""
    L = _sided_roles("L", roles)
    R = _sided_roles("R", roles)
    pelvis = (*front, *back)
    neck = ("C7", "CLAV")
    L["NECK"] = R["NECK"] = "+".join(neck)  # clavicles start at the neck base (C7/CLAV mid)
    thorax_fwd: tuple[Group, Group] = (("C7",), ("CLAV",))
    centres: dict[str, Group] = {
        "PELVIS": pelvis,
        "THORAX": neck,
        "HEAD": head,
        "headend": head_front,
        "lefthandend": (L["FIN"],),
        "righthandend": (R["FIN"],),
        "leftfootend": (L["TOE"],),
        "rightfootend": (R["TOE"],),
    }
    for side, m in (("LEFT", L), ("RIGHT", R)):
        centres[f"{side}_CLAVICLE"] = neck
        centres[f"{side}_HUMERUS"] = (m["SHO"],)
        centres[f"{side}_RADIUS"] = (m["ELB"],)
        centres[f"{side}_HAND"] = (m["WRA"], m["WRB"])
        centres[f"{side}_TIBIA"] = (m["KNE"],)
        centres[f"{side}_FOOT"] = (m["ANK"],)
    frames = {
        "PELVIS": FrameSpec("x", ((front[1], back[1]), (front[0], back[0])), "z", (back, front)),
        "THORAX": FrameSpec("z", thorax_fwd, "x", ((R["SHO"],), (L["SHO"],))),
        "HEAD": FrameSpec("z", (head_back, head_front), "x", (head_right, head_left)),
    }
    # "#HIP" stands for the computed hip joint centre (no marker sits there).
    frames.update(_limb_frames({**L, "HIP": "#HIP"}, {**R, "HIP": "#HIP"}, thorax_fwd))
    chain: tuple[Group, ...] = (
        pelvis,
        ("T10",),
        ("C7",),
        head,
        ("STRN",),
        ("CLAV",),
        (back_marker,),
    )
    return MarkerSet(
        name=name,
        centres=centres,
        frames=frames,
        pelvis_front=front,
        pelvis_back=back,
        chain=chain,
        chain_names=("pelvis", "T10", "C7", "head", "STRN", "CLAV", back_marker),
        chain_parents=(-1, 0, 1, 2, 0, 4, 1),
        up_axis=up_axis,
    )


_CMU_ROLES = {
    "SHO": "SHO", "ELB": "ELB", "UPA": "UPA", "WRA": "WRA", "WRB": "WRB", "FIN": "FIN",
    "THI": "THI", "KNE": "KNE", "SHN": "SHN", "ANK": "ANK", "HEE": "HEE", "TOE": "TOE",
}  # fmt: skip

#: CMU 41-marker set (LFWT/RFWT/LBWT/RBWT pelvis, C7 T10 CLAV STRN RBAC trunk), Z-up.
CMU_41 = _standard_set(
    "cmu-41",
    front=("LFWT", "RFWT"),
    back=("LBWT", "RBWT"),
    head=("LFHD", "RFHD", "LBHD", "RBHD"),
    head_front=("LFHD", "RFHD"),
    head_back=("LBHD", "RBHD"),
    head_left=("LFHD", "LBHD"),
    head_right=("RFHD", "RBHD"),
    roles=_CMU_ROLES,
    back_marker="RBAC",
    up_axis="z",
)

#: Vicon Plug-in Gait full body (LASI/RASI/LPSI/RPSI pelvis, RBAK back marker), Z-up.
PLUG_IN_GAIT = _standard_set(
    "plug-in-gait",
    front=("LASI", "RASI"),
    back=("LPSI", "RPSI"),
    head=("LFHD", "RFHD", "LBHD", "RBHD"),
    head_front=("LFHD", "RFHD"),
    head_back=("LBHD", "RBHD"),
    head_left=("LFHD", "LBHD"),
    head_right=("RFHD", "RBHD"),
    roles={**_CMU_ROLES, "SHN": "TIB"},
    back_marker="RBAK",
    up_axis="z",
)

#: The DART / nimblephysics 53-marker Vicon set (LFWT/LBWT pelvis, LFSH/LBSH shoulders, inner and
#: outer wrist, LHEL heels), Y-up. It has no RBAC; the right back shoulder RBSH takes its place.
DART_53 = _standard_set(
    "dart-53",
    front=("LFWT", "RFWT"),
    back=("LBWT", "RBWT"),
    head=("LFHD", "RFHD", "LBHD", "RBHD"),
    head_front=("LFHD", "RFHD"),
    head_back=("LBHD", "RBHD"),
    head_left=("LFHD", "LBHD"),
    head_right=("RFHD", "RBHD"),
    roles={
        **_CMU_ROLES,
        "SHO": "FSH",
        "WRA": "IWR",
        "WRB": "OWR",
        "FIN": "IHAND",
        "HEE": "HEL",
        "THI": "KNI",
    },
    back_marker="RBSH",
    up_axis="y",
)

#: Known marker sets by name.
MARKER_SETS: dict[str, MarkerSet] = {m.name: m for m in (CMU_41, PLUG_IN_GAIT, DART_53)}


def detect_marker_set(labels: tuple[str, ...] | list[str]) -> MarkerSet:
    """The first known :class:`MarkerSet` whose markers all appear in ``labels``."""
    have = set(labels)
    for ms in MARKER_SETS.values():
        if ms.markers <= have:
            return ms
    best = min(MARKER_SETS.values(), key=lambda ms: len(ms.markers - have))
    raise ValueError(
        f"no known marker set fits these labels; closest {best.name!r} lacks "
        f"{sorted(best.markers - have)}"
    )


def vertical_axis(labels: tuple[str, ...] | list[str], positions: FloatArray) -> str:
    """The up axis (``"y"`` or ``"z"``) of marker ``positions`` ``(T, M, 3)`` (NaN = gap).

    A known marker set (:func:`detect_marker_set`) answers with its protocol's axis. Otherwise
    the data do: for a body that stands or moves about, its height is its largest extent most
    of the time, so the axis (of y and z, the two any capture software uses for up) with the
    larger median per-frame extent wins; a take with no usable frame is taken as y-up.
    """
    try:
        return detect_marker_set(labels).up_axis
    except ValueError:
        pass
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"positions must have shape (T, M, 3); got {p.shape}")
    seen = ~np.isnan(p[..., 0])
    usable = seen.sum(axis=1) >= 2
    if not usable.any():
        return "y"
    q = p[usable]
    with np.errstate(invalid="ignore"):
        extent = np.nanmax(q, axis=1) - np.nanmin(q, axis=1)  # (T', 3)
    y, z = np.median(extent[:, 1]), np.median(extent[:, 2])
    return "z" if z > y else "y"


# ------------------------------------------------------------------------------- marker access


def to_y_up(positions: FloatArray, up_axis: str, units: str) -> FloatArray:
    """Marker positions in metres with +Y up (the engine's convention, see module docstring)."""
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim < 1 or p.shape[-1] != 3:
        raise ValueError(f"positions must have shape (..., 3); got {p.shape}")
    scale = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}.get(units.strip().lower())
    if scale is None:
        raise ValueError(f"units must be mm, cm or m; got {units!r}")
    if up_axis == "z":
        p = np.stack([p[..., 0], p[..., 2], -p[..., 1]], axis=-1)
    elif up_axis != "y":
        raise ValueError(f"up_axis must be 'y' or 'z'; got {up_axis!r}")
    return p * scale


def marker_positions(
    markers: MarkerData, markerset: MarkerSet, up_axis: str | None = None, max_gap: int = 60
) -> dict[str, FloatArray]:
    """Gap-filled, Y-up, metre trajectories ``(T, 3)`` of every marker the set uses (5.1.2)."""
    if not isinstance(markers, MarkerData):
        raise ValueError(f"markers must be MarkerData; got {type(markers).__name__}")
    missing = sorted(markerset.markers - set(markers.labels))
    if missing:
        raise ValueError(f"capture lacks markers {missing} of marker set {markerset.name!r}")
    names = sorted(markerset.markers)
    raw = np.stack([markers.marker(n) for n in names], axis=1)
    filled = fill_gaps(raw, max_gap=max_gap)
    # Edges and long gaps stay NaN after interpolation: hold the nearest valid sample.
    for m in range(filled.shape[1]):
        col = filled[:, m, 0]
        ok = np.flatnonzero(np.isfinite(col))
        if ok.size == 0:
            raise ValueError(f"marker {names[m]!r} is never visible")
        if ok.size < col.size:
            idx = np.arange(col.size)
            near = ok[np.clip(np.searchsorted(ok, idx), 0, ok.size - 1)]
            prev = ok[np.clip(np.searchsorted(ok, idx) - 1, 0, ok.size - 1)]
            pick = np.where(np.abs(prev - idx) < np.abs(near - idx), prev, near)
            bad = ~np.isfinite(filled[:, m, 0])
            filled[bad, m] = filled[pick[bad], m]
    p = to_y_up(filled, up_axis or markerset.up_axis, markers.units)
    return {n: p[:, i] for i, n in enumerate(names)}


def _centroid(pos: dict[str, FloatArray], group: Group) -> FloatArray:
    return np.mean([pos[g] for g in group], axis=0)


def _unit(v: FloatArray) -> FloatArray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-12)


def frame_from_vectors(
    primary: FloatArray, secondary: FloatArray, primary_axis: str, secondary_axis: str
) -> FloatArray:
    """Rotation quaternions (..., 4) whose ``primary_axis`` is along ``primary`` (Gram-Schmidt).

    ``secondary_axis`` points along the component of ``secondary`` orthogonal to ``primary``;
    the remaining axis completes a right-handed frame (5.2: a joint frame from a marker triad).
    """
    a, b = _AXES[primary_axis], _AXES[secondary_axis]
    if a == b:
        raise ValueError("primary_axis and secondary_axis must differ")
    c = 3 - a - b
    e = [np.empty(0)] * 3
    e[a] = _unit(np.asarray(primary, dtype=np.float64))
    s = np.asarray(secondary, dtype=np.float64)
    e[b] = _unit(s - np.sum(s * e[a], axis=-1, keepdims=True) * e[a])
    # Right-handed: e[c] = e[c+1] x e[c+2] (cyclic).
    e[c] = np.cross(e[(c + 1) % 3], e[(c + 2) % 3])
    return rot.from_matrix(np.stack(e, axis=-1))


def hip_centres(pos: dict[str, FloatArray], markerset: MarkerSet) -> tuple[FloatArray, FloatArray]:
    """Left and right hip joint centres from the pelvis markers (regression of Bell et al. 1990).

    In the pelvis frame (X left, Y up, Z forward) with ``w`` the distance between the front
    pelvis markers: lateral ``±0.36 w``, down ``0.30 w``, back ``0.19 w`` from the front-marker
    midpoint. The joint centre is needed for a rigid femur; the marker on the skin is not it.
    """
    lf, rf = (pos[m] for m in markerset.pelvis_front)
    lb, rb = (pos[m] for m in markerset.pelvis_back)
    q = frame_from_vectors((lf + lb) - (rf + rb), (lf + rf) - (lb + rb), "x", "z")
    w = np.linalg.norm(lf - rf, axis=-1, keepdims=True)
    mid = 0.5 * (lf + rf)
    out = []
    for side in (1.0, -1.0):
        local = np.concatenate([0.36 * side * w, -0.30 * w, -0.19 * w], axis=-1)
        out.append(mid + rot.rotate(q, local))
    return out[0], out[1]


def _resolve(pos: dict[str, FloatArray], group: Group) -> FloatArray:
    return _centroid(pos, group)


def fit_rigid_skeleton(
    markers: MarkerData, markerset: MarkerSet | None = None, up_axis: str | None = None
) -> Motion:
    """The rigid 17-joint standard skeleton (5.2) fitted to a marker capture (8.1.1).

    Joint centres are centroids of the declared marker groups (hips: :func:`hip_centres`). Each
    joint's world frame comes from its :class:`FrameSpec`; local rotations are
    ``G[parent]* ∘ G[j]``. Bone offsets are the per-component **median over the take** of the
    child centre expressed in the parent frame, so the skeleton is rigid (fixed bone lengths)
    and forward kinematics with the measured rotations reproduces the joint centres up to the
    skin motion the rigid model cannot follow. The result is Y-up, in metres, at the capture
    rate.
    """
    ms = markerset or detect_marker_set(markers.labels)
    pos = marker_positions(markers, ms, up_axis)
    lhip, rhip = hip_centres(pos, ms)
    pos = dict(pos)
    pos["#HIP_L"], pos["#HIP_R"] = lhip, rhip

    def group(g: Group, side: str) -> Group:
        return tuple(("#HIP_" + side) if m == "#HIP" else m for m in g)

    T = markers.n_frames
    G = np.empty((T, 17, 4))
    centres = np.empty((T, 17, 3))
    for j, name in enumerate(STANDARD_JOINTS):
        side = "R" if name.startswith("RIGHT") else "L"
        f = ms.frames[name]
        p0, p1 = (_resolve(pos, group(g, side)) for g in f.primary)
        s0, s1 = (_resolve(pos, group(g, side)) for g in f.secondary)
        G[:, j] = frame_from_vectors(p1 - p0, s1 - s0, f.primary_axis, f.secondary_axis)
        if name.endswith("FEMUR"):
            centres[:, j] = lhip if side == "L" else rhip
        else:
            centres[:, j] = _resolve(pos, ms.centres[name])
    parents = np.array(STANDARD_PARENTS)
    local = rot.normalize(global_to_local(parents, G))
    offsets = np.zeros((17, 3))
    for j in range(1, 17):
        p = parents[j]
        rel = rot.rotate(rot.conjugate(G[:, p]), centres[:, j] - centres[:, p])
        offsets[j] = np.median(rel, axis=0)
    ends = np.zeros((5, 3))
    for k, (end, p) in enumerate(zip(STANDARD_ENDS, STANDARD_END_PARENTS, strict=True)):
        rel = rot.rotate(rot.conjugate(G[:, p]), _resolve(pos, ms.centres[end]) - centres[:, p])
        ends[k] = np.median(rel, axis=0)
    translations = np.broadcast_to(offsets, (T, 17, 3)).copy()
    translations[:, 0] = centres[:, 0]
    return Motion(
        skeleton=standard_skeleton(offsets, ends),
        frame_time=1.0 / markers.rate,
        rotations=local,
        translations=translations,
    )


def spine_chain(
    markers: MarkerData, markerset: MarkerSet | None = None, up_axis: str | None = None
) -> FloatArray:
    """Trunk control points ``(T, K, 3)`` (Y-up, metres) in ``markerset.chain`` order (8.1.2).

    Point 0 is the pelvis centre (the centroid of the pelvis markers, i.e. the rigid skeleton's
    PELVIS joint), so the chain hangs from the rigid root; the others are the raw deformable
    markers (gap-filled) and the head centre.
    """
    ms = markerset or detect_marker_set(markers.labels)
    pos = marker_positions(markers, ms, up_axis)
    return np.stack([_centroid(pos, g) for g in ms.chain], axis=1)


# ------------------------------------------------------------------- left/right mirror (aug.)

#: Midline trunk markers whose plane is the body's sagittal plane in :func:`mirror_markers`.
MIDLINE_MARKERS: tuple[str, ...] = ("C7", "T10", "CLAV", "STRN")


def _partner(label: str, labels: set[str]) -> str | None:
    if len(label) > 1 and label[0] in "LR":
        other = ("R" if label[0] == "L" else "L") + label[1:]
        if other in labels:
            return other
    return None


def mirror_markers(
    markers: MarkerData,
    markerset: MarkerSet | None = None,
    midline: tuple[str, ...] = MIDLINE_MARKERS,
) -> MarkerData:
    """The capture of the left/right mirrored performer, for data augmentation.

    Positions are reflected across the plane ``x = 0`` (a horizontal axis in every declared
    protocol, Z-up or Y-up; the heading is removed later, so which vertical plane does not
    matter) and every ``L*``/``R*`` marker pair swaps labels, so the result is a capture of a
    plausible body doing the movement with the other side.

    Single-sided markers (a back marker such as RBAC or RBAK with no left partner) would land
    on the wrong side. The ones the marker set uses are put back on their own side by a
    second reflection, across the mirrored body's sagittal plane, fitted each frame through the
    ``midline`` markers (least-squares plane of C7, T10, CLAV, STRN): that is exact for a back
    that is left/right symmetric and an approximation when the trunk twists (the unseen left
    back marker is assumed to mirror the right one). Midline markers need no such care.
    Frames where a midline marker is missing leave the single-sided marker missing (NaN), to
    be gap-filled like any other gap.
    """
    if not isinstance(markers, MarkerData):
        raise ValueError(f"markers must be MarkerData; got {type(markers).__name__}")
    ms = markerset or detect_marker_set(markers.labels)
    labels = list(markers.labels)
    have = set(labels)
    index = {lab: i for i, lab in enumerate(labels)}
    order = [index[_partner(lab, have) or lab] for lab in labels]
    P = np.array(markers.positions[:, order], dtype=np.float64)
    P[..., 0] *= -1.0
    single = sorted(
        m for m in ms.markers if len(m) > 1 and m[0] in "LR" and _partner(m, have) is None
    )
    if single:
        missing = [m for m in midline if m not in have]
        if missing:
            raise ValueError(f"mirroring needs the midline markers {missing} for {single}")
        mid = P[:, [index[m] for m in midline]]  # (T, M, 3), already mirrored
        c = mid.mean(axis=1)
        n = np.full_like(c, np.nan)  # (T, 3) normals of the least-squares planes
        ok = np.all(np.isfinite(mid), axis=(1, 2))
        if ok.any():
            n[ok] = np.linalg.svd(mid[ok] - c[ok, None], full_matrices=False)[2][:, -1]
        for m in single:
            i = index[m]
            d = np.einsum("ti,ti->t", P[:, i] - c, n)
            P[:, i] = P[:, i] - 2.0 * d[:, None] * n
    return MarkerData(
        labels=markers.labels, rate=markers.rate, units=markers.units, positions=P,
        first_frame=markers.first_frame, raw_labels=markers.raw_labels,
        analog_labels=markers.analog_labels, analog_rate=markers.analog_rate,
        analogs=markers.analogs,
    )  # fmt: skip
