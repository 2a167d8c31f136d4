"""Role-based access for every API view.

The default permission class (settings ``REST_FRAMEWORK``) is :class:`RoleBasedAccess`: reads
need any role, writes need one of the roles a view lists in ``write_roles`` (researcher by
default). A view opts out only by naming another permission class explicitly.
"""

from __future__ import annotations

from typing import Any

from rest_framework.permissions import SAFE_METHODS, BasePermission

from .roles import RESEARCHER, can_read, has_role


class RoleBasedAccess(BasePermission):
    message = "Your role does not allow this action."

    def has_permission(self, request: Any, view: Any) -> bool:
        user = request.user
        if not user or not user.is_authenticated:
            return False
        if request.method in SAFE_METHODS:
            read_roles = getattr(view, "read_roles", None)
            return has_role(user, *read_roles) if read_roles else can_read(user)
        write_roles = getattr(view, "write_roles", (RESEARCHER,))
        return has_role(user, *write_roles)
