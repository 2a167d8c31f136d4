"""Reads of the motion database."""

from __future__ import annotations

from typing import Any

from django.db.models import QuerySet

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
