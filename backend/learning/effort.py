"""Effort models behind the knobs (dissertation 7.1): which stored model a job or a preview
uses, and the descriptor prior that every knob uses until a learned model exists.

Models are :class:`~learning.models.TrainedModel` rows of algorithm ``"effort"``; their
``params["kind"]`` is ``"prior"`` (the literature's descriptors, signs fixed, scaled on a
reference set of takes; :class:`motionlab.laban.effort.DescriptorPrior`) or ``"learned"`` (fitted
to expert annotations by ``effort_train``; :class:`motionlab.laban.effort.EffortRegressor`).
The prior is named ``"effort prior"``; a job may name a model by id, or by ``"prior"``.
"""

from __future__ import annotations

import functools
import threading
from typing import Any

from motionlab.kinematics import Motion
from motionlab.laban import effort as le
from motions import services as motion_services
from motions.models import Skeleton, Take

from .artifacts import create_trained_model, load_model_artifact
from .models import TrainedModel

ALGORITHM = "effort"
PRIOR_NAME = "effort prior"
#: The prior is scaled on at most this many captured or synthetic takes (oldest first), each
#: cut to its first REFERENCE_FRAMES frames: enough for robust scales, seconds of work.
REFERENCE_TAKES = 40
REFERENCE_FRAMES = 3000

EffortModel = le.DescriptorPrior | le.EffortRegressor

_lock = threading.Lock()


def maps_to_body(skeleton: Skeleton | None) -> bool:
    """Whether the Effort descriptors can read a take of this skeleton (a humanoid rig that
    maps to the 17 standard joints)."""
    if skeleton is None:
        return False
    return _maps(skeleton.pk, skeleton.signature)


@functools.lru_cache(maxsize=256)
def _maps(pk: int, signature: str) -> bool:
    try:
        le.body_map(motion_services.skeleton_from_row(Skeleton.objects.get(pk=pk)))
    except (ValueError, Skeleton.DoesNotExist):
        return False
    return True


def body_error(take: Take) -> str | None:
    """Why the Effort descriptors cannot read ``take``, or None."""
    if take.kind != Take.Kind.SKELETON:
        return f"take {take.pk} holds markers only: Effort is read from a skeleton's joints"
    if not maps_to_body(take.skeleton):
        return (
            f"take {take.pk}'s skeleton does not map to the 17 standard joints that the Effort "
            "descriptors read (known rigs: Bandai Namco, CMU, Character Creator, the synthetic "
            "figure, or the standard names)"
        )
    return None


def reference_motion(take: Take) -> Motion:
    """A take's motion cut to :data:`REFERENCE_FRAMES` frames, for scaling a prior."""
    motion = motion_services.load_motion(take)
    if motion.n_frames <= REFERENCE_FRAMES:
        return motion
    return Motion(
        motion.skeleton,
        motion.frame_time,
        motion.rotations[:REFERENCE_FRAMES],
        motion.translations[:REFERENCE_FRAMES],
    )


def reference_takes(limit: int = REFERENCE_TAKES) -> list[Take]:
    """The database's captured and synthetic takes the descriptors can read, oldest first."""
    out = []
    rows = (
        Take.objects.filter(kind=Take.Kind.SKELETON)
        .exclude(source=Take.Source.GENERATED)
        .select_related("skeleton")
        .order_by("pk")
    )
    for take in rows.iterator():
        if maps_to_body(take.skeleton):
            out.append(take)
            if len(out) >= limit:
                break
    return out


def store_prior(
    *, takes: list[Take], region: str = "whole_body", job: Any = None, user: Any = None
) -> TrainedModel:
    """Fit the descriptor prior on ``takes`` and store it (its report holds the correlation
    matrix of its factor descriptors over these takes)."""
    if len(takes) < 2:
        raise ValueError(
            f"the descriptor prior is scaled on two takes at least; {len(takes)} can be read"
        )
    prior = le.DescriptorPrior(region=region).fit([reference_motion(t) for t in takes])
    return create_trained_model(
        algorithm=ALGORITHM,
        name=PRIOR_NAME if region == "whole_body" else f"{PRIOR_NAME} ({region})",
        artifact={"kind": "effort", "model": prior.to_dict()},
        params={"kind": "prior", "region": region},
        metrics={"prior": prior.report(), "reference_takes": [t.pk for t in takes]},
        training_takes=takes,
        job=job,
        user=user,
    )


def newest(region: str, kind: str | None = None) -> TrainedModel | None:
    qs = TrainedModel.objects.filter(algorithm=ALGORITHM, params__region=region)
    if kind is not None:
        qs = qs.filter(params__kind=kind)
    return qs.order_by("-created_at", "-pk").first()


def default_model(region: str = "whole_body") -> TrainedModel | None:
    """The newest learned model of ``region``, else its newest prior, else None."""
    return newest(region, "learned") or newest(region, "prior")


def ensure_model(region: str = "whole_body", *, job: Any = None, user: Any = None) -> TrainedModel:
    """:func:`default_model`, creating the prior on :func:`reference_takes` when none exists."""
    with _lock:
        row = default_model(region)
        if row is None:
            row = store_prior(takes=reference_takes(), region=region, job=job, user=user)
    return row


def resolve(chosen: Any, region: str, *, job: Any = None, user: Any = None) -> TrainedModel:
    """The model a job or preview names (a row, or ``"prior"``: the region's newest prior,
    made if there is none), else the region's default (:func:`ensure_model`). ValueError when
    a prior must be made and too few takes can be read."""
    if chosen == "prior":
        return newest(region, "prior") or store_prior(
            takes=reference_takes(), region=region, job=job, user=user
        )
    if chosen is not None:
        return chosen if isinstance(chosen, TrainedModel) else TrainedModel.objects.get(pk=chosen)
    return ensure_model(region, job=job, user=user)


def load(row: TrainedModel) -> EffortModel:
    """The engine model of a stored row (cached: rows are never changed once stored)."""
    return _load(row.pk, row.artifact_path)


@functools.lru_cache(maxsize=16)
def _load(pk: int, artifact_path: str) -> EffortModel:
    row = TrainedModel.objects.get(pk=pk)
    return le.model_from_dict(load_model_artifact(row)["model"])


def region_of(row: TrainedModel) -> str:
    return str((row.params or {}).get("region") or "whole_body")


def region_of_edit(region: str | None) -> str:
    """The model region an edit of ``region`` reads: its own when a model of it exists, else the
    whole body's (an edit of one region is still read by the whole-body model)."""
    if region and region != "whole_body" and default_model(region) is not None:
        return region
    return "whole_body"
