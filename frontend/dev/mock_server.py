#!/usr/bin/env python3
"""Stand-in for the Django site, for working on the frontend without the backend.

Serves frontend/dist at /static/, renders the pages (/viewer/, /takes/, /jobs/, /jobs/<id>/,
/jobs/new/) from the real Django templates (template tags stripped, {% static %} resolved),
answers the take API with procedurally generated stick figures in the EMSF binary frames
format, and the jobs API with canned jobs whose state advances with wall-clock time (see
JOBS below): a finished interpolation with a family of five generated takes and plots of
every kind, a finished classifier, a long running job, a short one that finishes ~12 s
after start, a failed job with a traceback, a queued and a cancelled one.

    cd frontend && npm run build && python3 dev/mock_server.py --port 8765
    open http://127.0.0.1:8765/viewer/?takes=1,2

Standard library only.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import struct
import sys
import time
from functools import lru_cache
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlencode, urlparse

import mock_annotate
import mock_dashboard
import mock_jobs
import mock_spine
import mock_surveys

FRONTEND = Path(__file__).resolve().parent.parent
DIST = FRONTEND / "dist"
TEMPLATES = FRONTEND.parent / "backend" / "templates" / "pages"

# name, parent, end site
SKELETON = [
    ("Hips", -1, False),
    ("Spine", 0, False),
    ("Chest", 1, False),
    ("Neck", 2, False),
    ("Head", 3, False),
    ("HeadEnd", 4, True),
    ("LeftArm", 2, False),
    ("LeftForeArm", 6, False),
    ("LeftHand", 7, False),
    ("LeftHandEnd", 8, True),
    ("RightArm", 2, False),
    ("RightForeArm", 10, False),
    ("RightHand", 11, False),
    ("RightHandEnd", 12, True),
    ("LeftUpLeg", 0, False),
    ("LeftLeg", 14, False),
    ("LeftFoot", 15, False),
    ("LeftToe", 16, True),
    ("RightUpLeg", 0, False),
    ("RightLeg", 18, False),
    ("RightFoot", 19, False),
    ("RightToe", 20, True),
]

TAKES = [
    {
        "id": 1,
        "name": "March in place",
        "fps": 30.0,
        "frame_count": 240,
        "content": "walk",
        "style": "neutral",
        "intensity": "neutral",
        "source": "synthetic",
        "performer": "stick-figure",
        "_gen": {"units": "cm", "up": "y", "tempo": 0.9, "lift": 0.55, "arms": 0.45, "drift": 0.0},
    },
    {
        "id": 2,
        "name": "Energetic march, circling",
        "fps": 60.0,
        "frame_count": 420,
        "content": "walk",
        "style": "happy",
        "intensity": "high",
        "source": "synthetic",
        "performer": "stick-figure",
        # metres and z-up on purpose: the viewer must normalise both.
        "_gen": {"units": "m", "up": "z", "tempo": 1.4, "lift": 0.9, "arms": 0.9, "drift": 0.6},
    },
    {
        "id": 3,
        "name": "Long session (100k frames)",
        "fps": 120.0,
        "frame_count": 100_000,
        "content": "walk",
        "style": "tired",
        "intensity": "low",
        "source": "synthetic",
        "performer": "stick-figure",
        "_gen": {"units": "cm", "up": "y", "tempo": 0.7, "lift": 0.35, "arms": 0.25, "drift": 0.3},
    },
    {
        "id": 4,
        "name": "Generated knock (frames missing)",
        "fps": 30.0,
        "frame_count": 90,
        "content": "knock",
        "style": "angry",
        "intensity": "high",
        "source": "generated",
        "performer": None,
        "_gen": None,  # its frames endpoint answers 404, to exercise the viewer's error path
    },
    # The interpolation family of job 1: low (11), high (12) and five generated members.
    *mock_jobs.family_takes(),
    # A rigid march (21), its deformable-spine version (22) and an exaggerated one (23).
    *mock_spine.takes(),
]


def public(take: dict) -> dict:
    out = {k: v for k, v in take.items() if not k.startswith("_")}
    out["joint_count"] = len(SKELETON)
    out["joints"] = [name for name, _, _ in SKELETON]
    out["duration"] = take["frame_count"] / take["fps"]
    out["provenance"] = take.get("_provenance") or {"generator": "frontend/dev/mock_server.py"}
    return out


def _rot(angle: float, length: float) -> tuple[float, float]:
    """Segment hanging down, rotated forward by `angle` in the sagittal (y, z) plane."""
    return -length * math.cos(angle), length * math.sin(angle)


def figure(t: float, g: dict) -> list[tuple[float, float, float]]:
    """One pose in metres, y up, facing +z: a march in place, optionally circling."""
    w = 2 * math.pi * g["tempo"]
    pts: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * len(SKELETON)
    bob = 0.025 * math.cos(2 * w * t) * g["lift"]
    hips = (0.0, 0.98 + bob, 0.0)
    pts[0] = hips
    sway = 0.03 * math.sin(w * t)
    spine = (hips[0] + sway * 0.3, hips[1] + 0.12, hips[2])
    chest = (spine[0] + sway * 0.5, spine[1] + 0.2, spine[2] + 0.01)
    neck = (chest[0] + sway * 0.2, chest[1] + 0.17, chest[2])
    head = (neck[0], neck[1] + 0.1, neck[2] + 0.02)
    head_end = (head[0], head[1] + 0.16, head[2])
    pts[1:6] = [spine, chest, neck, head, head_end]

    for side, (arm, fore, hand, hand_end) in ((1, (6, 7, 8, 9)), (-1, (10, 11, 12, 13))):
        phase = w * t + (math.pi if side == 1 else 0.0)  # arms swing opposite the legs
        shoulder = (chest[0] + side * 0.19, chest[1] + 0.12, chest[2])
        a = g["arms"] * 0.6 * math.sin(phase)
        dy, dz = _rot(a, 0.28)
        elbow = (shoulder[0] + side * 0.02, shoulder[1] + dy, shoulder[2] + dz)
        e = a + 0.35 + 0.35 * g["arms"] * max(0.0, math.sin(phase))
        dy, dz = _rot(e, 0.25)
        wrist = (elbow[0], elbow[1] + dy, elbow[2] + dz)
        dy, dz = _rot(e, 0.08)
        tip = (wrist[0], wrist[1] + dy, wrist[2] + dz)
        pts[arm], pts[fore], pts[hand] = shoulder, elbow, wrist
        pts[hand_end] = (tip[0], tip[1] + dy * 0.2, tip[2] + dz * 0.2)

    for side, (up, leg, foot, toe) in ((1, (14, 15, 16, 17)), (-1, (18, 19, 20, 21))):
        phase = w * t + (0.0 if side == 1 else math.pi)
        hip = (hips[0] + side * 0.09, hips[1] - 0.05, hips[2])
        lift = g["lift"] * max(0.0, math.sin(phase))
        a = 1.2 * lift
        dy, dz = _rot(a, 0.43)
        knee = (hip[0], hip[1] + dy, hip[2] + dz)
        s = a - 2.0 * lift
        dy, dz = _rot(s, 0.42)
        ankle = (knee[0], knee[1] + dy, knee[2] + dz)
        pts[up], pts[leg], pts[foot] = hip, knee, ankle
        pts[toe] = (ankle[0], ankle[1] - 0.06 + 0.05 * lift, ankle[2] + 0.14)

    if g["drift"]:
        # Walk a slow circle of radius `drift` metres, turning to face along it.
        theta = 0.25 * t
        cx, cz = g["drift"] * math.sin(theta), g["drift"] * (1 - math.cos(theta))
        c, s_ = math.cos(theta), math.sin(theta)
        pts = [(x * c + z * s_ + cx, y, -x * s_ + z * c + cz) for x, y, z in pts]
    return pts


@lru_cache(maxsize=16)
def frames_blob(take_id: int) -> bytes:
    take = next(t for t in TAKES if t["id"] == take_id)
    g = take["_gen"]
    scale = {"m": 1.0, "cm": 100.0, "mm": 1000.0}[g["units"]]
    header = {
        "frames": take["frame_count"],
        "points": len(SKELETON),
        "fps": take["fps"],
        "names": [n for n, _, _ in SKELETON],
        "parents": [p for _, p, _ in SKELETON],
        "end_site": [e for _, _, e in SKELETON],
        "units": g["units"],
        "up": g["up"],
        "source": take["source"],
        "layout": "positions",
    }
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * ((-(12 + len(text))) % 4)
    values: list[float] = []
    for f in range(take["frame_count"]):
        for x, y, z in figure(f / take["fps"], g):
            if g["up"] == "z":
                values.extend((x * scale, -z * scale, y * scale))
            else:
                values.extend((x * scale, y * scale, z * scale))
    body = struct.pack(f"<{len(values)}f", *values)
    return b"EMSF" + struct.pack("<II", 1, len(text)) + text + body


PAGES = {"/viewer/": "viewer", "/takes/": "takes", "/jobs/": "jobs", "/jobs/new/": "job_new", "/surveys/": "surveys", "/dashboard/": "dashboard"}
PAGE_PATTERNS = [
    (r"/jobs/\d+/", "job"),
    (r"/spine/\d+/", "spine"),
    (r"/annotate/\d+/", "annotate"),
    (r"/survey/\d+/", "survey"),
    (r"/surveys/\d+/", "survey_analysis"),
]
FACTOR_POLES = {"space": ("indirect", "direct"), "weight": ("light", "strong"), "time": ("sustained", "sudden"), "flow": ("free", "bound")}


def page_for(path: str) -> str | None:
    if path in PAGES:
        return PAGES[path]
    return next((name for pattern, name in PAGE_PATTERNS if re.fullmatch(pattern, path)), None)


def render_page(name: str) -> bytes:
    """The Django template with its tags resolved the simple way, inside a base-like shell."""
    src = (TEMPLATES / f"{name}.html").read_text(encoding="utf-8")

    def block(block_name: str) -> str:
        m = re.search(r"{%\s*block " + block_name + r"\s*%}(.*?){%\s*endblock\s*%}", src, re.S)
        return m.group(1) if m else ""

    def resolve(text: str) -> str:
        text = re.sub(r"""{%\s*static\s+['"]([^'"]+)['"]\s*%}""", r"/static/\1", text)
        return re.sub(r"{%.*?%}", "", text, flags=re.S)

    html = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{resolve(block("title"))} (mock)</title>
<style>
  body {{ margin: 0; font-family: system-ui, sans-serif; background: #f5f6f8; }}
  .ems-nav {{ display: flex; align-items: center; gap: 1.25rem; padding: 0 1rem; height: 44px;
             background: #1d2330; color: #e8ebf2; font-size: 14px; }}
  .ems-nav a {{ color: #c9d2e3; text-decoration: none; }} .ems-nav .brand {{ font-weight: 600; color: #fff; }}
</style>
{resolve(block("head"))}
</head><body>
<nav class="ems-nav"><span class="brand">Expressive Motion Studio</span>
<a href="/takes/">Takes</a><a href="/viewer/?takes=1,2">Viewer</a><a href="/annotate/1/">Annotate</a><a href="/surveys/">Surveys</a><a href="/jobs/">Jobs</a><a href="/dashboard/">Dashboard</a><span style="flex:1"></span>
<span style="color:#8f9bb3;font-size:12px">mock server</span></nav>
<main class="ems-main">{resolve(block("content"))}</main>
{resolve(block("scripts"))}
</body></html>"""
    return html.encode()


