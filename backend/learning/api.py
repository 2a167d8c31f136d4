"""Jobs API: submit (202), poll, cancel, retry."""

from __future__ import annotations

import json
from typing import Any

from django.http import HttpResponse
from django.shortcuts import get_object_or_404
from drf_spectacular.types import OpenApiTypes
from drf_spectacular.utils import OpenApiParameter, extend_schema, inline_serializer
from rest_framework import mixins, serializers, status, viewsets
from rest_framework.decorators import action
from rest_framework.exceptions import PermissionDenied
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from common.errors import ServiceError
from common.params import choice_param
from common.roles import RESEARCHER, has_role
from motions.models import Take

from . import effort_preview, services
from .job_types import JOB_TYPES, JOB_TYPES_RESPONSE, describe_job_types, validate_params
from .models import Job, TrainedModel
from .serializers import JobSerializer, JobSubmitSerializer, TrainedModelSerializer, take_names

# Job types whose params and results map survey clips to their alphas (the clip take ids in
# alpha order, the campaign they belong to): hidden from whoever is not a researcher or admin,
# since Laban experts answer those surveys blind. Researchers see them unchanged.
BLIND_JOB_TYPES = ("survey_generate",)


def _field_doc(field: dict[str, Any]) -> str:
    text = f"`{field['name']}` ({field['kind']}"
    text += ", required" if field["required"] else ""
    if "default" in field:
        text += f", default `{json.dumps(field['default'])}`"
    if field.get("choices"):
        text += f", one of {', '.join(field['choices'])}"
    return text + (f"): {field['help']}" if field["help"] else ")")


def _job_types_doc() -> str:
    """What each job type's ``params`` take, from the serializers that validate them (the
    same list ``GET /api/job-types/`` answers with)."""
    lines = [
        "Queue a job: `type` names it, `params` are that type's parameters. A parameter the "
        "type does not take, or a missing required one, is a 400 naming it.",
        "",
    ]
    for entry in describe_job_types():
        fields = "; ".join(_field_doc(f) for f in entry["fields"]) or "none"
        lines.append(f"- **{entry['type']}**: {entry['description']} Params: {fields}")
    return "\n".join(lines)


JOB_SUBMIT_SCHEMA = inline_serializer(
    "JobSubmit",
    {
        "type": serializers.ChoiceField(choices=sorted(JOB_TYPES)),
        "params": serializers.JSONField(
            required=False, help_text="the type's parameters (see the description)"
        ),
    },
)


