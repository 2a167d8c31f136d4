from typing import Any

from rest_framework.pagination import PageNumberPagination

from .errors import ServiceError
from .params import MAX_ID, is_integer


def _positive(name: str, raw: str, allowed: str) -> int:
    """``raw`` as a whole number >= 1, else a 400 naming ``name`` and what it takes."""
    # The length check first: int() refuses strings of more than 4300 digits (a ValueError).
    if len(raw) > 20 or not is_integer(raw) or not 1 <= int(raw) <= MAX_ID:
        raise ServiceError(
            f"{name} must be {allowed}, not {raw[:40]!r}", fields={name: [f"must be {allowed}"]}
        )
    return int(raw)


class StandardPagination(PageNumberPagination):
    """``{"count", "next", "previous", "results"}`` with ``?page=`` and ``?page_size=`` (<= 500).

    DRF answers a ``page_size`` it cannot read with the default size and a ``page`` it cannot
    read with a 404: both hide the client's mistake. Here either is a 400 naming the parameter
    and what it takes; a page past the last one stays a 404 (that page does not exist), and a
    ``page_size`` above the maximum is cut to it, as DRF does.
    """

    page_size_query_param = "page_size"
    max_page_size = 500
    invalid_page_message = "page {page_number} does not exist: {message}"

    def get_page_size(self, request: Any) -> Any:
        raw = request.query_params.get(self.page_size_query_param)
        if raw is None or raw == "":
            return self.page_size
        allowed = f"a whole number from 1 to {self.max_page_size} (larger ones are cut to it)"
        return min(_positive(self.page_size_query_param, raw, allowed), self.max_page_size)

    def get_page_number(self, request: Any, paginator: Any) -> Any:
        raw = request.query_params.get(self.page_query_param)
        if raw is None or raw == "":
            return 1
        if raw in self.last_page_strings:
            return paginator.num_pages
        return _positive(self.page_query_param, raw, "a whole number from 1, or 'last'")
