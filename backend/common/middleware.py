"""Database failures and NUL characters answered in the error shape instead of a 500."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from django.db import DataError, InterfaceError, OperationalError, close_old_connections
from django.http import HttpRequest, HttpResponse, JsonResponse

from .errors import error_body

log = logging.getLogger(__name__)


class DatabaseUnavailableMiddleware:
    """Database outages become 503, values the database refuses become 400: never a 500."""

    def __init__(self, get_response: Callable[[HttpRequest], HttpResponse]) -> None:
        self.get_response = get_response

    def __call__(self, request: HttpRequest) -> HttpResponse:
        return self.get_response(request)

    def process_exception(self, request: HttpRequest, exception: Exception) -> Any:
        if isinstance(exception, DataError):
            # A value the database cannot hold (a NUL character, a number out of range) is bad
            # input, not a server fault; its transaction was rolled back, so nothing was written.
            log.info("refused a value the database cannot store at %s: %s", request.path, exception)
            return JsonResponse(
                error_body(
                    "invalid",
                    "a value in the request cannot be stored (for example a "
                    "NUL character or a number out of range); nothing was changed",
                ),
                status=400,
            )
        if not isinstance(exception, OperationalError | InterfaceError):
            return None
        log.warning("database unavailable for %s: %s", request.path, exception)
        close_old_connections()  # the next request opens a fresh connection
        body = error_body(
            "database_unavailable",
            "The database is unavailable right now; nothing was changed. Try again shortly.",
        )
        response: HttpResponse
        if request.path.startswith("/api/"):
            response = JsonResponse(body, status=503)
        else:
            response = HttpResponse(body["error"]["message"], status=503, content_type="text/plain")
        response["Retry-After"] = "5"
        return response


class RejectNulInQueryMiddleware:
    """A NUL character in a query parameter is never meaningful and PostgreSQL refuses it in any
    string literal (a 500 otherwise): answer 400 in the error shape before any view runs."""

    def __init__(self, get_response: Callable[[HttpRequest], HttpResponse]) -> None:
        self.get_response = get_response

    def __call__(self, request: HttpRequest) -> HttpResponse:
        if "\x00" in request.path or any(
            "\x00" in key or any("\x00" in v for v in values) for key, values in request.GET.lists()
        ):
            body = error_body("invalid", "the URL must not contain NUL characters")
            return JsonResponse(body, status=400)
        return self.get_response(request)
