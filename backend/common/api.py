"""Authentication and health endpoints: the only API views anonymous users may reach."""

from __future__ import annotations

from typing import Any

from django.db import connection
from drf_spectacular.utils import extend_schema, inline_serializer
from drf_spectacular.views import SpectacularRedocView
from rest_framework import serializers
from rest_framework.authtoken.models import Token
from rest_framework.authtoken.serializers import AuthTokenSerializer
from rest_framework.permissions import AllowAny
from rest_framework.request import Request
from rest_framework.response import Response
from rest_framework.views import APIView

from config import celery_app

from .roles import role_names
from .throttling import LoginRateThrottle


class ObtainToken(APIView):
    """``POST {"username", "password"}`` -> ``{"token"}``; throttled against guessing."""

    permission_classes = [AllowAny]
    authentication_classes: list[Any] = []
    throttle_classes = [LoginRateThrottle]
    throttle_scope = "login"

    @extend_schema(
        request=AuthTokenSerializer,
        responses=inline_serializer("TokenResponse", {"token": serializers.CharField()}),
    )
    def post(self, request: Request) -> Response:
        form = AuthTokenSerializer(data=request.data, context={"request": request})
        form.is_valid(raise_exception=True)
        token, _ = Token.objects.get_or_create(user=form.validated_data["user"])
        return Response({"token": token.key})


class Me(APIView):
    @extend_schema(
        responses=inline_serializer(
            "Me", {"username": serializers.CharField(), "roles": serializers.ListField()}
        )
    )
    def get(self, request: Request) -> Response:
        return Response(
            {"username": request.user.username, "roles": sorted(role_names(request.user))}
        )


class Healthz(APIView):
    permission_classes = [AllowAny]
    authentication_classes: list[Any] = []

    @extend_schema(responses=inline_serializer("Health", {"status": serializers.CharField()}))
    def get(self, request: Request) -> Response:
        return Response({"status": "ok"})


class Readyz(APIView):
    """Database and broker reachable: 200, else 503 naming what is down."""

    permission_classes = [AllowAny]
    authentication_classes: list[Any] = []

    @extend_schema(responses=inline_serializer("Ready", {"status": serializers.CharField()}))
    def get(self, request: Request) -> Response:
        checks: dict[str, str] = {}
        try:
            with connection.cursor() as cur:
                cur.execute("SELECT 1")
            checks["database"] = "ok"
        except Exception as exc:
            checks["database"] = f"down: {exc.__class__.__name__}"
        try:
            with celery_app.app.connection_for_write() as conn:
                conn.ensure_connection(max_retries=1, timeout=2)
            checks["broker"] = "ok"
        except Exception as exc:
            checks["broker"] = f"down: {exc.__class__.__name__}"
        ok = all(v == "ok" for v in checks.values())
        return Response(
            {"status": "ok" if ok else "unavailable", **checks}, status=200 if ok else 503
        )


class OfflineRedoc(SpectacularRedocView):
    """ReDoc from drf-spectacular-sidecar's bundle, without the Google Fonts links of
    drf-spectacular's template: the page loads nothing from the internet."""

    template_name = "api/redoc.html"
