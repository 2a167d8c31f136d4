"""Job family ``markers``: raw optical markers to a clean capture (dissertation 5.1.2, issue 20).

Handler: ``workers/jobs/markers.py``; engine: ``motionlab.markers`` (``clean``, ``fill``).
"""

from __future__ import annotations

import math
from typing import Any

from rest_framework import serializers

from motionlab.markers.clean import FILTERS
from motionlab.markers.fill import FILL_METHODS
from motionlab.markers.solve import resolve_markerset
from motionlab.spine.markersets import MARKER_SETS
from motions.models import Take

from .fields import AnyTake


class MarkerTake(AnyTake):
    """A markers-only (C3D) take; a skeleton take is refused with the reason."""

    kinds = (str(Take.Kind.MARKERS),)

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("requires", ("markers",))
        super().__init__(**kwargs)


class FilterParams(serializers.Serializer):
    type = serializers.ChoiceField(
        choices=FILTERS, default="butterworth",
        help_text="butterworth: zero-phase low-pass; kalman: constant-velocity Kalman + RTS "
        "smoother; none",
    )  # fmt: skip
    cutoff_hz = serializers.FloatField(
        required=False, allow_null=True, min_value=0.0,
        help_text="Butterworth cut-off in Hz, below the Nyquist frequency (default: chosen by "
        "Winter's residual analysis, and the result says so)",
    )  # fmt: skip
    order = serializers.IntegerField(default=4, min_value=1, max_value=8)


def _filter_default() -> dict[str, Any]:
    return {"type": "butterworth", "cutoff_hz": None, "order": 4}


class CleanMarkersParams(serializers.Serializer):
    """Fill the gaps of a C3D capture and filter it (5.1.2): a new, cleaned marker take."""

    title = "Clean a marker capture"
    take = MarkerTake(help_text="a markers-only (C3D) take; it is never changed")
    fill = serializers.ChoiceField(
        choices=FILL_METHODS, default="auto",
        help_text="linear, spline, pattern (most correlated marker), rigid (3+ markers of the "
        "segment), pca (the whole marker set), auto (per gap, by cross-validated error)",
    )  # fmt: skip
    max_gap = serializers.FloatField(
        default=1.0, min_value=0.0,
        help_text="longest gap filled, in seconds; longer gaps are listed as unfilled",
    )  # fmt: skip
    filter = serializers.DictField(
        default=_filter_default,
        help_text='{"type": butterworth | kalman | none, "cutoff_hz" (default: residual '
        'analysis), "order" (default 4)}',
    )
    markers = serializers.ListField(
        child=serializers.CharField(max_length=128), required=False, allow_empty=False,
        max_length=1000, help_text="markers to clean (default: every marker)",
    )  # fmt: skip

    def validate_max_gap(self, value: float) -> float:
        if not math.isfinite(value) or value <= 0:
            raise serializers.ValidationError("max_gap must be a positive number of seconds")
        return value

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        take: Take = attrs["take"]
        fps = float(take.fps)
        if attrs["max_gap"] > take.duration:
            raise serializers.ValidationError(
                {"max_gap": f"max_gap {attrs['max_gap']:g} s is longer than the take "
                            f"({take.duration:g} s, {take.frame_count} frames)"}
            )  # fmt: skip
        if round(attrs["max_gap"] * fps) < 1:
            raise serializers.ValidationError(
                {"max_gap": f"max_gap {attrs['max_gap']:g} s is shorter than one frame "
                            f"(1/{fps:g} s)"}
            )  # fmt: skip
        raw = dict(attrs.get("filter") or {})
        unknown = sorted(set(raw) - {"type", "cutoff_hz", "order"})
        if unknown:
            raise serializers.ValidationError(
                {"filter": f"filter has type, cutoff_hz and order; not {unknown}"}
            )
        checked = FilterParams(data=raw)
        if not checked.is_valid():
            raise serializers.ValidationError({"filter": checked.errors})
        filt = {**_filter_default(), **dict(checked.validated_data)}
        cutoff = filt.get("cutoff_hz")
        if cutoff is not None:
            if filt["type"] != "butterworth":
                raise serializers.ValidationError(
                    {"filter": {"cutoff_hz": "a cut-off is a Butterworth filter's parameter"}}
                )
            if not 0 < cutoff < fps / 2:
                raise serializers.ValidationError(
                    {"filter": {"cutoff_hz": f"cutoff_hz {cutoff:g} Hz must lie between 0 and "
                                             f"the Nyquist frequency, {fps / 2:g} Hz (half the "
                                             f"take's {fps:g} fps)"}}
                )  # fmt: skip
        attrs["filter"] = filt
        labels = list(getattr(getattr(take, "markers", None), "labels", None) or [])
        wanted = attrs.get("markers")
        if wanted:
            unknown = [m for m in wanted if m not in labels]
            if unknown:
                raise serializers.ValidationError(
                    {"markers": f"take {take.pk} has no markers {unknown}"}
                )
            if len(set(wanted)) != len(wanted):
                raise serializers.ValidationError({"markers": "a marker is listed twice"})
        return attrs


class SolveSkeletonParams(serializers.Serializer):
    """Fit a rigid skeleton to a C3D capture (inverse kinematics): a new, playable BVH-rig take."""

    title = "Solve a skeleton from markers"
    take = MarkerTake(help_text="a markers-only (C3D) take (raw or cleaned)")
    markerset = serializers.JSONField(
        required=False, allow_null=True, default=None,
        help_text=f"a known marker set ({', '.join(MARKER_SETS)}; default: the one the "
        'labels fit) or a mapping {"base": set name, "labels": {set label: take label}}',
    )  # fmt: skip
    scale = serializers.FloatField(
        default=1.0, min_value=1e-3, max_value=1e4,
        help_text="multiply every length of the solved take (metres; 100 gives centimetres)",
    )  # fmt: skip
    weights = serializers.DictField(
        child=serializers.FloatField(min_value=0.0, max_value=1e3), required=False,
        help_text="per-marker weights of the least squares (default 1; 0 ignores a marker)",
    )  # fmt: skip

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        take: Take = attrs["take"]
        labels = list(getattr(getattr(take, "markers", None), "labels", None) or [])
        try:
            ms, _ = resolve_markerset(attrs.get("markerset"), labels)
        except ValueError as exc:
            raise serializers.ValidationError({"markerset": str(exc)}) from exc
        unknown = sorted(set(attrs.get("weights") or {}) - set(ms.markers))
        if unknown:
            raise serializers.ValidationError(
                {"weights": f"marker set {ms.name!r} has no markers {unknown}"}
            )
        if take.frame_count < 2:
            raise serializers.ValidationError({"take": "a solve needs two frames at least"})
        return attrs


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "clean_markers": CleanMarkersParams,
    "solve_skeleton": SolveSkeletonParams,
}
