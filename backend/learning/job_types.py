"""The job types the API accepts and how their parameters are validated.

Each entry is a DRF serializer for ``params``; the worker side (``workers/jobs/handlers.py``)
has one handler per name. Adding a job type means adding both.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

from django.conf import settings
from django.db import models
from rest_framework import serializers

from common.fields import IdField
from motions.models import Take
from motions.services import ImportRejected, TakeMeta

from .models import TrainedModel

#: A staged upload's name as ``POST /api/takes/`` makes it (motions.api ``_import_later``).
STAGED_UPLOAD = re.compile(r"uploads/[0-9a-f]{32}\.(bvh|c3d)")


class ImportParams(serializers.Serializer):
    """Import a server folder (``path``), or a large upload that ``POST /api/takes/`` staged."""

    title = "Import motion files"

    upload = serializers.CharField(
        required=False, help_text="set by POST /api/takes/ for large files; not for clients"
    )
    path = serializers.CharField(required=False, help_text="File or folder under an import root")
    filename = serializers.CharField(required=False, max_length=255)
    meta = serializers.DictField(required=False)

    def validate_upload(self, value: str) -> str:
        # Only the upload endpoint stages files and names them; a client naming any media file
        # here would have the worker read it as a take and then delete it.
        if not self.context.get("internal"):
            raise serializers.ValidationError(
                "upload files with POST /api/takes/ (large ones are imported by a job there)"
            )
        if not STAGED_UPLOAD.fullmatch(value):
            raise serializers.ValidationError("not a staged upload name")
        return value

    def validate_meta(self, value: dict[str, Any]) -> dict[str, Any]:
        fields = {f.name for f in dataclasses.fields(TakeMeta)}
        unknown = sorted(set(value) - fields)
        if unknown:
            raise serializers.ValidationError(f"unknown fields {unknown}; known: {sorted(fields)}")
        try:
            TakeMeta(**value).validate()
        except ImportRejected as exc:
            raise serializers.ValidationError(str(exc)) from exc
        return value

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if bool(attrs.get("upload")) == bool(attrs.get("path")):
            raise serializers.ValidationError("give exactly one of 'upload' or 'path'")
        if attrs.get("path"):
            target = Path(attrs["path"]).resolve()
            roots = [Path(r).resolve() for r in settings.EMS_IMPORT_ROOTS]
            if not any(target == r or r in target.parents for r in roots):
                raise serializers.ValidationError(
                    {"path": "must lie under one of the configured import roots (EMS_IMPORT_ROOTS)"}
                )
            if not target.exists():
                raise serializers.ValidationError({"path": f"{target} does not exist"})
        return attrs


class SkeletonTake(IdField):
    """A take with joint rotations (not a markers-only C3D take)."""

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


class TakeParam(serializers.Serializer):
    take = IdField(queryset=Take.objects.all(), help_text="the take")


class PositionsParams(TakeParam):
    """Precompute the world positions the viewer streams for a take."""

    title = "Precompute viewer positions"
    force = serializers.BooleanField(default=False, help_text="recompute even if cached")


SIDES = ("right", "left", "both")


#: Styles that mark a take as its movement's neutral rendition (``reference="neutral"``).
NEUTRAL_STYLES = ("normal", "neutral")


def neutral_reference_takes(take: Take) -> list[Take]:
    """The captured or synthetic takes of ``take``'s content in a neutral style, the same
    performer's when there are any; ValueError naming the take when there is none."""
    refs = list(
        Take.objects.filter(content=take.content, style__in=NEUTRAL_STYLES)
        .exclude(pk=take.pk)
        .exclude(source=Take.Source.GENERATED)
        .select_related("skeleton")
    )
    if take.performer_id is not None:
        refs = [t for t in refs if t.performer_id == take.performer_id] or refs
    if not take.content or not refs:
        raise ValueError(
            f"take {take.pk} ({take.name!r}) has no neutral reference: no other take of "
            f"content {take.content!r} has style 'normal' or 'neutral'; pass neutral_takes"
        )
    return refs


def _check_neutral_references(takes: list[Take], field: str) -> None:
    for take in takes:
        try:
            neutral_reference_takes(take)
        except ValueError as exc:
            raise serializers.ValidationError({field: str(exc)}) from exc


