"""Mock deformable-spine data for dev/mock_server.py: GET /api/takes/{id}/spine/ and the spine jobs.

Take 21 is a rigid march (the standard skeleton), take 22 its "deformable" version: the same
figure with a 7-point trunk chain (pelvis, T10, C7, head, STRN, CLAV, RBAK) whose segments
breathe and bend over time. ``spine(take, c, variant)`` answers in the API's contract (see
frontend/README.md); the exaggeration here is a stand-in (each length ratio's and angle's
deviation from its mean scaled by a gain that grows with c, 0.5 neutral), not the
dissertation's method. Standard library only.
"""

from __future__ import annotations

import math

RIGID, DEFORMABLE, EXAGGERATED = 21, 22, 23
GEN = {"units": "cm", "up": "y", "tempo": 0.9, "lift": 0.55, "arms": 0.45, "drift": 0.0}
NAMES = ["pelvis", "T10", "C7", "head", "STRN", "CLAV", "RBAK"]
PARENTS = [-1, 0, 1, 2, 0, 4, 1]
SCALE = 100.0  # cm, like the take's frames


def takes() -> list[dict]:
    base = {"fps": 30.0, "frame_count": 240, "content": "walk", "style": "neutral", "intensity": "neutral",
            "performer": "stick-figure", "_gen": GEN}
    return [
        {**base, "id": RIGID, "name": "March · rigid skeleton", "source": "captured"},
        {**base, "id": DEFORMABLE, "name": "March · deformable spine", "source": "generated",
         "_provenance": {"job": 17, "method": "spine_reconstruct", "model": 9, "source_take": RIGID}},
        {**base, "id": EXAGGERATED, "name": "March · spine exaggerated c=1.2", "source": "generated",
         "_provenance": {"job": 18, "method": "spine_exaggerate", "c": 1.2, "source_take": DEFORMABLE}},
    ]


def _sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def _add(a, b):
    return [a[i] + b[i] for i in range(3)]


def _mul(a, k):
    return [v * k for v in a]


def _norm(a):
    return math.sqrt(sum(v * v for v in a))


def _chain(pose: list, t: float) -> list[list[float]]:
    """Trunk control points (metres, y up) from the figure's joints, with a breathing bend."""
    hips, spine, chest, neck, head = pose[0], pose[1], pose[2], pose[3], pose[4]
    w = 2 * math.pi * GEN["tempo"]
    bend = 0.03 * math.sin(w * t)
    stretch = 1 + 0.06 * math.sin(2 * w * t + 0.4)
    pelvis = list(hips)
    t10 = _add(pelvis, _mul(_add(_sub(spine, hips), [0, 0, bend]), stretch * 1.2))
    c7 = _add(t10, _mul(_add(_sub(neck, spine), [0, 0, -bend * 0.8]), 1 + 0.04 * math.sin(w * t + 1.1)))
    hd = _add(c7, _mul(_sub(head, neck), 1.3))
    strn = _add(pelvis, [0, 0.32 * stretch, 0.11 + bend * 0.5])
    clav = _add(strn, [0, 0.16 * (1 + 0.05 * math.sin(w * t)), 0.01])
    rbak = _add(t10, [-0.08, 0.08 + 0.01 * math.cos(w * t), -0.1])
    del chest
    return [pelvis, t10, c7, hd, strn, clav, rbak]


def _angle(u, v) -> float:
    nu, nv = _norm(u), _norm(v)
    if nu == 0 or nv == 0:
        return 0.0
    cos = max(-1.0, min(1.0, sum(u[i] * v[i] for i in range(3)) / (nu * nv)))
    return math.acos(cos)


def _gain(c: float, variant: str) -> float:
    return max(0.0, 1 + (2.0 if variant == "stable" else 1.0) * (c - 0.5))


