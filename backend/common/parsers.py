"""JSON from clients, parsed with a bound on its nesting.

``json.loads`` recurses once per level of nesting, so a body such as ``"[" * 3000`` raises
``RecursionError`` (not ``ValueError``), which nothing handles: a 500, reachable without logging
in (``POST /api/auth/token/``). Anything nested deeper than :data:`MAX_JSON_DEPTH` is refused
with a 400 in the one error shape instead; no request or file this API takes comes close.

Every place that decodes a client's JSON goes through :func:`loads`: request bodies
(:class:`BoundedJSONParser`, the ``REST_FRAMEWORK`` default and the views' parser lists), JSON
in form fields (:class:`BoundedJSONField`, e.g. a multipart upload's ``labels``) and uploaded
JSON files (the annotation import).
"""

from __future__ import annotations

import codecs
import json
from typing import Any

from rest_framework import serializers
from rest_framework.exceptions import ParseError
from rest_framework.parsers import JSONParser, get_encoding
from rest_framework.utils.json import strict_constant

MAX_JSON_DEPTH = 100


class JSONTooDeep(ValueError):
    """JSON nested deeper than :data:`MAX_JSON_DEPTH` levels (a ``ValueError``, as bad JSON is)."""

    def __init__(self) -> None:
        super().__init__(
            f"JSON is nested more than {MAX_JSON_DEPTH} levels deep (arrays or objects "
            "inside one another); flatten it"
        )


def _depth_exceeds(value: Any, limit: int) -> bool:
    """Whether ``value`` nests lists or dicts more than ``limit`` deep; no recursion."""
    stack: list[tuple[Any, int]] = [(value, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > limit:
            return True
        children = node.values() if isinstance(node, dict) else node
        stack.extend((c, depth + 1) for c in children if isinstance(c, list | dict))
    return False


def check_depth(value: Any) -> Any:
    """``value`` unchanged, or :class:`JSONTooDeep`."""
    if isinstance(value, list | dict) and _depth_exceeds(value, MAX_JSON_DEPTH):
        raise JSONTooDeep()
    return value


def loads(text: str | bytes, **kwargs: Any) -> Any:
    """``json.loads`` for client input: too deep a nesting is :class:`JSONTooDeep`, never a
    ``RecursionError``; malformed JSON is ``ValueError`` as usual."""
    try:
        value = json.loads(text, **kwargs)
    except RecursionError as exc:
        raise JSONTooDeep() from exc
    return check_depth(value)


class BoundedJSONParser(JSONParser):
    """DRF's JSON parser with the nesting bound; too deep a body is a 400 ``parse_error``."""

    def parse(self, stream: Any, media_type: Any = None, parser_context: Any = None) -> Any:
        encoding = get_encoding(parser_context or {})
        try:
            text = codecs.getreader(encoding)(stream).read()
            return loads(text, parse_constant=strict_constant if self.strict else None)
        except ValueError as exc:  # malformed, or JSONTooDeep
            raise ParseError(f"JSON parse error - {exc}") from exc


class BoundedJSONField(serializers.JSONField):
    """A JSON value, from a JSON body or as text in a form field, with the nesting bound."""

    def to_internal_value(self, data: Any) -> Any:
        if self.binary or getattr(data, "is_json_string", False):
            try:
                text = data.decode() if isinstance(data, bytes) else data
                return loads(text, cls=self.decoder, parse_constant=strict_constant)
            except JSONTooDeep as exc:
                raise serializers.ValidationError(str(exc), code="invalid") from exc
            except (TypeError, ValueError):
                self.fail("invalid")
        try:
            check_depth(data)
        except JSONTooDeep as exc:
            raise serializers.ValidationError(str(exc), code="invalid") from exc
        return super().to_internal_value(data)
