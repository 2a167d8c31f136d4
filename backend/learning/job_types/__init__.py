"""The job types the API accepts, and how their parameters are validated and described.

One job type is one family name in three rooms: its params here (``learning/job_types/
<family>.py``, a DRF serializer per type), its handler in ``workers/jobs/<family>.py`` and the
engine function that handler calls (``motionlab``). This package holds the registry, built
from each family's ``JOB_TYPES``, :func:`validate_params` and :func:`describe_job_types`.
"""

from __future__ import annotations

from typing import Any

from django.db import models
from drf_spectacular.utils import inline_serializer
from rest_framework import serializers

from motions.capabilities import CAPABILITIES
from motions.models import Take

from . import effort, intensity, interpolation, markers, personality, spine, style, surveys
from . import motions as motion_files
from .fields import ALL_KINDS, TakeRef

__all__ = [
    "FAMILIES",
    "JOB_TYPES",
    "JOB_TYPES_RESPONSE",
    "describe_job_types",
    "take_requirements",
    "validate_params",
]

#: Each family module, in the order ``GET /api/job-types/`` lists their types.
FAMILIES = (
    motion_files,
    intensity,
    style,
    interpolation,
    personality,
    surveys,
    spine,
    effort,
    markers,
)

JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    name: params for family in FAMILIES for name, params in family.JOB_TYPES.items()
}


def _plain(value: Any) -> Any:
    """Validated data as JSON: model instances become their ids."""
    if isinstance(value, models.Model):
        return value.pk
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def validate_params(job_type: str, params: Any, *, internal: bool = False) -> dict[str, Any]:
    """The cleaned ``params`` of a ``job_type`` job, or a ValidationError (400).

    ``internal`` marks a job the server submits itself (an upload's import), which may set
    parameters no client may (``upload``).
    """
    if job_type not in JOB_TYPES:
        known = ", ".join(sorted(JOB_TYPES))
        raise serializers.ValidationError(
            {"type": f"unknown job type {job_type!r}; one of {known}"}
        )
    if not isinstance(params, dict):
        raise serializers.ValidationError({"params": "must be an object"})
    ser = JOB_TYPES[job_type](data=params, context={"internal": internal})
    unknown = sorted(set(params) - set(ser.fields))
    if unknown:
        raise serializers.ValidationError(
            {"params": {k: f"{job_type} has no parameter {k!r}" for k in unknown}}
        )
    if not ser.is_valid():
        raise serializers.ValidationError({"params": ser.errors})
    return _plain(dict(ser.validated_data))


def _related_model(field: serializers.RelatedField) -> Any:
    queryset = field.queryset
    return getattr(queryset, "model", None)


def _field_kind(field: serializers.Field) -> str:
    if isinstance(field, serializers.ManyRelatedField):
        return "takes" if _related_model(field.child_relation) is Take else "models"
    if isinstance(field, serializers.PrimaryKeyRelatedField):
        return "take" if _related_model(field) is Take else "model"
    if isinstance(field, serializers.ListField):
        child = field.child
        if isinstance(child, serializers.PrimaryKeyRelatedField):
            return "takes"
        if isinstance(child, serializers.FloatField | serializers.IntegerField):
            return "numbers"
        return "strings" if isinstance(child, serializers.CharField) else "object"
    if isinstance(field, serializers.BooleanField):
        return "boolean"
    if isinstance(field, serializers.ChoiceField):
        return "choice"
    if isinstance(field, serializers.FloatField | serializers.IntegerField):
        return "number"
    if isinstance(field, serializers.DictField | serializers.JSONField):
        return "object"
    return "string"


def take_requirements(field: serializers.Field) -> dict[str, list[str]] | None:
    """What a take input (one take or a list) accepts, from the field that validates it:
    ``{"kind": [take kinds], "requires": [capability names, all needed]}``; None if the field
    is no take input."""
    if isinstance(field, serializers.ManyRelatedField):
        field = field.child_relation
    elif isinstance(field, serializers.ListField):
        field = field.child
    if isinstance(field, TakeRef):
        return field.requirements()
    if isinstance(field, serializers.PrimaryKeyRelatedField) and _related_model(field) is Take:
        return {"kind": list(ALL_KINDS), "requires": []}
    return None


def describe_job_types() -> list[dict[str, Any]]:
    """Each job type's parameters, derived from its serializer, for forms and integrators."""
    out = []
    for name, cls in JOB_TYPES.items():
        fields = []
        inputs: dict[str, dict[str, list[str]]] = {}
        for fname, field in cls().fields.items():
            needs = take_requirements(field)
            if needs is not None:
                inputs[fname] = needs
            entry: dict[str, Any] = {
                "name": fname,
                "kind": _field_kind(field),
                "required": bool(field.required),
                "help": str(field.help_text or ""),
            }
            if field.default is not serializers.empty:
                entry["default"] = field.default() if callable(field.default) else field.default
            if isinstance(field, serializers.ChoiceField):
                entry["choices"] = [str(c) for c in field.choices]
            fields.append(entry)
        # The first paragraph of the docstring, without reST literal markup (shown to users).
        doc = " ".join((cls.__doc__ or "").strip().split("\n\n")[0].split()).replace("``", "")
        out.append(
            {
                "type": name,
                "title": getattr(cls, "title", name),
                "description": doc,
                "fields": fields,
                # Per take parameter: the take kinds it accepts and the capabilities it needs
                # (the take representation's ``capabilities``; see motions.capabilities).
                "inputs": inputs,
            }
        )
    return out


_TAKE_INPUT = inline_serializer(
    "JobTypeTakeInput",
    {
        "kind": serializers.ListField(
            child=serializers.ChoiceField(choices=ALL_KINDS), help_text="take kinds accepted"
        ),
        "requires": serializers.ListField(
            child=serializers.ChoiceField(choices=list(CAPABILITIES)),
            help_text="capabilities a take needs, all of them (a take's `capabilities`)",
        ),
    },
)

#: The schema of ``GET /api/job-types/`` (what :func:`describe_job_types` returns, wrapped).
JOB_TYPES_RESPONSE = inline_serializer(
    "JobTypes",
    {
        "types": serializers.ListField(
            child=inline_serializer(
                "JobType",
                {
                    "type": serializers.CharField(),
                    "title": serializers.CharField(),
                    "description": serializers.CharField(),
                    "fields": serializers.ListField(child=serializers.DictField()),
                    "inputs": serializers.DictField(
                        child=_TAKE_INPUT,
                        help_text="per take parameter (one take or a list): the takes it "
                        "accepts; a take is eligible when its kind is listed and its "
                        "capabilities hold every requirement",
                    ),
                },
            )
        )
    },
)
