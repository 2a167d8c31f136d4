"""Canned jobs, job types, trained models and plot data for dev/mock_server.py.

State advances with wall-clock time: a job with ``_run = (start, duration)`` (epoch seconds)
is queued before ``start``, running (progress rising) until ``start + duration`` and then
succeeded with ``_final`` as its result. Standard library only.
"""

from __future__ import annotations

import math
import random
import time
from datetime import datetime, timezone

T0 = time.time()

LOW, HIGH = 11, 12
ALPHAS = [-0.5, 0.25, 0.5, 0.75, 1.5]
FAMILY = [101, 102, 103, 104, 105]
LOW_GEN = {"units": "cm", "up": "y", "tempo": 0.75, "lift": 0.3, "arms": 0.25, "drift": 0.0}
HIGH_GEN = {"units": "cm", "up": "y", "tempo": 1.25, "lift": 0.85, "arms": 0.85, "drift": 0.0}


def iso(t: float | None) -> str | None:
    if t is None:
        return None
    return datetime.fromtimestamp(t, tz=timezone.utc).isoformat().replace("+00:00", "Z")


def lerp_gen(alpha: float) -> dict:
    g = dict(LOW_GEN)
    for k in ("tempo", "lift", "arms"):
        g[k] = max(0.05, LOW_GEN[k] + alpha * (HIGH_GEN[k] - LOW_GEN[k]))
    return g


def family_takes() -> list[dict]:
    """The two source takes of the interpolation and its five generated members."""
    base = {"fps": 30.0, "frame_count": 180, "content": "walk", "performer": "stick-figure"}
    out = [
        {**base, "id": LOW, "name": "Walk · tired (low)", "style": "tired", "intensity": "low",
         "source": "synthetic", "_gen": LOW_GEN},
        {**base, "id": HIGH, "name": "Walk · proud (high)", "style": "proud", "intensity": "high",
         "source": "synthetic", "_gen": HIGH_GEN},
    ]
    for tid, a in zip(FAMILY, ALPHAS):
        out.append({
            **base, "id": tid, "name": f"Walk interpolated α={a:g}", "style": "interpolated",
            "intensity": "high" if a > 1 else "low" if a < 0 else "neutral", "source": "generated",
            "_gen": lerp_gen(a),
            "_provenance": {"job": 1, "method": "slerp", "alpha": a, "low_take": LOW, "high_take": HIGH},
        })
    return out


# ---- plots ---------------------------------------------------------------------------

def _speed_plot() -> dict:
    rng = random.Random(1)
    n = 2000
    xs = [round(i / 200, 3) for i in range(n)]
    series = []
    for name, amp, tempo, color in (("low · α=0", 0.35, 0.75, "#4e79a7"),
                                    ("α=0.5", 0.6, 1.0, "#b07aa1"),
                                    ("high · α=1", 0.85, 1.25, "#e15759")):
        ys, lo, hi = [], [], []
        for x in xs:
            m = 0.4 + amp * (0.5 + 0.5 * math.sin(2 * math.pi * tempo * x)) + rng.gauss(0, 0.01)
            sd = 0.05 + 0.06 * amp * (0.5 + 0.5 * math.cos(2 * math.pi * tempo * x))
            ys.append(round(m, 4))
            lo.append(round(m - sd, 4))
            hi.append(round(m + sd, 4))
        series.append({"name": name, "x": xs, "y": ys, "band": {"lower": lo, "upper": hi}, "color": color})
    return {"id": "hand_speed", "title": "Right hand speed (mean ± sd over 8 cycles)", "kind": "line",
            "x_label": "time (s)", "y_label": "speed (m/s)", "series": series,
            "note": "2,000 samples per series; shaded band = mean ± 1 sd across gait cycles."}


