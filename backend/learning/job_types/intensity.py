"""Job family ``intensity``: train and apply the high/low intensity classifier (7.4).

Handlers: ``workers/jobs/intensity.py``; engine: ``motionlab.laban.intensity``.
"""

from __future__ import annotations

from typing import Any

from rest_framework import serializers

from motionlab.laban.features import FEATURE_SETS
from motionlab.laban.intensity import cv_folds
from motions.models import Take
from motions.selectors import neutral_reference_takes

from .fields import ModelRef, take_list

SIDES = ("right", "left", "both")


def _has_neutral_reference(take: Take) -> bool:
    try:
        neutral_reference_takes(take)
    except ValueError:
        return False
    return True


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
        required=False,
        help_text=(
            "neutral: score each take against the neutral take(s) of its movement (speed ratios, "
            "posture offsets); transfers across movements better than absolute speeds. Default: "
            "neutral when neutral_takes are given or every take has a neutral rendition of its "
            "movement (style 'normal' or 'neutral'), else none; the result says which"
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
        if "reference" not in attrs:
            takes = [*attrs["high_takes"], *attrs["low_takes"]]
            every = bool(neutral) or all(_has_neutral_reference(t) for t in takes)
            attrs["reference"] = "neutral" if every else "none"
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


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "intensity_train": IntensityTrainParams,
    "intensity_classify": IntensityClassifyParams,
}
