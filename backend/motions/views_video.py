"""A take's reference video over the API.

* ``POST /api/takes/{id}/video/`` (multipart ``file``, optional ``offset_s``, ``rate``): Laban
  experts, researchers and admins attach an MP4 or WebM (replacing the take's video, if any);
  ``201`` with the metadata. Over ``EMS_VIDEO_MAX_BYTES`` is a 413, content that is no MP4 or
  WebM a 415 ``unsupported_file_type``, a codec browsers do not play a 415
  ``unsupported_codec``; nothing is stored then.
* ``GET /api/takes/{id}/video/``: the metadata (204 when the take has none); ``PATCH`` the
  sync (``offset_s``, ``rate``), ``DELETE`` the video.
* ``GET /api/takes/{id}/video/file/``: the video itself, every role, with HTTP range requests
  (``206 Partial Content``), so a long video seeks without being downloaded.
"""

from __future__ import annotations

from typing import Any

from django.http import HttpResponse, StreamingHttpResponse
from django.shortcuts import get_object_or_404
from drf_spectacular.types import OpenApiTypes
from drf_spectacular.utils import (
    OpenApiParameter,
    OpenApiResponse,
    extend_schema,
    inline_serializer,
)
from rest_framework import serializers, status
from rest_framework.exceptions import NotFound
from rest_framework.parsers import JSONParser, MultiPartParser
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from common.errors import ServiceError
from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER
from common.uploads import SizeCheckedUploads

from . import selectors, storage, video
from .models import Take, TakeVideo
from .services import StorageUnavailable


class TakeVideoSerializer(serializers.ModelSerializer):
    url = serializers.SerializerMethodField(help_text="where the video plays from (ranges)")

    class Meta:
        model = TakeVideo
        fields = [
            "take",
            "url",
            "original_name",
            "mime_type",
            "codec",
            "size",
            "duration_s",
            "offset_s",
            "rate",
            "created_at",
            "updated_at",
        ]
        read_only_fields = fields

    def get_url(self, obj: TakeVideo) -> str:
        # The file name changes with each upload, so a browser never plays a cached old video.
        return f"/api/takes/{obj.take_id}/video/file/?v={obj.file_name.rsplit('-', 1)[-1]}"


def _take(pk: int) -> Take:
    return get_object_or_404(selectors.takes({}), pk=pk)


def _video(take: Take) -> TakeVideo:
    try:
        return take.video
    except TakeVideo.DoesNotExist as exc:
        raise NotFound(f"take {take.pk} has no reference video") from exc


PATH_ID = OpenApiParameter("id", int, OpenApiParameter.PATH)
SYNC = inline_serializer(
    "TakeVideoSync",
    {
        "offset_s": serializers.FloatField(
            required=False, help_text="video time (s) of the take's frame 0"
        ),
        "rate": serializers.FloatField(required=False, help_text="video seconds per take second"),
    },
)


class TakeVideoView(SizeCheckedUploads, APIView):
    parser_classes = [MultiPartParser, JSONParser]
    write_roles = (LABAN_EXPERT, RESEARCHER, ADMIN)

    def upload_limit(self, request: Any) -> int | None:
        return video_limit()

    @extend_schema(
        parameters=[PATH_ID],
        responses={200: TakeVideoSerializer, 204: OpenApiResponse(description="no video")},
    )
    def get(self, request: Request, pk: int) -> Response:
        # No video is an answer, not an error: every annotation page asks.
        take = _take(pk)
        if not TakeVideo.objects.filter(take=take).exists():
            return Response(status=status.HTTP_204_NO_CONTENT)
        return Response(TakeVideoSerializer(_video(take)).data)

    @extend_schema(
        parameters=[PATH_ID],
        request={
            "multipart/form-data": inline_serializer(
                "TakeVideoUpload",
                {
                    "file": serializers.FileField(),
                    "offset_s": serializers.FloatField(required=False),
                    "rate": serializers.FloatField(required=False),
                },
            )
        },
        responses={201: TakeVideoSerializer},
    )
    def post(self, request: Request, pk: int) -> Response:
        take = _take(pk)  # the size was checked before the body was read (SizeCheckedUploads)
        form: Any = request.data
        upload = form.get("file")
        if upload is None or not hasattr(upload, "chunks"):
            raise ServiceError(
                "send the video as multipart field 'file'", fields={"file": ["required"]}
            )
        try:
            saved = video.store_video(
                take=take,
                upload=upload,
                user=request.user,
                offset_s=form.get("offset_s"),
                rate=form.get("rate"),
            )
        except storage.StorageError as exc:
            raise StorageUnavailable.from_os_error(exc) from exc
        return Response(TakeVideoSerializer(saved).data, status=status.HTTP_201_CREATED)

    @extend_schema(parameters=[PATH_ID], request=SYNC, responses={200: TakeVideoSerializer})
    def patch(self, request: Request, pk: int) -> Response:
        saved = video.update_sync(video=_video(_take(pk)), data=dict(request.data))
        return Response(TakeVideoSerializer(saved).data)

    @extend_schema(parameters=[PATH_ID], responses={204: None})
    def delete(self, request: Request, pk: int) -> Response:
        video.delete_video(video=_video(_take(pk)))
        return Response(status=status.HTTP_204_NO_CONTENT)


def video_limit() -> int:
    from django.conf import settings

    # The multipart envelope adds a little to the file itself.
    return int(settings.VIDEO_MAX_BYTES) + 64 * 1024


class TakeVideoFileView(APIView):
    """The video's bytes, whole (200) or a range (206); every role may watch."""

    @extend_schema(
        parameters=[PATH_ID],
        responses={
            (200, "video/mp4"): OpenApiTypes.BINARY,
            (206, "video/mp4"): OpenApiTypes.BINARY,
        },
    )
    def get(self, request: Request, pk: int) -> Any:
        clip = _video(_take(pk))
        size = clip.size
        wanted = video.parse_range(request.META.get("HTTP_RANGE"), size)
        if wanted == "unsatisfiable":
            refused = HttpResponse(status=416)
            refused["Content-Range"] = f"bytes */{size}"
            return refused
        start, end = wanted if isinstance(wanted, tuple) else (0, size - 1)
        length = end - start + 1
        try:
            chunks = storage.stream_range(clip.file_name, start, length)
        except FileNotFoundError as exc:
            raise NotFound(f"the video file of take {pk} is missing from media storage") from exc
        except storage.StorageError as exc:
            raise StorageUnavailable.for_read(exc) from exc
        response = StreamingHttpResponse(
            chunks,
            status=206 if isinstance(wanted, tuple) else 200,
            content_type=clip.mime_type,
        )
        response["Content-Length"] = str(length)
        response["Accept-Ranges"] = "bytes"
        if isinstance(wanted, tuple):
            response["Content-Range"] = f"bytes {start}-{end}/{size}"
        response["Cache-Control"] = "private, max-age=3600"
        return response
