from typing import Any

from .roles import role_names


def roles(request: Any) -> dict[str, Any]:
    names = role_names(getattr(request, "user", None))
    return {"user_roles": sorted(names)}
