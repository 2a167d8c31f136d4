"""The API's one error shape: ``{"error": {"code", "message", "fields"}}``.

Every DRF exception and every :class:`~common.errors.ServiceError` passes through
:func:`api_exception_handler`, the only place that knows both; Django-level 404/500 on
``/api/`` paths go through :func:`json_not_found` / :func:`json_server_error`, so clients never
have to parse an HTML error page.
"""

from __future__ import annotations

from typing import Any

from django.conf import settings
from django.core.exceptions import PermissionDenied as DjangoPermissionDenied
from django.core.exceptions import (
    RequestDataTooBig,
    SuspiciousOperation,
    TooManyFieldsSent,
    TooManyFilesSent,
)
from django.http import Http404, JsonResponse
from rest_framework import exceptions
from rest_framework.response import Response
from rest_framework.views import exception_handler

from .errors import PayloadTooLarge, ServiceError

_CODES = {
    400: "invalid",
    401: "not_authenticated",
    403: "permission_denied",
    404: "not_found",
    405: "method_not_allowed",
    406: "not_acceptable",
    409: "conflict",
    413: "file_too_large",
    415: "unsupported_media_type",
    429: "throttled",
    503: "service_unavailable",
}


def error_body(code: str, message: str, fields: dict[str, Any] | None = None) -> dict[str, Any]:
    """The error shape; ``fields`` is always there (``{}`` when no field is to blame), so
    clients read ``error.fields`` without checking for it first."""
    return {"error": {"code": code, "message": message, "fields": fields or {}}}


def _flatten(detail: Any) -> Any:
    if isinstance(detail, dict):
        return {str(k): _flatten(v) for k, v in detail.items()}
    if isinstance(detail, list):
        flat = [_flatten(v) for v in detail]
        return flat
    return str(detail)


def _first_message(fields: Any) -> str:
    if isinstance(fields, dict):
        for key, value in fields.items():
            inner = _first_message(value)
            return inner if key == "non_field_errors" else f"{key}: {inner}"
    if isinstance(fields, list) and fields:
        return _first_message(fields[0])
    return str(fields)


def request_refusal(exc: BaseException) -> ServiceError | None:
    """Django's refusals of a request body (raised when the body is first read) as API errors."""
    if isinstance(exc, RequestDataTooBig):
        limit = settings.DATA_UPLOAD_MAX_MEMORY_SIZE
        return PayloadTooLarge(
            f"the request body is larger than the limit of {limit} bytes "
            "(files go in a multipart upload)",
            code="request_too_large",
        )
    if isinstance(exc, TooManyFieldsSent | TooManyFilesSent):
        return ServiceError(f"the request has too many fields or files: {exc}")
    if isinstance(exc, SuspiciousOperation):
        return ServiceError("the request was refused as malformed", code="bad_request")
    return None


def api_exception_handler(exc: Exception, context: dict[str, Any]) -> Response | None:
    if (refusal := request_refusal(exc)) is not None:
        exc = refusal
    if isinstance(exc, ServiceError):
        return Response(error_body(exc.error_code, exc.message, exc.fields), status=exc.status_code)
    if isinstance(exc, Http404):
        exc = exceptions.NotFound()
    elif isinstance(exc, DjangoPermissionDenied):
        exc = exceptions.PermissionDenied()
    handled = exception_handler(exc, context)
    if handled is None:
        return None  # unexpected: Django's 500 handling takes over (and logs it)
    response = handled
    code = _CODES.get(response.status_code, "error")
    detail = exc.detail if isinstance(exc, exceptions.APIException) else str(exc)
    fields: Any = {}
    if isinstance(exc, exceptions.ValidationError):
        fields = _flatten(detail)
        if isinstance(fields, list):
            fields = {"non_field_errors": fields}
        message = _first_message(fields)
    else:
        message = (
            _first_message(_flatten(detail)) if isinstance(detail, dict | list) else str(detail)
        )
    response.data = error_body(code, message, fields)
    return response


def json_not_found(request: Any, exception: Exception | None = None) -> JsonResponse:
    return JsonResponse(error_body("not_found", "No such page or object."), status=404)


def json_server_error(request: Any) -> JsonResponse:
    return JsonResponse(
        error_body("server_error", "An unexpected error occurred; it has been logged."),
        status=500,
    )
