from __future__ import annotations

from drf_spectacular.utils import extend_schema
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from common.roles import ADMIN, RESEARCHER

from .selectors import dashboard


class DashboardView(APIView):
    """Counts, live and failed jobs, worker health, survey progress, agreement, models, storage."""

    read_roles = (RESEARCHER, ADMIN)

    @extend_schema(responses={200: dict})
    def get(self, request: Request) -> Response:
        return Response(dashboard())