def _effort_plot() -> dict:
    alphas = [-0.5, 0, 0.25, 0.5, 0.75, 1, 1.5]
    efforts = {"Weight": (0.2, 0.7), "Time": (0.3, 0.9), "Space": (0.5, 0.55), "Flow": (0.6, 0.25)}
    series = []
    for name, (a, b) in efforts.items():
        series.append({"name": name, "x": alphas, "y": [round(a + t * (b - a) + 0.03 * math.sin(5 * t), 3) for t in alphas]})
    return {"id": "laban_effort", "title": "Laban effort vs α", "kind": "line", "x_label": "α",
            "y_label": "effort score", "series": series}


def _distance_bar() -> dict:
    labels = ["α=-0.5", "α=0.25", "α=0.5", "α=0.75", "α=1.5"]
    to_low = [0.42, 0.21, 0.44, 0.63, 1.31]
    to_high = [1.38, 0.66, 0.45, 0.24, 0.47]
    return {"id": "dtw_distance", "title": "DTW distance to the source takes", "kind": "bar",
            "x_label": "generated take", "y_label": "distance (normalised)", "x_ticks": labels,
            "series": [{"name": "to low", "x": list(range(5)), "y": to_low},
                       {"name": "to high", "x": list(range(5)), "y": to_high}]}


def _family_heatmap() -> dict:
    names = ["low", "α=-0.5", "α=0.25", "α=0.5", "α=0.75", "high", "α=1.5"]
    pos = [0, -0.5, 0.25, 0.5, 0.75, 1, 1.5]
    z = [[round(abs(a - b) * 0.9 + (0.02 if a != b else 0), 2) for b in pos] for a in pos]
    return {"id": "pairwise", "title": "Pairwise distance within the family", "kind": "heatmap",
            "x_label": "take", "y_label": "take", "x_ticks": names, "y_ticks": names, "z": z,
            "note": "Mean per-frame joint distance after DTW alignment (m)."}


def _family_scatter() -> dict:
    rng = random.Random(3)
    series = []
    for name, a in (("low", 0), ("α=-0.5", -0.5), ("α=0.25", 0.25), ("α=0.5", 0.5), ("α=0.75", 0.75), ("high", 1), ("α=1.5", 1.5)):
        xs, ys = [], []
        for i in range(80):
            t = 2 * math.pi * i / 80
            r = 0.6 + 0.5 * a
            xs.append(round(r * math.cos(t) + a * 1.4 + rng.gauss(0, 0.05), 3))
            ys.append(round(r * math.sin(t) * 0.6 + rng.gauss(0, 0.05), 3))
        series.append({"name": name, "x": xs, "y": ys})
    return {"id": "lle_family", "title": "LLE embedding of the family's frames", "kind": "scatter",
            "x_label": "LLE 1", "y_label": "LLE 2", "series": series}


CLASSES = ["angry", "happy", "neutral", "sad"]
CONFUSION = [[9, 1, 0, 0], [1, 8, 1, 0], [0, 1, 8, 1], [0, 0, 2, 8]]


def _confusion_heatmap() -> dict:
    return {"id": "confusion", "title": "Confusion matrix (test set)", "kind": "heatmap",
            "x_label": "predicted", "y_label": "true", "x_ticks": CLASSES, "y_ticks": CLASSES, "z": CONFUSION}


def _class_scatter() -> dict:
    rng = random.Random(5)
    centres = {"angry": (1.5, 1.0), "happy": (1.2, -1.1), "neutral": (-0.6, 0.1), "sad": (-1.8, -0.6)}
    series = []
    for name, (cx, cy) in centres.items():
        series.append({"name": name, "x": [round(rng.gauss(cx, 0.45), 3) for _ in range(150)],
                       "y": [round(rng.gauss(cy, 0.4), 3) for _ in range(150)]})
    return {"id": "lle_classes", "title": "LLE embedding coloured by style", "kind": "scatter",
            "x_label": "LLE 1", "y_label": "LLE 2", "series": series,
            "note": "600 windows, 12 neighbours."}


