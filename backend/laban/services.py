"""Writes of annotations and panels; keyword-only and atomic."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

from django.db import transaction
from django.utils import timezone

from common.errors import ServiceError
from common.params import MAX_ID
from common.roles import ADMIN, role_names
from motions.models import Take

from .models import FACTORS, BodyRegion, EffortAnnotation, Panel, StateDrive
from .serializers import AnnotationImportRowSerializer

EXPORT_FIELDS = (
    "id",
    "take",
    "annotator",
    "start_frame",
    "end_frame",
    "body_region",
    *FACTORS,
    "state_drive",
    "confidence",
    "comment",
    "segment",
)


def validate_annotation(take: Take, data: dict[str, Any]) -> None:
    start, end = data.get("start_frame"), data.get("end_frame")
    if start is None or end is None or not 0 <= start < end <= take.frame_count:
        raise ServiceError(
            f"frame range [{start}, {end}) must lie within [0, {take.frame_count}) of take "
            f"{take.pk}",
            code="invalid",
            fields={"end_frame": ["outside the take"]},
        )
    for factor in FACTORS:
        value = data.get(factor, 0.0)
        if value is None or not -1.0 <= float(value) <= 1.0:
            raise ServiceError(f"{factor} must lie in [-1, 1]", fields={factor: ["in [-1, 1]"]})
    conf = data.get("confidence")
    if conf is not None and not 0.0 <= float(conf) <= 1.0:
        raise ServiceError("confidence must lie in [0, 1]", fields={"confidence": ["in [0, 1]"]})
    if data.get("body_region", BodyRegion.WHOLE_BODY) not in BodyRegion.values:
        raise ServiceError("unknown body region", fields={"body_region": list(BodyRegion.values)})
    if data.get("state_drive") not in ("", None, *StateDrive.values):
        raise ServiceError(
            "unknown state or drive", fields={"state_drive": list(StateDrive.values)}
        )


def _open_panel(take: Take, annotator: Any) -> Panel | None:
    return Panel.objects.filter(is_open=True, takes=take, experts=annotator).first()


def create_annotation(*, annotator: Any, take: Take, data: dict[str, Any]) -> EffortAnnotation:
    validate_annotation(take, data)
    # One INSERT, atomic on its own: no transaction round trips around it.
    return EffortAnnotation.objects.create(
        annotator=annotator,
        take=take,
        panel=_open_panel(take, annotator),
        **{k: v for k, v in data.items() if k in _WRITABLE},
    )


_WRITABLE = {
    "start_frame",
    "end_frame",
    "body_region",
    *FACTORS,
    "state_drive",
    "confidence",
    "comment",
    "segment",
}


def may_change(annotation: EffortAnnotation, user: Any) -> bool:
    """Experts edit and delete their own annotations; admins (group or superuser) any."""
    return annotation.annotator_id == user.pk or ADMIN in role_names(user)


def update_annotation(
    *, annotation: EffortAnnotation, user: Any, data: dict[str, Any]
) -> EffortAnnotation:
    if not may_change(annotation, user):
        raise ServiceError(
            "you can only edit your own annotations", code="permission_denied", status_code=403
        )
    merged = {k: getattr(annotation, k) for k in _WRITABLE if k != "segment"} | data
    validate_annotation(annotation.take, merged)
    with transaction.atomic():
        for key, value in data.items():
            if key in _WRITABLE:
                setattr(annotation, key, value)
        annotation.save()
    return annotation


def delete_annotation(*, annotation: EffortAnnotation, user: Any) -> None:
    if not may_change(annotation, user):
        raise ServiceError(
            "you can only delete your own annotations", code="permission_denied", status_code=403
        )
    annotation.delete()


def create_panel(*, name: str, takes: list[Take], experts: list[Any], user: Any) -> Panel:
    with transaction.atomic():
        panel = Panel.objects.create(name=name, created_by=user)
        panel.takes.set(takes)
        panel.experts.set(experts)
    return panel


def close_panel(*, panel: Panel) -> Panel:
    Panel.objects.filter(pk=panel.pk).update(is_open=False, closed_at=timezone.now())
    panel.refresh_from_db()
    return panel


def export_rows(annotations: Any) -> list[dict[str, Any]]:
    return [
        {
            "id": a.pk,
            "take": a.take_id,
            "annotator": a.annotator.username,
            "start_frame": a.start_frame,
            "end_frame": a.end_frame,
            "body_region": a.body_region,
            **{f: getattr(a, f) for f in FACTORS},
            "state_drive": a.state_drive,
            "confidence": a.confidence,
            "comment": a.comment,
            "segment": a.segment_id,
        }
        for a in annotations
    ]


def export_csv(annotations: Any) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=EXPORT_FIELDS)
    writer.writeheader()
    for row in export_rows(annotations):
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return buf.getvalue()


def parse_import(text: str, fmt: str) -> list[dict[str, Any]]:
    """Rows from CSV or JSON (the export formats); raises ServiceError naming the bad row."""
    if fmt == "json":
        try:
            rows = json.loads(text)
        except ValueError as exc:
            raise ServiceError(f"not valid JSON: {exc}") from exc
        if isinstance(rows, dict):
            rows = rows.get("annotations", [])
        if not isinstance(rows, list):
            raise ServiceError("JSON must be a list of annotations")
    else:
        rows = list(csv.DictReader(io.StringIO(text)))
    out = []
    for i, row in enumerate(rows, start=1):
        if not isinstance(row, dict):
            raise ServiceError(f"row {i} is not an object", fields={"row": [i]})
        # An empty cell (CSV) or null (JSON) means "not given": the field's default applies.
        given = {
            key: row[key]
            for key in AnnotationImportRowSerializer.Meta.fields
            if row.get(key) not in (None, "")
        }
        form = AnnotationImportRowSerializer(data=given)
        if not form.is_valid():
            field, problems = next(iter(form.errors.items()))
            problem = str(problems[0]) if isinstance(problems, list) and problems else str(problems)
            raise ServiceError(
                f"row {i}: {field}: {problem}", fields={"row": [i], str(field): [problem]}
            )
        out.append(dict(form.validated_data))
    return out


def import_annotations(*, annotator: Any, rows: list[dict[str, Any]]) -> list[EffortAnnotation]:
    """All rows or none: one bad row (range, value) rejects the whole file."""
    # An id no column can hold names no take (and would overflow the query): "no such take".
    ids = {r["take"] for r in rows if isinstance(r.get("take"), int) and 0 <= r["take"] <= MAX_ID}
    takes = {t.pk: t for t in Take.objects.filter(pk__in=ids)}
    with transaction.atomic():
        created = []
        for i, row in enumerate(rows, start=1):
            take = takes.get(row.pop("take"))
            if take is None:
                raise ServiceError(f"row {i}: no such take", fields={"row": [i]})
            try:
                created.append(create_annotation(annotator=annotator, take=take, data=row))
            except ServiceError as exc:
                raise ServiceError(f"row {i}: {exc.detail}", fields={"row": [i]}) from exc
    return created
