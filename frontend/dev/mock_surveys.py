"""Survey API data for dev/mock_server.py: a ready campaign with 30 pairwise questions whose
next/responses endpoints keep state, a generating and a closed one, and an analysis payload."""

from __future__ import annotations

import math
import random
import time

import mock_jobs

LOW, HIGH = 11, 12
FAMILY = dict(zip(mock_jobs.ALPHAS, mock_jobs.FAMILY))  # alpha -> generated take id


def iso(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


def _questions(seed: int, n_rep: int) -> list[dict]:
    rng = random.Random(seed)
    out = []
    qid = 1000 * seed
    for rep in range(n_rep):
        for alpha, take in FAMILY.items():
            for control in ("high", "low"):
                other = HIGH if control == "high" else LOW
                left, right = (take, other) if rng.random() < 0.5 else (other, take)
                qid += 1
                out.append({"id": qid, "left": left, "right": right, "alpha": alpha, "control": control,
                            "factor": "weight", "pole": "strong"})
    rng.shuffle(out)
    return out


def initial_surveys() -> dict[int, dict]:
    now = time.time()
    alphas = [-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2]
    s1 = {
        "id": 1, "name": "Weight · strong (pilot panel)", "low_take": LOW, "high_take": HIGH,
        "alphas": list(mock_jobs.ALPHAS), "controls": "both", "questions_per_segment": 3,
        "factor": "weight", "pole": "strong", "attention_checks": 2,
        "segment_list": [{"name": "whole take", "low_range": [0, 180], "high_range": [0, 180], "factor": "weight", "pole": "strong"}],
        "state": "ready", "job": 1, "created_at": iso(now - 3 * 86400),
        "_questions": _questions(1, 3), "_answered": {}, "_served": set(),
    }
    s2 = {
        "id": 2, "name": "Time · sudden (full panel)", "low_take": LOW, "high_take": HIGH, "alphas": alphas,
        "controls": "high", "questions_per_segment": 4, "factor": "time", "pole": "sudden", "attention_checks": 4,
        "segment_list": [], "state": "generating", "job": 2, "created_at": iso(now - 3600),
        "_questions": [], "_answered": {}, "_served": set(),
    }
    s3 = {
        "id": 3, "name": "Flow · bound (2024 study)", "low_take": 1, "high_take": 2, "alphas": alphas,
        "controls": "low", "questions_per_segment": 2, "factor": "flow", "pole": "bound", "attention_checks": 2,
        "segment_list": [], "state": "closed", "job": 5, "created_at": iso(now - 40 * 86400),
        "_questions": _questions(3, 1), "_answered": {}, "_served": set(),
    }
    return {s["id"]: s for s in (s1, s2, s3)}


def public(s: dict) -> dict:
    out = {k: v for k, v in s.items() if not k.startswith("_")}
    out["questions"] = len(s["_questions"])
    return out


def question_payload(s: dict, q: dict) -> dict:
    answered = len(s["_answered"])
    total = len(s["_questions"])
    return {"id": q["id"], "left": q["left"], "right": q["right"],
            "prompt": f"Which motion shows more {q['pole'].capitalize()} {q['factor'].capitalize()}?",
            "factor": q["factor"], "pole": q["pole"], "answered": answered, "total": total,
            "remaining": total - answered}


def unanswered(s: dict) -> list[dict]:
    return [q for q in s["_questions"] if q["id"] not in s["_answered"]]


def analysis(s: dict) -> dict:
    rates = []
    rng = random.Random(5)
    fits = {"high": (-1.35, 1.9), "low": (0.2, 1.4)}
    for control, (b0, b1) in fits.items():
        for alpha in sorted(FAMILY):
            p = 1 / (1 + math.exp(-(b0 + b1 * alpha)))
            decided = 18 + rng.randint(0, 6)
            chose = round(p * decided + rng.uniform(-1.5, 1.5))
            chose = max(0, min(decided, chose))
            rate = chose / decided
            half = 1.96 * math.sqrt(max(rate * (1 - rate), 0.02) / decided)
            rates.append({"factor": "weight", "pole": "strong", "control": control, "alpha": alpha,
                          "chose_generated": chose, "decided": decided, "cannot_tell": rng.randint(0, 4),
                          "rate": round(rate, 3), "ci95": [round(max(0, rate - half), 3), round(min(1, rate + half), 3)]})
    psych = {c: {"intercept": b0, "slope": b1, "slope_p": 0.0004 if c == "high" else 0.012, "linearity_lr": 1.8 if c == "high" else 4.9,
                 "linearity_p": 0.41 if c == "high" else 0.086, "converged": True, "alpha_50": round(-b0 / b1, 3)} for c, (b0, b1) in fits.items()}
    experts = [
        {"expert": "ana", "answered": 30, "attention_checks": 2, "attention_passed": 2, "repeated_items": 4, "repeated_consistent": 4, "median_response_ms": 4210},
        {"expert": "ben", "answered": 30, "attention_checks": 2, "attention_passed": 2, "repeated_items": 4, "repeated_consistent": 3, "median_response_ms": 6120},
        {"expert": "chloe", "answered": 28, "attention_checks": 2, "attention_passed": 1, "repeated_items": 3, "repeated_consistent": 2, "median_response_ms": 2890},
        {"expert": "dev", "answered": 12, "attention_checks": 1, "attention_passed": 1, "repeated_items": 1, "repeated_consistent": 1, "median_response_ms": 5340},
    ]
    return {
        "responses": 100 + len(s["_answered"]), "comparisons": 94,
        "rates": rates, "psychometric": psych,
        "bradley_terry": {"-0.5": -0.92, "0": -0.41, "0.25": -0.18, "0.5": 0.05, "0.75": 0.31, "1": 0.47, "1.5": 0.89},
        "experts": experts,
        "agreement": {"experts": 4, "items": 30, "krippendorff_alpha": 0.612},
        "new_quality_reports": 3,
    }
