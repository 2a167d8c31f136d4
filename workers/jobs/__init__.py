"""Celery side: thin tasks (``jobs.tasks``) and one handler module per job family; the app
itself is ``config.celery_app``."""
