"""Celery side: the app (``jobs.celery_app``), thin tasks and one handler per job type."""