class Handler(BaseHTTPRequestHandler):
    server_version = "EMSMock/1"

    def log_message(self, fmt: str, *args: object) -> None:
        if not self.server.quiet:  # type: ignore[attr-defined]
            sys.stderr.write("%s - %s\n" % (self.address_string(), fmt % args))

    def send(self, status: int, body: bytes, content_type: str, extra: dict | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def json(self, status: int, data: object) -> None:
        self.send(status, json.dumps(data).encode(), "application/json")

    def error(self, status: int, code: str, message: str, fields: dict | None = None) -> None:
        self.json(status, {"error": {"code": code, "message": message, "fields": fields or {}}})

    def do_HEAD(self) -> None:
        self.do_GET()

    def do_GET(self) -> None:
        url = urlparse(self.path)
        path = url.path
        query = {k: v[-1] for k, v in parse_qs(url.query).items()}
        if path in ("/", ""):
            self.send(302, b"", "text/plain", {"Location": "/takes/"})
        elif page := page_for(path):
            self.send(200, render_page(page), "text/html; charset=utf-8",
                      {"Set-Cookie": "csrftoken=mock-csrf-token; Path=/; SameSite=Lax"})
        elif path.startswith("/static/"):
            self.static(path[len("/static/"):])
        elif path == "/api/takes/":
            self.list_takes(query, url.query)
        elif m := re.fullmatch(r"/api/takes/(\d+)/", path):
            take = self.find(int(m.group(1)))
            if take:
                self.json(200, public(take))
        elif m := re.fullmatch(r"/api/takes/(\d+)/frames/", path):
            take = self.find(int(m.group(1)))
            if take is None:
                return
            if take["_gen"] is None:
                self.error(404, "not_found", "This take has no frame data yet.")
                return
            self.send(200, frames_blob(take["id"]), "application/octet-stream")
        elif m := re.fullmatch(r"/api/takes/(\d+)/spine/", path):
            take = self.find(int(m.group(1)))
            if take is None:
                return
            try:
                c = float(query["c"]) if "c" in query else None  # None: the take's own c
            except ValueError:
                self.error(400, "invalid", "c must be a number.", {"c": ["not a number"]})
                return
            variant = query.get("variant", "stable")
            if variant not in ("stable", "recursion") or (c is not None and not -2 <= c <= 4):
                self.error(400, "invalid", "Invalid exaggeration.", {"variant": ["stable or recursion"]})
                return
            data = mock_spine.spine(take["id"], figure, c, variant)
            if data is None:
                self.error(404, "not_found", f"Take {take['id']} has no spine data.")
                return
            time.sleep(0.15)  # a real round trip, so the debounce and the loading state show
            self.json(200, data)
        elif m := re.fullmatch(r"/api/takes/(\d+)/export/", path):
            take = self.find(int(m.group(1)))
            if take:
                body = f"HIERARCHY\n# mock BVH export of take {take['id']} ({take['name']})\n".encode()
                self.send(200, body, "text/plain; charset=utf-8",
                          {"Content-Disposition": f'attachment; filename="take-{take["id"]}.bvh"'})
        elif path == "/api/jobs/":
            self.list_jobs(query)
        elif m := re.fullmatch(r"/api/jobs/(\d+)/", path):
            job = self.find_job(int(m.group(1)))
            if job:
                self.json(200, mock_jobs.public_job(job))
        elif m := re.fullmatch(r"/api/jobs/(\d+)/plots/", path):
            job = self.find_job(int(m.group(1)))
            if job:
                mock_jobs.advance(job)
                self.json(200, {"plots": job.get("_plots", []) if job["state"] == "succeeded" else []})
        elif path == "/api/me/":
            self.json(200, {"username": mock_annotate.ME, "roles": self.roles()})
        elif path == "/api/segments/":
            rows = [x for x in self.server.segments.values() if str(x["take"]) == query.get("take", str(x["take"]))]  # type: ignore[attr-defined]
            rows.sort(key=lambda x: x["start_frame"])
            self.paginate(rows, query, "/api/segments/", lambda x: x, 500)
        elif path == "/api/annotations/":
            self.list_annotations(query)
        elif path == "/api/annotations/export/":
            rows = [a for a in self.server.annotations.values() if str(a["take"]) == query.get("take")]  # type: ignore[attr-defined]
            if query.get("format") == "json":
                self.send(200, json.dumps(rows, indent=1).encode(), "application/json",
                          {"Content-Disposition": f'attachment; filename="annotations-take-{query.get("take")}.json"'})
            else:
                cols = ["id", "take", "annotator", "start_frame", "end_frame", "body_region", "space", "weight", "time", "flow", "state_drive", "confidence", "comment"]
                lines = [",".join(cols)] + [",".join(str(a.get(c) if a.get(c) is not None else "") for c in cols) for a in rows]
                self.send(200, ("\n".join(lines) + "\n").encode(), "text/csv",
                          {"Content-Disposition": f'attachment; filename="annotations-take-{query.get("take")}.csv"'})
        elif m := re.fullmatch(r"/api/takes/(\d+)/agreement/", path):
            take = self.find(int(m.group(1)))
            if take:
                self.json(200, mock_annotate.agreement(take["id"], query.get("body_region", "whole_body"),
                                                       list(self.server.annotations.values()), list(self.server.segments.values()), take["frame_count"]))  # type: ignore[attr-defined]
        elif path == "/api/surveys/":
            rows = sorted(self.server.surveys.values(), key=lambda x: -x["id"])  # type: ignore[attr-defined]
            for r in rows:
                self.refresh_survey(r)
            self.paginate(rows, query, "/api/surveys/", mock_surveys.public, 20)
        elif m := re.fullmatch(r"/api/surveys/(\d+)/", path):
            if sv := self.find_survey(int(m.group(1))):
                self.json(200, mock_surveys.public(sv))
        elif m := re.fullmatch(r"/api/surveys/(\d+)/next/", path):
            if sv := self.find_survey(int(m.group(1))):
                self.next_question(sv, query.get("ahead") == "1")
        elif m := re.fullmatch(r"/api/surveys/(\d+)/analysis/", path):
            if sv := self.find_survey(int(m.group(1))):
                if not {"researcher", "admin"} & set(self.roles()):
                    self.error(403, "permission_denied", "The analysis is for researchers.")
                else:
                    self.json(200, mock_surveys.analysis(sv))
        elif m := re.fullmatch(r"/api/surveys/(\d+)/export/", path):
            if sv := self.find_survey(int(m.group(1))):
                lines = ["question,expert,choice,response_ms"] + [f"{q},{mock_annotate.ME},{a['choice']},{a['response_ms']}" for q, a in sv["_answered"].items()]
                self.send(200, ("\n".join(lines) + "\n").encode(), "text/csv",
                          {"Content-Disposition": f'attachment; filename="survey-{sv["id"]}.csv"'})
        elif path == "/api/dashboard/":
            if not {"researcher", "admin"} & set(self.roles()):
                self.error(403, "permission_denied", "The dashboard is for researchers and admins.")
            else:
                self.json(200, mock_dashboard.payload(self.server))
        elif path == "/api/job-types/":
            self.json(200, {"types": mock_jobs.JOB_TYPES})
        elif path == "/api/models/":
            self.json(200, {"count": len(mock_jobs.MODELS), "next": None, "previous": None, "results": mock_jobs.MODELS})
        elif path.startswith("/api/"):
            self.error(404, "not_found", f"No API endpoint at {path}.")
        else:
            self.send(404, b"not found", "text/plain")

    # ---- jobs ---------------------------------------------------------------------------

    def find_job(self, job_id: int) -> dict | None:
        job = self.server.jobs.get(job_id)  # type: ignore[attr-defined]
        if job is None:
            self.error(404, "not_found", f"Job {job_id} does not exist.")
        return job

    def list_jobs(self, query: dict) -> None:
        jobs = [mock_jobs.advance(j) for j in self.server.jobs.values()]  # type: ignore[attr-defined]
        rows = [j for j in jobs if all(not query.get(k) or j[k] == query[k] for k in ("state", "type"))]
        ordering = query.get("ordering") or "-created_at"
        key = ordering.lstrip("-")
        if key not in {"created_at", "id", "state", "type"}:
            self.error(400, "invalid", f"Cannot order by {key}.", {"ordering": ["unknown field"]})
            return
        rows.sort(key=lambda j: (j[key], j["id"]), reverse=ordering.startswith("-"))
        self.paginate(rows, query, "/api/jobs/", mock_jobs.public_job, self.server.jobs_page_size)  # type: ignore[attr-defined]

    def do_POST(self) -> None:
        path = urlparse(self.path).path
        length = int(self.headers.get("Content-Length") or 0)
        raw = self.rfile.read(length) if length else b""
        if self.headers.get("X-CSRFToken") != "mock-csrf-token":
            self.error(403, "permission_denied", "CSRF Failed: CSRF token missing or incorrect.")
            return
        if path == "/api/annotations/import/":
            self.import_annotations(raw)
            return
        try:
            body = json.loads(raw or b"{}")
        except ValueError:
            self.error(400, "parse_error", "JSON parse error.")
            return
        if path == "/api/jobs/":
            self.create_job(body)
        elif path == "/api/annotations/":
            self.create_annotation(body)
        elif path == "/api/segments/":
            if not {"laban_expert", "researcher", "admin"} & set(self.roles()):
                self.error(403, "permission_denied", "Only Laban experts and researchers edit segments.")
                return
            sid = max(self.server.segments, default=0) + 1  # type: ignore[attr-defined]
            seg = {"id": sid, "take": body.get("take"), "name": body.get("name") or f"Segment {sid}",
                   "start_frame": body.get("start_frame"), "end_frame": body.get("end_frame"), "notes": body.get("notes", "")}
            if not isinstance(seg["start_frame"], int) or not isinstance(seg["end_frame"], int) or seg["end_frame"] <= seg["start_frame"]:
                self.error(400, "invalid", "Invalid input.", {"end_frame": ["end_frame must be greater than start_frame."]})
                return
            self.server.segments[sid] = seg  # type: ignore[attr-defined]
            self.json(201, seg)
        elif path == "/api/surveys/":
            self.create_survey(body)
        elif m := re.fullmatch(r"/api/surveys/(\d+)/responses/", path):
            if sv := self.find_survey(int(m.group(1))):
                self.respond(sv, body)
        elif m := re.fullmatch(r"/api/jobs/(\d+)/cancel/", path):
            job = self.find_job(int(m.group(1)))
            if job is None:
                return
            mock_jobs.advance(job)
            if job["state"] not in ("queued", "running"):
                self.error(409, "conflict", f"Job {job['id']} has already finished ({job['state']}).")
                return
            job.pop("_run", None)
            job.update(state="cancelled", message="Cancelled by ana", finished_at=mock_jobs.iso(time.time()))
            self.json(200, mock_jobs.public_job(job))
        elif m := re.fullmatch(r"/api/jobs/(\d+)/retry/", path):
            job = self.find_job(int(m.group(1)))
            if job is None:
                return
            mock_jobs.advance(job)
            if job["state"] not in ("failed", "cancelled"):
                self.error(409, "conflict", f"Only failed or cancelled jobs can be retried; job {job['id']} is {job['state']}.")
                return
            new = self.new_job(job["type"], job["params"])
            new["_final"] = job.get("_retry_final", job.get("_final", {}))
            new["_plots"] = job.get("_retry_plots", job.get("_plots", []))
            self.json(202, {"job": new["id"], **mock_jobs.public_job(new)})
        else:
            self.error(404, "not_found", f"No API endpoint at {path}.")

    # ---- annotations, segments, surveys ------------------------------------------------

    def roles(self) -> list[str]:
        cookie = self.headers.get("Cookie") or ""
        m = re.search(r"mockroles=([a-z_,]+)", cookie)
        return m.group(1).split(",") if m else ["laban_expert", "researcher"]

    def read_body(self) -> dict | None:
        length = int(self.headers.get("Content-Length") or 0)
        raw = self.rfile.read(length) if length else b""
        if self.command != "GET" and self.headers.get("X-CSRFToken") != "mock-csrf-token":
            self.error(403, "permission_denied", "CSRF Failed: CSRF token missing or incorrect.")
            return None
        try:
            return json.loads(raw or b"{}")
        except ValueError:
            self.error(400, "parse_error", "JSON parse error.")
            return None

    def do_PATCH(self) -> None:
        path = urlparse(self.path).path
        body = self.read_body()
        if body is None:
            return
        if m := re.fullmatch(r"/api/annotations/(\d+)/", path):
            a = self.own_annotation(int(m.group(1)))
            if a is None:
                return
            errors = mock_annotate.validate({**a, **body}, partial=True)
            if errors:
                self.error(400, "invalid", "Invalid input.", errors)
                return
            a.update({k: v for k, v in body.items() if k not in ("id", "annotator", "take")}, updated_at=mock_annotate.iso(time.time()))
            self.json(200, a)
        elif m := re.fullmatch(r"/api/segments/(\d+)/", path):
            seg = self.server.segments.get(int(m.group(1)))  # type: ignore[attr-defined]
            if seg is None:
                self.error(404, "not_found", "No such segment.")
                return
            seg.update({k: v for k, v in body.items() if k in ("name", "start_frame", "end_frame", "notes")})
            self.json(200, seg)
        else:
            self.error(404, "not_found", f"No API endpoint at {path}.")

    def do_DELETE(self) -> None:
        path = urlparse(self.path).path
        if self.read_body() is None:
            return
        if m := re.fullmatch(r"/api/annotations/(\d+)/", path):
            a = self.own_annotation(int(m.group(1)))
            if a is None:
                return
            del self.server.annotations[a["id"]]  # type: ignore[attr-defined]
            self.send(204, b"", "application/json")
        elif m := re.fullmatch(r"/api/segments/(\d+)/", path):
            if self.server.segments.pop(int(m.group(1)), None) is None:  # type: ignore[attr-defined]
                self.error(404, "not_found", "No such segment.")
                return
            self.send(204, b"", "application/json")
        else:
            self.error(404, "not_found", f"No API endpoint at {path}.")

    def own_annotation(self, aid: int) -> dict | None:
        a = self.server.annotations.get(aid)  # type: ignore[attr-defined]
        if a is None:
            self.error(404, "not_found", f"Annotation {aid} does not exist.")
            return None
        if a["annotator"] != mock_annotate.ME:
            self.error(403, "permission_denied", "You can only change your own annotations.")
            return None
        return a

    def list_annotations(self, query: dict) -> None:
        rows = [a for a in self.server.annotations.values() if str(a["take"]) == query.get("take", str(a["take"]))]  # type: ignore[attr-defined]
        if query.get("mine") == "1" or self.server.blind:  # type: ignore[attr-defined]
            rows = [a for a in rows if a["annotator"] == mock_annotate.ME]
        if query.get("body_region"):
            rows = [a for a in rows if a["body_region"] == query["body_region"]]
        rows.sort(key=lambda a: (a["start_frame"], a["id"]))
        self.paginate(rows, query, "/api/annotations/", lambda a: a, 100)

    def create_annotation(self, body: dict) -> None:
        if "laban_expert" not in self.roles():
            self.error(403, "permission_denied", "Only Laban experts annotate.")
            return
        errors = mock_annotate.validate(body)
        if errors:
            self.error(400, "invalid", "Invalid input.", errors)
            return
        aid = max(self.server.annotations, default=0) + 1  # type: ignore[attr-defined]
        now = mock_annotate.iso(time.time())
        a = {"id": aid, "take": body.get("take"), "segment": body.get("segment"), "panel": None, "annotator": mock_annotate.ME,
             "start_frame": body["start_frame"], "end_frame": body["end_frame"], "body_region": body.get("body_region", "whole_body"),
             **{f: body[f] for f in mock_annotate.FACTORS}, "state_drive": body.get("state_drive", ""),
             "confidence": body.get("confidence"), "comment": body.get("comment", ""), "created_at": now, "updated_at": now}
        self.server.annotations[aid] = a  # type: ignore[attr-defined]
        self.json(201, a)

    def import_annotations(self, raw: bytes) -> None:
        text = raw.decode("utf-8", "replace")
        m = re.search(r'filename="([^"]+)"', text)
        name = m.group(1) if m else ""
        if not name.endswith((".csv", ".json")):
            self.error(400, "invalid", "Upload a .csv or .json file.", {"file": ["unsupported file type"]})
            return
        payload = text.split("\r\n\r\n", 1)[-1].rsplit("\r\n--", 1)[0]
        if name.endswith(".json"):
            try:
                n = len(json.loads(payload))
            except ValueError:
                self.error(400, "invalid", "The file is not valid JSON.", {"file": ["not JSON"]})
                return
        else:
            n = max(0, len([ln for ln in payload.splitlines() if ln.strip()]) - 1)
        self.json(201, {"imported": n})

    def find_survey(self, sid: int) -> dict | None:
        sv = self.server.surveys.get(sid)  # type: ignore[attr-defined]
        if sv is None:
            self.error(404, "not_found", f"Survey {sid} does not exist.")
            return None
        return self.refresh_survey(sv)

    def refresh_survey(self, sv: dict) -> dict:
        if sv["state"] == "generating" and sv.get("_created_here"):
            job = self.server.jobs.get(sv["job"])  # type: ignore[attr-defined]
            if job is not None and mock_jobs.advance(job)["state"] == "succeeded":
                sv["state"] = "ready"
                sv["_questions"] = mock_surveys._questions(sv["id"], max(1, int(sv["questions_per_segment"] or 1)))
        return sv

    def next_question(self, sv: dict, ahead: bool) -> None:
        if "laban_expert" not in self.roles():
            self.error(403, "permission_denied", "Only Laban experts answer surveys.")
            return
        if sv["state"] != "ready":
            self.error(409, "conflict", f"The survey is {sv['state']}, not ready.")
            return
        todo = mock_surveys.unanswered(sv)
        index = 1 if ahead else 0
        if len(todo) <= index:
            self.send(204, b"", "application/json")
            return
        q = todo[index]
        sv["_served"].add(q["id"])
        self.json(200, mock_surveys.question_payload(sv, q))

    def respond(self, sv: dict, body: dict) -> None:
        qid = body.get("question")
        if body.get("choice") not in ("left", "right", "cannot_tell"):
            self.error(400, "invalid", "Invalid input.", {"choice": ["must be left, right or cannot_tell"]})
            return
        if qid in sv["_answered"]:
            self.error(409, "conflict", "This question is already answered.")
            return
        if qid not in sv["_served"]:
            self.error(400, "invalid", "This question was not served to you.", {"question": ["not served"]})
            return
        if not isinstance(body.get("response_ms"), int) or body["response_ms"] < 0:
            self.error(400, "invalid", "Invalid input.", {"response_ms": ["a non-negative integer is required"]})
            return
        sv["_answered"][qid] = {"choice": body["choice"], "response_ms": body["response_ms"], "note": body.get("note", ""), "new_quality": bool(body.get("new_quality"))}
        self.server.responses_log.append({"survey": sv["id"], **body})  # type: ignore[attr-defined]
        self.json(201, {"id": len(self.server.responses_log), "question": qid, "choice": body["choice"]})  # type: ignore[attr-defined]

    def create_survey(self, body: dict) -> None:
        if not {"researcher", "admin"} & set(self.roles()):
            self.error(403, "permission_denied", "Only researchers create surveys.")
            return
        errors: dict[str, list[str]] = {}
        take_ids = {t["id"] for t in TAKES}
        if not str(body.get("name") or "").strip():
            errors["name"] = ["This field is required."]
        for k in ("low_take", "high_take"):
            if body.get(k) not in take_ids:
                errors[k] = ["This field is required." if body.get(k) is None else f'Invalid pk "{body.get(k)}" - object does not exist.']
        if body.get("low_take") is not None and body.get("low_take") == body.get("high_take"):
            errors.setdefault("non_field_errors", []).append("low_take and high_take must be different takes.")
        factor, pole = body.get("factor"), body.get("pole")
        if factor not in FACTOR_POLES:
            errors["factor"] = [f'"{factor}" is not a valid choice.']
        elif pole not in FACTOR_POLES[factor]:
            errors["pole"] = [f"{factor} has the poles {' and '.join(FACTOR_POLES[factor])}."]
        if body.get("controls", "both") not in ("high", "low", "both"):
            errors["controls"] = ["must be high, low or both"]
        for i, seg in enumerate(body.get("segments") or []):
            for k in ("low_range", "high_range"):
                r = seg.get(k)
                if not (isinstance(r, list) and len(r) == 2 and all(isinstance(v, int) for v in r) and r[1] > r[0]):
                    errors.setdefault("segments", []).append(f"segment {i + 1}: {k} must be [start, end] with end > start")
        if errors:
            self.error(400, "invalid", "Invalid input.", errors)
            return
        job = self.new_job("survey", {k: body.get(k) for k in ("low_take", "high_take", "alphas", "factor", "pole")})
        sid = max(self.server.surveys) + 1  # type: ignore[attr-defined]
        sv = {"id": sid, "name": body["name"].strip(), "low_take": body["low_take"], "high_take": body["high_take"],
              "alphas": body.get("alphas") or [-2, -1.5, -1, -0.5, 0, 0.5, 1, 1.5, 2], "controls": body.get("controls", "both"),
              "questions_per_segment": body.get("questions_per_segment", 1), "factor": factor, "pole": pole,
              "attention_checks": body.get("attention_checks", 0),
              "segment_list": [{"factor": factor, "pole": pole, **seg} for seg in body.get("segments") or []],
              "state": "generating", "job": job["id"], "created_at": mock_annotate.iso(time.time()),
              "_questions": [], "_answered": {}, "_served": set(), "_created_here": True}
        self.server.surveys[sid] = sv  # type: ignore[attr-defined]
        self.json(201, mock_surveys.public(sv))

    def new_job(self, type_: str, params: dict) -> dict:
        jobs = self.server.jobs  # type: ignore[attr-defined]
        now = time.time()
        jid = max(jobs) + 1
        job = mock_jobs._job(jid, type_, params, "queued", now, _run=(now + 1.5, 5.0), _final={}, _plots=[])
        jobs[jid] = job
        return job

    def create_job(self, body: dict) -> None:
        type_ = body.get("type")
        params = body.get("params", {})
        spec = next((t for t in mock_jobs.JOB_TYPES if t["type"] == type_), None)
        if spec is None:
            known = ", ".join(t["type"] for t in mock_jobs.JOB_TYPES)
            self.error(400, "invalid", "Invalid input.", {"type": [f"unknown job type {type_!r}; one of {known}"]})
            return
        if not isinstance(params, dict):
            self.error(400, "invalid", "Invalid input.", {"params": ["must be an object"]})
            return
        errors: dict[str, list[str]] = {}
        take_ids = {t["id"] for t in TAKES}
        for f in spec["fields"]:
            v = params.get(f["name"])
            if v is None:
                if f["required"]:
                    errors[f["name"]] = ["This field is required."]
                continue
            if f["kind"] == "take" and v not in take_ids:
                errors[f["name"]] = [f'Invalid pk "{v}" - object does not exist.']
            if f["kind"] == "takes" and (not isinstance(v, list) or not v or any(i not in take_ids for i in v)):
                errors[f["name"]] = ["Give at least one existing take."]
            if f["kind"] == "number" and not isinstance(v, (int, float)):
                errors[f["name"]] = ["A valid number is required."]
            if f["kind"] == "numbers" and (not isinstance(v, list) or not v):
                errors[f["name"]] = ["Give at least one number."]
        if type_ == "interpolate" and params.get("low_take") is not None and params.get("low_take") == params.get("high_take"):
            errors.setdefault("non_field_errors", []).append("low_take and high_take must be different takes.")
        if type_ == "classify" and isinstance(params.get("test_fraction"), (int, float)) and not 0 < params["test_fraction"] < 1:
            errors["test_fraction"] = ["Ensure this value is between 0 and 1."]
        if errors:
            self.error(400, "invalid", "Invalid job parameters.", {"params": errors})
            return
        job = self.new_job(type_, params)
        if type_ == "interpolate":
            job["_final"] = mock_jobs.INTERPOLATE_RESULT
            job["_plots"] = mock_jobs.INTERPOLATE_PLOTS
        self.json(202, {"job": job["id"], **mock_jobs.public_job(job)})

    def paginate(self, rows: list, query: dict, base: str, render, default_size: int) -> None:
        try:
            page = int(query.get("page", "1"))
            size = int(query.get("page_size", default_size))
        except ValueError:
            self.error(400, "invalid", "page must be an integer", {"page": ["not an integer"]})
            return
        pages = max(1, math.ceil(len(rows) / size))
        if page < 1 or page > pages:
            self.error(404, "not_found", "Invalid page.")
            return

        def link(n: int) -> str:
            q = {k: v for k, v in query.items() if k != "page"}
            q["page"] = str(n)
            return f"http://{self.headers.get('Host')}{base}?{urlencode(q)}"

        self.json(200, {
            "count": len(rows),
            "next": link(page + 1) if page < pages else None,
            "previous": link(page - 1) if page > 1 else None,
            "results": [render(r) for r in rows[(page - 1) * size: page * size]],
        })

    # ---- takes --------------------------------------------------------------------------

    def find(self, take_id: int) -> dict | None:
        take = next((t for t in TAKES if t["id"] == take_id), None)
        if take is None:
            self.error(404, "not_found", f"Take {take_id} does not exist.")
        return take

    def list_takes(self, query: dict, raw: str) -> None:
        rows = [t for t in TAKES if all(not query.get(k) or str(t.get(k)) == query[k]
                                        for k in ("content", "style", "intensity", "source"))]
        if search := query.get("search", "").strip().lower():
            rows = [t for t in rows if any(search in str(t.get(k) or "").lower()
                                           for k in ("name", "content", "style", "intensity"))]
        ordering = query.get("ordering", "")
        if ordering:
            key = ordering.lstrip("-")
            if key not in {"id", "name", "fps", "frame_count", "content", "style"}:
                self.error(400, "invalid", f"Cannot order by {key}.", {"ordering": ["unknown field"]})
                return
            rows.sort(key=lambda t: (t.get(key) is None, t.get(key)), reverse=ordering.startswith("-"))
        self.paginate(rows, query, "/api/takes/", public, self.server.page_size)  # type: ignore[attr-defined]

    def static(self, rel: str) -> None:
        target = (DIST / rel).resolve()
        if DIST.resolve() not in target.parents or not target.is_file():
            self.send(404, b"not found (did you run npm run build?)", "text/plain")
            return
        types = {".js": "text/javascript", ".css": "text/css", ".map": "application/json",
                 ".svg": "image/svg+xml", ".png": "image/png", ".woff2": "font/woff2"}
        self.send(200, target.read_bytes(), types.get(target.suffix, "application/octet-stream"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8765)
    parser.add_argument("--page-size", type=int, default=3, help="takes per list page")
    parser.add_argument("--jobs-page-size", type=int, default=10, help="jobs per list page")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--no-workers", action="store_true", help="the dashboard's worker ping fails")
    parser.add_argument("--blind", action="store_true", help="annotation lists show only the caller's own (an open panel)")
    args = parser.parse_args()
    server = ThreadingHTTPServer((args.host, args.port), Handler)
    server.page_size = args.page_size  # type: ignore[attr-defined]
    server.quiet = args.quiet  # type: ignore[attr-defined]
    server.jobs_page_size = args.jobs_page_size  # type: ignore[attr-defined]
    server.jobs = mock_jobs.initial_jobs()  # type: ignore[attr-defined]
    server.segments = mock_annotate.initial_segments()  # type: ignore[attr-defined]
    server.annotations = mock_annotate.initial_annotations()  # type: ignore[attr-defined]
    server.surveys = mock_surveys.initial_surveys()  # type: ignore[attr-defined]
    server.responses_log = []  # type: ignore[attr-defined]
    server.blind = args.blind  # type: ignore[attr-defined]
    server.workers_down = args.no_workers  # type: ignore[attr-defined]
    print(f"mock server on http://{args.host}:{args.port}/  (viewer: /viewer/?takes=1,2, jobs: /jobs/)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
