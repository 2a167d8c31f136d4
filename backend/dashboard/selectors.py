"""What the lab admin's dashboard shows, gathered in a few aggregate queries."""

from __future__ import annotations

import shutil
from datetime import timedelta
from pathlib import Path
from typing import Any

from django.conf import settings
from django.db.models import Count, F, FloatField, Max, Sum
from django.db.models.functions import Cast, TruncDate
from django.utils import timezone

from laban.models import EffortAnnotation
from laban.selectors import take_agreement
from learning import queue
from learning.models import Job, TrainedModel
from motions import storage as media
from motions.models import Performer, Take
from surveys.models import Campaign, Response


def counts() -> dict[str, Any]:
    takes = Take.objects.aggregate(
        n=Count("id"),
        seconds=Sum(Cast("frame_count", FloatField()) / F("fps")),
        data_bytes=Sum("data_bytes"),
    )
    by_source = dict(Take.objects.values_list("source").annotate(n=Count("id")))
    # Captured motion alone: synthetic takes and what the jobs generated are not captures.
    captured = Take.objects.filter(source=Take.Source.CAPTURED).aggregate(
        seconds=Sum(Cast("frame_count", FloatField()) / F("fps"))
    )
    return {
        "takes": takes["n"] or 0,
        "hours_of_motion": round((takes["seconds"] or 0.0) / 3600.0, 3),
        "hours_captured": round((captured["seconds"] or 0.0) / 3600.0, 3),
        "takes_by_source": by_source,
        "performers": Performer.objects.count(),
        "annotations": EffortAnnotation.objects.count(),
        "annotators": EffortAnnotation.objects.values("annotator").distinct().count(),
        "survey_responses": Response.objects.count(),
        "models": TrainedModel.objects.count(),
        "take_data_bytes": takes["data_bytes"] or 0,
    }


def jobs(limit: int = 20) -> dict[str, Any]:
    by_state = dict(Job.objects.values_list("state").annotate(n=Count("id")))
    live = Job.objects.filter(state__in=[Job.State.QUEUED, Job.State.RUNNING]).order_by(
        "created_at"
    )
    failed = Job.objects.filter(state=Job.State.FAILED).order_by("-finished_at")
    since = timezone.now() - timedelta(days=14)
    per_day = (
        Job.objects.filter(created_at__gte=since)
        .annotate(day=TruncDate("created_at"))
        .values("day", "state")
        .annotate(n=Count("id"))
        .order_by("day")
    )

    def row(j: Job) -> dict[str, Any]:
        return {
            "id": j.pk,
            "type": j.type,
            "state": j.state,
            "progress": j.progress,
            "message": j.message,
            "error": (j.error or "").split("\n", 1)[0],
            "created_at": j.created_at,
            "started_at": j.started_at,
            "finished_at": j.finished_at,
            "attempts": j.attempts,
            "worker": j.worker,
        }

    return {
        "by_state": by_state,
        "live": [row(j) for j in live[:limit]],
        "failed": [row(j) for j in failed[:limit]],
        "per_day": [{"day": str(r["day"]), "state": r["state"], "n": r["n"]} for r in per_day],
    }


def workers(timeout: float = 1.0) -> dict[str, Any]:
    try:
        replies = queue.ping(timeout=timeout)
    except Exception as exc:
        return {"reachable": False, "error": f"{exc.__class__.__name__}: {exc}", "workers": []}
    names = sorted(name for reply in replies for name in reply)
    return {"reachable": True, "workers": names, "count": len(names)}


def surveys() -> list[dict[str, Any]]:
    out = []
    for campaign in Campaign.objects.annotate(n_questions=Count("questions", distinct=True)):
        per_expert = (
            Response.objects.filter(question__campaign=campaign)
            .values("expert__username")
            .annotate(n=Count("id"), last=Max("created_at"))
        )
        out.append(
            {
                "id": campaign.pk,
                "name": campaign.name,
                "state": campaign.state,
                "questions": campaign.n_questions,
                "experts": [
                    {
                        "expert": r["expert__username"],
                        "answered": r["n"],
                        "progress": (r["n"] / campaign.n_questions)
                        if campaign.n_questions
                        else 0.0,
                        "last": r["last"],
                    }
                    for r in per_expert
                ],
            }
        )
    return out


def agreement_overview(limit: int = 20) -> list[dict[str, Any]]:
    """Takes with annotations from two or more experts: per factor Krippendorff's alpha,
    Gwet's AC2 and rwg of the whole take, as the annotate page computes them
    (``laban.selectors``: alpha turns paradoxical when ratings crowd one pole, AC2 does not)."""
    takes = (
        Take.objects.annotate(n=Count("annotations__annotator", distinct=True))
        .filter(n__gte=2)
        .order_by("-n")[:limit]
    )
    rows = []
    for take in takes:
        report = take_agreement(take, user=None, body_region="whole_body", everyone=True)
        whole = report["segments"][0]
        rows.append(
            {
                "take": take.pk,
                "name": take.name,
                "annotators": len(report["annotators"]),
                "alpha": {f: v["alpha"] for f, v in whole["factors"].items()},
                "rwg": {f: v["rwg"] for f, v in whole["factors"].items()},
                "ac2": {f: v["ac2"] for f, v in whole["factors"].items()},
                "disagreements": len(report["disagreements"]),
            }
        )
    return rows


def _headline(metrics: dict[str, Any]) -> dict[str, Any]:
    """The scalar metrics, the confusion matrix, and per-learner metrics ({learner: value},
    as a spine model reports its errors) narrowed to the learner the model uses."""
    selected = metrics.get("selected")
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        if isinstance(v, int | float | str) or k in ("confusion",):
            out[k] = v
        elif isinstance(selected, str) and isinstance(v, dict):
            value = v.get(selected)
            if isinstance(value, int | float) and not isinstance(value, bool):
                out[k] = {selected: value}
    return out


def models(limit: int = 50) -> list[dict[str, Any]]:
    return [
        {
            "id": m.pk,
            "algorithm": m.algorithm,
            "name": m.name,
            "created_at": m.created_at,
            "metrics": _headline(m.metrics),
        }
        for m in TrainedModel.objects.order_by("-created_at")[:limit]
    ]


def storage() -> dict[str, Any]:
    root = Path(settings.MEDIA_ROOT)
    try:  # the media folder, or the bucket's listing with EMS_MEDIA_STORAGE=s3
        used: int | None = media.total_bytes()
    except OSError:
        used = None  # the object store is unreachable: shown as unknown, not as a 500
    usage = shutil.disk_usage(root if root.exists() else root.parent)
    return {"media_bytes": used, "disk_total": usage.total, "disk_free": usage.free}


def dashboard() -> dict[str, Any]:
    return {
        "counts": counts(),
        "jobs": jobs(),
        "workers": workers(),
        "surveys": surveys(),
        "agreement": agreement_overview(),
        "models": models(),
        "storage": storage(),
        "generated_at": timezone.now(),
    }