def spine(take_id: int, figure, c: float | None = None, variant: str = "stable") -> dict | None:
    """The take's spine at the absolute knob value ``c``; ``None`` means the take's own c."""
    if take_id not in (DEFORMABLE, EXAGGERATED):
        return None
    if c is None:
        c = 1.2 if take_id == EXAGGERATED else 0.5
    fps, frames = 30.0, 240
    chains = [_chain(figure(f / fps, GEN), f / fps) for f in range(frames)]
    segments = [f"{NAMES[p]}-{NAMES[i]}" for i, p in enumerate(PARENTS) if p >= 0]
    seg_idx = [i for i, p in enumerate(PARENTS) if p >= 0]
    lengths = [[_norm(_sub(ch[i], ch[PARENTS[i]])) for i in seg_idx] for ch in chains]
    rest = [sorted(col)[len(col) // 2] for col in zip(*lengths)]
    g = _gain(c, variant)
    out_pos, ratios, angles = [], [], []
    mean_ratio = [sum(col) / len(col) / rest[s] for s, col in enumerate(zip(*lengths))]
    for f, ch in enumerate(chains):
        new = [list(p) for p in ch]
        row_r = []
        for s, i in enumerate(seg_idx):
            r = lengths[f][s] / rest[s]
            r2 = mean_ratio[s] + g * (r - mean_ratio[s])
            vec = _sub(ch[i], ch[PARENTS[i]])
            new[i] = _add(new[PARENTS[i]], _mul(vec, r2 / r if r else 1.0))
            row_r.append(round(r2, 5))
        row_a = []
        for i in seg_idx:
            p = PARENTS[i]
            ref = _sub(new[p], new[PARENTS[p]]) if PARENTS[p] >= 0 else [0.0, 1.0, 0.0]
            row_a.append(_angle(ref, _sub(new[i], new[p])))
        ratios.append(row_r)
        angles.append(row_a)
        out_pos.append([[round(v * SCALE, 3) for v in p] for p in new])
    mean_a = [sum(col) / len(col) for col in zip(*angles)]
    angles = [[round(mean_a[s] + g * (a - mean_a[s]), 5) for s, a in enumerate(row)] for row in angles]
    rng = lambda rows: [[min(col), max(col)] for col in zip(*rows)]  # noqa: E731
    return {
        "take": take_id, "rigid_take": RIGID, "model": 9, "frame_time": 1 / fps, "frame_count": frames,
        "c": c, "variant": variant, "neutral_c": 0.5,
        "points": {"names": NAMES, "parents": PARENTS},
        "positions": out_pos, "segments": segments, "length_ratios": ratios, "angles": angles,
        "ranges": {"length_ratios": rng(ratios), "angles": rng(angles)},
    }


TRAIN_RESULT = {
    "model": 9,
    "metrics": {
        "units": "mean squared control-point error (cm²), test takes of unseen subjects",
        "selected": "ridge",
        "train_mse": {"final": 2.91, "global_pca": 3.88, "nearest_neighbour": 0.0, "ridge": 1.62, "mean": 11.4, "mlp": 1.21},
        "test_mse": {"final": 4.12, "global_pca": 4.37, "nearest_neighbour": 6.05, "ridge": 2.44, "mean": 12.9, "mlp": 2.71},
        "jitter": {"final": 0.018, "global_pca": 0.061, "nearest_neighbour": 0.204, "ridge": 0.052, "mean": 0.0, "mlp": 0.071},
        "tables": {
            "8.1 cross-validated k and d (local linear PCA)": [
                {"k": k, "d": d, "cv_mse": round(3.1 + 0.4 * abs(k - 20) / 10 + 0.3 * abs(d - 3), 3), "test_mse": round(4.0 + 0.3 * abs(k - 20) / 10 + 0.25 * abs(d - 3), 3)}
                for k in (10, 20, 40) for d in (2, 3, 5)
            ],
            "8.3 final method by cluster count": [
                {"clusters": n, "cv_mse": round(4.6 - 0.5 * math.log(n), 3), "test_mse": round(4.9 - 0.45 * math.log(n), 3), "jitter": round(0.02 + 0.002 * n, 4)}
                for n in (2, 4, 8, 16)
            ],
        },
    },
}
RECONSTRUCT_RESULT = {"take": DEFORMABLE, "model": 9, "source_take": RIGID, "frames": 240,
                      "jitter": {"raw": 0.061, "filtered": 0.018}}
EXAGGERATE_RESULT = {"take": EXAGGERATED, "source_take": DEFORMABLE, "c": 1.2, "variant": "stable",
                     "ranges": {"length_ratios": [[0.91, 1.1]] * 6, "angles": [[0.1, 0.4]] * 6}}

JOB_TYPES = [
    {"type": "spine_train", "title": "Train a deformable spine model",
     "description": "Learn the deformable spine from takes with trunk markers (dissertation 8.2-8.3).",
     "fields": [
         {"name": "takes", "kind": "takes", "required": True, "help": "training takes with a spine"},
         {"name": "test_takes", "kind": "takes", "required": False, "help": "held-out takes (other subjects)"},
         {"name": "algorithm", "kind": "choice", "required": False, "choices": ["final", "global_pca", "ridge", "mlp", "nearest_neighbour", "mean"], "help": "default: the best by cross-validation"},
         {"name": "params", "kind": "object", "required": False, "default": {}, "help": "learner parameters"},
     ]},
    {"type": "spine_reconstruct", "title": "Reconstruct the spine of a take",
     "description": "Add the learned deformable spine to a rigid take.",
     "fields": [
         {"name": "model", "kind": "model", "required": True, "help": "a spine_train model"},
         {"name": "take", "kind": "take", "required": True, "help": "a take whose skeleton maps to the 17 joints"},
     ]},
    {"type": "spine_exaggerate", "title": "Exaggerate the spine",
     "description": "Squash and stretch: c = 0.5 neutral, above exaggerates, below diminishes.",
     "fields": [
         {"name": "take", "kind": "take", "required": True, "help": "a take with spine data"},
         {"name": "c", "kind": "number", "required": True, "help": "0.5 neutral"},
         {"name": "variant", "kind": "choice", "required": False, "default": "stable", "choices": ["stable", "recursion"], "help": ""},
     ]},
]
