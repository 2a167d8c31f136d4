"""Annotation API data for dev/mock_server.py: the caller, segments, three annotators'
Effort annotations on take 1, and an agreement payload computed from them."""

from __future__ import annotations

import random
import statistics
import time

ME = "ana"
ANNOTATORS = ["ana", "ben", "chloe"]
FACTORS = ["space", "weight", "time", "flow"]
REGIONS = ["whole_body", "torso", "head", "left_arm", "right_arm", "left_leg", "right_leg"]


def iso(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


def initial_segments() -> dict[int, dict]:
    rows = [
        (1, 1, "Approach", 0, 80, "steps in, arms low"),
        (2, 1, "Gather", 80, 160, ""),
        (3, 1, "Release", 160, 240, "sudden throw of both arms"),
    ]
    return {i: {"id": i, "take": t, "name": n, "start_frame": s, "end_frame": e, "notes": notes} for i, t, n, s, e, notes in rows}


def initial_annotations() -> dict[int, dict]:
    rng = random.Random(7)
    base = {  # per segment: the "true" Effort the panel roughly agrees on
        "Approach": {"space": 0.6, "weight": -0.4, "time": -0.5, "flow": -0.3},
        "Gather": {"space": -0.3, "weight": 0.2, "time": -0.7, "flow": 0.5},
        "Release": {"space": 0.7, "weight": 0.8, "time": 0.9, "flow": -0.6},
    }
    drives = {"Approach": "awake", "Gather": "dream", "Release": "action"}
    out: dict[int, dict] = {}
    now = time.time() - 86400
    aid = 1
    spans = [("Approach", 0, 80, 1), ("Gather", 80, 160, 2), ("Release", 160, 240, 3)]
    for who in ANNOTATORS:
        for name, s, e, seg in spans:
            jitter = 6 if who != "ana" else 0
            start = max(0, s + rng.randint(-jitter, jitter))
            end = min(240, e + rng.randint(-jitter, jitter))
            vals = {f: round(max(-1, min(1, v + rng.uniform(-0.25, 0.25))) / 0.05) * 0.05 for f, v in base[name].items()}
            if who == "chloe" and name == "Gather":
                vals["flow"] = -0.4  # a real disagreement
            if who == "ben" and name == "Release":
                vals["space"] = 0.0  # not exhibited
            out[aid] = {
                "id": aid, "take": 1, "segment": seg, "panel": None, "annotator": who,
                "start_frame": start, "end_frame": end, "body_region": "whole_body",
                **{f: round(v, 2) for f, v in vals.items()},
                "state_drive": drives[name] if who != "ben" or name != "Gather" else "remote",
                "confidence": round(rng.uniform(0.5, 0.95), 2), "comment": "",
                "created_at": iso(now + aid * 60), "updated_at": iso(now + aid * 60),
            }
            aid += 1
    extra = [
        ("ana", "right_arm", 168, 205, {"space": 0.8, "weight": 0.9, "time": 1.0, "flow": -0.2}, "", "strong fling"),
        ("ben", "right_arm", 170, 210, {"space": 0.6, "weight": 0.7, "time": 0.8, "flow": 0.0}, "", ""),
        ("chloe", "left_arm", 20, 70, {"space": -0.5, "weight": -0.6, "time": 0.0, "flow": -0.7}, "", "floaty"),
        ("ben", "torso", 90, 150, {"space": 0.0, "weight": 0.4, "time": -0.6, "flow": 0.6}, "stable", ""),
        ("ana", "head", 100, 130, {"space": -0.45, "weight": 0.0, "time": -0.3, "flow": 0.0}, "", ""),
    ]
    for who, region, s, e, vals, sd, comment in extra:
        out[aid] = {
            "id": aid, "take": 1, "segment": None, "panel": None, "annotator": who,
            "start_frame": s, "end_frame": e, "body_region": region, **vals, "state_drive": sd,
            "confidence": None, "comment": comment, "created_at": iso(now + aid * 60), "updated_at": iso(now + aid * 60),
        }
        aid += 1
    return out


def agreement(take: int, region: str, annotations: list[dict], segments: list[dict], frames: int) -> dict:
    rows = [a for a in annotations if a["take"] == take and a["body_region"] == region]
    names = sorted({a["annotator"] for a in rows})
    spans = [{"name": "Whole take", "start_frame": 0, "end_frame": frames}] + [
        {"name": s["name"], "start_frame": s["start_frame"], "end_frame": s["end_frame"]}
        for s in sorted(segments, key=lambda s: s["start_frame"]) if s["take"] == take
    ]
    out_segments = []
    disagreements = []
    for sp in spans:
        inside = [a for a in rows if a["start_frame"] < sp["end_frame"] and a["end_frame"] > sp["start_frame"]]
        factors = {}
        for f in FACTORS:
            vals = [a[f] for a in inside]
            if len(vals) == 0:
                factors[f] = {"mean": None, "median": None, "annotators": 0, "alpha": None}
                continue
            spread = (max(vals) - min(vals)) if len(vals) > 1 else 0
            alpha = round(max(-0.2, 1 - spread * 0.9), 3) if len({a["annotator"] for a in inside}) > 1 else None
            factors[f] = {"mean": round(statistics.mean(vals), 3), "median": round(statistics.median(vals), 3),
                          "annotators": len({a["annotator"] for a in inside}), "alpha": alpha}
            if sp["name"] != "Whole take" and alpha is not None and alpha < 0.45 and f in ("flow", "weight", "space"):
                disagreements.append({"factor": f, "start_frame": sp["start_frame"], "end_frame": sp["end_frame"]})
        sds = [a["state_drive"] for a in inside if a["state_drive"]]
        consensus = max(set(sds), key=sds.count) if sds else ""
        kappa = round(sds.count(consensus) / len(sds) * 1.1 - 0.3, 3) if sds else None
        out_segments.append({**sp, "factors": factors, "state_drive": {"fleiss_kappa": kappa, "alpha_nominal": None if kappa is None else round(kappa - 0.05, 3), "consensus": consensus}})
    return {"take": take, "body_region": region, "annotators": names, "frame_step": 5,
            "segments": out_segments if rows else [], "disagreements": disagreements}


def validate(body: dict, partial: bool = False) -> dict[str, list[str]]:
    errors: dict[str, list[str]] = {}
    for f in FACTORS:
        if f in body:
            v = body[f]
            if not isinstance(v, (int, float)) or not -1 <= v <= 1:
                errors[f] = ["Ensure this value is between -1 and 1."]
        elif not partial:
            errors[f] = ["This field is required."]
    if "body_region" in body and body["body_region"] not in REGIONS:
        errors["body_region"] = [f'"{body["body_region"]}" is not a valid choice.']
    s, e = body.get("start_frame"), body.get("end_frame")
    if not partial and (s is None or e is None):
        errors["start_frame"] = ["start_frame and end_frame are required."]
    if isinstance(s, int) and isinstance(e, int) and e <= s:
        errors["end_frame"] = ["end_frame must be greater than start_frame."]
    return errors
