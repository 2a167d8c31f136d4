"""Content negotiation that never answers 406.

Binary and text endpoints (frames, export) return Django responses of their own type; their
clients send ``Accept: application/octet-stream`` or ``text/csv``, which no DRF renderer offers.
Falling back to JSON keeps those requests working and makes their errors arrive in the one
JSON error shape instead of a 406.
"""

from __future__ import annotations

from typing import Any

from rest_framework.exceptions import NotAcceptable
from rest_framework.negotiation import DefaultContentNegotiation


class FallbackToJSONNegotiation(DefaultContentNegotiation):
    def select_renderer(self, request: Any, renderers: Any, format_suffix: Any = None) -> Any:
        try:
            return super().select_renderer(request, renderers, format_suffix)
        except NotAcceptable:
            return renderers[0], renderers[0].media_type