def _f1_bar() -> dict:
    return {"id": "per_class", "title": "Per-class scores", "kind": "bar", "x_label": "style", "y_label": "score",
            "x_ticks": CLASSES,
            "series": [{"name": "precision", "x": [0, 1, 2, 3], "y": [0.9, 0.8, 0.73, 0.89]},
                       {"name": "recall", "x": [0, 1, 2, 3], "y": [0.9, 0.8, 0.8, 0.8]},
                       {"name": "F1", "x": [0, 1, 2, 3], "y": [0.9, 0.8, 0.76, 0.84]}]}


def _curve() -> dict:
    epochs = list(range(1, 41))
    train = [round(1.4 * math.exp(-e / 9) + 0.12, 4) for e in epochs]
    val = [round(1.45 * math.exp(-e / 11) + 0.22 + 0.004 * e, 4) for e in epochs]
    return {"id": "loss", "title": "Training curve (5-fold CV)", "kind": "line", "x_label": "epoch", "y_label": "loss",
            "series": [{"name": "train", "x": epochs, "y": train,
                        "band": {"lower": [round(v - 0.04, 4) for v in train], "upper": [round(v + 0.04, 4) for v in train]}},
                       {"name": "validation", "x": epochs, "y": val,
                        "band": {"lower": [round(v - 0.09, 4) for v in val], "upper": [round(v + 0.09, 4) for v in val]}}]}


INTERPOLATE_PLOTS = [_speed_plot(), _effort_plot(), _distance_bar(), _family_heatmap(), _family_scatter()]
CLASSIFY_PLOTS = [_confusion_heatmap(), _class_scatter(), _f1_bar(), _curve()]

INTERPOLATE_RESULT = {
    "takes": FAMILY, "alphas": ALPHAS, "low_take": LOW, "high_take": HIGH, "method": "slerp",
    "frames": 180, "aligned": True,
    "distance_to_low": [0.42, 0.21, 0.44, 0.63, 1.31],
    "effort": {"weight": [0.15, 0.33, 0.45, 0.58, 0.95], "time": [0.2, 0.45, 0.6, 0.75, 1.2]},
}

CLASSIFY_RESULT = {
    "accuracy": 0.825, "macro_f1": 0.825, "classes": CLASSES, "confusion": CONFUSION,
    "per_class": [{"class": c, "precision": p, "recall": r, "support": 10}
                  for c, p, r in zip(CLASSES, [0.9, 0.8, 0.73, 0.89], [0.9, 0.8, 0.8, 0.8])],
    "n_train": 120, "n_test": 40, "model": 7, "cv_folds": 5,
}

TRACEBACK = """Not enough labelled takes: LLE needs at least 2 styles, the selection has 1 ("neutral").
Traceback (most recent call last):
  File "/srv/ems/workers/jobs/runner.py", line 88, in run_job
    result = handler(ctx, **job.params)
  File "/srv/ems/workers/jobs/handlers.py", line 214, in lle_embedding
    labels = _style_labels(takes, min_classes=2)
  File "/srv/ems/workers/motionlab/features.py", line 57, in _style_labels
    raise JobError(f"Not enough labelled takes: LLE needs at least {min_classes} styles, ...")
workers.jobs.errors.JobError: Not enough labelled takes"""


def _job(jid: int, type_: str, params: dict, state: str, created: float, **kw) -> dict:
    job = {"id": jid, "type": type_, "params": params, "state": state, "progress": 0.0, "message": "",
           "error": "", "result": {}, "attempts": 0, "created_by": "ana", "created_at": iso(created),
           "started_at": None, "finished_at": None}
    job.update(kw)
    return job


