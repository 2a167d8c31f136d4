"""REST API of the motion database. Views validate, call a service, serialize."""

from __future__ import annotations

import hashlib
import itertools
import re
import unicodedata
from typing import Any
from urllib.parse import quote

from django.conf import settings
from django.http import FileResponse, HttpResponse, StreamingHttpResponse
from django.http.response import HttpResponseBase
from drf_spectacular.types import OpenApiTypes
from drf_spectacular.utils import OpenApiParameter, OpenApiResponse, extend_schema
from rest_framework import mixins, status, viewsets
from rest_framework.decorators import action
from rest_framework.parsers import FormParser, MultiPartParser
from rest_framework.request import Request
from rest_framework.response import Response

from common.errors import PayloadTooLarge, ServiceError
from common.params import int_param, parse_int
from common.parsers import BoundedJSONParser
from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER, has_role
from common.uploads import SizeCheckedUploads
from learning import services as job_services
from learning.serializers import JobSerializer
from motionlab.io.gltf import GLB_CONTENT_TYPE

from . import selectors, services, storage
from .models import CaptureSession, Performer, Segment, Skeleton, Take
from .selectors import TAKE_CHOICE_FILTERS
from .serializers import (
    CaptureSessionSerializer,
    PerformerSerializer,
    SegmentSerializer,
    SkeletonSerializer,
    TakeBulkUpdateSerializer,
    TakeSerializer,
    TakeUpdateSerializer,
    TakeUploadSerializer,
)

# Generated takes are named like "walk → run" with a Greek alpha: the characters a shell or a
# DCC tool's file dialog trips over get ASCII words before the rest becomes "_".
_ASCII_WORDS = {"→": " to ", "←": " from ", "α": "alpha", "β": "beta", "×": "x", "–": "-", "—": "-"}


def ascii_filename(name: str) -> str:
    """A portable file name: ASCII letters, digits and ``._=+-``, no spaces."""
    for char, word in _ASCII_WORDS.items():
        name = name.replace(char, word)
    text = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode("ascii")
    stem, dot, ext = text.rpartition(".")
    if not dot:
        stem, ext = text, ""
    stem = re.sub(r"[^A-Za-z0-9._=+-]+", "_", stem)
    stem = re.sub(r"_{2,}", "_", stem).strip("._-") or "take"
    return f"{stem}.{ext}" if ext else stem


#: Bidirectional controls (embeddings, overrides, isolates, marks): a take named
#: "evil\u202egpj.bvh" would be shown by a file dialog as "evilhvb.jpg". Dropped from
#: download names, both ``filename`` and ``filename*``.
BIDI_CONTROLS = dict.fromkeys(
    [*range(0x202A, 0x202F), *range(0x2066, 0x206A), 0x200E, 0x200F, 0x061C]
)


def attachment(filename: str) -> str:
    """Content-Disposition with an ASCII-safe ``filename`` and, when the take's own name
    differs from it, the exact name as RFC 5987 ``filename*`` (UTF-8) too, both without
    bidirectional control characters."""
    filename = filename.translate(BIDI_CONTROLS)
    safe = ascii_filename(filename)
    header = f'attachment; filename="{safe}"'
    if safe != filename:
        header += f"; filename*=utf-8''{quote(filename, safe='')}"
    return header


#: The takes list's filters by value (``derived_from`` and ``search`` are documented apart).
TAKE_FILTER_PARAMS = (
    "content", "style", "intensity", "performer", "session", "source", "skeleton", "kind",
)  # fmt: skip


#: Takes one multi-take glTF export may hold (each is read whole into memory).
EXPORT_MANY_MAX = 20


def parse_ids(raw: str | None) -> list[int]:
    """``"1,2,3"`` as distinct ids in their order; a 400 naming ``ids`` otherwise."""
    parts = [p.strip() for p in (raw or "").split(",") if p.strip()]
    if not parts:
        message = "ids is required: take ids separated by commas, e.g. ids=1,2"
        raise ServiceError(message, fields={"ids": [message]})
    ids = list(dict.fromkeys(parse_int("ids", p, minimum=1) for p in parts))
    if len(ids) > EXPORT_MANY_MAX:
        message = f"at most {EXPORT_MANY_MAX} takes go into one file; got {len(ids)}"
        raise ServiceError(message, fields={"ids": [message]})
    return ids


