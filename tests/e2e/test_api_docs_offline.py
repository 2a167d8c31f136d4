"""The API docs work on a machine without internet: Swagger UI (/api/docs/) and ReDoc
(/api/redoc/) come from the project's own static files (drf-spectacular-sidecar), so with
every request to anything but this server refused they still render the operations."""

from __future__ import annotations

from urllib.parse import urlsplit

import pytest

pytestmark = pytest.mark.django_db(transaction=True)

LOCAL = {"127.0.0.1", "localhost", "::1", "[::1]"}


def offline_page(browser):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    blocked: list[str] = []
    errors: list[str] = []

    def route(r) -> None:
        url = r.request.url
        host = urlsplit(url).hostname or ""
        if url.startswith(("data:", "blob:")) or host in LOCAL:
            r.continue_()
        else:
            blocked.append(url)
            r.abort("internetdisconnected")

    page.route("**/*", route)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    return context, page, blocked, errors


def test_swagger_ui_renders_the_operations_with_the_internet_blocked(browser, live_server):
    context, page, blocked, errors = offline_page(browser)
    try:
        page.goto(f"{live_server.url}/api/docs/")
        takes = page.locator(".opblock-summary-path", has_text="/api/takes/").first
        takes.wait_for(state="visible", timeout=20000)
        assert page.locator(".opblock").count() > 20  # every operation, not one stray block
        assert (
            page.locator(".swagger-ui .info .title")
            .inner_text()
            .startswith("Expressive Motion Studio API")
        )
        assert blocked == [], f"the docs asked the internet for {blocked}"
        assert errors == [], errors
    finally:
        context.close()


def test_redoc_renders_the_operations_with_the_internet_blocked(browser, live_server):
    context, page, blocked, _ = offline_page(browser)
    try:
        page.goto(f"{live_server.url}/api/redoc/")
        page.get_by_text("/api/takes/", exact=False).first.wait_for(state="attached", timeout=30000)
        assert "Expressive Motion Studio API" in page.inner_text("body")
        # ReDoc's own "by Redocly" badge is an image on Redocly's CDN that hides itself when
        # it cannot load; nothing else may come from outside (no fonts, no script).
        blocked = [u for u in blocked if u != "https://cdn.redoc.ly/redoc/logo-mini.svg"]
        assert blocked == [], f"the docs asked the internet for {blocked}"
    finally:
        context.close()
