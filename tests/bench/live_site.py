"""The site for a browser benchmark: the test settings on a throwaway SQLite database and media
folder, served from a live-server thread, and a signed-in session for Chromium."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any


def configure(prefix: str) -> Path:
    """Points Django at a fresh folder (database and media) and sets it up; returns the folder."""
    folder = Path(tempfile.mkdtemp(prefix=prefix))
    os.environ.update(
        DJANGO_SETTINGS_MODULE="config.settings.test",
        DATABASE_URL=f"sqlite:///{folder / 'bench.sqlite3'}",
        MEDIA_ROOT=str(folder / "media"),
        # Playwright's sync API keeps an event loop on this thread; the ORM calls stay sync.
        DJANGO_ALLOW_ASYNC_UNSAFE="true",
    )
    import django
    from django.core.management import call_command

    django.setup()
    call_command("migrate", verbosity=0)
    return folder


def serve() -> tuple[Any, str]:
    """A live server thread with the static files (the built frontend), and its URL."""
    from django.contrib.staticfiles.handlers import StaticFilesHandler
    from django.test.testcases import LiveServerThread

    server = LiveServerThread("localhost", StaticFilesHandler)
    server.daemon = True
    server.start()
    server.is_ready.wait()
    if server.error:
        raise server.error
    return server, f"http://localhost:{server.port}"


def session_cookie(username: str, role: str) -> str:
    """The session id of a new user holding ``role``."""
    from django.contrib.auth.models import Group, User
    from django.test import Client

    user = User.objects.create_user(username, password="x-Bench-pw-9")
    user.groups.add(Group.objects.get_or_create(name=role)[0])
    client = Client()
    client.force_login(user)
    return client.cookies["sessionid"].value


def signed_in_page(pw: Any, executable: str, url: str, cookie: str) -> tuple[Any, Any]:
    """Debian's Chromium (the e2e tests' flags) and a 1280 x 900 page holding the session."""
    from tests.e2e.conftest import CHROMIUM_ARGS

    browser = pw.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    context.add_cookies([{"name": "sessionid", "value": cookie, "url": url}])
    return browser, context.new_page()
