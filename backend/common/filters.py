"""Ordering that refuses what it cannot do.

DRF's ``OrderingFilter`` drops every ``?ordering=`` term that names no orderable field, so a
typo answers 200 in the default order and looks like it worked. Here an unknown term is a 400
in the one error shape naming the parameter and the fields the endpoint orders by.
"""

from __future__ import annotations

from typing import Any

from rest_framework.filters import OrderingFilter

from .errors import ServiceError


class StrictOrderingFilter(OrderingFilter):
    def remove_invalid_fields(self, queryset: Any, fields: Any, view: Any, request: Any) -> Any:
        valid = [f[0] for f in self.get_valid_fields(queryset, view, {"request": request})]
        terms = [term for term in fields if term]  # "name," has an empty last term: no field
        unknown = [term for term in terms if term.removeprefix("-") not in valid]
        if unknown:
            name = self.ordering_param
            listed = ", ".join(valid)
            raise ServiceError(
                f"{name}: cannot order by {', '.join(repr(t[:40]) for t in unknown[:5])}; "
                f"order by one or more of {listed} (comma-separated, '-' for descending)",
                fields={name: [f"must be among: {listed}, each optionally prefixed by '-'"]},
            )
        return terms
