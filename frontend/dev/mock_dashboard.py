"""`GET /api/dashboard/` for dev/mock_server.py: live/failed/per-day from the mock jobs (so
Cancel / Retry on the dashboard go through the real mock job endpoints), canned counts,
survey progress, agreement and models. `--no-workers` (server.workers_down) makes the
worker ping fail."""

from __future__ import annotations

import time
from collections import Counter
from datetime import datetime, timezone

import mock_jobs

EXPERTS = {
    1: [("ana", 30), ("ben", 22), ("chloe", 9), ("dmitri", 30)],
    2: [("ana", 4)],
    3: [("ben", 40), ("chloe", 40), ("ana", 37)],
}
QUESTIONS = {1: 30, 2: 60, 3: 40}

AGREEMENT = [
    {"take": 1, "name": "march_neutral_01", "annotators": 3, "alpha": {"space": 0.71, "weight": 0.52, "time": 0.83, "flow": 0.31}, "disagreements": 2},
    {"take": 2, "name": "walk_circle_strong", "annotators": 3, "alpha": {"space": 0.44, "weight": 0.78, "time": 0.69, "flow": None}, "disagreements": 1},
    {"take": 11, "name": "reach_low_intensity", "annotators": 2, "alpha": {"space": 0.12, "weight": 0.38, "time": 0.9, "flow": 0.66}, "disagreements": 4},
    {"take": 12, "name": "reach_high_intensity", "annotators": 2, "alpha": {"space": 0.93, "weight": 0.87, "time": 0.58, "flow": 0.74}, "disagreements": 0},
]


def _day(t: float) -> str:
    return datetime.fromtimestamp(t, tz=timezone.utc).strftime("%Y-%m-%d")


def _row(j: dict) -> dict:
    return {
        "id": j["id"], "type": j["type"], "state": j["state"], "progress": j.get("progress", 0.0),
        "message": j.get("message", ""), "error": (j.get("error") or "").split("\n", 1)[0],
        "created_at": j.get("created_at"), "started_at": j.get("started_at"),
        "finished_at": j.get("finished_at"), "attempts": j.get("attempts", 0),
    }


def per_day(jobs: list[dict]) -> list[dict]:
    """Canned history over the last 14 days plus today's real mock jobs."""
    now = time.time()
    counts: Counter = Counter()
    pattern = [(3, 1, 0), (5, 0, 1), (0, 0, 0), (8, 2, 0), (6, 1, 1), (2, 0, 0), (9, 3, 1),
               (4, 1, 0), (7, 0, 2), (0, 0, 0), (11, 2, 1), (5, 1, 0), (6, 0, 0)]
    for i, (ok, failed, cancelled) in enumerate(pattern):
        day = _day(now - (13 - i) * 86400)
        counts[(day, "succeeded")] += ok
        counts[(day, "failed")] += failed
        counts[(day, "cancelled")] += cancelled
    for j in jobs:
        created = j.get("created_at")
        if created:
            counts[(created[:10], j["state"])] += 1
    return [{"day": d, "state": s, "n": n} for (d, s), n in sorted(counts.items()) if n]


def payload(server) -> dict:
    jobs = [mock_jobs.advance(j) for j in server.jobs.values()]
    by_state = Counter(j["state"] for j in jobs)
    live = sorted((j for j in jobs if j["state"] in ("queued", "running")), key=lambda j: j["created_at"])
    failed = sorted((j for j in jobs if j["state"] == "failed"), key=lambda j: j.get("finished_at") or "", reverse=True)
    surveys = []
    for sv in sorted(server.surveys.values(), key=lambda x: x["id"]):
        q = QUESTIONS.get(sv["id"], 30)
        experts = [{"expert": name, "answered": n, "progress": n / q,
                    "last": mock_jobs.iso(time.time() - 600 * (k + 1) * sv["id"])} for k, (name, n) in enumerate(EXPERTS.get(sv["id"], []))]
        surveys.append({"id": sv["id"], "name": sv["name"], "state": sv["state"], "questions": q, "experts": experts})
    models = [{"id": m["id"], "algorithm": m["algorithm"], "name": m["name"], "created_at": m["created_at"],
               "metrics": {**m["metrics"], **({"cv_accuracy": 0.793, "n_classes": 4} if m["id"] == 7 else {})}}
              for m in mock_jobs.MODELS]
    models.append({"id": 9, "algorithm": "ridge", "name": "Weight regressor (joint speeds)",
                   "created_at": mock_jobs.iso(time.time() - 3 * 86400), "metrics": {"test_mse": 0.0412, "r2": 0.81, "n_features": 96}})
    models.sort(key=lambda m: m["created_at"], reverse=True)
    if getattr(server, "workers_down", False):
        workers = {"reachable": False, "workers": [], "error": "OperationalError: Error 111 connecting to redis:6379. Connection refused."}
    else:
        workers = {"reachable": True, "workers": ["celery@worker-1", "celery@worker-2"], "count": 2}
    return {
        "counts": {"takes": 148, "hours_of_motion": 6.372, "takes_by_source": {"captured": 112, "generated": 31, "synthetic": 5},
                   "performers": 12, "annotations": 1284, "annotators": 6, "survey_responses": len(server.responses_log) + 212,
                   "models": len(models), "take_data_bytes": 2_914_000_000},
        "jobs": {"by_state": dict(by_state), "live": [_row(j) for j in live], "failed": [_row(j) for j in failed],
                 "per_day": per_day(jobs)},
        "workers": workers,
        "surveys": surveys,
        "agreement": AGREEMENT,
        "models": models,
        "storage": {"media_bytes": 3_481_000_000, "disk_total": 250_000_000_000, "disk_free": 81_700_000_000},
        "generated_at": mock_jobs.iso(time.time()),
    }