def initial_jobs() -> dict[int, dict]:
    now = T0
    jobs = [
        _job(1, "interpolate", {"low_take": LOW, "high_take": HIGH, "alphas": ALPHAS, "method": "slerp", "align": True},
             "succeeded", now - 3600, progress=1.0, message="5 takes generated", result=INTERPOLATE_RESULT,
             attempts=1, started_at=iso(now - 3590), finished_at=iso(now - 3542), _plots=INTERPOLATE_PLOTS),
        _job(2, "classify", {"takes": [1, 2, 3, 11, 12], "algorithm": "svm", "test_fraction": 0.25, "standardize": True},
             "running", now - 120, attempts=1, _run=(now - 90, 900), _msg="epoch {e}/40 · val loss {l:.3f}",
             _final=CLASSIFY_RESULT, _plots=CLASSIFY_PLOTS),
        _job(3, "lle_embedding", {"takes": [1, 3], "n_neighbors": 12, "n_components": 2}, "failed", now - 1800,
             progress=0.35, message="extracting features", error=TRACEBACK, attempts=1,
             started_at=iso(now - 1795), finished_at=iso(now - 1781),
             _retry_final={"n_windows": 600, "n_components": 2}, _retry_plots=[_class_scatter()]),
        _job(4, "interpolate", {"low_take": 1, "high_take": 2, "alphas": [0.5, 1.5]}, "queued", now - 30),
        _job(5, "classify", {"takes": [1, 2, 3, 11, 12], "algorithm": "svm", "test_fraction": 0.25}, "succeeded",
             now - 7200, progress=1.0, message="accuracy 0.825", result=CLASSIFY_RESULT, attempts=1,
             started_at=iso(now - 7190), finished_at=iso(now - 7003), _plots=CLASSIFY_PLOTS),
        _job(6, "positions", {"take": 3, "force": True}, "queued", now - 5, _run=(now + 2, 10),
             _msg="caching positions · frame {f:,} of 100,000", _final={"frames": 100000, "bytes": 26400000}),
        _job(7, "import", {"path": "/data/mocap/session_04"}, "cancelled", now - 5400, progress=0.6,
             message="Cancelled by ana", attempts=1, started_at=iso(now - 5390), finished_at=iso(now - 5300)),
    ]
    import mock_spine

    for k, type_, params, result in (
        (16, "spine_train", {"takes": [21, 1], "test_takes": [2]}, mock_spine.TRAIN_RESULT),
        (17, "spine_reconstruct", {"model": 9, "take": 21}, mock_spine.RECONSTRUCT_RESULT),
        (18, "spine_exaggerate", {"take": 22, "c": 1.2, "variant": "stable"}, mock_spine.EXAGGERATE_RESULT),
    ):
        jobs.append(_job(k, type_, params, "succeeded", now - 600 + k, progress=1.0, message="done", result=result,
                         attempts=1, started_at=iso(now - 590 + k), finished_at=iso(now - 560 + k)))
    for k in range(8, 16):
        jobs.append(_job(k, "positions", {"take": (k % 4) + 1, "force": False}, "succeeded", now - 86400 - k * 600,
                         progress=1.0, message="cached", result={"frames": 240}, attempts=1,
                         started_at=iso(now - 86400 - k * 600 + 2), finished_at=iso(now - 86400 - k * 600 + 9)))
    return {j["id"]: j for j in jobs}


def advance(job: dict) -> dict:
    """Bring a job with a timeline up to date (mutates and returns it)."""
    run = job.get("_run")
    if not run or job["state"] not in ("queued", "running"):
        return job
    start, duration = run
    now = time.time()
    if now < start:
        job.update(state="queued", progress=0.0, message="waiting for a worker")
    elif now < start + duration:
        p = (now - start) / duration
        msg = job.get("_msg", "working").format(e=int(p * 40) + 1, l=1.4 * math.exp(-p * 4) + 0.2, f=int(p * 100000))
        job.update(state="running", progress=round(p, 4), message=msg, started_at=iso(start), attempts=max(job["attempts"], 1))
    else:
        job.update(state="succeeded", progress=1.0, message="done", started_at=iso(start),
                   finished_at=iso(start + duration), result=job.get("_final", {}), attempts=max(job["attempts"], 1))
    return job


def public_job(job: dict) -> dict:
    return {k: v for k, v in advance(job).items() if not k.startswith("_")}


