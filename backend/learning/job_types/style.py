"""Job family ``style``: frequency bands, band mixing, the band equalizer and time
normalisation (3.1, 7.3).

Handlers: ``workers/jobs/style.py``; engine: ``motionlab.laban.style`` (on
``motionlab.signal.bands``).
"""

from __future__ import annotations

from typing import Any

from rest_framework import serializers

from motionlab.laban.interpolation import FEET_MODES

from .fields import (
    SkeletonTake,
    check_alignment,
    check_band_length,
    check_band_values,
    check_joints,
    check_levels,
    check_same_joints,
    joint_names,
    numbers,
    take_list,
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
        check_band_length({"take": attrs["take"]})
        check_joints([attrs["take"]], attrs.get("joints"))
        check_levels(attrs.get("levels"), attrs["take"].frame_count)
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
        choices=FEET_MODES,
        default="free",
        help_text=(
            "free: the 7.3 formula as it is (every band from take_b gives take_b's angles); "
            "contact: where both takes plant a foot, the mix plants it on take_a's footprints "
            "(leg IK; the root is take_a's), so leg bands from take_b do not skate"
        ),
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        a, b = attrs["take_a"], attrs["take_b"]
        check_band_length({"take_a": a, "take_b": b})
        check_same_joints([a, b], "take_a and take_b must share one skeleton")
        check_alignment(a, b, "take_a and take_b")
        aligned = a.frame_count + b.frame_count - 1  # the longest a DTW path can be
        check_levels(attrs.get("levels"), aligned)
        check_band_values("deltas", attrs["deltas"], aligned)
        return attrs


class BandGainParams(serializers.Serializer):
    """An equalizer: per-band gains on one take's joint rotations into a generated take."""

    title = "Band equalizer"
    take = SkeletonTake(help_text="the take")
    gains = numbers(lo=0.0, hi=10.0, help_text="per band, highest first (missing bands keep 1)")
    joints = joint_names(help_text="joints to equalise (default: all)")
    feet = serializers.ChoiceField(
        choices=FEET_MODES,
        default="contact",
        help_text=(
            "contact: feet the take plants stay where it plants them (leg IK), so gained leg "
            "bands do not skate; free: the equalised angles as they are"
        ),
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        check_band_length({"take": attrs["take"]})
        check_joints([attrs["take"]], attrs.get("joints"))
        check_band_values("gains", attrs["gains"], attrs["take"].frame_count)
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
        check_same_joints(
            attrs["takes"],
            "time normalisation averages joint angles: the takes need one skeleton",
            "takes",
        )
        check_joints(attrs["takes"][:1], attrs.get("joints"))
        return attrs


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "bands": BandsParams,
    "band_mix": BandMixParams,
    "band_gain": BandGainParams,
    "timenorm": TimenormParams,
}
