"""CSV cells that a spreadsheet will not run as formulas.

Exported comments and notes are typed by users; a cell that starts with ``=``, ``+``, ``-``,
``@``, a tab or a carriage return is taken by Excel, LibreOffice and Google Sheets as a formula
(``=HYPERLINK(...)`` came through an export as it was). Such text cells are written with a
leading apostrophe, which spreadsheets show as text, and :func:`read_cell` removes it again so
that an exported file imports back to the same text. Numbers are never changed.
"""

from __future__ import annotations

from typing import Any

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def _needs_quote(value: str) -> bool:
    """A spreadsheet would run it (leading spaces are trimmed by some importers), or it is
    already a quoted form of such text (so that a typed apostrophe survives the round trip)."""
    return value.lstrip(" ").startswith(FORMULA_STARTS) or (
        value.startswith("'") and _needs_quote(value[1:])
    )


def cell(value: Any) -> Any:
    """``value`` as it is safe to write into a CSV cell."""
    if isinstance(value, str) and _needs_quote(value):
        return "'" + value
    return value


def read_cell(value: Any) -> Any:
    """The text :func:`cell` was given, from a cell read back: ``read_cell(cell(v)) == v``."""
    if isinstance(value, str) and value.startswith("'") and _needs_quote(value[1:]):
        return value[1:]
    return value
