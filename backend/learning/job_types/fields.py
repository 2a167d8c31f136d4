"""Parameter fields and checks that several job families share."""

from __future__ import annotations

from typing import Any

from rest_framework import serializers

from common.fields import IdField
from motionlab.signal.bands import band_count
from motions.capabilities import CAPABILITIES, missing
from motions.models import Take

from ..limits import MAX_BAND_VALUES, MAX_DTW_CELLS, MAX_JOINTS
from ..models import TrainedModel

#: The take kinds, as ``inputs`` in ``GET /api/job-types/`` names them (also capabilities).
ALL_KINDS = (str(Take.Kind.SKELETON), str(Take.Kind.MARKERS))


class TakeRef(IdField):
    """A take input and what it must be: ``kinds`` (the take kinds it accepts) and
    ``requires`` (capability names of :mod:`motions.capabilities`, all needed). The same
    names describe the input in ``GET /api/job-types/`` (:meth:`requirements`) and refuse a
    take here, with the check's own reason, so a picker and the validation cannot disagree."""

    kinds: tuple[str, ...] = ALL_KINDS

    def __init__(self, *, requires: tuple[str, ...] = (), **kwargs: Any) -> None:
        unknown = [r for r in requires if r not in CAPABILITIES]
        if unknown:
            raise ValueError(f"unknown take requirements {unknown}; known: {list(CAPABILITIES)}")
        self.requires = tuple(requires)
        super().__init__(**kwargs)

    def requirements(self) -> dict[str, list[str]]:
        return {"kind": list(self.kinds), "requires": list(self.requires)}

    def to_internal_value(self, data: Any) -> Any:
        take = super().to_internal_value(data)
        reason = missing(take, self.requires)
        if reason is not None:
            raise serializers.ValidationError(reason)
        return take


class SkeletonTake(TakeRef):
    """A take with joint rotations (not a markers-only C3D take)."""

    kinds = (str(Take.Kind.SKELETON),)
    default_error_messages = {
        "does_not_exist": "take {pk_value} does not exist or holds markers only (no skeleton)",
        "incorrect_type": "expected a take id, got {data_type}",
    }

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("queryset", Take.objects.filter(kind=Take.Kind.SKELETON))
        super().__init__(**kwargs)


def take_list(**kwargs: Any) -> serializers.ManyRelatedField:
    kwargs.setdefault("allow_empty", False)
    return SkeletonTake(many=True, **kwargs)  # type: ignore[return-value]  # many=True builds a ManyRelatedField


class ModelRef(IdField):
    default_error_messages = {
        "does_not_exist": "model {pk_value} does not exist or is not {article} {algorithm} model",
        "incorrect_type": "expected a model id, got {data_type}",
    }

    def __init__(self, algorithm: str, **kwargs: Any) -> None:
        self.algorithm = algorithm
        kwargs.setdefault("queryset", TrainedModel.objects.filter(algorithm=algorithm))
        super().__init__(**kwargs)

    def fail(self, key: str, **kwargs: Any) -> Any:
        article = "an" if self.algorithm[:1].lower() in "aeiou" else "a"
        return super().fail(key, algorithm=self.algorithm, article=article, **kwargs)


class AnyTake(TakeRef):
    """A take of either kind (skeleton or markers-only C3D)."""

    default_error_messages = {
        "does_not_exist": "take {pk_value} does not exist",
        "incorrect_type": "expected a take id, got {data_type}",
    }

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("queryset", Take.objects.select_related("skeleton", "markers"))
        super().__init__(**kwargs)


def check_same_joints(takes: list[Take], message: str, field: str | None = None) -> None:
    """400 unless every take has the first one's joint names and parents (what the rotation
    methods need; rest and End Site offsets may differ, see ``Skeleton.same_joints``)."""
    first = takes[0].skeleton
    for take in takes[1:]:
        if first is None or not first.same_joints(take.skeleton):
            detail = (
                f"{message} (the same joint names and parents): take {takes[0].pk} has "
                f"{first.joint_count if first else 0} joints, take {take.pk} "
                f"{take.skeleton.joint_count if take.skeleton else 0}"
            )
            if first and take.skeleton and first.joint_count == take.skeleton.joint_count:
                detail += " with other names or parents"
            raise serializers.ValidationError({field: detail} if field else detail)


def check_alignment(a: Take, b: Take, names: str) -> None:
    cells = int(a.frame_count) * int(b.frame_count)
    if cells > MAX_DTW_CELLS:
        raise serializers.ValidationError(
            f"aligning {names} ({a.frame_count} x {b.frame_count} frames) is beyond the "
            f"{MAX_DTW_CELLS:,} frame pairs one job may align; cut the takes into segments"
        )


def numbers(*, lo: float = -1e3, hi: float = 1e3, **kwargs: Any) -> serializers.ListField:
    """A list of finite numbers within ``[lo, hi]``."""
    kwargs.setdefault("max_length", MAX_BAND_VALUES)
    return serializers.ListField(child=serializers.FloatField(min_value=lo, max_value=hi), **kwargs)


def joint_names(**kwargs: Any) -> serializers.ListField:
    return serializers.ListField(
        child=serializers.CharField(max_length=128), required=False, max_length=MAX_JOINTS, **kwargs
    )


def check_joints(takes: list[Take], joints: list[str] | None) -> None:
    """Every named joint exists in every take's skeleton (names checked at submit, not in the
    worker, so a typo is a 400 naming it)."""
    for take in takes:
        names = list(take.skeleton.joint_names) if take.skeleton else []
        unknown = [j for j in joints or [] if j not in names]
        if unknown:
            raise serializers.ValidationError(
                {"joints": f"take {take.pk} has no joints {unknown}; it has {names}"}
            )


def _bands_for(frames: int) -> int:
    return band_count(max(int(frames), 1))


def check_band_values(name: str, values: list[float], frames: int) -> None:
    """``values`` (gains or deltas, one per band, highest first) fit a take of ``frames``."""
    most = _bands_for(frames) + 1
    if not values:
        raise serializers.ValidationError({name: "give at least one value (the highest band)"})
    if len(values) > most:
        raise serializers.ValidationError(
            {name: f"{len(values)} values, but {frames} frames make at most {most} bands"}
        )


def check_band_length(takes: dict[str, Take]) -> None:
    """Frequency bands need two frames at least (one frame is its own low-pass band)."""
    for name, take in takes.items():
        if take.frame_count < 2:
            message = (
                f"take {take.pk} has {take.frame_count} frame; frequency bands need 2 frames "
                "at least"
            )
            raise serializers.ValidationError({name: message})


def check_levels(levels: int | None, frames: int) -> None:
    if levels is not None and levels > _bands_for(frames):
        raise serializers.ValidationError(
            {"levels": f"{frames} frames allow at most {_bands_for(frames)} levels"}
        )
