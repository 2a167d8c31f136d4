"""Writes of annotations and panels; keyword-only and atomic."""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from typing import Any

import numpy as np
from django.contrib.auth import get_user_model
from django.db import connection, transaction
from django.utils import timezone

from common import csvsafe, parsers
from common.errors import ServiceError
from common.params import MAX_ID
from common.roles import ADMIN, LABAN_EXPERT, RESEARCHER, has_role, role_names
from motions.models import Take

from .models import FACTORS, BodyRegion, EffortAnnotation, EffortSuggestion, Panel, StateDrive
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


def frozen_by(annotation: EffortAnnotation) -> Panel | None:
    """The closed panel whose results ``annotation`` is part of, if any.

    Frozen: an annotation by one of a closed panel's experts on one of its takes, created while
    that panel was open (between its creation and its close). Annotations made under a panel
    carry it (``panel``); the time window also catches a member of two overlapping panels.
    """
    if annotation.panel is not None and not annotation.panel.is_open:
        return annotation.panel
    return (
        Panel.objects.filter(
            is_open=False,
            takes=annotation.take_id,
            experts=annotation.annotator_id,
            created_at__lte=annotation.created_at,
            closed_at__gte=annotation.created_at,
        )
        .order_by("closed_at", "pk")
        .first()
    )


def _refuse_frozen(panel: Panel, consequence: str) -> ServiceError:
    when = f" on {panel.closed_at:%Y-%m-%d %H:%M} UTC" if panel.closed_at else ""
    return ServiceError(
        f"panel {panel.name!r} (id {panel.pk}) was closed{when}: {consequence}, so that its "
        "results stay as they were (an admin may still correct them)",
        code="panel_closed",
        status_code=409,
        fields={"panel": [panel.pk]},
    )


def _share_lock_panels(*, take_id: int, expert_id: int, panel_id: int | None = None) -> None:
    """Share-lock (PostgreSQL) the panels that hold ``take_id`` and ``expert_id``, and
    ``panel_id``, until the caller's transaction ends.

    :func:`close_panel` locks its panel for update, so an annotation write that holds this
    lock commits before a close or waits for it and then reads the panel closed: no write
    of a panel's expert on its take lands after the close. Writes share the lock and never
    wait for one another. SQLite needs none: its IMMEDIATE transactions run one at a time.
    """
    if connection.vendor != "postgresql":
        return
    q = connection.ops.quote_name
    on_take, on_expert = Panel.takes.through, Panel.experts.through

    def col(model: Any, field: str) -> str:
        return q(model._meta.get_field(field).column)

    sql = (
        f"SELECT p.{col(Panel, 'id')} FROM {q(Panel._meta.db_table)} p "
        f"WHERE p.{col(Panel, 'id')} = %s OR p.{col(Panel, 'id')} IN ("
        f"SELECT t.{col(on_take, 'panel')} FROM {q(on_take._meta.db_table)} t "
        f"INNER JOIN {q(on_expert._meta.db_table)} e "
        f"ON e.{col(on_expert, 'panel')} = t.{col(on_take, 'panel')} "
        f"WHERE t.{col(on_take, 'take')} = %s AND e.{col(on_expert, 'user')} = %s) "
        "FOR SHARE"
    )
    with connection.cursor() as cursor:
        cursor.execute(sql, [panel_id or 0, take_id, expert_id])


