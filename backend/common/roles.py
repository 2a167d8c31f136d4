"""Roles are Django groups. Admin is a superuser or a member of the ``admin`` group.

Each role includes what the ones before it may do for reading; writes are granted per role:

* viewer: read everything public to the lab;
* laban_expert: read, annotate, answer surveys;
* researcher: read, upload, run jobs, manage campaigns;
* admin: everything.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from typing import Any

from django.contrib.auth import get_user_model
from django.contrib.auth.models import Group
from django.db import connection

VIEWER = "viewer"
LABAN_EXPERT = "laban_expert"
RESEARCHER = "researcher"
ADMIN = "admin"
ROLES = (VIEWER, LABAN_EXPERT, RESEARCHER, ADMIN)


def remember_roles(user: Any, group_names: Iterable[str]) -> None:
    """Keep the user's roles on that user object (``common.authentication`` reads them with
    the token). The object lives for one request, so nothing is cached across requests: a role
    granted or revoked counts from the next request on."""
    names = set(group_names) & set(ROLES)
    if user.is_superuser:
        names.add(ADMIN)
    user._ems_roles = frozenset(names)


@functools.cache
def _groups_sql(vendor: str) -> str:
    """The user's role groups in one statement, written once per database vendor: this runs
    on every request that is not token-authenticated, and building it with the ORM each time
    costs several times what the database spends on it."""

    def col(model: Any, field: str) -> str:
        return connection.ops.quote_name(model._meta.get_field(field).column)

    membership = get_user_model().groups.through
    table = connection.ops.quote_name
    return (
        f"SELECT g.{col(Group, 'name')} FROM {table(Group._meta.db_table)} g "
        f"INNER JOIN {table(membership._meta.db_table)} m "
        f"ON m.{col(membership, 'group')} = g.{col(Group, 'id')} "
        f"WHERE m.{col(membership, 'user')} = %s AND g.{col(Group, 'name')} IN "
        f"({', '.join(['%s'] * len(ROLES))})"
    )


def role_names(user: Any) -> set[str]:
    if user is None or not user.is_authenticated or not user.is_active:
        return set()
    cached = getattr(user, "_ems_roles", None)
    if cached is None:
        with connection.cursor() as cursor:
            cursor.execute(_groups_sql(connection.vendor), [user.pk, *ROLES])
            remember_roles(user, (name for (name,) in cursor.fetchall()))
        cached = user._ems_roles
    return set(cached)


def has_role(user: Any, *roles: str) -> bool:
    """True when the user holds one of ``roles``; admin holds every role."""
    names = role_names(user)
    return ADMIN in names or bool(names.intersection(roles))


def can_read(user: Any) -> bool:
    return bool(role_names(user))


def grant_admin_staff(user_ids: Iterable[int]) -> None:
    """The admin role includes Django's admin site (``/admin/``), whose login asks for
    ``is_staff``: joining the ``admin`` group sets it (``common.signals`` calls this)."""
    get_user_model().objects.filter(
        pk__in=set(user_ids), groups__name=ADMIN, is_staff=False
    ).update(is_staff=True)


def revoke_admin_staff(user_ids: Iterable[int]) -> None:
    """Leaving the ``admin`` group clears ``is_staff`` again, except for superusers (whose
    flags an admin sets by hand) and users still in the group."""
    get_user_model().objects.filter(
        pk__in=set(user_ids), is_staff=True, is_superuser=False
    ).exclude(groups__name=ADMIN).update(is_staff=False)


class AdminRoleBackend:
    """Authorization only (it authenticates nobody): the admin role holds every permission of
    Django's admin site, as superusers do, so "admin: everything" holds there too."""

    def authenticate(self, request: Any, **credentials: Any) -> None:
        return None

    def has_perm(self, user_obj: Any, perm: str, obj: Any = None) -> bool:
        return ADMIN in role_names(user_obj)

    def has_module_perms(self, user_obj: Any, app_label: str) -> bool:
        return ADMIN in role_names(user_obj)


def users_with_role(role: str) -> list[dict[str, str]]:
    """Active users holding ``role`` through its group (username and full name), by username;
    superusers are admins but sit on no panel unless they are in the group too."""
    users = (
        get_user_model()
        .objects.filter(is_active=True, groups__name=role)
        .order_by("username")
        .distinct()
    )
    return [{"username": u.username, "name": u.get_full_name()} for u in users]
