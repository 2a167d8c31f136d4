"""Query parameters parsed once, the same way, for every view.

An id in a query string goes straight into a database filter; ``"abc"`` there raises
``ValueError`` and ``99999999999999999999`` raises ``OverflowError`` on SQLite (PostgreSQL
refuses it too), both 500s. :func:`int_param` turns either into a 400 in the one error shape,
naming the parameter.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from typing import Any

from .errors import ServiceError

MAX_ID = 2**63 - 1  # the largest value of a 64-bit signed integer column (BigAutoField)
_INTEGER = re.compile(r"-?[0-9]+")  # ASCII digits only: int() also takes "²", "٣", "1_0", " 1"


def parse_int(name: str, raw: Any, *, minimum: int = 0, maximum: int = MAX_ID) -> int:
    """``raw`` as an int in ``[minimum, maximum]``, else a 400 naming ``name``."""
    text = raw if isinstance(raw, str) else str(raw)
    if not _INTEGER.fullmatch(text):
        raise ServiceError(
            f"{name} must be a whole number, not {text[:40]!r}",
            fields={name: ["must be a whole number"]},
        )
    value = int(text)
    if not minimum <= value <= maximum:
        raise ServiceError(
            f"{name} must lie between {minimum} and {maximum}",
            fields={name: [f"between {minimum} and {maximum}"]},
        )
    return value


def int_param(
    params: Mapping[str, Any], name: str, *, minimum: int = 0, maximum: int = MAX_ID
) -> int | None:
    """The integer query parameter ``name``, or None when it is absent or empty."""
    raw = params.get(name)
    if raw is None or raw == "":
        return None
    return parse_int(name, raw, minimum=minimum, maximum=maximum)


def is_integer(text: str) -> bool:
    """True when ``text`` is written as a whole number (whatever its size)."""
    return bool(_INTEGER.fullmatch(text))


def choice_param(params: Mapping[str, Any], name: str, choices: Iterable[str]) -> str | None:
    """The query parameter ``name`` if it is one of ``choices``, None when absent or empty,
    else a 400 naming the parameter and the values it takes (a filter on a value no row can
    hold would answer an empty list, which reads as "nothing matches", not "you mistyped")."""
    raw = params.get(name)
    if raw is None or raw == "":
        return None
    allowed = list(choices)
    if raw not in allowed:
        listed = ", ".join(allowed)
        raise ServiceError(
            f"{name} must be one of {listed}, not {str(raw)[:40]!r}",
            fields={name: [f"must be one of: {listed}"]},
        )
    return str(raw)
