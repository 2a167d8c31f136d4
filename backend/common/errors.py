"""The one application error that services raise, with no knowledge of HTTP frameworks.

A service refuses with :class:`ServiceError` (a message for the user, a code, the fields to
blame and the HTTP status it stands for); :mod:`common.exception_handlers` alone turns it, and
every DRF exception, into the API's one error shape ``{"error": {"code", "message",
"fields"}}``. Management commands and workers read ``str(exc)`` as the user's message.
"""

from __future__ import annotations

from typing import Any


class ServiceError(Exception):
    """A refusal raised by a service: bad input (400), a conflict (409), a missing right (403)...

    ``fields`` maps a field name to its messages, as DRF's validation errors do.
    """

    status_code: int = 400
    default_code = "invalid"

    def __init__(
        self,
        message: str,
        *,
        code: str | None = None,
        fields: dict[str, Any] | None = None,
        status_code: int | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.error_code = code or self.default_code
        self.fields = fields or {}
        if status_code is not None:
            self.status_code = status_code

    @classmethod
    def invalid_file(cls, message: str, *, field: str = "file") -> ServiceError:
        """A file (or an upload's metadata ``field``) that cannot become a take."""
        return cls(
            message,
            code="invalid_file" if field == "file" else "invalid",
            fields={field: [message]},
        )


class PayloadTooLarge(ServiceError):
    status_code = 413
    default_code = "file_too_large"


class ServiceUnavailable(ServiceError):
    status_code = 503
    default_code = "service_unavailable"
