"""Reads of the motion database."""

from __future__ import annotations

from typing import Any

from django.db.models import QuerySet

from .models import Take

TAKE_FILTERS = ("content", "style", "intensity", "source", "kind")


def takes(params: Any) -> QuerySet[Take]:
    qs = Take.objects.select_related(
        "skeleton", "performer", "session", "markers"
    ).prefetch_related("source_takes")
    for key in TAKE_FILTERS:
        value = params.get(key)
        if value:
            qs = qs.filter(**{key: value})
    performer = params.get("performer")
    if performer:
        qs = (
            qs.filter(performer__id=performer)
            if performer.isdigit()
            else qs.filter(performer__name=performer)
        )
    skeleton = params.get("skeleton")
    if skeleton and skeleton.isdigit():
        qs = qs.filter(skeleton_id=int(skeleton))
    search = params.get("search")
    if search:
        qs = qs.filter(name__icontains=search)
    return qs