class IntensityTrainParams(serializers.Serializer):
    """Learn to tell high from low intensity (7.4): LDA/Fisher on arm features, grouped CV."""

    title = "Train an intensity classifier"
    high_takes = take_list(help_text="high-intensity takes")
    low_takes = take_list(help_text="low-intensity takes")
    side = serializers.ChoiceField(choices=SIDES, default="both", help_text="which arm(s)")
    features = serializers.CharField(
        required=False, help_text="feature set (default: the one that transfers best)"
    )
    discriminant = serializers.ChoiceField(choices=("lda", "fisher"), default="lda")
    reference = serializers.ChoiceField(
        choices=("none", "neutral"),
        default="none",
        help_text=(
            "neutral: score each take against the neutral take(s) of its movement (speed ratios, "
            "posture offsets); transfers across movements better than absolute speeds"
        ),
    )
    aggregate = serializers.ChoiceField(
        choices=("frames", "mean"),
        required=False,
        help_text="frames: LDA on frames, majority of moving frames; mean: one row per take",
    )
    window = serializers.FloatField(
        required=False, min_value=0.0, max_value=10.0, help_text="feature smoothing window (s)"
    )
    neutral_takes = take_list(
        required=False,
        help_text=(
            "the neutral takes to compare with (reference=neutral); default: the takes of the "
            "same content whose style is 'normal' or 'neutral'"
        ),
    )

    def validate_features(self, value: str) -> str:
        from motionlab.laban.features import FEATURE_SETS

        if value not in FEATURE_SETS:
            raise serializers.ValidationError(f"one of {', '.join(sorted(FEATURE_SETS))}")
        return value

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        high = {t.pk for t in attrs["high_takes"]}
        low = {t.pk for t in attrs["low_takes"]}
        if high & low:
            raise serializers.ValidationError("a take cannot be both high and low")
        if len(high) + len(low) < 3:
            raise serializers.ValidationError("cross-validation needs at least 3 takes")
        neutral = {t.pk for t in attrs.get("neutral_takes") or []}
        if neutral & (high | low):
            raise serializers.ValidationError("a neutral reference take cannot also be high or low")
        if neutral and attrs.get("reference") != "neutral":
            raise serializers.ValidationError("neutral_takes need reference='neutral'")
        if attrs.get("reference") == "neutral" and not neutral:
            _check_neutral_references([*attrs["high_takes"], *attrs["low_takes"]], "neutral_takes")
        # Grouped CV holds out whole takes: a class of one take leaves a fold without it.
        for name, ids in (("high_takes", high), ("low_takes", low)):
            if len(ids) < 2:
                raise serializers.ValidationError(
                    {name: f"cross-validation holds out whole takes, so each class needs 2 takes "
                     f"at least; got {len(ids)}"}
                )  # fmt: skip
        _check_intensity_folds(attrs["high_takes"], attrs["low_takes"])
        return attrs


def _check_intensity_folds(high: list[Take], low: list[Take]) -> None:
    """400 when one of the worker's grouped folds (by take id, up to 5) would train without
    a class: two takes of a class per fold are dealt by id, not by class."""
    from motionlab.laban.intensity import cv_folds

    groups = [t.pk for t in high] + [t.pk for t in low]
    labels = ["high"] * len(high) + ["low"] * len(low)
    for train, test in cv_folds(groups, min(5, len(set(groups)))):
        for name in ("high", "low"):
            if not any(labels[i] == name for i in train):
                held = sorted({groups[i] for i in test if labels[i] == name})
                raise serializers.ValidationError(
                    {f"{name}_takes": f"grouped cross-validation holds out {name} takes {held} "
                     f"together, so one fold trains without a {name} take; add {name} takes"}
                )  # fmt: skip