def glb_response(data: bytes, filename: str) -> HttpResponse:
    response = HttpResponse(data, content_type=GLB_CONTENT_TYPE)
    response["Content-Disposition"] = attachment(filename)
    return response


class TakeViewSet(SizeCheckedUploads, viewsets.ModelViewSet):
    """Takes: captured, generated or synthetic motion clips."""

    def upload_limit(self, request: Any) -> int | None:
        return int(settings.MAX_UPLOAD_BYTES) if self.action == "create" else None

    serializer_class = TakeSerializer
    parser_classes = [MultiPartParser, FormParser, BoundedJSONParser]
    ordering_fields = [
        "id",
        "name",
        "created_at",
        "frame_count",
        "fps",
        "content",
        "style",
        "source",
    ]
    ordering = ["-created_at", "-id"]
    http_method_names = ["get", "post", "patch", "delete", "head", "options"]

    def get_queryset(self) -> Any:
        if self.action == "bulk_update":  # the ids name the takes; query filters play no part
            return self._visible(selectors.takes({}))
        qs = selectors.takes(self.request.query_params)
        if self.action == "frames":
            # The frame stream needs the take row only: no joins, no source-take prefetch.
            return qs.select_related(None).prefetch_related(None)
        return self._visible(qs)

    def _visible(self, qs: Any) -> Any:
        # Survey clips stay blind: whoever is not a researcher may stream their frames (the
        # survey player does) but not read their names, alphas or provenance.
        if not has_role(self.request.user, RESEARCHER):
            qs = qs.exclude(labels__has_key="survey")
        return qs

    @extend_schema(
        parameters=[
            OpenApiParameter(
                name, str, description=f"filter by {name}", enum=TAKE_CHOICE_FILTERS.get(name)
            )
            for name in TAKE_FILTER_PARAMS
        ]
        + [
            OpenApiParameter("derived_from", int, description="takes made from this take"),
            OpenApiParameter("search", str, description="takes whose name contains this text"),
        ]
    )
    def list(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        return super().list(request, *args, **kwargs)

    @extend_schema(
        request={"multipart/form-data": TakeUploadSerializer},
        responses={201: TakeSerializer, 202: OpenApiResponse(description='{"job": id}')},
    )
    def create(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        form = TakeUploadSerializer(data=request.data)
        form.is_valid(raise_exception=True)
        data = dict(form.validated_data)
        upload = data.pop("file")
        asf_upload = data.pop("asf", None)
        allow_duplicate = bool(data.pop("allow_duplicate", False))
        if upload.size > settings.MAX_UPLOAD_BYTES:
            raise PayloadTooLarge(
                f"the file is {upload.size} bytes; the limit is {settings.MAX_UPLOAD_BYTES} bytes"
            )
        ext = "." + upload.name.rsplit(".", 1)[-1].lower() if "." in upload.name else ""
        if ext not in settings.ALLOWED_UPLOAD_EXTENSIONS:
            raise ServiceError(
                f"unsupported file type {ext or '(none)'}; upload .bvh, .c3d, .trc, or .amc "
                "with its .asf in the asf field",
                code="unsupported_file_type",
                fields={"file": ["must be a .bvh, .c3d, .trc or .amc file"]},
                status_code=415,
            )
        meta = services.TakeMeta(**{k: v for k, v in data.items() if v not in (None, "")})
        meta.validate()
        asf = self._asf(asf_upload)
        if upload.size > settings.SYNC_IMPORT_MAX_BYTES and ext == ".amc":
            # An AMC is parsed with its ASF in the request; a large one would hold a web
            # worker for a minute, and the import job takes one staged file.
            raise PayloadTooLarge(
                f"the AMC is {upload.size} bytes; AMC uploads are imported in the request, up "
                f"to {settings.SYNC_IMPORT_MAX_BYTES} bytes: import larger ones with "
                "`manage.py import_motions`, which pairs each .amc with its .asf"
            )
        if upload.size > settings.SYNC_IMPORT_MAX_BYTES and asf is None:
            if not allow_duplicate:  # say so now, not in a job that fails later
                digest = hashlib.sha256()
                for chunk in upload.chunks():
                    digest.update(chunk)
                services.check_duplicate(digest.hexdigest(), upload.name)
            return self._import_later(request, upload, meta, allow_duplicate)
        take = services.import_motion_bytes(
            data=upload.read(),
            filename=upload.name,
            meta=meta,
            created_by=request.user,
            allow_duplicate=allow_duplicate,
            asf=asf,
        )
        return Response(TakeSerializer(take).data, status=status.HTTP_201_CREATED)

    @staticmethod
    def _asf(asf_upload: Any) -> tuple[bytes, str] | None:
        """The ASF skeleton beside an AMC upload, checked before it is read (the service says
        when it comes with a file that is not an AMC)."""
        if asf_upload is None:
            return None
        name = str(asf_upload.name)
        if not name.lower().endswith(".asf"):
            raise ServiceError(
                f"{name} is not an .asf file; the asf field takes the AMC's skeleton (.asf)",
                code="invalid",
                fields={"asf": ["must be an .asf file"]},
            )
        if asf_upload.size > settings.MAX_ASF_BYTES:
            raise PayloadTooLarge(
                f"the ASF is {asf_upload.size} bytes; the limit is {settings.MAX_ASF_BYTES} "
                "bytes (a skeleton file is a few kilobytes)"
            )
        return asf_upload.read(), name

    def _import_later(
        self, request: Request, upload: Any, meta: services.TakeMeta, allow_duplicate: bool
    ) -> Response:
        relpath = storage.staged_upload_name(upload.name)
        try:
            storage.atomic_write(storage.key(relpath), chunks=upload.chunks())
        except OSError as exc:
            raise services.StorageUnavailable.from_os_error(exc) from exc
        try:
            job = job_services.submit_job(
                job_type="import",
                params={
                    "upload": relpath,
                    "filename": upload.name,
                    "meta": meta.__dict__,
                    "allow_duplicate": allow_duplicate,
                },
                user=request.user,
                internal=True,
            )
        except BaseException:
            storage.delete(relpath)
            raise
        return Response(
            {"job": job.pk, **JobSerializer(job, context={"request": request}).data},
            status=status.HTTP_202_ACCEPTED,
        )

    @extend_schema(request=TakeUpdateSerializer, responses=TakeSerializer)
    def partial_update(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        take = self.get_object()
        form = TakeUpdateSerializer(take, data=request.data, partial=True)
        form.is_valid(raise_exception=True)
        form.save()
        return Response(TakeSerializer(take).data)

    @extend_schema(
        request=TakeBulkUpdateSerializer,
        responses={200: OpenApiResponse(description='{"updated": n, "takes": [take, ...]}')},
        description="Set the same fields on many takes in one transaction: every id must name "
        "a take you may edit and every field must pass PATCH's rules, else a 400 naming the "
        "bad ids or field and nothing is written.",
    )
    @action(detail=False, methods=["post"], url_path="bulk-update")
    def bulk_update(self, request: Request) -> Response:
        form = TakeBulkUpdateSerializer(data=request.data)
        form.is_valid(raise_exception=True)
        takes = services.bulk_update_takes(
            takes=self.get_queryset(),
            ids=form.validated_data["ids"],
            changes=form.validated_data["set"],
        )
        return Response({"updated": len(takes), "takes": TakeSerializer(takes, many=True).data})

    @extend_schema(
        parameters=[
            OpenApiParameter(name, str, description=f"narrow by {name}, as the list does")
            for name in (*TAKE_FILTER_PARAMS, "search", "derived_from")
        ],
        responses={200: OpenApiResponse(description="facet -> [{value|id,name, count}, ...]")},
        description="Suggestions for every filter of the takes list from the whole database: "
        '{"content": [{"value", "count"}], "style", "kind", "intensity", "source" likewise, '
        '"performer" and "session": [{"id", "name", "count"}]}, most frequent first. Each '
        "facet is narrowed by the list's other filters (not its own).",
    )
    @action(detail=False, methods=["get"])
    def facets(self, request: Request) -> Response:
        return Response(selectors.take_facets(request.query_params, visible=self._visible))

    def destroy(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        services.delete_take(take=self.get_object(), user=request.user)
        return Response(status=status.HTTP_204_NO_CONTENT)

    @extend_schema(
        responses={(200, "application/octet-stream"): OpenApiTypes.BINARY},
        description="World positions as an EMSF v1 stream; see motions/frames.py.",
    )
    @action(detail=True, methods=["get"])
    def frames(self, request: Request, pk: str | None = None) -> HttpResponseBase:
        take = self.get_object()
        response: HttpResponseBase
        try:
            if storage.is_local():
                path = storage.media_path(services.ensure_frames(take=take))
                response = FileResponse(open(path, "rb"), content_type="application/octet-stream")
            else:
                # An object store: relay the object's body as it arrives (one GET), so the
                # bucket stays private and the viewer's request stays same-origin.
                try:
                    chunks, length = storage.stream(storage.frames_name(take.data_path))
                except FileNotFoundError:
                    chunks, length = storage.stream(services.ensure_frames(take=take))
                response = StreamingHttpResponse(chunks, content_type="application/octet-stream")
                response["Content-Length"] = str(length)
        except storage.StorageError as exc:
            raise services.StorageUnavailable.for_read(exc) from exc
        response["Cache-Control"] = "private, max-age=3600"
        return response

    @extend_schema(
        parameters=[OpenApiParameter("format", str, enum=["bvh", "csv", "glb", "c3d"])],
        responses={
            (200, "text/plain"): OpenApiTypes.STR,
            (200, "text/csv"): OpenApiTypes.STR,
            (200, GLB_CONTENT_TYPE): OpenApiTypes.BINARY,
        },
        description="The take as BVH, as CSV world positions, or as binary glTF 2.0 (glb: the "
        "rig as a skin, a procedural body mesh and the motion as an animation, in metres, Y "
        "up, at the take's rate). A marker-only take has csv only: bvh and glb are a 400.",
    )
    @action(detail=True, methods=["get"])
    def export(self, request: Request, pk: str | None = None) -> Any:
        take = self.get_object()
        try:
            return self._export(take, request.query_params.get("format", "bvh"))
        except storage.StorageError as exc:
            raise services.StorageUnavailable.for_read(exc) from exc

    def _export(self, take: Take, fmt: str) -> Any:
        stem = take.name.translate(BIDI_CONTROLS).replace('"', "").replace("/", "_")
        # A take named after its file ("walk.bvh") downloads as walk.bvh, not walk.bvh.bvh.
        stem = (
            re.sub(r"\.(bvh|c3d|csv|trc|amc)$", "", stem, flags=re.IGNORECASE) or f"take-{take.pk}"
        )
        if fmt == "bvh":
            if take.kind != Take.Kind.SKELETON:
                raise ServiceError("this take holds markers only; export it as csv", code="invalid")
            response = HttpResponse(services.export_bvh(take=take), content_type="text/plain")
            response["Content-Disposition"] = attachment(f"{stem}.bvh")
            return response
        if fmt == "csv":
            rows = services.export_csv(take=take)
            first = next(rows)  # reads the arrays now, so a storage failure is still a 503
            streaming = StreamingHttpResponse(
                itertools.chain([first], rows), content_type="text/csv"
            )
            streaming["Content-Disposition"] = attachment(f"{stem}.csv")
            return streaming
        if fmt == "glb":
            return glb_response(services.export_glb(takes=[take]), f"{stem}.glb")
        if fmt == "c3d":
            c3d = HttpResponse(
                services.export_c3d(take=take), content_type="application/octet-stream"
            )
            c3d["Content-Disposition"] = attachment(f"{stem}.c3d")
            return c3d
        raise ServiceError(
            "format must be bvh, csv, glb or c3d",
            code="invalid",
            fields={"format": ["bvh, csv, glb or c3d"]},
        )

    @extend_schema(
        operation_id="api_takes_export_many",
        parameters=[
            OpenApiParameter("ids", str, required=True, description="take ids, e.g. 1,2,3"),
            OpenApiParameter("format", str, enum=["glb"]),
        ],
        responses={(200, GLB_CONTENT_TYPE): OpenApiTypes.BINARY},
        description="Several takes on one rig in one binary glTF 2.0 file, each take a "
        f"separate animation (at most {EXPORT_MANY_MAX} takes). Takes on different rigs or "
        "in different length units, or a marker-only take, are a 400; an id you may not see "
        "is a 404.",
    )
    @action(detail=False, methods=["get"], url_path="export", url_name="export-many")
    def export_many(self, request: Request) -> Any:
        fmt = request.query_params.get("format", "glb")
        if fmt != "glb":
            raise ServiceError(
                "several takes export as glb only", fields={"format": ["glb for several takes"]}
            )
        ids = parse_ids(request.query_params.get("ids"))
        found = {t.pk: t for t in self._visible(selectors.takes({})).filter(pk__in=ids)}
        missing = [pk for pk in ids if pk not in found]
        if missing:
            raise ServiceError(
                f"no take you may see has id {', '.join(map(str, missing))}",
                code="not_found",
                fields={"ids": missing},
                status_code=404,
            )
        shown = "-".join(map(str, ids[:5])) + (f"-and-{len(ids) - 5}-more" if len(ids) > 5 else "")
        try:
            data = services.export_glb(takes=[found[pk] for pk in ids])
        except storage.StorageError as exc:
            raise services.StorageUnavailable.for_read(exc) from exc
        return glb_response(data, f"takes-{shown}.glb")


class PerformerViewSet(viewsets.ModelViewSet):
    queryset = Performer.objects.all()
    serializer_class = PerformerSerializer
    ordering_fields = ["name", "created_at"]


class CaptureSessionViewSet(viewsets.ModelViewSet):
    queryset = CaptureSession.objects.select_related("performer")
    serializer_class = CaptureSessionSerializer


class SkeletonViewSet(mixins.ListModelMixin, mixins.RetrieveModelMixin, viewsets.GenericViewSet):
    queryset = Skeleton.objects.all()
    serializer_class = SkeletonSerializer


class SegmentViewSet(viewsets.ModelViewSet):
    """Named phrase components of a take, which annotations, agreement and surveys use.

    Researchers and admins design them. A Laban expert may split a take for their own work
    and edit or delete the segments they made, but never another's, and nothing while the
    take is in an open (blind) panel, whose units every member must share.
    """

    serializer_class = SegmentSerializer
    write_roles = (RESEARCHER, LABAN_EXPERT, ADMIN)

    @extend_schema(parameters=[OpenApiParameter("take", int, description="segments of this take")])
    def list(self, request: Request, *args: Any, **kwargs: Any) -> Response:
        return super().list(request, *args, **kwargs)

    def get_queryset(self) -> Any:
        qs = Segment.objects.select_related("take")
        take = int_param(self.request.query_params, "take")
        return qs if take is None else qs.filter(take_id=take)

    def perform_create(self, serializer: Any) -> None:
        data = serializer.validated_data
        serializer.instance = services.create_segment(
            take=data["take"],
            name=data["name"],
            start_frame=data["start_frame"],
            end_frame=data["end_frame"],
            notes=data.get("notes", ""),
            created_by=self.request.user,
        )

    def perform_update(self, serializer: Any) -> None:
        serializer.instance = services.update_segment(
            segment=serializer.instance,
            data=dict(serializer.validated_data),
            user=self.request.user,
        )

    def perform_destroy(self, instance: Segment) -> None:
        services.delete_segment(segment=instance, user=self.request.user)
