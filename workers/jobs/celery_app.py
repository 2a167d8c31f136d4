"""The Celery application. Worker: ``celery -A jobs.celery_app worker``.

Configuration comes from Django settings (``CELERY_*``), so the web process and the workers
always agree on the broker.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from celery import Celery

_backend = Path(__file__).resolve().parents[2] / "backend"
if _backend.is_dir() and str(_backend) not in sys.path:
    sys.path.insert(0, str(_backend))
os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings.dev")

app = Celery("ems")
app.config_from_object("django.conf:settings", namespace="CELERY")
app.conf.imports = ("jobs.tasks",)
