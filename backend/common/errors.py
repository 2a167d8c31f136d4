"""The one error shape of the API: ``{"error": {"code", "message", "fields"}}``.

Every DRF exception passes through :func:`api_exception_handler`; Django-level 404/500 on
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
from rest_framework import exceptions, status
from rest_framework.response import Response
from rest_framework.views import exception_handler


class ServiceError(exceptions.APIException):
    """A refusal raised by a service; views let it propagate to the handler."""

    status_code: int = status.HTTP_400_BAD_REQUEST
    default_code = "invalid"
    default_detail = "The request could not be processed."

    def __init__(
        self,
        message: str,
        *,
        code: str | None = None,
        fields: dict[str, Any] | None = None,
        status_code: int | None = None,
    ) -> None:
        super().__init__(detail=message, code=code or self.default_code)
        self.error_code = code or self.default_code
        self.fields = fields or {}
        if status_code is not None:
            self.status_code = status_code


class PayloadTooLarge(ServiceError):
    status_code = status.HTTP_413_REQUEST_ENTITY_TOO_LARGE
    default_code = "file_too_large"


class ServiceUnavailable(ServiceError):
    status_code = status.HTTP_503_SERVICE_UNAVAILABLE
    default_code = "service_unavailable"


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
    if isinstance(exc, Http404):
        exc = exceptions.NotFound()
    elif isinstance(exc, DjangoPermissionDenied):
        exc = exceptions.PermissionDenied()
    elif (refusal := request_refusal(exc)) is not None:
        exc = refusal
    response = exception_handler(exc, context)
    if response is None:
        return None  # unexpected: Django's 500 handling takes over (and logs it)
    code = getattr(exc, "error_code", None) or _CODES.get(response.status_code, "error")
    fields = getattr(exc, "fields", None) or {}
    detail = exc.detail if isinstance(exc, exceptions.APIException) else str(exc)
    if isinstance(exc, exceptions.ValidationError) and not isinstance(exc, ServiceError):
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