class IntensityClassifyParams(serializers.Serializer):
    """Label takes high or low intensity with a trained intensity model."""

    title = "Classify intensity"
    model = ModelRef("intensity", help_text="a model from intensity_train")
    takes = take_list(help_text="takes to classify")
    neutral_takes = take_list(
        required=False,
        help_text=(
            "for a model trained with reference=neutral: the neutral takes to compare with "
            "(default: the same content's takes of style 'normal' or 'neutral')"
        ),
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        clf = (attrs["model"].params or {}).get("reference")
        if clf == "neutral" and not attrs.get("neutral_takes"):
            _check_neutral_references(attrs["takes"], "neutral_takes")
        return attrs


#: Upper bounds on list parameters. A pyramid has at most 16 levels here (``levels``), so 17
#: per-band values; 16 alphas are a generous family (the survey design uses 9); 256 joints
#: cover every rig in the shared data (the largest, Character Creator's, has 100). Anything
#: longer is a typo or an attack (5,000 alphas made 5,000 takes and held the database for
#: minutes).
MAX_BAND_VALUES = 17
MAX_ALPHAS = 16
MAX_JOINTS = 256
#: DTW between two takes costs (frames of one) x (frames of the other) in time and memory; 16
#: million cells is one 4,000-frame pair, some 15 s of worker time (the survey budget too,
#: see surveys.services).
MAX_DTW_CELLS = 16_000_000


def _check_same_joints(takes: list[Take], message: str, field: str | None = None) -> None:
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


def _check_alignment(a: Take, b: Take, names: str) -> None:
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


def _check_joints(takes: list[Take], joints: list[str] | None) -> None:
    """Every named joint exists in every take's skeleton (names checked at submit, not in the
    worker, so a typo is a 400 naming it)."""
    for take in takes:
        names = list(take.skeleton.joint_names) if take.skeleton else []
        unknown = [j for j in joints or [] if j not in names]
        if unknown:
            raise serializers.ValidationError(
                {"joints": f"take {take.pk} has no joints {unknown}; it has {names}"}
            )


def _band_count(frames: int) -> int:
    from motionlab.signal.bands import band_count

    return band_count(max(int(frames), 1))


def _check_band_values(name: str, values: list[float], frames: int) -> None:
    """``values`` (gains or deltas, one per band, highest first) fit a take of ``frames``."""
    most = _band_count(frames) + 1
    if not values:
        raise serializers.ValidationError({name: "give at least one value (the highest band)"})
    if len(values) > most:
        raise serializers.ValidationError(
            {name: f"{len(values)} values, but {frames} frames make at most {most} bands"}
        )


def _check_band_length(takes: dict[str, Take]) -> None:
    """Frequency bands need two frames at least (one frame is its own low-pass band)."""
    for name, take in takes.items():
        if take.frame_count < 2:
            message = (
                f"take {take.pk} has {take.frame_count} frame; frequency bands need 2 frames "
                "at least"
            )
            raise serializers.ValidationError({name: message})


def _check_levels(levels: int | None, frames: int) -> None:
    if levels is not None and levels > _band_count(frames):
        raise serializers.ValidationError(
            {"levels": f"{frames} frames allow at most {_band_count(frames)} levels"}
        )


class BandsParams(serializers.Serializer):
    """Laplacian pyramid of chosen joints (3.1, 7.3): band plots like figures 7.11-7.13."""

    title = "Frequency bands of a take"
    take = SkeletonTake(help_text="the take")
    joints = joint_names(help_text="joint names (default: the take's most active joints)")
    levels = serializers.IntegerField(
        required=False, min_value=1, max_value=16,
        help_text="band-pass levels, finest first (default and most: as many as the take's "
        "length allows, at most 16)",
    )  # fmt: skip

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        _check_band_length({"take": attrs["take"]})
        _check_joints([attrs["take"]], attrs.get("joints"))
        _check_levels(attrs.get("levels"), attrs["take"].frame_count)
        return attrs


class BandMixParams(serializers.Serializer):
    """Mix two DTW-aligned takes band by band with the 7.3 formula into a generated take."""

    title = "Band mixing of two takes"
    take_a = SkeletonTake(help_text="take whose low bands and root are kept (e.g. low intensity)")
    take_b = SkeletonTake(help_text="take mixed in (e.g. high intensity)")
    deltas = numbers(
        lo=-2.0, hi=3.0,
        help_text="per band, highest first, the dissertation's delta (7.3): 1 keeps take_a's "
        "band, 0 takes take_b's, between blends; bands after the list keep take_a's",
    )  # fmt: skip
    levels = serializers.IntegerField(required=False, min_value=1, max_value=16)
    feet = serializers.ChoiceField(
        choices=("contact", "free"),
        default="free",
        help_text=(
            "free: the 7.3 formula as it is (every band from take_b gives take_b's angles); "
            "contact: where both takes plant a foot, the mix plants it on take_a's footprints "
            "(leg IK; the root is take_a's), so leg bands from take_b do not skate"
        ),
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        a, b = attrs["take_a"], attrs["take_b"]
        _check_band_length({"take_a": a, "take_b": b})
        _check_same_joints([a, b], "take_a and take_b must share one skeleton")
        _check_alignment(a, b, "take_a and take_b")
        aligned = a.frame_count + b.frame_count - 1  # the longest a DTW path can be
        _check_levels(attrs.get("levels"), aligned)
        _check_band_values("deltas", attrs["deltas"], aligned)
        return attrs


class BandGainParams(serializers.Serializer):
    """An equalizer: per-band gains on one take's joint rotations into a generated take."""

    title = "Band equalizer"
    take = SkeletonTake(help_text="the take")
    gains = numbers(lo=0.0, hi=10.0, help_text="per band, highest first (missing bands keep 1)")
    joints = joint_names(help_text="joints to equalise (default: all)")
    feet = serializers.ChoiceField(
        choices=("contact", "free"),
        default="contact",
        help_text=(
            "contact: feet the take plants stay where it plants them (leg IK), so gained leg "
            "bands do not skate; free: the equalised angles as they are"
        ),
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        _check_band_length({"take": attrs["take"]})
        _check_joints([attrs["take"]], attrs.get("joints"))
        _check_band_values("gains", attrs["gains"], attrs["take"].frame_count)
        return attrs


class TimenormParams(serializers.Serializer):
    """Time-normalise takes by group (7.3): mean and spread per joint; band regression."""

    title = "Time normalisation by intensity"
    takes = take_list(help_text="takes (grouped by their intensity, and performer if asked)")
    by_performer = serializers.BooleanField(default=False)
    harmonics = serializers.IntegerField(default=7, min_value=1, max_value=50)
    length = serializers.IntegerField(default=1000, min_value=10, max_value=10000)
    joints = joint_names(help_text="joints to plot (default: arm and trunk joints)")

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        _check_same_joints(
            attrs["takes"],
            "time normalisation averages joint angles: the takes need one skeleton",
            "takes",
        )
        _check_joints(attrs["takes"][:1], attrs.get("joints"))
        return attrs


class InterpolateParams(serializers.Serializer):
    """Interpolate and extrapolate between a low and a high take (7.5): alpha in [-2, 2]."""

    title = "Interpolate / extrapolate intensity"
    low_take = SkeletonTake(help_text="low-intensity take (alpha 0)")
    high_take = SkeletonTake(help_text="high-intensity take (alpha 1)")
    alphas = numbers(
        default=[-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0],
        max_length=MAX_ALPHAS,
        help_text=f"alphas in [-2, 2] (at most {MAX_ALPHAS})",
    )
    timing = serializers.ChoiceField(choices=("low", "high", "blend"), default="blend")
    feet = serializers.ChoiceField(
        choices=("contact", "free"),
        default="contact",
        help_text=(
            "contact: where both takes plant a foot, the result plants it too (leg IK, the "
            "body lowered where a leg cannot reach), so extrapolated feet neither float, sink "
            "nor slide; free: the plain per-joint slerp"
        ),
    )

    def validate_alphas(self, value: list[float]) -> list[float]:
        if not value or any(not -2.0 <= a <= 2.0 for a in value):
            raise serializers.ValidationError("give one or more alphas within [-2, 2]")
        repeated = sorted({a for a in value if value.count(a) > 1})
        if repeated:  # each would be the same generated take again
            raise serializers.ValidationError(
                f"alphas repeat: {', '.join(f'{a:g}' for a in repeated)}; give each once"
            )
        return value

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        pair = [attrs["low_take"], attrs["high_take"]]
        _check_same_joints(pair, "low_take and high_take must share one skeleton")
        _check_alignment(attrs["low_take"], attrs["high_take"], "low_take and high_take")
        return attrs


class PersonalityTrainParams(serializers.Serializer):
    """Classify takes into personalities (7.6): states/drives from annotations, or style."""

    title = "Train a personality classifier"
    takes = take_list(help_text="labelled takes")
    label = serializers.ChoiceField(choices=("style", "state_drive"), default="style")  # type: ignore[assignment]
    method = serializers.ChoiceField(choices=("lda", "forest", "logistic"), default="lda")
    group_by = serializers.ChoiceField(
        choices=("content", "performer"),
        default="content",
        help_text="cross-validation leaves one of these out at a time",
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        takes = attrs["takes"]
        if attrs["label"] == "style":
            unlabelled = [t.pk for t in takes if not (t.style or "").strip()]
            if unlabelled:
                raise serializers.ValidationError(
                    {"takes": f"takes {unlabelled} have no style (label='style' reads it)"}
                )
            # Styles and contents are compared as stored, as the worker labels and groups them.
            if len({t.style for t in takes}) < 2:
                raise serializers.ValidationError({"takes": "the takes need two styles or more"})
        if attrs["group_by"] == "content":
            groups = {t.content for t in takes}
        else:
            groups = {t.performer_id for t in takes}
        if len(groups) < 2:
            raise serializers.ValidationError(
                {"group_by": f"cross-validation by {attrs['group_by']} needs two groups or more; "
                 "the takes have one"}
            )  # fmt: skip
        if attrs["label"] == "style" and attrs["method"] == "lda":
            # LDA fits only on more takes than classes; each fold trains without one group.
            classes = len({t.style for t in takes})
            keys = [t.content if attrs["group_by"] == "content" else t.performer_id for t in takes]
            fewest = min(sum(k != g for k in keys) for g in set(keys))
            if fewest <= classes:
                raise serializers.ValidationError(
                    {"takes": f"leaving one {attrs['group_by']} out leaves {fewest} training takes "
                     f"for {classes} styles; LDA needs more takes than classes (add takes, or "
                     "use method 'forest' or 'logistic')"}
                )  # fmt: skip
        return attrs


class PersonalityApplyParams(serializers.Serializer):
    """Give a take the personality of a class (7.6, Pullen-style band transfer)."""

    title = "Apply a personality"
    model = ModelRef("personality", help_text="a model from personality_train")
    take = SkeletonTake(help_text="the take to restyle")
    target = serializers.CharField(help_text="class to move towards (e.g. a style name)")
    amount = serializers.FloatField(default=1.0, min_value=0.0, max_value=2.0)

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        metrics = attrs["model"].metrics or {}
        classes = [str(c) for c in metrics.get("classes") or metrics.get("labels") or []]
        if classes and attrs["target"] not in classes:
            raise serializers.ValidationError(
                {"target": f"model {attrs['model'].pk} knows the classes {classes}"}
            )
        # The transfer copies bands from the model's training takes with the take's joints;
        # a take of another rig would only fail in the worker.
        take = attrs["take"]
        trained = list(attrs["model"].training_takes.select_related("skeleton"))
        if trained and not any(
            take.skeleton is not None and take.skeleton.same_joints(t.skeleton) for t in trained
        ):
            joints = take.skeleton.joint_count if take.skeleton else 0
            raise serializers.ValidationError(
                {"take": f"model {attrs['model'].pk} was trained on takes of other rigs: none "
                 f"has the joints of take {take.pk} ({joints} joints) to transfer from"}
            )  # fmt: skip
        return attrs


class SurveyGenerateParams(serializers.Serializer):
    """Generate a survey campaign's clips and questions (started by POST /api/surveys/)."""

    title = "Generate survey clips"
    campaign = serializers.IntegerField(help_text="campaign id")

    def validate_campaign(self, value: int) -> int:
        from surveys.models import Campaign
        from surveys.services import check_regenerable

        campaign = Campaign.objects.filter(pk=value).first()
        if campaign is None:
            raise serializers.ValidationError(f"campaign {value} does not exist")
        check_regenerable(campaign)  # 409 once experts have seen or answered its questions
        return value


# ---------------------------------------------------------------------------- deformable spine


class AnyTake(IdField):
    """A take of either kind (skeleton or markers-only C3D)."""

    default_error_messages = {
        "does_not_exist": "take {pk_value} does not exist",
        "incorrect_type": "expected a take id, got {data_type}",
    }

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("queryset", Take.objects.select_related("skeleton", "markers"))
        super().__init__(**kwargs)


def _skeleton(take: Take) -> Any:
    from motions.services import skeleton_from_row

    if take.skeleton is None:
        raise ValueError(f"take {take.pk} has no skeleton")
    return skeleton_from_row(take.skeleton)


def _has_stored_spine(take: Take) -> bool:
    from motions import storage

    return bool(take.data_path) and storage.exists(f"{take.data_path}/spine.npz")


def spine_chain_of(take: Take) -> tuple[str, ...]:
    """The control points a take's own data gives the spine learner; ValueError if none."""
    if take.kind == Take.Kind.MARKERS:
        from motionlab.spine.markersets import detect_marker_set

        labels = list(getattr(getattr(take, "markers", None), "labels", None) or [])
        try:
            return tuple(detect_marker_set(labels).chain_names)
        except ValueError as exc:
            raise ValueError(f"take {take.pk} has no usable trunk markers: {exc}") from exc
    from motionlab.spine.pipeline import bvh_spine_names

    names = bvh_spine_names(_skeleton(take)) if take.skeleton else None
    if not names or len(names) < 3:
        raise ValueError(
            f"take {take.pk} has no deformable spine in its data (needs C3D trunk markers or a "
            "CMU / Character Creator BVH spine)"
        )
    return names


def _check_maps_to_standard(take: Take) -> None:
    if take.kind == Take.Kind.MARKERS:
        spine_chain_of(take)  # the rigid body is fitted from the declared marker set
        return
    from motionlab.spine.pipeline import maps_to_standard

    if not maps_to_standard(_skeleton(take)):
        raise ValueError(
            f"take {take.pk}'s skeleton does not map to the 17 standard joints (known rigs: "
            "Bandai Namco, CMU, Character Creator, or the standard names)"
        )


def _check_c(value: float) -> float:
    import math

    from motionlab.spine.pipeline import C_RANGE

    if not math.isfinite(value):
        raise serializers.ValidationError("c must be a finite number")
    if not C_RANGE[0] <= value <= C_RANGE[1]:
        raise serializers.ValidationError(
            f"c must lie within [{C_RANGE[0]:g}, {C_RANGE[1]:g}] (0.5 is neutral)"
        )
    return value


SPINE_VARIANTS = ("stable", "recursion")
SPINE_FILTERS = ("ukf", "smoother", "none")


class SpineTrainParams(serializers.Serializer):
    """Learn a deformable spine from rigid skeletons (8.2-8.3): all learners, blocked CV, tables."""

    title = "Train a deformable spine"
    takes = serializers.ListField(
        child=AnyTake(), allow_empty=False,
        help_text="training takes with a deformable spine (C3D trunk markers or CMU/CC BVH)",
    )  # fmt: skip
    test_takes = serializers.ListField(
        child=AnyTake(), allow_empty=False,
        help_text="held-out takes (ideally other subjects) for test_mse",
    )  # fmt: skip
    algorithm = serializers.ChoiceField(
        choices=(), required=False,
        help_text="learner to use (default: the best by blocked cross-validation)",
    )  # fmt: skip
    params = serializers.DictField(
        required=False, help_text='hyper-parameters of the algorithm (e.g. {"alpha": 10})'
    )
    step = serializers.IntegerField(
        default=4, min_value=1, max_value=120, help_text="keep every step-th frame for learning"
    )
    tables = serializers.BooleanField(default=True, help_text="compute the 8.1-8.4 tables")
    mirror = serializers.BooleanField(
        default=False,
        help_text="also train on the left/right mirrored copy of every training capture "
        "(C3D takes only; data augmentation, never tested on)",
    )

    def get_fields(self) -> dict[str, serializers.Field]:
        from motionlab.spine.pipeline import algorithms

        fields = super().get_fields()
        fields["algorithm"].choices = algorithms()  # type: ignore[attr-defined]
        return fields

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        train, test = attrs["takes"], attrs["test_takes"]
        if len({t.pk for t in train}) != len(train) or len({t.pk for t in test}) != len(test):
            raise serializers.ValidationError("a take is listed twice")
        overlap = sorted({t.pk for t in train} & {t.pk for t in test})
        if overlap:
            raise serializers.ValidationError(
                {"test_takes": f"takes {overlap} are also training takes"}
            )
        if attrs.get("mirror"):
            bvh = [t.pk for t in train if t.kind != Take.Kind.MARKERS]
            if bvh:
                raise serializers.ValidationError(
                    {"mirror": f"mirrored copies are made from C3D captures only; takes {bvh} "
                     "are BVH takes"}
                )  # fmt: skip
        chains = {}
        for field in ("takes", "test_takes"):
            for t in attrs[field]:
                try:
                    chains[t.pk] = spine_chain_of(t)
                except ValueError as exc:
                    raise serializers.ValidationError({field: str(exc)}) from exc
        if len(set(chains.values())) > 1:
            raise serializers.ValidationError(
                "all takes need the same spine chain (one marker set or one rig family); got "
                + "; ".join(f"take {k}: {'/'.join(v)}" for k, v in chains.items())
            )
        params = attrs.get("params") or {}
        if params:
            algo = attrs.get("algorithm")
            if not algo:
                raise serializers.ValidationError({"params": "params need an algorithm"})
            from motionlab.spine.pipeline import learner_param_defaults

            defaults = learner_param_defaults(algo)
            unknown = sorted(set(params) - set(defaults))
            if unknown:
                raise serializers.ValidationError({"params": f"{algo} has no parameters {unknown}"})
            bad = [k for k, v in params.items() if not isinstance(v, int | float | str | bool)]
            if bad or any(isinstance(v, float) and v != v for v in params.values()):
                raise serializers.ValidationError({"params": f"values must be scalars: {bad}"})
            for key, value in params.items():
                want = _scalar_kind(defaults.get(key))
                if want and _scalar_kind(value) not in want:
                    raise serializers.ValidationError(
                        {"params": f"{algo} {key} must be {' or '.join(want)}, not {value!r}"}
                    )
        return attrs


def _scalar_kind(value: Any) -> tuple[str, ...]:
    """What kind of value a hyper-parameter takes, judged by its default (``()``: any)."""
    if isinstance(value, bool):
        return ("a boolean",)
    if isinstance(value, int | float):
        return ("a number",)
    if isinstance(value, str):
        return ("a string",)
    return ()


def _check_own_rig(take: Take) -> None:
    """400 unless ``take`` has a BVH rig of its own that can carry a deformable spine."""
    if take.kind == Take.Kind.MARKERS:
        raise serializers.ValidationError(
            {"rig": f"take {take.pk} is a C3D capture: it has no rig of its own; use rig "
                    "'standard'"}
        )  # fmt: skip
    if (take.provenance or {}).get("rig") == "standard":
        rigid = take.provenance.get("rigid_take")
        raise serializers.ValidationError(
            {"rig": f"take {take.pk} already plays a spine on the standard rig; start from its "
                    f"rigid take ({rigid}) for rig 'source'"}
        )  # fmt: skip


SPINE_RIGS = ("standard", "source")
SPINE_RIG_HELP = (
    "standard: the 17 standard joints plus a joint per spine point (what the spine view "
    "draws); source: the source BVH's own rig, names and fingers kept, its spine and neck "
    "joints given position channels that carry the deformation (for export to an animation "
    "package)"
)


class SpineReconstructParams(serializers.Serializer):
    """Put a learned deformable spine into a rigid take (8.3): UKF over time, template FK."""

    title = "Reconstruct a deformable spine"
    model = ModelRef("spine", help_text="a model from spine_train")
    take = AnyTake(help_text="a take whose skeleton maps to the 17 standard joints")
    filter = serializers.ChoiceField(
        choices=SPINE_FILTERS,
        default="ukf",
        help_text="temporal filter: causal UKF, smoother, none",
    )
    rig = serializers.ChoiceField(choices=SPINE_RIGS, default="standard", help_text=SPINE_RIG_HELP)

    def validate_take(self, take: Take) -> Take:
        try:
            _check_maps_to_standard(take)
        except ValueError as exc:
            raise serializers.ValidationError(str(exc)) from exc
        return take

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if attrs.get("rig") == "source":
            _check_own_rig(attrs["take"])
        return attrs


class SpineExaggerateParams(serializers.Serializer):
    """Squash and stretch (8.3): exaggerate (c > 0.5) or diminish (c < 0.5) a deformable spine."""

    title = "Exaggerate a deformable spine"
    take = AnyTake(help_text="a deformable take, or a take with its own spine (C3D / CMU / CC)")
    c = serializers.FloatField(help_text="the knob: 0.5 neutral, above widens, below narrows")
    variant = serializers.ChoiceField(
        choices=SPINE_VARIANTS, default="stable",
        help_text="stable: deviation from a low-pass scaled by 2c; recursion: the 8.3 recursion",
    )  # fmt: skip
    limbs = serializers.BooleanField(
        default=False, help_text="also exaggerate limbs whose movement coincides with the spine's"
    )
    rig = serializers.ChoiceField(choices=SPINE_RIGS, default="standard", help_text=SPINE_RIG_HELP)

    def validate_c(self, value: float) -> float:
        return _check_c(value)

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if attrs.get("rig") == "source":
            take = attrs["take"]
            rigid = (take.provenance or {}).get("rigid_take")
            if take.source == Take.Source.GENERATED and rigid is not None:
                source = Take.objects.filter(pk=rigid).first()
                if source is None:
                    raise serializers.ValidationError(
                        {"rig": f"the rigid take {rigid} this spine came from is gone: use "
                                "rig 'standard'"}
                    )  # fmt: skip
                _check_own_rig(source)
            else:
                _check_own_rig(take)
        return attrs

    def validate_take(self, take: Take) -> Take:
        if _has_stored_spine(take):
            return take
        try:
            spine_chain_of(take)
        except ValueError as exc:
            raise serializers.ValidationError(str(exc)) from exc
        return take


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "import": ImportParams,
    "positions": PositionsParams,
    "intensity_train": IntensityTrainParams,
    "intensity_classify": IntensityClassifyParams,
    "bands": BandsParams,
    "band_mix": BandMixParams,
    "band_gain": BandGainParams,
    "timenorm": TimenormParams,
    "interpolate": InterpolateParams,
    "personality_train": PersonalityTrainParams,
    "personality_apply": PersonalityApplyParams,
    "survey_generate": SurveyGenerateParams,
    "spine_train": SpineTrainParams,
    "spine_reconstruct": SpineReconstructParams,
    "spine_exaggerate": SpineExaggerateParams,
}


def _plain(value: Any) -> Any:
    """Validated data as JSON: model instances become their ids."""
    if isinstance(value, models.Model):
        return value.pk
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def validate_params(job_type: str, params: Any, *, internal: bool = False) -> dict[str, Any]:
    """The cleaned ``params`` of a ``job_type`` job, or a ValidationError (400).

    ``internal`` marks a job the server submits itself (an upload's import), which may set
    parameters no client may (``upload``).
    """
    if job_type not in JOB_TYPES:
        known = ", ".join(sorted(JOB_TYPES))
        raise serializers.ValidationError(
            {"type": f"unknown job type {job_type!r}; one of {known}"}
        )
    if not isinstance(params, dict):
        raise serializers.ValidationError({"params": "must be an object"})
    ser = JOB_TYPES[job_type](data=params, context={"internal": internal})
    unknown = sorted(set(params) - set(ser.fields))
    if unknown:
        raise serializers.ValidationError(
            {"params": {k: f"{job_type} has no parameter {k!r}" for k in unknown}}
        )
    if not ser.is_valid():
        raise serializers.ValidationError({"params": ser.errors})
    return _plain(dict(ser.validated_data))


def _related_model(field: serializers.RelatedField) -> Any:
    queryset = field.queryset
    return getattr(queryset, "model", None)


def _field_kind(field: serializers.Field) -> str:
    if isinstance(field, serializers.ManyRelatedField):
        return "takes" if _related_model(field.child_relation) is Take else "models"
    if isinstance(field, serializers.PrimaryKeyRelatedField):
        return "take" if _related_model(field) is Take else "model"
    if isinstance(field, serializers.ListField):
        child = field.child
        if isinstance(child, serializers.PrimaryKeyRelatedField):
            return "takes"
        if isinstance(child, serializers.FloatField | serializers.IntegerField):
            return "numbers"
        return "strings" if isinstance(child, serializers.CharField) else "object"
    if isinstance(field, serializers.BooleanField):
        return "boolean"
    if isinstance(field, serializers.ChoiceField):
        return "choice"
    if isinstance(field, serializers.FloatField | serializers.IntegerField):
        return "number"
    if isinstance(field, serializers.DictField | serializers.JSONField):
        return "object"
    return "string"


def describe_job_types() -> list[dict[str, Any]]:
    """Each job type's parameters, derived from its serializer, for forms and integrators."""
    out = []
    for name, cls in JOB_TYPES.items():
        fields = []
        for fname, field in cls().fields.items():
            entry: dict[str, Any] = {
                "name": fname,
                "kind": _field_kind(field),
                "required": bool(field.required),
                "help": str(field.help_text or ""),
            }
            if field.default is not serializers.empty:
                entry["default"] = field.default() if callable(field.default) else field.default
            if isinstance(field, serializers.ChoiceField):
                entry["choices"] = [str(c) for c in field.choices]
            fields.append(entry)
        # The first paragraph of the docstring, without reST literal markup (shown to users).
        doc = (cls.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ").replace("``", "")
        out.append(
            {
                "type": name,
                "title": getattr(cls, "title", name),
                "description": doc,
                "fields": fields,
            }
        )
    return out
