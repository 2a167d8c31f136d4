"""Job family ``motions``: import motion files, precompute the viewer's world positions.

Handlers: ``workers/jobs/motions.py``; engine: ``motionlab.io`` (BVH, C3D) and
``motionlab.kinematics`` (forward kinematics), reached through ``motions.services``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from django.conf import settings
from rest_framework import serializers

from common.errors import ServiceError
from motions.services import TakeMeta
from motions.storage import STAGED_UPLOAD

from .fields import AnyTake


class ImportParams(serializers.Serializer):
    """Import a server folder (``path``), or a large upload that ``POST /api/takes/`` staged."""

    title = "Import motion files"

    upload = serializers.CharField(
        required=False, help_text="set by POST /api/takes/ for large files; not for clients"
    )
    path = serializers.CharField(required=False, help_text="File or folder under an import root")
    filename = serializers.CharField(required=False, max_length=255)
    meta = serializers.DictField(required=False)
    allow_duplicate = serializers.BooleanField(
        default=False,
        help_text="import files whose bytes a take already holds (else a staged upload fails "
        "with duplicate_take and a folder import lists them under duplicates)",
    )

    def validate_upload(self, value: str) -> str:
        # Only the upload endpoint stages files and names them; a client naming any media file
        # here would have the worker read it as a take and then delete it.
        if not self.context.get("internal"):
            raise serializers.ValidationError(
                "upload files with POST /api/takes/ (large ones are imported by a job there)"
            )
        if not STAGED_UPLOAD.fullmatch(value):
            raise serializers.ValidationError("not a staged upload name")
        return value

    def validate_meta(self, value: dict[str, Any]) -> dict[str, Any]:
        fields = {f.name for f in dataclasses.fields(TakeMeta)}
        unknown = sorted(set(value) - fields)
        if unknown:
            raise serializers.ValidationError(f"unknown fields {unknown}; known: {sorted(fields)}")
        try:
            TakeMeta(**value).validate()
        except ServiceError as exc:
            raise serializers.ValidationError(str(exc)) from exc
        return value

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if bool(attrs.get("upload")) == bool(attrs.get("path")):
            raise serializers.ValidationError("give exactly one of 'upload' or 'path'")
        if attrs.get("path"):
            target = Path(attrs["path"]).resolve()
            roots = [Path(r).resolve() for r in settings.EMS_IMPORT_ROOTS]
            if not any(target == r or r in target.parents for r in roots):
                raise serializers.ValidationError(
                    {"path": "must lie under one of the configured import roots (EMS_IMPORT_ROOTS)"}
                )
            if not target.exists():
                raise serializers.ValidationError({"path": f"{target} does not exist"})
        return attrs


class TakeParam(serializers.Serializer):
    take = AnyTake(help_text="the take")


class PositionsParams(TakeParam):
    """Precompute the world positions the viewer streams for a take."""

    title = "Precompute viewer positions"
    force = serializers.BooleanField(default=False, help_text="recompute even if cached")


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "import": ImportParams,
    "positions": PositionsParams,
}
