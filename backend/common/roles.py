"""Roles are Django groups. Admin is a superuser or a member of the ``admin`` group.

Each role includes what the ones before it may do for reading; writes are granted per role:

* viewer: read everything public to the lab;
* laban_expert: read, annotate, answer surveys;
* researcher: read, upload, run jobs, manage campaigns;
* admin: everything.
"""

from __future__ import annotations

from typing import Any

VIEWER = "viewer"
LABAN_EXPERT = "laban_expert"
RESEARCHER = "researcher"
ADMIN = "admin"
ROLES = (VIEWER, LABAN_EXPERT, RESEARCHER, ADMIN)


def role_names(user: Any) -> set[str]:
    if user is None or not user.is_authenticated or not user.is_active:
        return set()
    cached = getattr(user, "_ems_roles", None)
    if cached is None:
        cached = set(user.groups.filter(name__in=ROLES).values_list("name", flat=True))
        if user.is_superuser:
            cached.add(ADMIN)
        user._ems_roles = cached
    return set(cached)


def has_role(user: Any, *roles: str) -> bool:
    """True when the user holds one of ``roles``; admin holds every role."""
    names = role_names(user)
    return ADMIN in names or bool(names.intersection(roles))


def can_read(user: Any) -> bool:
    return bool(role_names(user))
