"""One login budget for every way of logging in.

``POST /api/auth/token/`` is throttled by DRF's ``ScopedRateThrottle`` with the ``login`` scope
(``REST_FRAMEWORK["DEFAULT_THROTTLE_RATES"]["login"]``, ``EMS_LOGIN_THROTTLE``). The browser
login forms (``/login/`` and ``/admin/login/``) are plain Django views; :func:`throttle_login`
puts them under the same throttle and the same cache keys, so a guesser has one budget per
client address across all three, not one per endpoint.

The counts live in Django's cache: per process with the default local-memory cache (the
demo's one process), shared through Redis in production (``config.settings.prod``), so that
every gunicorn worker spends the same budget. A cache that cannot be reached lets the attempt
through (and logs it) rather than failing every login with a 500.
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Callable
from typing import Any

from django.http import HttpRequest
from django.http.response import HttpResponseBase
from django.shortcuts import render
from rest_framework.throttling import ScopedRateThrottle

LOGIN_SCOPE = "login"

logger = logging.getLogger(__name__)


class LoginRateThrottle(ScopedRateThrottle):
    """The ``login`` scope's throttle, open when its cache is unreachable."""

    def allow_request(self, request: Any, view: Any) -> bool:
        try:
            return super().allow_request(request, view)
        except Exception:  # the cache backend's own connection errors (redis, memcached, ...)
            logger.warning("login throttle: cache unreachable; attempt allowed", exc_info=True)
            return True


class _LoginScope:
    """Stands in for the DRF view the throttle asks for its scope."""

    throttle_scope = LOGIN_SCOPE


def login_attempt_allowed(request: HttpRequest) -> tuple[bool, int]:
    """Counts one attempt; returns (allowed, seconds to wait when not)."""
    throttle = LoginRateThrottle()
    if throttle.allow_request(request, _LoginScope()):  # type: ignore[arg-type]
        return True, 0
    return False, max(1, math.ceil(throttle.wait() or 1))


def throttle_login(view: Callable[..., HttpResponseBase]) -> Callable[..., HttpResponseBase]:
    """Wraps a login form view: past the budget a POST gets a 429 page and ``Retry-After``."""

    @functools.wraps(view)
    def wrapped(request: HttpRequest, *args: Any, **kwargs: Any) -> HttpResponseBase:
        if request.method == "POST":
            allowed, wait = login_attempt_allowed(request)
            if not allowed:
                response = render(
                    request, "common/login_throttled.html", {"wait": wait}, status=429
                )
                response["Retry-After"] = str(wait)
                return response
        return view(request, *args, **kwargs)

    return wrapped
