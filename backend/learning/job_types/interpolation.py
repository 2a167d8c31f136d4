"""Job family ``interpolation``: interpolate and extrapolate between a low and a high take
(7.5).

Handler: ``workers/jobs/interpolation.py``; engine: ``motionlab.laban.interpolation``.
"""

from __future__ import annotations

from typing import Any

from rest_framework import serializers

from motionlab.laban.interpolation import FEET_MODES

from ..limits import ALPHA_RANGE, MAX_ALPHAS
from .fields import SkeletonTake, check_alignment, check_same_joints, numbers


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
        choices=FEET_MODES,
        default="contact",
        help_text=(
            "contact: where both takes plant a foot, the result plants it too (leg IK, the "
            "body lowered where a leg cannot reach), so extrapolated feet neither float, sink "
            "nor slide; free: the plain per-joint slerp"
        ),
    )

    def validate_alphas(self, value: list[float]) -> list[float]:
        lo, hi = ALPHA_RANGE
        if not value or any(not lo <= a <= hi for a in value):
            raise serializers.ValidationError(f"give one or more alphas within [{lo:g}, {hi:g}]")
        repeated = sorted({a for a in value if value.count(a) > 1})
        if repeated:  # each would be the same generated take again
            raise serializers.ValidationError(
                f"alphas repeat: {', '.join(f'{a:g}' for a in repeated)}; give each once"
            )
        return value

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        pair = [attrs["low_take"], attrs["high_take"]]
        check_same_joints(pair, "low_take and high_take must share one skeleton")
        check_alignment(attrs["low_take"], attrs["high_take"], "low_take and high_take")
        return attrs


JOB_TYPES: dict[str, type[serializers.Serializer]] = {"interpolate": InterpolateParams}
