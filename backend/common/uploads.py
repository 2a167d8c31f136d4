"""Upload size limits checked before a request's body is read."""

from __future__ import annotations

from typing import Any

from django.conf import settings
from rest_framework.request import Request

from common.errors import PayloadTooLarge


def check_upload_size(request: Request, limit: int | None = None) -> None:
    """Refuse an oversized body from its Content-Length, before Django reads it; ``limit``
    defaults to ``MAX_UPLOAD_BYTES`` (the reference video has a limit of its own)."""
    limit = settings.MAX_UPLOAD_BYTES if limit is None else limit
    try:
        length = int(request.META.get("CONTENT_LENGTH") or 0)
    except ValueError:
        length = 0
    if length > limit:
        raise PayloadTooLarge(f"the upload is {length} bytes; the limit is {limit} bytes")


class SizeCheckedUploads:
    """Refuse an oversized upload from its Content-Length before anything reads the body.

    Authentication comes first in a DRF view, and with a browser session its CSRF check reads
    ``request.POST``, which parses the whole multipart body and spools the file to disk: a
    limit checked in the handler would come after the bytes were taken. ``upload_limit``
    gives the limit of a request (None: not an upload)."""

    def upload_limit(self, request: Any) -> int | None:
        return None

    def initial(self, request: Request, *args: Any, **kwargs: Any) -> None:
        limit = self.upload_limit(request) if request.method == "POST" else None
        if limit is not None:
            check_upload_size(request, limit=limit)
        super().initial(request, *args, **kwargs)  # type: ignore[misc]
