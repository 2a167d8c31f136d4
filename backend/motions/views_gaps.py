"""``GET /api/takes/{id}/gaps/``: the gap report of a marker take (issue 20, dissertation 5.1.2).

Per marker, the runs of frames it is missing (start, length in frames and seconds, whether the
run touches an end of the take) and the fraction of frames missing; the take page draws it as a
marker x time strip. Reads follow the frames endpoint: every role, the same takes. A skeleton
take has joint rotations, not markers, so it has no gaps to report: a 400.
"""

from __future__ import annotations

from typing import Any

from django.shortcuts import get_object_or_404
from drf_spectacular.utils import OpenApiParameter, extend_schema, inline_serializer
from rest_framework import serializers
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from common.errors import ServiceError
from motionlab.markers.gaps import gap_report

from . import selectors, services, storage
from .models import Take

_GAP = inline_serializer(
    "MarkerGap",
    {
        "start": serializers.IntegerField(help_text="first missing frame (0-based)"),
        "length": serializers.IntegerField(help_text="missing frames"),
        "start_s": serializers.FloatField(),
        "length_s": serializers.FloatField(),
        "edge": serializers.BooleanField(help_text="touches the first or last frame"),
    },
)
GAPS_RESPONSE = inline_serializer(
    "TakeGaps",
    {
        "take": serializers.IntegerField(),
        "frame_count": serializers.IntegerField(),
        "rate": serializers.FloatField(),
        "fraction_missing": serializers.FloatField(help_text="over every marker and frame"),
        "markers": serializers.ListField(
            child=inline_serializer(
                "MarkerGaps",
                {
                    "label": serializers.CharField(),
                    "fraction_missing": serializers.FloatField(),
                    "gap_count": serializers.IntegerField(),
                    "longest_s": serializers.FloatField(),
                    "gaps": serializers.ListField(child=_GAP),
                },
            )
        ),
    },
)


def take_gaps(take: Take) -> dict[str, Any]:
    """The gap report of a marker take; a ServiceError (400) for a skeleton take."""
    if take.kind != Take.Kind.MARKERS:
        raise ServiceError(
            f"take {take.pk} is a skeleton take (joint rotations); gaps are reported for marker "
            "(C3D) takes only",
            code="invalid",
            fields={"take": ["not a marker take"]},
        )
    try:
        positions = services.load_markers(take)
    except storage.StorageError as exc:
        raise services.StorageUnavailable.for_read(exc) from exc
    labels = list(take.markers.labels)
    return {"take": take.pk, **gap_report(positions, labels, float(take.fps))}


class TakeGapsView(APIView):
    """The gaps of a marker take, per marker: start, length (frames, seconds), fraction missing."""

    @extend_schema(
        operation_id="takes_gaps_retrieve",
        parameters=[OpenApiParameter("id", int, OpenApiParameter.PATH)],
        responses={200: GAPS_RESPONSE},
        tags=["takes"],
    )
    def get(self, request: Request, pk: int) -> Response:
        take = get_object_or_404(selectors.takes({}), pk=pk)
        return Response(take_gaps(take))
