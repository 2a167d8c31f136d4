"""Token authentication that reads the user and their roles in one statement.

DRF's ``TokenAuthentication`` reads the token with its user; the role check of every API view
then reads the user's groups (``common.roles``): two round trips, each built by the ORM anew on
every request, which costs more CPU than the database spends answering. Here one statement,
written once, returns the user's row and one ``EXISTS`` flag per role, and the user object
comes from ``User.objects.raw`` (the ORM's own field conversions). Nothing outlives the
request: a role granted or revoked, a user deactivated or a token deleted counts from the next
request on (tests/backend/test_request_cost.py checks this).
"""

from __future__ import annotations

import functools
from typing import Any

from django.contrib.auth import get_user_model
from django.contrib.auth.models import Group
from django.db import connections
from django.utils.translation import gettext_lazy as _
from rest_framework import exceptions
from rest_framework.authentication import TokenAuthentication
from rest_framework.authtoken.models import Token

from .roles import ROLES, remember_roles


@functools.cache
def _user_and_roles_sql(alias: str) -> str:
    ops = connections[alias].ops
    user_model = get_user_model()
    membership = user_model.groups.through

    def col(model: Any, field: str) -> str:
        return ops.quote_name(model._meta.get_field(field).column)

    u, t = ops.quote_name(user_model._meta.db_table), ops.quote_name(Token._meta.db_table)
    u_pk = f"{u}.{col(user_model, user_model._meta.pk.name)}"
    columns = ", ".join(f"{u}.{col(user_model, f.name)}" for f in user_model._meta.concrete_fields)
    flags = ", ".join(
        f"EXISTS (SELECT 1 FROM {ops.quote_name(membership._meta.db_table)} m "
        f"INNER JOIN {ops.quote_name(Group._meta.db_table)} g "
        f"ON g.{col(Group, 'id')} = m.{col(membership, 'group')} "
        f"WHERE m.{col(membership, 'user')} = {u_pk} "
        f"AND g.{col(Group, 'name')} = %s) AS ems_role_{role}"
        for role in ROLES
    )
    return (
        f"SELECT {columns}, {flags} FROM {u} "
        f"INNER JOIN {t} ON {t}.{col(Token, 'user')} = {u_pk} "
        f"WHERE {t}.{col(Token, 'key')} = %s"
    )


class RoleTokenAuthentication(TokenAuthentication):
    """``Authorization: Token <key>``: DRF's semantics and errors, one statement."""

    def authenticate_credentials(self, key: str) -> tuple[Any, Any]:
        token_model = self.get_model()
        users = get_user_model().objects
        sql = _user_and_roles_sql(users.db)
        user = next(iter(users.raw(sql, [*ROLES, key])), None)
        if user is None:
            raise exceptions.AuthenticationFailed(_("Invalid token."))
        if not user.is_active:
            raise exceptions.AuthenticationFailed(_("User inactive or deleted."))
        remember_roles(user, {role for role in ROLES if getattr(user, f"ems_role_{role}")})
        # The token as DRF hands it on (``request.auth``): its key and user are known; any
        # other field is deferred and read from the database only if something asks for it.
        token: Any = token_model.from_db(users.db, ["key", "user_id"], [key, user.pk])
        token.user = user
        return user, token
