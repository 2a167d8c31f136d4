"""Handlers of the ``personality`` family (7.6): params in
``learning/job_types/personality.py``, engine ``motionlab.laban.personality``."""

from __future__ import annotations

from typing import Any

import numpy as np

from laban.selectors import consensus_state_drive
from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab.laban import personality as lp
from motions.models import Take

from . import plots
from .context import JobContext
from .takes import load_takes, save_generated


def take_label(take: Take, label: str) -> str | None:
    if label == "style":
        return take.style or None
    return consensus_state_drive(take)


def handle_personality_train(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    items = load_takes(p["takes"])
    labelled = [(t, m, take_label(t, p["label"])) for t, m in items]
    missing = [t.pk for t, _, lab in labelled if not lab]
    if missing:
        raise ValueError(f"takes {missing} have no {p['label']} label")
    ctx.progress(0.2, "take features")
    X = np.stack([lp.take_features(m) for _, m, _ in labelled])
    labels = [lab for _, _, lab in labelled]
    groups = [(t.content if p["group_by"] == "content" else t.performer_id) for t, _, _ in labelled]
    if len(set(groups)) < 2:
        raise ValueError(f"leave-one-{p['group_by']}-out needs at least 2 groups")
    ctx.progress(0.4, "leave-one-group-out evaluation")
    report = lp.evaluate_leave_one_group_out(None, labels, groups, method=p["method"], features=X)
    classes = [str(c) for c in report["labels"]]
    ctx.plots.append(
        plots.heatmap(
            "confusion",
            "Confusion (leave one group out)",
            report["confusion"],
            classes,
            classes,
            "predicted",
            "true",
        )
    )
    per_group = {str(k): v for k, v in (report.get("per_group") or {}).items()}
    if per_group:
        ctx.plots.append(
            plots.plot(
                "per-group",
                "Accuracy per held-out group",
                "bar",
                "group",
                "accuracy",
                [
                    plots.series(
                        "accuracy",
                        list(range(len(per_group))),
                        [
                            float(v if not isinstance(v, dict) else v.get("accuracy", 0))
                            for v in per_group.values()
                        ],
                    )
                ],
                x_ticks=list(per_group),
            )
        )
    model = job_services.create_trained_model(
        algorithm="personality",
        name=f"personality ({p['label']}, {p['method']})",
        # The artifact holds the training features and labels: loading refits the same
        # deterministic estimator, so no pickle is ever stored.
        artifact={
            "kind": "PersonalityClassifier",
            "method": p["method"],
            "features": np.round(X, 9).tolist(),
            "labels": labels,
            "takes": [t.pk for t, _, _ in labelled],
        },
        params={k: p[k] for k in ("label", "method", "group_by")},
        metrics={k: v for k, v in report.items() if k != "per_group"} | {"per_group": per_group},
        training_takes=[t for t, _, _ in labelled],
        job=job,
        user=job.created_by,
    )
    return {
        "model": model.pk,
        "accuracy": report["accuracy"],
        "chance": report["chance"],
        "majority": report["majority"],
        "classes": classes,
        "confusion": report["confusion"],
        "n_takes": len(labelled),
    }


def _personality_model(model_row: TrainedModel) -> tuple[Any, dict[str, Any]]:
    art = job_services.load_model_artifact(model_row)
    clf = lp.PersonalityClassifier(method=art["method"], random_state=0)
    clf.fit(np.asarray(art["features"]), art["labels"])
    return clf, art


def _no_examples_message(take: Take, target: str, example_ids: list[int], rows: Any) -> str:
    """Why a personality cannot be transferred to ``take``: no training take of ``target``
    is left, or none has the take's joints."""
    if not rows:
        return (
            f"the model's training takes of {target!r} ({example_ids}) no longer exist: "
            "retrain the model"
        )
    rigs = sorted({f"{t.skeleton.joint_count} joints" for t in rows if t.skeleton})
    return (
        f"no training take of {target!r} has the joints of take {take.pk} "
        f"({take.skeleton.joint_count if take.skeleton else 0} joints); the model's examples of "
        f"{target!r} are on rigs of {', '.join(rigs) or 'no skeleton'}"
    )


def handle_personality_apply(job: Job, ctx: JobContext) -> dict[str, Any]:
    p = job.params
    model_row = TrainedModel.objects.get(pk=p["model"])
    clf, art = _personality_model(model_row)
    if p["target"] not in art["labels"]:
        raise ValueError(
            f"the model knows no class {p['target']!r}; it has {sorted(set(art['labels']))}"
        )
    ((take, motion),) = load_takes([p["take"]])
    example_ids = [
        t for t, lab in zip(art["takes"], art["labels"], strict=True) if lab == p["target"]
    ]
    rows = Take.objects.filter(pk__in=example_ids).select_related("skeleton")
    own = take.skeleton
    same = {t.pk for t in rows if own is not None and own.same_joints(t.skeleton)}
    examples = [m for t, m in load_takes([i for i in example_ids if i in same])]
    if not examples:
        raise ValueError(_no_examples_message(take, p["target"], example_ids, rows))
    ctx.progress(0.3, f"transferring {p['target']} from {len(examples)} examples")
    out = lp.apply_personality(motion, examples, amount=p["amount"])
    classes = list(clf.classes_)
    k = classes.index(p["target"])
    before = float(clf.predict_proba(lp.take_features(motion)[None])[0, k])
    after = float(clf.predict_proba(lp.take_features(out)[None])[0, k])
    new = save_generated(job, out, f"{take.name} as {p['target']}", [take], target=p["target"])
    ctx.plots.append(
        plots.plot(
            "target-probability",
            f"P({p['target']}) before and after",
            "bar",
            "",
            "probability",
            [plots.series("P", [0, 1], [before, after])],
            x_ticks=["before", "after"],
        )
    )
    return {
        "takes": [new.pk],
        "target": p["target"],
        "before": before,
        "after": after,
        "examples": len(examples),
    }


HANDLERS = {
    "personality_train": handle_personality_train,
    "personality_apply": handle_personality_apply,
}
