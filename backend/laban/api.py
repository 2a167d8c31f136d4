"""Annotations, panels and agreement."""

from __future__ import annotations

from typing import Any

from django.http import HttpResponse
from django.shortcuts import get_object_or_404
from drf_spectacular.types import OpenApiTypes
from drf_spectacular.utils import OpenApiParameter, extend_schema, inline_serializer
from rest_framework import serializers, status, viewsets
from rest_framework.decorators import action
from rest_framework.parsers import MultiPartParser
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from common.errors import ServiceError
from common.params import choice_param, int_param
from common.parsers import BoundedJSONParser
from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER, has_role, users_with_role
from common.uploads import SizeCheckedUploads
from motions.models import Take

from . import eaf, selectors, services
from .models import BodyRegion, EffortAnnotation, EffortSuggestion, Panel
from .serializers import AnnotationImportSerializer, EffortAnnotationSerializer, PanelSerializer


class EffortAnnotationViewSet(viewsets.ModelViewSet):
    """Effort annotations. Only Laban experts write, and only their own."""

    serializer_class = EffortAnnotationSerializer
    parser_classes = [BoundedJSONParser, MultiPartParser]
    http_method_names = ["get", "post", "patch", "delete", "head", "options"]
    ordering_fields = ["start_frame", "created_at", "id"]

    @property
    def write_roles(self) -> tuple[str, ...]:
        """Experts (and admins) write their annotations; researchers may also import a study's
        annotations for its experts (the service credits each row to its annotator)."""
        if getattr(self, "action", None) == "import_file":
            return (LABAN_EXPERT, RESEARCHER, ADMIN)
        return (LABAN_EXPERT, ADMIN)

    @extend_schema(
        parameters=[
            OpenApiParameter("take", int, description="annotations of this take"),
            OpenApiParameter("panel", int, description="annotations made under this panel"),
            OpenApiParameter("body_region", str, enum=BodyRegion.values),
            OpenApiParameter("annotator", str, description="the annotator's username"),
            OpenApiParameter("mine", bool, description="only your own annotations"),
        ]
    )
    def list(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        return super().list(request, *args, **kwargs)

    def get_queryset(self) -> Any:
        if getattr(self, "swagger_fake_view", False):  # schema generation has no user
            return EffortAnnotation.objects.none()
        qs = selectors.visible_annotations(self.request.user)
        params = self.request.query_params
        for key in ("take", "panel"):
            value = int_param(params, key)
            if value is not None:
                qs = qs.filter(**{f"{key}_id": value})
        region = choice_param(params, "body_region", BodyRegion.values)
        if region is not None:
            qs = qs.filter(body_region=region)
        if params.get("annotator"):
            qs = qs.filter(annotator__username=params["annotator"])
        if params.get("mine") in ("1", "true"):
            qs = qs.filter(annotator_id=self.request.user.pk)
        return qs

    def perform_create(self, serializer: Any) -> None:
        data = dict(serializer.validated_data)
        take = data.pop("take")
        serializer.instance = services.create_annotation(
            annotator=self.request.user, take=take, data=data
        )

    def perform_update(self, serializer: Any) -> None:
        data = dict(serializer.validated_data)
        if "take" in data and data.pop("take").pk != serializer.instance.take_id:
            raise ServiceError(
                "an annotation cannot move to another take",
                fields={"take": ["read-only after creation"]},
            )
        serializer.instance = services.update_annotation(
            annotation=serializer.instance, user=self.request.user, data=data
        )

    def perform_destroy(self, instance: EffortAnnotation) -> None:
        services.delete_annotation(annotation=instance, user=self.request.user)

    @extend_schema(
        parameters=[OpenApiParameter("format", str, enum=["csv", "json"])],
        responses={
            (200, "application/json"): inline_serializer(
                "AnnotationExport", {"annotations": EffortAnnotationSerializer(many=True)}
            ),
            (200, "text/csv"): OpenApiTypes.STR,
        },
    )
    @action(detail=False, methods=["get"])
    def export(self, request: Request) -> Any:
        rows = self.filter_queryset(self.get_queryset())
        fmt = request.query_params.get("format", "json")
        if fmt not in ("csv", "json"):
            raise ServiceError("format must be csv or json", fields={"format": ["csv or json"]})
        take = int_param(request.query_params, "take")
        stem = "annotations" if take is None else f"annotations-take-{take}"
        if fmt == "csv":
            response = HttpResponse(services.export_csv(rows), content_type="text/csv")
            response["Content-Disposition"] = f'attachment; filename="{stem}.csv"'
            return response
        response = Response({"annotations": services.export_rows(rows)})
        response["Content-Disposition"] = f'attachment; filename="{stem}.json"'
        return response

    @extend_schema(
        request={"multipart/form-data": AnnotationImportSerializer},
        responses={
            201: inline_serializer(
                "AnnotationImportResult",
                {
                    "imported": serializers.IntegerField(),
                    "ids": serializers.ListField(child=serializers.IntegerField()),
                    "duplicates": serializers.ListField(
                        child=serializers.IntegerField(),
                        help_text="rows already stored (the same file imported again)",
                    ),
                },
            )
        },
    )
    @action(detail=False, methods=["post"], url_path="import")
    def import_file(self, request: Request) -> Response:
        form = AnnotationImportSerializer(data=request.data)
        form.is_valid(raise_exception=True)
        upload = form.validated_data["file"]
        fmt = form.validated_data.get("format") or (
            "json" if upload.name.lower().endswith(".json") else "csv"
        )
        try:
            text = upload.read().decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise ServiceError(
                "the file is not UTF-8 text", fields={"file": ["not UTF-8"]}
            ) from exc
        skipped: list[int] = []
        created = services.import_annotations(
            annotator=request.user, rows=services.parse_import(text, fmt), skipped=skipped
        )
        return Response(
            {"imported": len(created), "ids": [a.pk for a in created], "duplicates": skipped},
            status=status.HTTP_201_CREATED,
        )


class ExpertsView(APIView):
    """The Laban experts a researcher may put on a panel (usernames), for the panel form."""

    read_roles = (RESEARCHER, ADMIN)

    @extend_schema(
        responses=inline_serializer(
            "Expert",
            {"username": serializers.CharField(), "name": serializers.CharField()},
            many=True,
        )
    )
    def get(self, request: Request) -> Response:
        return Response(users_with_role(LABAN_EXPERT))


class PanelViewSet(viewsets.ModelViewSet):
    """Panels of experts assigned to takes (blind while open).

    Researchers and admins see every panel; others only the panels they sit on, and while one
    is open, no other member's name (the serializer leaves the count).
    """

    serializer_class = PanelSerializer
    write_roles = (RESEARCHER, ADMIN)

    def get_queryset(self) -> Any:
        qs = Panel.objects.prefetch_related("takes", "experts")
        if getattr(self, "swagger_fake_view", False) or has_role(self.request.user, RESEARCHER):
            return qs
        return qs.filter(experts=self.request.user.pk)

    def perform_create(self, serializer: Any) -> None:
        data = serializer.validated_data
        serializer.instance = services.create_panel(
            name=data["name"],
            takes=list(data["takes"]),
            experts=list(data["experts"]),
            user=self.request.user,
        )

    def perform_update(self, serializer: Any) -> None:
        serializer.instance = services.update_panel(
            panel=serializer.instance, user=self.request.user, data=dict(serializer.validated_data)
        )

    def perform_destroy(self, instance: Panel) -> None:
        services.delete_panel(panel=instance, user=self.request.user)

    @extend_schema(request=None)
    @action(detail=True, methods=["post"])
    def close(self, request: Request, pk: str | None = None) -> Response:
        panel = services.close_panel(panel=self.get_object(), user=request.user)
        return Response(self.get_serializer(panel).data)


class TakeAgreementView(APIView):
    """Consensus and agreement per segment and factor of one take."""

    @extend_schema(
        parameters=[
            OpenApiParameter("id", int, OpenApiParameter.PATH),  # a regex in urls.py: say int
            OpenApiParameter("body_region", str, enum=BodyRegion.values),
            OpenApiParameter(
                "panel", int, description="only the annotations made under this panel"
            ),
        ],
        responses={200: dict},
    )
    def get(self, request: Request, pk: int) -> Response:
        take = get_object_or_404(Take, pk=pk)
        region = choice_param(request.query_params, "body_region", BodyRegion.values)
        region = region or BodyRegion.WHOLE_BODY.value
        panel = int_param(request.query_params, "panel")
        return Response(selectors.take_agreement(take, request.user, region, panel=panel))


class EffortSuggestionSerializer(serializers.ModelSerializer):
    class Meta:
        model = EffortSuggestion
        fields = [
            "id",
            "model",
            "model_name",
            "job",
            "body_region",
            "created_at",
            "values",
            "frames",
            "frame_step",
            "curves",
        ]
        read_only_fields = fields


class TakeEffortView(APIView):
    """A take's machine Effort suggestions (``effort_predict``), newest first: a model's
    reading, never an expert annotation; they enter no agreement statistic."""

    @extend_schema(
        parameters=[
            OpenApiParameter("id", int, OpenApiParameter.PATH),
            OpenApiParameter("body_region", str, enum=BodyRegion.values),
        ],
        responses={
            200: inline_serializer(
                "TakeEffortSuggestions",
                {
                    "take": serializers.IntegerField(),
                    "suggestions": EffortSuggestionSerializer(many=True),
                },
            )
        },
    )
    def get(self, request: Request, pk: int) -> Response:
        take = get_object_or_404(Take, pk=pk)
        region = choice_param(request.query_params, "body_region", BodyRegion.values)
        rows = selectors.effort_suggestions(take, request.user, region)
        return Response(
            {"take": take.pk, "suggestions": EffortSuggestionSerializer(rows, many=True).data}
        )


class TakeAnnotationsEafView(SizeCheckedUploads, APIView):
    """A take's annotations as ELAN's EAF 3.0 (``GET``), and an EAF file imported into the take
    (``POST`` multipart ``file``) under the rules of ``POST /api/annotations/import/``: an
    expert imports only their own tiers, a researcher a study's file credited to the experts
    its tiers name, annotations already stored are skipped and reported; all or nothing."""

    parser_classes = [MultiPartParser]
    write_roles = (LABAN_EXPERT, RESEARCHER, ADMIN)

    def upload_limit(self, request: Any) -> int | None:
        return eaf.MAX_EAF_BYTES + 64 * 1024  # the file and its multipart envelope

    @extend_schema(
        parameters=[OpenApiParameter("id", int, OpenApiParameter.PATH)],
        responses={(200, "application/xml"): OpenApiTypes.STR},
    )
    def get(self, request: Request, pk: int) -> HttpResponse:
        take = get_object_or_404(Take, pk=pk)
        rows = (
            selectors.visible_annotations(request.user)
            .filter(take=take)
            .select_related("annotator")
        )
        body = eaf.export_eaf(take=take, annotations=rows, media=eaf_media(request, take))
        response = HttpResponse(body, content_type="application/xml; charset=utf-8")
        response["Content-Disposition"] = f'attachment; filename="annotations-take-{take.pk}.eaf"'
        return response

    @extend_schema(
        parameters=[OpenApiParameter("id", int, OpenApiParameter.PATH)],
        request={
            "multipart/form-data": inline_serializer("EafImport", {"file": serializers.FileField()})
        },
        responses={201: OpenApiTypes.OBJECT},
    )
    def post(self, request: Request, pk: int) -> Response:
        take = get_object_or_404(Take, pk=pk)
        form: Any = request.data
        upload = form.get("file")
        if upload is None or not hasattr(upload, "read"):
            raise ServiceError(
                "send the EAF file as multipart field 'file'", fields={"file": ["required"]}
            )
        rows, names = eaf.parse_eaf(upload.read(), take=take)
        skipped: list[int] = []
        created = services.import_annotations(
            annotator=request.user, rows=rows, skipped=skipped, row_names=names
        )
        return Response(
            {
                "imported": len(created),
                "ids": [a.pk for a in created],
                "duplicates": skipped,
                "duplicate_tiers": sorted({names[i - 1] for i in skipped}),
            },
            status=status.HTTP_201_CREATED,
        )


def eaf_media(request: Request, take: Take) -> eaf.Media | None:
    """The take's reference video as the EAF links it (its URL on this server), if any."""
    video = getattr(take, "video", None)
    if video is None:
        return None
    # ELAN's TIME_ORIGIN is the media time at annotation time 0: the video's offset (a rate
    # other than 1 has no EAF field; ELAN users stretch the media themselves).
    return eaf.Media(
        url=request.build_absolute_uri(f"/api/takes/{take.pk}/video/file/"),
        mime_type=video.mime_type,
        relative_url=video.original_name,
        time_origin_ms=max(round(video.offset_s * 1000), 0),
    )
