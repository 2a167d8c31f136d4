"""Live preview of the Effort knobs (``GET /api/takes/{id}/effort/preview/``).

A take is prepared for one model once (band decomposition, the model's sensitivity to each edit
parameter at zero: :func:`motionlab.laban.effort.prepare`), and kept in a small per-process
cache, so that moving a slider costs one small linear solve, the edit and forward kinematics.
``effort_edit`` then iterates the same solve to convergence for the take it stores.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

from common.errors import ServiceError
from motionlab.laban import effort as le
from motions import services as motion_services
from motions.models import Take

from . import effort
from .models import TrainedModel

#: Prepared takes kept per process (each holds a take's bands: some 15 MB for 1,000 frames).
CACHE_SIZE = 4

_cache: OrderedDict[tuple[Any, ...], le.EffortEditor] = OrderedDict()
_lock = threading.Lock()


def _model_row(params: dict[str, Any], region: str, user: Any) -> TrainedModel:
    try:
        return effort.resolve(params.get("model"), region, user=user)
    except ValueError as exc:  # too few takes in the database to scale the prior on
        raise ServiceError(
            f"there is no Effort model yet, and {exc}: import more takes, or train one with "
            "effort_train",
            code="no_effort_model",
            status_code=409,
        ) from exc


def editor(take: Take, row: TrainedModel, region: str | None, feet: str) -> le.EffortEditor:
    """The prepared editor of ``take`` for ``row`` (cached)."""
    key = (take.pk, take.data_path, row.pk, region, feet)
    with _lock:
        found = _cache.get(key)
        if found is not None:
            _cache.move_to_end(key)
            return found
    prepared = le.prepare(
        motion_services.load_motion(take), effort.load(row), region=region, feet=feet
    )
    with _lock:
        _cache[key] = prepared
        while len(_cache) > CACHE_SIZE:
            _cache.popitem(last=False)
    return prepared


def preview(*, take: Take, params: dict[str, Any], user: Any = None) -> bytes:
    """The EMSF stream of the previewed edit (``params`` as ``effort_edit`` validated them)."""
    region = params.get("region")
    row = _model_row(params, effort.region_of_edit(region), user)
    prepared = editor(take, row, region, params["feet"])
    knobs = {f: float(params[f]) for f in le.FACTORS}
    result = prepared.preview(knobs)
    before = {f: float(v) for f, v in zip(le.FACTORS, prepared.before, strict=True)}
    return motion_services.frames_bytes(
        take,
        result.motion,
        effort={
            "knobs": knobs,
            "predicted": {"before": before, "after": result.predicted},
            "edit": {"parameters": result.parameters, "region": region or "whole_body"},
            "model": {"id": row.pk, "name": row.name, "kind": (row.params or {}).get("kind")},
            "preview": "linearised (effort_edit iterates to convergence)",
        },
    )
