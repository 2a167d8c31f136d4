"""Reads of the motion database."""

from __future__ import annotations

from typing import Any

from django.db.models import Count, QuerySet

from common.errors import ServiceError
from common.params import choice_param, int_param, is_integer, parse_int

from .models import Performer, Take

TAKE_FILTERS = ("content", "style")  # free text
# Filters with a fixed set of values: any other value is a 400 naming the values.
TAKE_CHOICE_FILTERS = {
    "intensity": Take.Intensity.values,
    "source": Take.Source.values,
    "kind": Take.Kind.values,
}


def find_performer(value: str | int | None, *, field: str = "performer") -> Performer | None:
    """The performer that ``value`` names, as an upload, an edit and the take filter read it:
    a value written as a whole number is an id and must exist (else a 400 naming ``field``);
    any other text is a name. None for no value. Does not create a performer."""
    text = "" if value is None else str(value).strip()
    if not text:
        return None
    if is_integer(text):
        pk = parse_int(field, text)
        performer = Performer.objects.filter(pk=pk).first()
        if performer is None:
            message = f"no performer has id {pk} (a number names a performer by id)"
            raise ServiceError(message, fields={field: [message]})
        return performer
    return Performer.objects.filter(name=text).first()


def takes(params: Any) -> QuerySet[Take]:
    qs = Take.objects.select_related(
        "skeleton", "performer", "session", "markers"
    ).prefetch_related("source_takes")
    for key in TAKE_FILTERS:
        value = params.get(key)
        if value:
            qs = qs.filter(**{key: value})
    for key, choices in TAKE_CHOICE_FILTERS.items():
        choice = choice_param(params, key, choices)
        if choice is not None:
            qs = qs.filter(**{key: choice})
    performer = params.get("performer")
    if performer:
        # By id or by name, as an upload names it: a number is an id, and must exist (400).
        qs = (
            qs.filter(performer=find_performer(performer))
            if is_integer(performer.strip())
            else qs.filter(performer__name=performer.strip())
        )
    session = (params.get("session") or "").strip()
    if session:
        # A session by id (a number) or by name, as the performer filter reads a performer.
        qs = (
            qs.filter(session_id=parse_int("session", session))
            if is_integer(session)
            else qs.filter(session__name=session)
        )
    skeleton = int_param(params, "skeleton")
    if skeleton is not None:
        qs = qs.filter(skeleton_id=skeleton)
    derived_from = int_param(params, "derived_from")
    if derived_from is not None:
        # Takes a job made from this one (interpolations, deformable spines, ...).
        qs = qs.filter(source_takes__id=derived_from).distinct()
    search = params.get("search")
    if search:
        qs = qs.filter(name__icontains=search)
    return qs


#: The facets of the takes list: suggestions for each of its filters.
FACET_VALUES = ("content", "style", "kind", "intensity", "source")  # {"value", "count"}
FACET_LINKS = ("performer", "session")  # {"id", "name", "count"}
FACET_LIMIT = 500  # values per facet, most frequent first


def take_facets(params: Any, *, visible: Any = None) -> dict[str, list[dict[str, Any]]]:
    """How many takes hold each value of each filter of the takes list, over the whole
    database, narrowed by the list's filters in ``params`` (validated as the list does).

    Each facet is counted with every filter but its own, so a box already set to
    ``walk`` still suggests the other contents (with the counts they would give). One query
    per facet, whatever the number of takes. ``visible`` narrows a queryset to the takes the
    user may read (the list's rule for survey clips)."""
    out: dict[str, list[dict[str, Any]]] = {}
    plain = {key: params.get(key) for key in params}
    for name in (*FACET_VALUES, *FACET_LINKS):
        qs = takes({k: v for k, v in plain.items() if k != name})
        if visible is not None:
            qs = visible(qs)
        qs = qs.select_related(None).prefetch_related(None).order_by()
        if name in FACET_VALUES:
            rows = (
                qs.exclude(**{name: ""})
                .values(name)
                .annotate(count=Count("id", distinct=True))
                .order_by("-count", name)[:FACET_LIMIT]
            )
            out[name] = [{"value": r[name], "count": r["count"]} for r in rows]
        else:
            rows = (
                qs.filter(**{f"{name}__isnull": False})
                .values(f"{name}_id", f"{name}__name")
                .annotate(count=Count("id", distinct=True))
                .order_by("-count", f"{name}__name", f"{name}_id")[:FACET_LIMIT]
            )
            out[name] = [
                {"id": r[f"{name}_id"], "name": r[f"{name}__name"], "count": r["count"]}
                for r in rows
            ]
    return out


#: Styles that mark a take as its movement's neutral rendition (``reference="neutral"``).
NEUTRAL_STYLES = ("normal", "neutral")


def neutral_reference_takes(take: Take) -> list[Take]:
    """The captured or synthetic takes of ``take``'s content in a neutral style, the same
    performer's when there are any; ValueError naming the take when there is none."""
    refs = list(
        Take.objects.filter(content=take.content, style__in=NEUTRAL_STYLES)
        .exclude(pk=take.pk)
        .exclude(source=Take.Source.GENERATED)
        .select_related("skeleton")
    )
    if take.performer_id is not None:
        refs = [t for t in refs if t.performer_id == take.performer_id] or refs
    if not take.content or not refs:
        raise ValueError(
            f"take {take.pk} ({take.name!r}) has no neutral reference: no other take of "
            f"content {take.content!r} has style 'normal' or 'neutral'; pass neutral_takes"
        )
    return refs