class JobViewSet(
    mixins.ListModelMixin,
    mixins.RetrieveModelMixin,
    mixins.CreateModelMixin,
    viewsets.GenericViewSet,
):
    serializer_class = JobSerializer
    ordering_fields = ["created_at", "id", "state", "type"]

    def get_queryset(self) -> Any:
        qs = Job.objects.select_related("created_by")
        if not has_role(self.request.user, RESEARCHER):
            qs = qs.exclude(type__in=BLIND_JOB_TYPES)
        params = self.request.query_params
        for key, choices in (("state", Job.State.values), ("type", JOB_TYPES)):
            value = choice_param(params, key, choices)
            if value is not None:
                qs = qs.filter(**{key: value})
        return qs

    @extend_schema(
        parameters=[
            OpenApiParameter("state", str, enum=Job.State.values, description="filter by state"),
            OpenApiParameter("type", str, enum=sorted(JOB_TYPES), description="filter by type"),
        ]
    )
    def list(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        """Jobs, newest first; each names its input takes (``inputs``: one query for the
        whole page), its ``worker`` and its ``duration_s``."""
        queryset = self.filter_queryset(self.get_queryset())
        page = self.paginate_queryset(queryset)
        jobs = list(page if page is not None else queryset)
        context = {**self.get_serializer_context(), "take_names": take_names(jobs)}
        data = JobSerializer(jobs, many=True, context=context).data
        return self.get_paginated_response(data) if page is not None else Response(data)

    @extend_schema(
        request=JOB_SUBMIT_SCHEMA, responses={202: JobSerializer}, description=_job_types_doc()
    )
    def create(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        form = JobSubmitSerializer(data=request.data)
        form.is_valid(raise_exception=True)
        job = services.submit_job(
            job_type=form.validated_data["type"],
            params=form.validated_data.get("params") or {},
            user=request.user,
        )
        return Response(
            {"job": job.pk, **JobSerializer(job, context={"request": request}).data},
            status=status.HTTP_202_ACCEPTED,
        )

    @extend_schema(request=None, responses=JobSerializer)
    @action(detail=True, methods=["post"])
    def cancel(self, request: Request, pk: str | None = None) -> Response:
        job = services.cancel_job(job=self.get_object(), user=request.user)
        return Response(JobSerializer(job, context={"request": request}).data)

    @extend_schema(request=None, responses={202: JobSerializer})
    @action(detail=True, methods=["post"])
    def retry(self, request: Request, pk: str | None = None) -> Response:
        job = services.retry_job(job=self.get_object(), user=request.user)
        return Response(
            {"job": job.pk, **JobSerializer(job, context={"request": request}).data},
            status=status.HTTP_202_ACCEPTED,
        )

    @extend_schema(responses={200: dict})
    @action(detail=True, methods=["get"])
    def plots(self, request: Request, pk: str | None = None) -> Response:
        """Plot data of a finished job (empty until it succeeds)."""
        return Response(services.read_plots(self.get_object()))


class JobTypesView(APIView):
    @extend_schema(responses={200: JOB_TYPES_RESPONSE})
    def get(self, request: Request) -> Response:
        """The job types, their parameters, and per take parameter the takes it accepts."""
        return Response({"types": describe_job_types()})


class TrainedModelViewSet(
    mixins.ListModelMixin, mixins.RetrieveModelMixin, viewsets.GenericViewSet
):
    queryset = TrainedModel.objects.all()
    serializer_class = TrainedModelSerializer


class TakeEffortPreviewView(APIView):
    """Preview the Effort knobs on a take: the edit of the linearised solve (``effort_edit``'s
    first step), as an EMSF v1 frame stream like ``/frames/``; its header's ``effort`` key holds
    the model's predicted values before and after, the edit's parameters and the model.
    Researchers and admins only; nothing is stored (``effort_edit`` makes the take)."""

    @extend_schema(
        parameters=[
            OpenApiParameter("id", int, OpenApiParameter.PATH),
            *[
                OpenApiParameter(f, float, description="knob in [-2, 2] (default 0)")
                for f in ("space", "weight", "time", "flow")
            ],
            OpenApiParameter("model", str, description="an effort model id or 'prior'"),
            OpenApiParameter("region", str, description="edit this body region only"),
            OpenApiParameter("feet", str, enum=["contact", "free"]),
        ],
        responses={(200, "application/octet-stream"): OpenApiTypes.BINARY},
    )
    def get(self, request: Request, pk: int) -> HttpResponse:
        if not has_role(request.user, RESEARCHER):
            raise PermissionDenied("previewing and making Effort edits is for researchers")
        take = get_object_or_404(Take.objects.select_related("skeleton"), pk=pk)
        query = {k: v for k, v in request.query_params.items() if k in _PREVIEW_PARAMS}
        unknown = sorted(set(request.query_params) - set(_PREVIEW_PARAMS))
        if unknown:
            raise ServiceError(
                f"unknown query parameters {unknown}; known: {', '.join(_PREVIEW_PARAMS)}",
                fields={k: ["unknown parameter"] for k in unknown},
            )
        try:
            params = validate_params("effort_edit", {"take": take.pk, **query})
        except serializers.ValidationError as exc:  # name the query parameter, not "params"
            detail: Any = exc.detail
            raise serializers.ValidationError(
                detail.get("params", detail) if isinstance(detail, dict) else detail
            ) from exc
        payload = effort_preview.preview(take=take, params=params, user=request.user)
        return HttpResponse(payload, content_type="application/octet-stream")


_PREVIEW_PARAMS = ("space", "weight", "time", "flow", "model", "region", "feet")
