"""Database failures and NUL characters answered in the error shape instead of a 500."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from typing import Any

from django.core import signals
from django.db import DataError, InterfaceError, OperationalError, close_old_connections
from django.http import Http404, HttpRequest, HttpResponse, JsonResponse
from django.utils.log import log_response

from .exception_handlers import _CODES, error_body, request_refusal

log = logging.getLogger(__name__)

_GENERIC_MESSAGES = {
    400: "The request could not be understood.",
    403: "You may not do this.",
    404: "No such page or object.",
    405: "Method not allowed.",
    413: "The request body is too large.",
    500: "An unexpected error occurred; it has been logged.",
}


def is_api(request: HttpRequest) -> bool:
    return request.path.startswith("/api/")


class ApiErrorsAsJsonMiddleware:
    """Every ``/api/`` answer is JSON, in the one error shape, whatever ``DEBUG`` says.

    DRF's handler covers what views raise on purpose. This covers the rest: an exception no
    handler knows (a 500, whose traceback goes to the log, never to the client), Django's own
    error pages for unknown API URLs and, with ``DEBUG`` on (``make demo``), its HTML debug
    pages, which show settings and source. Pages outside ``/api/`` keep Django's behaviour,
    debug pages included.
    """

    def __init__(self, get_response: Callable[[HttpRequest], HttpResponse]) -> None:
        self.get_response = get_response

    def __call__(self, request: HttpRequest) -> HttpResponse:
        response = self.get_response(request)
        if not is_api(request) or response.status_code < 400:
            return response
        if "json" in response.get("Content-Type", "") or hasattr(response, "data"):
            return response  # already in the error shape (or a DRF response rendered by it)
        status = response.status_code
        code = _CODES.get(status, "server_error" if status >= 500 else "error")
        message = _GENERIC_MESSAGES.get(status) or response.reason_phrase or "error"
        body = json.dumps(error_body(code, message)).encode()
        if response.streaming:
            return JsonResponse(error_body(code, message), status=status)
        # Rewritten in place: the headers and cookies other middleware set on it stay.
        response.content = body
        response["Content-Type"] = "application/json"
        if response.has_header("Content-Length"):
            response["Content-Length"] = str(len(body))
        return response

    def process_exception(self, request: HttpRequest, exception: Exception) -> Any:
        if not is_api(request):
            return None
        refusal = request_refusal(exception)
        if refusal is not None:
            body = error_body(refusal.error_code, refusal.message, refusal.fields)
            return JsonResponse(body, status=refusal.status_code)
        if isinstance(exception, Http404):
            return JsonResponse(error_body("not_found", _GENERIC_MESSAGES[404]), status=404)
        # What Django would do for an uncaught exception, minus the HTML page: tell listeners
        # (the test client re-raises from this signal), log with the traceback, answer 500.
        signals.got_request_exception.send(sender=None, request=request)
        response = JsonResponse(error_body("server_error", _GENERIC_MESSAGES[500]), status=500)
        log_response(
            "%s: %s",
            "Internal Server Error",
            request.path,
            response=response,
            request=request,
            exception=exception,
        )
        return response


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
