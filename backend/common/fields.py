"""Serializer fields shared by the apps."""

from __future__ import annotations

from typing import Any

from rest_framework import serializers


class IdField(serializers.PrimaryKeyRelatedField):
    """A related object by its integer id. DRF passes the value to the database as it is, so
    ``1.5`` or ``1.9`` were taken for object 1 (Django rounds them down); ``true`` for 1. Only
    an integer, or a string of ASCII digits, is an id here; anything else is the field's
    ``incorrect_type`` error."""

    def to_internal_value(self, data: Any) -> Any:
        plain_int = isinstance(data, int) and not isinstance(data, bool)
        digits = isinstance(data, str) and data.isascii() and data.isdigit()
        if not (plain_int or digits):
            self.fail("incorrect_type", data_type=type(data).__name__)
        return super().to_internal_value(data)
