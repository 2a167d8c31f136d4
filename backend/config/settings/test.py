"""Settings for the test suite. DATABASE_URL picks SQLite (default) or PostgreSQL."""

import tempfile
from pathlib import Path

from .base import *  # noqa: F403
from .base import env

DEBUG = False
# A worker process started by the integration tests is handed the same folder through MEDIA_ROOT.
MEDIA_ROOT = Path(env.str("MEDIA_ROOT", default="") or tempfile.mkdtemp(prefix="ems-test-media-"))
PASSWORD_HASHERS = ["django.contrib.auth.hashers.MD5PasswordHasher"]  # speed only, tests only
REST_FRAMEWORK = {**REST_FRAMEWORK, "DEFAULT_THROTTLE_RATES": {"login": "1000/min"}}  # noqa: F405

# Each test run gets its own filesystem broker folder, so queued test messages never reach a
# demo worker. Integration runs set CELERY_BROKER_URL to a real Redis instead.
if CELERY_BROKER_URL.startswith("filesystem://"):  # noqa: F405
    _broker = Path(tempfile.mkdtemp(prefix="ems-test-broker-"))
    for _sub in ("queue", "processed", "control"):
        (_broker / _sub).mkdir()
    CELERY_BROKER_TRANSPORT_OPTIONS = {
        "data_folder_in": str(_broker / "queue"),
        "data_folder_out": str(_broker / "queue"),
        "processed_folder": str(_broker / "processed"),
        "control_folder": str(_broker / "control"),
        "store_processed": False,
        "polling_interval": 0.1,
    }

# Tests close each connection at the end of a request, as before persistent connections became
# the PostgreSQL default: test threads open their own connections, and kept ones would pile up.
DATABASES["default"]["CONN_MAX_AGE"] = env.int("DJANGO_CONN_MAX_AGE", default=0)  # noqa: F405

# SQLite tests use a file, not the shared-cache in-memory database: there a second writer fails
# at once ("table is locked") instead of waiting, which the embedded default never does.
if DATABASES["default"]["ENGINE"].endswith("sqlite3"):  # noqa: F405
    DATABASES["default"]["TEST"] = {  # noqa: F405
        "NAME": str(Path(tempfile.mkdtemp(prefix="ems-test-db-")) / "test.sqlite3")
    }