def create_annotation(
    *, annotator: Any, take: Take, data: dict[str, Any], user: Any = None
) -> EffortAnnotation:
    """``user`` is who acts (the annotator unless an admin or researcher imports for them).

    An annotation racing its panel's close is stored under the open panel before the close,
    or refused (409 ``panel_closed``), never stored after it (:func:`_share_lock_panels`).
    """
    acting = annotator if user is None else user
    with transaction.atomic():
        _share_lock_panels(take_id=take.pk, expert_id=annotator.pk)
        # The annotator's panels on this take, read after the lock: an open one takes the
        # annotation; a closed one without an open one refuses it (its members' work on the
        # take is frozen).
        panels = list(Panel.objects.filter(takes=take, experts=annotator).order_by("-created_at"))
        panel = next((p for p in panels if p.is_open), None)
        if panel is None and ADMIN not in role_names(acting):
            closed = next((p for p in panels if not p.is_open), None)
            if closed is not None:
                raise _refuse_frozen(
                    closed,
                    f"its experts cannot add annotations to its take {take.pk} any more "
                    "(a researcher may open a new panel)",
                )
        validate_annotation(take, data)
        return EffortAnnotation.objects.create(
            annotator=annotator,
            take=take,
            panel=panel,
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


def _check_not_frozen(annotation: EffortAnnotation, user: Any) -> None:
    """Refuse (409) a change to a frozen annotation. Inside a transaction, after
    :func:`_lock_annotation_panels`, the answer holds until that transaction ends."""
    if ADMIN in role_names(user):
        return
    panel = frozen_by(annotation)
    if panel is not None:
        raise _refuse_frozen(
            panel, "the annotations its experts made on its takes while it was open are read-only"
        )


def update_annotation(
    *, annotation: EffortAnnotation, user: Any, data: dict[str, Any]
) -> EffortAnnotation:
    if not may_change(annotation, user):
        raise ServiceError(
            "you can only edit your own annotations", code="permission_denied", status_code=403
        )
    _check_not_frozen(annotation, user)  # as the request read it: refuse early
    merged = {k: getattr(annotation, k) for k in _WRITABLE if k != "segment"} | data
    validate_annotation(annotation.take, merged)
    with transaction.atomic():
        _lock_annotation_panels(annotation)
        _check_not_frozen(annotation, user)  # again, as of the lock: no edit after a close
        for key, value in data.items():
            if key in _WRITABLE:
                setattr(annotation, key, value)
        annotation.save()
    return annotation


def _lock_annotation_panels(annotation: EffortAnnotation) -> None:
    """Share-lock the panels that may freeze ``annotation`` and forget the cached one, so
    that :func:`frozen_by` reads them as of the lock."""
    _share_lock_panels(
        take_id=annotation.take_id,
        expert_id=annotation.annotator_id,
        panel_id=annotation.panel_id,
    )
    if annotation.panel_id is not None:
        annotation.panel = Panel.objects.get(pk=annotation.panel_id)


def delete_annotation(*, annotation: EffortAnnotation, user: Any) -> None:
    if not may_change(annotation, user):
        raise ServiceError(
            "you can only delete your own annotations", code="permission_denied", status_code=403
        )
    _check_not_frozen(annotation, user)
    with transaction.atomic():
        _lock_annotation_panels(annotation)
        _check_not_frozen(annotation, user)
        annotation.delete()


def create_panel(*, name: str, takes: list[Take], experts: list[Any], user: Any) -> Panel:
    with transaction.atomic():
        panel = Panel.objects.create(name=name, created_by=user)
        panel.takes.set(takes)
        panel.experts.set(experts)
    return panel


def check_panel_owner(panel: Panel, user: Any, action: str) -> None:
    """Only the researcher who made a panel (or an admin) changes, closes or deletes it:
    another researcher's panel is theirs to run (403 ``not_panel_owner``). A panel with no
    maker on record (made by a script, or its maker's account was deleted) is any
    researcher's to run."""
    if panel.created_by_id is None or ADMIN in role_names(user):
        return
    if user is not None and panel.created_by_id == user.pk:
        return
    owner = panel.created_by.username if panel.created_by else "another researcher"
    raise ServiceError(
        f"panel {panel.name!r} (id {panel.pk}) belongs to {owner}: only they or an admin may "
        f"{action} it",
        code="not_panel_owner",
        status_code=403,
        fields={"panel": [panel.pk]},
    )


def update_panel(*, panel: Panel, user: Any, data: dict[str, Any]) -> Panel:
    """Rename a panel or change its takes and experts; a closed one only an admin may change
    (409 otherwise): its experts and takes bound the results that were frozen with it."""
    check_panel_owner(panel, user, "change")
    with transaction.atomic():
        # Read again under a row lock: a close that lands after the view loaded the panel
        # must not be overridden.
        panel = Panel.objects.select_for_update().get(pk=panel.pk)
        if not panel.is_open and ADMIN not in role_names(user):
            raise _refuse_frozen(panel, "its name, takes and experts cannot change any more")
        if "name" in data:
            panel.name = data["name"]
            panel.save(update_fields=["name"])
        if "takes" in data:
            panel.takes.set(data["takes"])
        if "experts" in data:
            panel.experts.set(data["experts"])
    return panel


def delete_panel(*, panel: Panel, user: Any) -> None:
    """Delete a panel (its annotations stay, without it); a closed one only an admin may
    delete (409 otherwise), since its annotations would no longer be frozen."""
    check_panel_owner(panel, user, "delete")
    with transaction.atomic():
        panel = Panel.objects.select_for_update().get(pk=panel.pk)
        if not panel.is_open and ADMIN not in role_names(user):
            raise _refuse_frozen(panel, "it cannot be deleted")
        panel.delete()


def close_panel(*, panel: Panel, user: Any = None) -> Panel:
    """Closing twice keeps the first close time (it bounds the frozen annotations).

    With ``user``, only the panel's maker or an admin may close it (:func:`check_panel_owner`).

    The row lock waits for the annotation writes under way on the panel (they share-lock
    it), and the close time is taken once it is held: every annotation stored under the
    panel was created before ``closed_at``.
    """
    if user is not None:
        check_panel_owner(panel, user, "close")
    with transaction.atomic():
        locked = Panel.objects.select_for_update().get(pk=panel.pk)
        if locked.is_open:
            locked.is_open = False
            locked.closed_at = timezone.now()
            locked.save(update_fields=["is_open", "closed_at"])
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
        writer.writerow({k: ("" if v is None else csvsafe.cell(v)) for k, v in row.items()})
    return buf.getvalue()


def _state_drive_names() -> dict[str, str]:
    """Every accepted spelling of a state or drive, lower-case, to its code: the code
    (``dream``), the label (``Dream state (Weight + Flow)``) and its name (``Dream state``)."""
    names: dict[str, str] = {}
    for value, label in StateDrive.choices:
        names[value] = value
        names[str(label).lower()] = value
        names[str(label).split(" (")[0].lower()] = value
    return names


def _row_label(number: int, line: int | None) -> str:
    """How an import error names a row: data rows count from 1, the CSV header not included."""
    if line is None:
        return f"row {number} (entry {number} of the JSON list)"
    return f"row {number} (line {line} of the file; rows are counted without the header)"


def parse_import(text: str, fmt: str) -> list[dict[str, Any]]:
    """Rows from CSV or JSON (the export formats); raises ServiceError naming the bad row.

    Each row keeps where it came from under ``"_row"`` (its label for error messages) and the
    file's ``annotator`` column, if given, under ``"annotator"``.
    """
    lines: list[int | None]
    if fmt == "json":
        try:
            rows = parsers.loads(text)  # too deep a nesting is a ValueError too
        except ValueError as exc:
            raise ServiceError(f"not valid JSON: {exc}") from exc
        if isinstance(rows, dict):
            rows = rows.get("annotations", [])
        if not isinstance(rows, list):
            raise ServiceError("JSON must be a list of annotations")
        lines = [None] * len(rows)
    else:
        reader = csv.DictReader(io.StringIO(text))
        rows, lines = [], []
        for row in reader:
            rows.append({k: csvsafe.read_cell(v) for k, v in row.items()})
            lines.append(reader.line_num)  # the file line the row ends on (header is line 1)
    out = []
    for i, (row, line) in enumerate(zip(rows, lines, strict=True), start=1):
        where = _row_label(i, line)
        if not isinstance(row, dict):
            raise ServiceError(f"{where} is not an object", fields={"row": [i]})
        out.append(validated_row(row, number=i, where=where))
    return out


def validated_row(row: Mapping[str, Any], *, number: int, where: str) -> dict[str, Any]:
    """One imported annotation checked as the API checks it (CSV, JSON and EAF alike): a
    ServiceError names ``where`` (the row as the file's reader counts it) and the field."""
    i = number
    # An empty cell (CSV) or null (JSON) means "not given": the field's default applies.
    given = {
        key: row[key]
        for key in AnnotationImportRowSerializer.Meta.fields
        if row.get(key) not in (None, "")
    }
    state = given.get("state_drive")
    if state is not None:
        code = _state_drive_names().get(str(state).strip().lower())
        if code is None:
            valid = ", ".join(StateDrive.values)
            raise ServiceError(
                f"{where}: state_drive: unknown state or drive {state!r}; valid values are "
                f"{valid} (any case; names such as 'Dream' or 'Dream state' also work), "
                "or empty for none",
                fields={"row": [i], "state_drive": [f"unknown value {state!r}"]},
            )
        given["state_drive"] = code
    form = AnnotationImportRowSerializer(data=given)
    if not form.is_valid():
        field, problems = next(iter(form.errors.items()))
        problem = str(problems[0]) if isinstance(problems, list) and problems else str(problems)
        raise ServiceError(
            f"{where}: {field}: {problem}", fields={"row": [i], str(field): [problem]}
        )
    return {**form.validated_data, "_row": where}


def _credit(
    importer: Any, rows: list[dict[str, Any]], row_names: list[str] | None = None
) -> list[Any]:
    """Who each row is credited to, or a refusal naming every row that cannot be credited.

    A row without an ``annotator`` (or naming the importer) is the importer's. Naming someone
    else needs a researcher or admin importing a study's data, and that user must exist with
    the laban_expert role; an expert may import only their own annotations. ``row_names``
    (one per row, e.g. an EAF tier) names the rows in the refusal instead of their numbers.
    """
    may_credit_others = has_role(importer, RESEARCHER)  # admin holds every role
    named = {str(r.get("annotator") or "").strip() for r in rows} - {"", importer.username}
    users = {u.username: u for u in get_user_model().objects.filter(username__in=named)}
    credited: list[Any] = []
    problems: dict[str, list[int]] = {}
    for i, row in enumerate(rows, start=1):
        name = str(row.get("annotator") or "").strip()
        if not name or name == importer.username:
            user, problem = importer, None
            if not has_role(importer, LABAN_EXPERT):
                problem = "rows without an annotator of the laban_expert role (name one)"
        elif not may_credit_others:
            user, problem = None, f"rows by another annotator ({name})"
        elif name not in users:
            user, problem = None, f"rows naming an unknown user ({name})"
        elif not has_role(users[name], LABAN_EXPERT):
            user, problem = None, f"rows naming a user without the laban_expert role ({name})"
        else:
            user, problem = users[name], None
        if problem is not None:
            problems.setdefault(problem, []).append(i)
        credited.append(user)
    if problems:
        if row_names is None:
            parts = [f"{what}: {_numbers(numbers)}" for what, numbers in problems.items()]
            counted = " (rows are counted without the CSV header)"
        else:
            parts = [
                f"{what}: {', '.join(dict.fromkeys(row_names[n - 1] for n in numbers))}"
                for what, numbers in problems.items()
            ]
            counted = ""
        if may_credit_others:
            advice = "nothing was imported"
        else:
            advice = (
                "you can import only your own annotations (a researcher or admin imports a "
                "study's data for its annotators); nothing was imported"
            )
        raise ServiceError(
            "the file credits annotations to someone who cannot receive them; "
            + "; ".join(parts)
            + f"{counted}; {advice}",
            code="permission_denied" if not may_credit_others else "invalid",
            status_code=403 if not may_credit_others else 400,
            fields={"row": sorted(n for ns in problems.values() for n in ns)},
        )
    return credited


def _numbers(numbers: list[int]) -> str:
    shown = ", ".join(str(n) for n in numbers[:20])
    more = f" and {len(numbers) - 20} more" if len(numbers) > 20 else ""
    return f"row{'s' if len(numbers) > 1 else ''} {shown}{more}"


def _same_as_stored(owner: Any, take: Take, data: dict[str, Any], new: list[int]) -> bool:
    """Whether ``owner`` already had this very annotation on ``take`` before this import
    (``new``: the ids it created so far), i.e. the same file is imported again."""
    # A field the row leaves out is stored with the model's default: compare with that.
    defaults = {f.name: f.get_default() for f in EffortAnnotation._meta.concrete_fields}
    match = {k: data[k] if k in data else defaults[k] for k in _WRITABLE if k != "segment"}
    stored = EffortAnnotation.objects.filter(annotator=owner, take=take, **match)
    return stored.exclude(pk__in=new).exists()


def import_annotations(
    *,
    annotator: Any,
    rows: list[dict[str, Any]],
    skipped: list[int] | None = None,
    row_names: list[str] | None = None,
) -> list[EffortAnnotation]:
    """All rows or none: one bad row (range, value, annotator) rejects the whole file.

    ``annotator`` is the importing user; each row is credited as :func:`_credit` decides. A
    row identical to an annotation its annotator already has on the take (the same file
    imported again) is not stored twice: its number goes to ``skipped``.
    """
    credited = _credit(annotator, rows, row_names)
    # An id no column can hold names no take (and would overflow the query): "no such take".
    ids = {r["take"] for r in rows if isinstance(r.get("take"), int) and 0 <= r["take"] <= MAX_ID}
    takes = {t.pk: t for t in Take.objects.filter(pk__in=ids)}
    with transaction.atomic():
        created: list[EffortAnnotation] = []
        for i, (row, owner) in enumerate(zip(rows, credited, strict=True), start=1):
            data = {k: v for k, v in row.items() if k not in ("take", "annotator", "_row")}
            where = row.get("_row") or f"row {i}"
            take = takes.get(row["take"])
            if take is None:
                raise ServiceError(f"{where}: no such take", fields={"row": [i]})
            if _same_as_stored(owner, take, data, [a.pk for a in created]):
                if skipped is not None:
                    skipped.append(i)
                continue
            try:
                created.append(
                    create_annotation(annotator=owner, take=take, data=data, user=annotator)
                )
            except ServiceError as exc:
                raise ServiceError(
                    f"{where}: {exc.message}",
                    code=exc.error_code,
                    status_code=exc.status_code,
                    fields={"row": [i], **exc.fields},
                ) from exc
    return created


#: Suggestion curves are stored at most this many samples long (a step of frames beyond).
MAX_SUGGESTION_SAMPLES = 5000


def store_effort_suggestion(
    *,
    take: Take,
    curves: Any,
    values: Mapping[str, float | None],
    model: Any = None,
    model_name: str,
    job: Any = None,
    region: str = BodyRegion.WHOLE_BODY,
) -> EffortSuggestion:
    """Store a model's per-frame Effort curves (``(frames, 4)``, :data:`FACTORS` order) of a
    take as a machine suggestion, sampled every ``ceil(frames / MAX_SUGGESTION_SAMPLES)``
    frames and rounded to 1e-3; NaN becomes null."""
    data = np.asarray(curves, dtype=np.float64)
    if data.ndim != 2 or data.shape[1] != len(FACTORS):
        raise ServiceError(f"curves must have shape (frames, {len(FACTORS)}); got {data.shape}")
    step = max(1, -(-data.shape[0] // MAX_SUGGESTION_SAMPLES))
    sampled = data[::step]
    return EffortSuggestion.objects.create(
        take=take,
        model=model,
        model_name=model_name[:200],
        job=job,
        body_region=region,
        values={f: (None if v is None else round(float(v), 4)) for f, v in values.items()},
        frames=int(data.shape[0]),
        frame_step=step,
        curves={
            f: [None if not np.isfinite(x) else round(float(x), 3) for x in sampled[:, k]]
            for k, f in enumerate(FACTORS)
        },
    )
