"""Survey campaigns: researchers create and analyse; Laban experts answer."""

from __future__ import annotations

from typing import Any

from django.http import HttpResponse
from drf_spectacular.utils import OpenApiResponse, extend_schema
from rest_framework import mixins, status, viewsets
from rest_framework.decorators import action
from rest_framework.request import Request
from rest_framework.response import Response

from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER

from . import analysis, services
from .models import Campaign
from .serializers import CampaignSerializer, ResponseSerializer, StoredResponseSerializer

EXPERT_ACTIONS = ("next", "responses")


class CampaignViewSet(
    mixins.ListModelMixin,
    mixins.RetrieveModelMixin,
    mixins.CreateModelMixin,
    viewsets.GenericViewSet,
):
    serializer_class = CampaignSerializer

    def get_queryset(self) -> Any:
        # The expert endpoints are the hot path: no prefetch they would not use.
        if self.action in ("list", "retrieve", "create"):
            return Campaign.objects.prefetch_related("segments")
        if self.action in EXPERT_ACTIONS:
            return Campaign.objects.only("id", "state")
        return Campaign.objects.all()

    @property
    def write_roles(self) -> tuple[str, ...]:  # type: ignore[override]
        return (LABAN_EXPERT, ADMIN) if self.action in EXPERT_ACTIONS else (RESEARCHER, ADMIN)

    @property
    def read_roles(self) -> tuple[str, ...] | None:  # type: ignore[override]
        if self.action == "next":
            return (LABAN_EXPERT, ADMIN)
        if self.action in ("analysis", "export"):
            return (RESEARCHER, ADMIN)
        return None

    @extend_schema(responses={201: CampaignSerializer})
    def create(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        form = CampaignSerializer(data=request.data)
        form.is_valid(raise_exception=True)
        campaign = services.create_campaign(data=dict(form.validated_data), user=request.user)
        body = CampaignSerializer(campaign).data
        return Response({**body, "job": campaign.job_id}, status=status.HTTP_201_CREATED)

    @extend_schema(responses={200: dict, 204: OpenApiResponse(description="all answered")})
    @action(detail=True, methods=["get"])
    def next(self, request: Request, pk: str | None = None) -> Response:
        """The calling expert's next question (``?ahead=1`` for the one after, to prefetch)."""
        try:
            ahead = max(0, min(int(request.query_params.get("ahead", 0)), 5))
        except ValueError:
            ahead = 0
        question = services.next_question(
            campaign=self.get_object(), expert=request.user, ahead=ahead
        )
        if question is None:
            return Response(status=status.HTTP_204_NO_CONTENT)
        return Response(question)

    @extend_schema(request=ResponseSerializer, responses={201: StoredResponseSerializer})
    @action(detail=True, methods=["post"])
    def responses(self, request: Request, pk: str | None = None) -> Response:
        form = ResponseSerializer(data=request.data)
        form.is_valid(raise_exception=True)
        stored = services.record_response(
            campaign=self.get_object(), expert=request.user, data=dict(form.validated_data)
        )
        return Response(StoredResponseSerializer(stored).data, status=status.HTTP_201_CREATED)

    @extend_schema(request=None, responses={200: CampaignSerializer})
    @action(detail=True, methods=["post"])
    def close(self, request: Request, pk: str | None = None) -> Response:
        """Stop taking answers; the answers and the analysis stay (researchers, admins)."""
        campaign = services.close_campaign(campaign=self.get_object())
        return Response(CampaignSerializer(campaign, context={"request": request}).data)

    @extend_schema(responses={200: dict})
    @action(detail=True, methods=["get"])
    def analysis(self, request: Request, pk: str | None = None) -> Response:
        return Response(analysis.analyse(self.get_object()))

    @extend_schema(responses={(200, "text/csv"): str})
    @action(detail=True, methods=["get"])
    def export(self, request: Request, pk: str | None = None) -> HttpResponse:
        campaign = self.get_object()
        response = HttpResponse(analysis.responses_csv(campaign), content_type="text/csv")
        response["Content-Disposition"] = f'attachment; filename="survey-{campaign.pk}.csv"'
        return response
