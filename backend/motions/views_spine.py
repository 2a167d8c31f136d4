"""``GET /api/takes/{id}/spine/``: the deformable spine of a take for the viewer (ch. 8).

Serves the spine data a ``spine_reconstruct`` / ``spine_exaggerate`` job stored beside the take's
arrays (``spine.npz``). ``?c=`` (and ``variant``) recompute the squash-and-stretch knob on the fly,
without a job, so a slider can preview it; ``c`` is absolute (it is applied to the take's neutral
spine), 0.5 is neutral. Reads follow the frames endpoint: every role, same takes.
"""

from __future__ import annotations

import math
from typing import Any

from django.shortcuts import get_object_or_404
from drf_spectacular.utils import OpenApiParameter, extend_schema, inline_serializer
from rest_framework import serializers
from rest_framework.exceptions import NotFound
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from common.errors import ServiceError
from common.roles import RESEARCHER, has_role
from motionlab.spine import pipeline

from . import selectors, storage
from .models import Take
from .services import StorageUnavailable

SPINE_FILE = "spine.npz"


def read_spine(take: Take) -> pipeline.SpineData | None:
    """The stored spine data of a take, or None when it has none."""
    if not take.data_path:
        return None
    try:
        payload = storage.read_bytes(f"{take.data_path}/{SPINE_FILE}")
    except FileNotFoundError:
        return None
    except storage.StorageError as exc:
        raise StorageUnavailable.for_read(exc) from exc
    return pipeline.spine_from_bytes(payload)


def _knob(request: Request, data: pipeline.SpineData) -> tuple[float, str]:
    raw_c = request.query_params.get("c")
    variant = request.query_params.get("variant") or data.variant
    fields: dict[str, list[str]] = {}
    c = data.c
    if raw_c is not None:
        try:
            c = float(raw_c)
        except ValueError:
            fields["c"] = [f"c must be a number; got {raw_c!r}"]
        else:
            lo, hi = pipeline.C_RANGE
            if not math.isfinite(c):
                fields["c"] = ["c must be a finite number"]
            elif not lo <= c <= hi:
                fields["c"] = [f"c must lie within [{lo:g}, {hi:g}] (0.5 is neutral)"]
    if variant not in pipeline.VARIANTS:
        fields["variant"] = [f"variant must be one of {', '.join(pipeline.VARIANTS)}"]
    if fields:
        first = next(iter(fields.values()))[0]
        raise ServiceError(first, code="invalid", fields=fields)
    return c, variant


_POINTS = inline_serializer(
    "SpinePoints",
    {
        "names": serializers.ListField(child=serializers.CharField()),
        "parents": serializers.ListField(child=serializers.IntegerField()),
    },
)
_RANGES = inline_serializer(
    "SpineRanges",
    {
        "length_ratios": serializers.ListField(child=serializers.ListField()),
        "angles": serializers.ListField(child=serializers.ListField()),
    },
)
SPINE_RESPONSE = inline_serializer(
    "TakeSpine",
    {
        "take": serializers.IntegerField(),
        "rigid_take": serializers.IntegerField(allow_null=True),
        "model": serializers.IntegerField(allow_null=True),
        "frame_time": serializers.FloatField(),
        "frame_count": serializers.IntegerField(),
        "c": serializers.FloatField(),
        "variant": serializers.ChoiceField(choices=pipeline.VARIANTS),
        "neutral_c": serializers.FloatField(),
        "points": _POINTS,
        "positions": serializers.ListField(
            child=serializers.ListField(), help_text="T x K x 3 world positions (take units)"
        ),
        "segments": serializers.ListField(child=serializers.CharField()),
        "length_ratios": serializers.ListField(child=serializers.ListField(), help_text="T x S"),
        "angles": serializers.ListField(
            child=serializers.ListField(), help_text="T x S, radians from the base direction"
        ),
        "ranges": _RANGES,
    },
)


class TakeSpineView(APIView):
    """The deformable spine of a take: control points, positions, length ratios and angles."""

    @extend_schema(
        operation_id="takes_spine_retrieve",
        parameters=[
            OpenApiParameter("id", int, OpenApiParameter.PATH),  # a regex in urls.py: say int
            OpenApiParameter(
                "c", float, description="exaggeration knob, 0.5 neutral (default: the take's)"
            ),
            OpenApiParameter("variant", str, enum=list(pipeline.VARIANTS)),
        ],
        responses={200: SPINE_RESPONSE},
        tags=["takes"],
    )
    def get(self, request: Request, pk: int) -> Response:
        take = get_object_or_404(selectors.takes({}), pk=pk)
        data = read_spine(take)
        if data is None:
            raise NotFound(f"take {take.pk} has no spine data (run spine_reconstruct first)")
        c, variant = _knob(request, data)
        meta: dict[str, Any] = data.meta
        # Survey clips stay blind for non-researchers (as the take endpoints keep them).
        blind = "survey" in (take.labels or {}) and not has_role(request.user, RESEARCHER)
        body = {
            "take": take.pk,
            "rigid_take": None if blind else meta.get("rigid_take"),
            "model": None if blind else meta.get("model"),
            **data.summary(c, variant),
        }
        return Response(body)
