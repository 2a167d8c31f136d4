"""The trained-model store: a model's JSON artifact in media storage, then its row.

No pickle anywhere: an artifact is JSON (and, for spine models, an array file it names).
"""

from __future__ import annotations

import json
import logging
import uuid
from typing import Any

from django.db import transaction

from motions import storage

from .models import Job, TrainedModel

log = logging.getLogger(__name__)


def create_trained_model(
    *,
    algorithm: str,
    artifact: dict[str, Any],
    params: dict[str, Any] | None = None,
    metrics: dict[str, Any] | None = None,
    training_takes: list[Any] | None = None,
    job: Job | None = None,
    name: str = "",
    user: Any = None,
) -> TrainedModel:
    """Store a model: its JSON artifact first (atomically), then the row; no pickle anywhere."""
    relpath = f"models/{uuid.uuid4().hex}.json"
    storage.atomic_write(storage.key(relpath), json.dumps(artifact, allow_nan=False).encode())
    try:
        with transaction.atomic():
            model = TrainedModel.objects.create(
                algorithm=algorithm,
                name=name or algorithm,
                params=params or {},
                metrics=metrics or {},
                artifact_path=relpath,
                job=job,
                created_by=user,
            )
            if training_takes:
                model.training_takes.set(training_takes)
    except BaseException:
        storage.delete(relpath)
        raise
    return model


def load_model_artifact(model: TrainedModel) -> dict[str, Any]:
    return json.loads(storage.read_bytes(model.artifact_path))


def remove_artifact(relpath: str) -> None:
    """A model's JSON artifact and the array file it names, if any (spine models)."""
    try:
        arrays = json.loads(storage.read_bytes(relpath)).get("arrays")
    except (OSError, ValueError, AttributeError):
        arrays = None
    try:
        if isinstance(arrays, str) and arrays.startswith("models/"):
            storage.delete(arrays)
        storage.delete(relpath)
    except storage.StorageError as exc:
        log.warning("could not remove the artifact %s: %s", relpath, exc)
