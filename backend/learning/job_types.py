"""The job types the API accepts and how their parameters are validated.

Each entry is a DRF serializer for ``params``; the worker side (``workers/jobs/handlers.py``)
has one handler per name. Adding a job type means adding both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from django.conf import settings
from rest_framework import serializers

from motions.models import Take


class ImportParams(serializers.Serializer):
    """Import a staged upload (``upload``, made by ``POST /api/takes/``) or a server folder."""

    upload = serializers.CharField(required=False, help_text="Media-relative staged upload")
    path = serializers.CharField(required=False, help_text="File or folder under an import root")
    filename = serializers.CharField(required=False)
    meta = serializers.DictField(required=False)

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
    take = serializers.PrimaryKeyRelatedField(queryset=Take.objects.all())

    def to_internal_value(self, data: Any) -> Any:
        value = super().to_internal_value(data)
        value["take"] = value["take"].pk
        return value


class PositionsParams(TakeParam):
    force = serializers.BooleanField(default=False)


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "import": ImportParams,
    "positions": PositionsParams,
}


def validate_params(job_type: str, params: Any) -> dict[str, Any]:
    if job_type not in JOB_TYPES:
        known = ", ".join(sorted(JOB_TYPES))
        raise serializers.ValidationError(
            {"type": f"unknown job type {job_type!r}; one of {known}"}
        )
    if not isinstance(params, dict):
        raise serializers.ValidationError({"params": "must be an object"})
    ser = JOB_TYPES[job_type](data=params)
    if not ser.is_valid():
        raise serializers.ValidationError({"params": ser.errors})
    return dict(ser.validated_data)
