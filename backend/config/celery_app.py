"""The Celery application, beside the Django settings it reads (cookiecutter-django's layout).

Worker: ``celery -A config.celery_app worker``. Configuration comes from Django settings
(``CELERY_*``), so the web process and the workers always agree on the broker; the task
module (``jobs.tasks``) is found by ``autodiscover_tasks`` when a worker starts, after Celery's
Django fix-up has set Django up. The web side only sends tasks by name (``learning.queue``).
"""

from __future__ import annotations

import os

from celery import Celery

os.environ.setdefault("DJANGO_SETTINGS_MODULE", "config.settings.dev")

app = Celery("ems")
app.config_from_object("django.conf:settings", namespace="CELERY")
app.autodiscover_tasks(["jobs"])