JOB_TYPES = [
    {"type": "interpolate", "title": "Interpolate between two takes",
     "description": "Generate a family of takes between (0 < α < 1) and beyond a low (α = 0) and a high (α = 1) take of the same content.",
     "fields": [
         {"name": "low_take", "kind": "take", "required": True, "help": "The α = 0 end (e.g. the low-intensity take)"},
         {"name": "high_take", "kind": "take", "required": True, "help": "The α = 1 end"},
         {"name": "alphas", "kind": "numbers", "required": False, "default": [-0.5, 0.25, 0.5, 0.75, 1.5],
          "help": "Blend factors; below 0 or above 1 extrapolates"},
         {"name": "method", "kind": "choice", "required": False, "default": "slerp", "choices": ["linear", "slerp", "feature"],
          "help": "How joint rotations are blended"},
         {"name": "align", "kind": "boolean", "required": False, "default": True, "help": "Time-align the takes with DTW first"},
         {"name": "name_prefix", "kind": "string", "required": False, "help": "Prefix for the generated takes' names"},
     ]},
    {"type": "classify", "title": "Train a style classifier",
     "description": "Fit a classifier on labelled takes and report cross-validated scores and a confusion matrix.",
     "fields": [
         {"name": "takes", "kind": "takes", "required": True, "help": "Labelled takes to train and test on"},
         {"name": "algorithm", "kind": "choice", "required": False, "default": "svm", "choices": ["knn", "svm", "random_forest"], "help": "Estimator"},
         {"name": "test_fraction", "kind": "number", "required": False, "default": 0.25, "help": "Held-out share of windows (0..1)"},
         {"name": "standardize", "kind": "boolean", "required": False, "default": True, "help": "Z-score features before fitting"},
         {"name": "hyperparams", "kind": "object", "required": False, "default": {"C": 1.0, "kernel": "rbf"}, "help": "Passed to the estimator"},
     ]},
    {"type": "lle_embedding", "title": "LLE embedding",
     "description": "Embed feature windows of the takes with locally linear embedding.",
     "fields": [
         {"name": "takes", "kind": "takes", "required": True, "help": "Takes to embed"},
         {"name": "n_neighbors", "kind": "number", "required": False, "default": 12, "help": "Neighbourhood size"},
         {"name": "n_components", "kind": "number", "required": False, "default": 2, "help": "Output dimensions"},
     ]},
    {"type": "predict", "title": "Predict styles with a trained model",
     "description": "Label takes with a previously trained classifier.",
     "fields": [
         {"name": "model", "kind": "model", "required": True, "help": "A trained model"},
         {"name": "takes", "kind": "takes", "required": True, "help": "Takes to label"},
     ]},
    {"type": "positions", "title": "Precompute viewer positions",
     "description": "Precompute the world positions the viewer streams for a take.",
     "fields": [
         {"name": "take", "kind": "take", "required": True, "help": "the take"},
         {"name": "force", "kind": "boolean", "required": False, "default": False, "help": "recompute even if cached"},
     ]},
]

def _spine_types() -> list[dict]:
    import mock_spine

    return mock_spine.JOB_TYPES


JOB_TYPES += _spine_types()

MODELS = [
    {"id": 9, "algorithm": "spine_ridge", "name": "Spine (ridge, CMU C3D)", "params": {}, "metrics": {"test_mse": 2.44},
     "training_takes": [21, 1], "job": 16, "created_at": iso(T0 - 560)},
    {"id": 7, "algorithm": "svm", "name": "Style SVM (4 classes)", "params": {"C": 1.0}, "metrics": {"accuracy": 0.825},
     "training_takes": [1, 2, 3, 11, 12], "job": 5, "created_at": iso(T0 - 7003)},
    {"id": 8, "algorithm": "knn", "name": "Style kNN baseline", "params": {"k": 5}, "metrics": {"accuracy": 0.71},
     "training_takes": [1, 2, 3], "job": None, "created_at": iso(T0 - 90000)},
]
