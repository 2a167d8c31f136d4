"""What a take's data can feed: the capabilities the job types require of their take inputs.

One home for each check. The job types' take fields refuse a take with :func:`require` (a 400
naming what is missing) and describe their requirements by capability name in
``GET /api/job-types/``; the take representation lists the capabilities a take has
(:func:`capabilities_of`), so a picker evaluates the same rule client-side. A requirement the
picker reads and the check that refuses a take are therefore one function.

The names (documented in the README's job-types section):

``skeleton``
    joint rotations (a BVH take, or one a job made).
``markers``
    markers only (a C3D capture).
``standard_joints``
    maps to the 17 standard joints (a known rig, or C3D trunk markers the rigid body is fitted
    from): what ``spine_reconstruct`` needs.
``captured_spine``
    its own data carries a deformable spine (C3D trunk markers, a CMU / Character Creator BVH
    spine): what ``spine_train`` learns from.
``spine_data``
    a spine job made it: it carries stored spine data (``spine.npz``).
``deformable_spine``
    ``captured_spine`` or ``spine_data``: a spine ``spine_exaggerate`` and the spine view use.

Checks that read a skeleton cache their answer per skeleton row (takes of one rig share it),
so a page of takes costs one rig detection per skeleton and no query beyond the list's own
``select_related("skeleton", "markers")``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from motionlab.spine.markersets import detect_marker_set
from motionlab.spine.pipeline import bvh_spine_names, maps_to_standard

from .models import Take
from .services import skeleton_from_row

__all__ = [
    "CAPABILITIES",
    "SPINE_JOB_TYPES",
    "Cache",
    "capabilities_of",
    "missing",
    "require",
    "spine_chain_of",
]

#: Job types whose takes carry stored spine data (they write ``spine.npz`` with the take).
SPINE_JOB_TYPES = ("spine_reconstruct", "spine_exaggerate")

#: Per-call memo of skeleton-derived answers: ``(check, skeleton id) -> error or None``.
Cache = dict[tuple[str, int], str | None]


def _markers_chain(take: Take) -> tuple[str, ...]:
    labels = list(getattr(getattr(take, "markers", None), "labels", None) or [])
    try:
        return tuple(detect_marker_set(labels).chain_names)
    except ValueError as exc:
        raise ValueError(f"take {take.pk} has no usable trunk markers: {exc}") from exc


def spine_chain_of(take: Take) -> tuple[str, ...]:
    """The control points a take's own data gives the spine learner; ValueError if none."""
    if take.kind == Take.Kind.MARKERS:
        return _markers_chain(take)
    names = bvh_spine_names(skeleton_from_row(take.skeleton)) if take.skeleton else None
    if not names or len(names) < 3:
        raise ValueError(
            f"take {take.pk} has no deformable spine in its data (needs C3D trunk markers or a "
            "CMU / Character Creator BVH spine)"
        )
    return names


def _kind(kind: str) -> Callable[[Take], None]:
    def check(take: Take) -> None:
        if take.kind != kind:
            what = "markers only (no skeleton)" if kind == Take.Kind.SKELETON else "a skeleton"
            raise ValueError(f"take {take.pk} holds {what}")

    return check


def _standard_joints(take: Take) -> None:
    if take.kind == Take.Kind.MARKERS:
        _markers_chain(take)  # the rigid body is fitted from the declared marker set
        return
    if take.skeleton is None or not maps_to_standard(skeleton_from_row(take.skeleton)):
        raise ValueError(
            f"take {take.pk}'s skeleton does not map to the 17 standard joints (known rigs: "
            "Bandai Namco, CMU, Character Creator, or the standard names)"
        )


def _captured_spine(take: Take) -> None:
    spine_chain_of(take)


def _spine_data(take: Take) -> None:
    if (take.provenance or {}).get("type") not in SPINE_JOB_TYPES:
        raise ValueError(
            f"take {take.pk} carries no spine data (a spine_reconstruct or spine_exaggerate "
            "job makes a take that does)"
        )


def _deformable_spine(take: Take) -> None:
    if (take.provenance or {}).get("type") in SPINE_JOB_TYPES:
        return
    spine_chain_of(take)


#: Each capability's check: returns when the take has it, else raises ValueError saying why.
CAPABILITIES: dict[str, Callable[[Take], None]] = {
    "skeleton": _kind(Take.Kind.SKELETON),
    "markers": _kind(Take.Kind.MARKERS),
    "standard_joints": _standard_joints,
    "captured_spine": _captured_spine,
    "spine_data": _spine_data,
    "deformable_spine": _deformable_spine,
}

# Checks whose answer depends on the skeleton row alone for a skeleton take (memoised).
_BY_SKELETON = frozenset({"standard_joints", "captured_spine"})


def _why_not(take: Take, name: str, cache: Cache | None) -> str | None:
    check = CAPABILITIES[name]
    key = None
    if (
        cache is not None
        and name in _BY_SKELETON
        and take.kind == Take.Kind.SKELETON
        and take.skeleton_id is not None
    ):
        key = (name, int(take.skeleton_id))
        if key in cache:
            cached = cache[key]
            return None if cached is None else cached.replace("take {pk}", f"take {take.pk}")
    try:
        check(take)
        error = None
    except ValueError as exc:
        error = str(exc)
    if key is not None and cache is not None:
        cache[key] = None if error is None else error.replace(f"take {take.pk}", "take {pk}")
    return error


def capabilities_of(take: Take, cache: Cache | None = None) -> list[str]:
    """The capability names ``take`` has, in :data:`CAPABILITIES` order."""
    out: list[str] = []
    for name in CAPABILITIES:
        if name == "deformable_spine":
            # The union of the two before it (saves a second rig or marker-set detection).
            if "spine_data" in out or "captured_spine" in out:
                out.append(name)
            continue
        if _why_not(take, name, cache) is None:
            out.append(name)
    return out


def missing(take: Take, requires: Any) -> str | None:
    """Why ``take`` lacks one of the capabilities ``requires`` names, or None if it has all."""
    for name in requires:
        error = _why_not(take, name, None)
        if error is not None:
            return error
    return None


def require(take: Take, requires: Any) -> None:
    """ValueError saying what ``take`` lacks unless it has every capability in ``requires``."""
    error = missing(take, requires)
    if error is not None:
        raise ValueError(error)
