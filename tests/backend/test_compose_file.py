"""docker-compose.yml declares the production stack the README describes.

The stack's commands are run for real (without Docker) in
tests/integration/test_compose_stack.py; this checks the declarations themselves.
"""

from __future__ import annotations

from typing import Any

import yaml

from tests.conftest import REPO_ROOT


def compose() -> dict[str, Any]:
    return yaml.safe_load((REPO_ROOT / "docker-compose.yml").read_text())


def test_the_compose_file_declares_the_production_stack():
    c = compose()
    services = c["services"]
    assert {"db", "redis", "migrate", "web", "worker", "flower"} <= set(services)
    assert services["flower"]["profiles"] == ["monitoring"]  # optional
    for name in ("db", "redis", "web", "worker"):
        assert services[name]["healthcheck"]["test"], f"{name} has no health check"
    assert {"pgdata", "redisdata", "media"} <= set(c["volumes"])  # named volumes
    assert "pgdata:/var/lib/postgresql/data" in services["db"]["volumes"]
    for name in ("web", "worker", "migrate"):
        assert services[name]["env_file"] == ".env"
        assert "media:/srv/ems/media" in services[name]["volumes"]
        assert services[name]["environment"]["DJANGO_SETTINGS_MODULE"] == "config.settings.prod"
    assert any("WORKER_CONCURRENCY" in str(a) for a in services["worker"]["command"])
    assert services["web"]["command"][0] == "gunicorn"
    # No default secrets: the database password must come from .env.
    assert ":?" in services["db"]["environment"]["POSTGRES_PASSWORD"]
