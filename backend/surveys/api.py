"""Survey campaigns: researchers create and analyse; Laban experts answer."""

from __future__ import annotations

from typing import Any, NoReturn

from django.db.models import Count, IntegerField, OuterRef, Subquery
from django.db.models.functions import Coalesce
from django.http import HttpResponse
from drf_spectacular.utils import OpenApiParameter, OpenApiResponse, extend_schema
from rest_framework import mixins, status, viewsets
from rest_framework.decorators import action
from rest_framework.request import Request
from rest_framework.response import Response

from common.errors import ServiceError
from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER, has_role

from . import analysis, services
from .models import Campaign, Question
from .models import Response as SurveyResponse
from .serializers import CampaignSerializer, ResponseSerializer, StoredResponseSerializer

EXPERT_ACTIONS = ("next", "responses")
PREVIEW_MESSAGE = (
    "Preview: answers are not recorded. Researchers and admins step through a campaign with "
    "GET next/?preview=1&position=N; only Laban experts' answers are stored."
)


def _count(rows: Any) -> Coalesce:
    """One correlated count per campaign row (a subquery, so two counts do not multiply)."""
    counted = rows.order_by().values(
        "question__campaign" if rows.model is SurveyResponse else "campaign"
    )
    return Coalesce(
        Subquery(counted.annotate(n=Count("id")).values("n")[:1], output_field=IntegerField()), 0
    )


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
            campaigns = Campaign.objects.prefetch_related("segments", "effort_jobs").annotate(
                n_questions=_count(Question.objects.filter(campaign=OuterRef("pk")))
            )
            user = self.request.user
            if has_role(user, LABAN_EXPERT):  # my_progress: the caller's answers, same query
                campaigns = campaigns.annotate(
                    my_answered=_count(
                        SurveyResponse.objects.filter(
                            question__campaign=OuterRef("pk"), expert_id=user.pk
                        )
                    )
                )
            return campaigns
        if self.action in EXPERT_ACTIONS:
            return Campaign.objects.only("id", "state")
        return Campaign.objects.all()

    @property
    def write_roles(self) -> tuple[str, ...]:  # type: ignore[override]
        return (LABAN_EXPERT, ADMIN) if self.action in EXPERT_ACTIONS else (RESEARCHER, ADMIN)

    def _previewing(self) -> bool:
        return self.request.query_params.get("preview") in ("1", "true")

    @property
    def read_roles(self) -> tuple[str, ...] | None:  # type: ignore[override]
        if self.action == "next":
            # A preview writes nothing and is for the campaign's makers; experts answer.
            return (RESEARCHER, ADMIN) if self._previewing() else (LABAN_EXPERT, ADMIN)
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

    def permission_denied(  # type: ignore[override]
        self, request: Any, message: str | None = None, code: str | None = None
    ) -> NoReturn:
        if self.action == "responses" and has_role(request.user, RESEARCHER):
            message = PREVIEW_MESSAGE  # a researcher's answer from a preview page
        elif self.action == "next" and self._previewing():
            message = "Previewing a campaign is for researchers and admins; experts answer it."
        super().permission_denied(request, message=message, code=code)

    @extend_schema(
        parameters=[
            OpenApiParameter("ahead", int, description="0-5: the question after the next"),
            OpenApiParameter(
                "preview", bool, description="researchers, admins: step through, nothing stored"
            ),
            OpenApiParameter("position", int, description="with preview: 0-based position"),
        ],
        responses={200: dict, 204: OpenApiResponse(description="all answered")},
    )
    @action(detail=True, methods=["get"])
    def next(self, request: Request, pk: str | None = None) -> Response:
        """The calling expert's next question (``?ahead=1`` for the one after, to prefetch).

        ``?preview=1&position=N`` (researchers and admins): the question at position N of the
        caller's order, exactly as an expert sees it, with ``"preview": true``; nothing is
        stored (no serve, and answers are not taken), 204 past the last question.
        """
        if self._previewing():
            raw = request.query_params.get("position", "0")
            if not (raw.isascii() and raw.isdigit()) or int(raw) > 1_000_000:
                raise ServiceError(
                    "position must be a whole number from 0", fields={"position": ["0, 1, 2, ..."]}
                )
            question = services.preview_question(
                campaign=self.get_object(), user=request.user, position=int(raw)
            )
            if question is None:
                return Response(status=status.HTTP_204_NO_CONTENT)
            return Response(question)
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
