"""Analysis of a campaign's responses (7.5).

* choice rate of the generated motion over the control per factor, control and alpha, with a
  Wilson 95% interval;
* Bradley-Terry strengths of the alpha levels (``choix``, regularised ILSR), where each answer is
  a comparison won by one alpha level (the control is alpha 0 or 1);
* a logistic psychometric fit of P(generated chosen) on alpha per control, and a likelihood-ratio
  test of linearity (adding alpha^2);
* per expert: attention checks passed, consistency over repeated items, answer counts and median
  response time; inter-expert agreement as Krippendorff's alpha (nominal) over the items.
"""

from __future__ import annotations

import csv
import io
import math
import warnings
from collections import defaultdict
from typing import Any

import numpy as np

from common import csvsafe
from laban.selectors import krippendorff_alpha

from .models import Campaign, Question, Response


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def _responses(campaign: Campaign) -> list[Response]:
    return list(
        Response.objects.filter(question__campaign=campaign).select_related(
            "question", "expert", "question__segment"
        )
    )


def _logistic(alpha: np.ndarray, y: np.ndarray) -> dict[str, Any] | None:
    import statsmodels.api as sm  # heavy: loaded on first analysis, not at web start-up
    from scipy import stats

    if y.size < 5 or y.min() == y.max() or np.unique(alpha).size < 3:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # separation is reported through "converged"
            linear = sm.Logit(y, sm.add_constant(alpha)).fit(disp=0)
            quad = sm.Logit(y, sm.add_constant(np.column_stack([alpha, alpha**2]))).fit(disp=0)
    except Exception:  # singular designs and friends: report no fit rather than fail
        return None
    lr = float(2 * (quad.llf - linear.llf))
    return {
        "intercept": float(linear.params[0]),
        "slope": float(linear.params[1]),
        "slope_p": float(linear.pvalues[1]),
        # Wald 95% interval of the slope: whether the experts perceived the alpha (or knob).
        "slope_ci95": [float(x) for x in np.asarray(linear.conf_int())[1]],
        "linearity_lr": lr,
        "linearity_p": float(stats.chi2.sf(max(lr, 0.0), 1)),
        "converged": bool(linear.mle_retvals.get("converged", True)),
        "alpha_50": (
            float(-linear.params[0] / linear.params[1]) if abs(linear.params[1]) > 1e-12 else None
        ),
    }


def _bradley_terry(comparisons: list[tuple[float, float]]) -> dict[str, float] | None:
    import choix  # loaded on first analysis, like statsmodels

    levels = sorted({a for pair in comparisons for a in pair})
    if len(levels) < 2 or not comparisons:
        return None
    index = {a: i for i, a in enumerate(levels)}
    data = [(index[w], index[lo]) for w, lo in comparisons]
    params = choix.ilsr_pairwise(len(levels), data, alpha=0.01)
    return {f"{a:g}": float(p) for a, p in zip(levels, params, strict=True)}


def analyse(campaign: Campaign) -> dict[str, Any]:
    responses = _responses(campaign)
    comparisons = [r for r in responses if r.question.kind == Question.Kind.COMPARISON]
    rates: dict[tuple[str, str, str, float], list[int]] = defaultdict(lambda: [0, 0, 0])
    for r in comparisons:
        key = (r.question.factor, r.question.pole, r.question.control_kind, r.question.alpha)
        cell = rates[key]
        cell[2] += 1
        if r.chose_generated is not None:
            cell[1] += 1
            cell[0] += int(r.chose_generated)
    rate_rows = []
    for (factor, pole, control, alpha), (k, n, total) in sorted(rates.items()):
        lo, hi = wilson(k, n)
        rate_rows.append(
            {
                "factor": factor,
                "pole": pole,
                "control": control,
                "alpha": alpha,
                "chose_generated": k,
                "decided": n,
                "cannot_tell": total - n,
                "rate": (k / n) if n else None,
                "ci95": [lo, hi],
            }
        )
    fits = {}
    for control in ("high", "low"):
        rows = [
            r
            for r in comparisons
            if r.question.control_kind == control and r.chose_generated is not None
        ]
        if rows:
            fits[control] = _logistic(
                np.array([r.question.alpha for r in rows]),
                np.array([int(bool(r.chose_generated)) for r in rows]),
            )
    decided = sum(r.chose_generated is not None for r in comparisons)
    bt_pairs = []
    for r in comparisons:
        if r.chose_generated is None:
            continue
        gen, ctl = r.question.alpha, 1.0 if r.question.control_kind == "high" else 0.0
        bt_pairs.append((gen, ctl) if r.chose_generated else (ctl, gen))
    return {
        "campaign": campaign.pk,
        "responses": len(responses),
        # Answers to comparison questions, and how they split: a decided answer (one side
        # chosen) is one pair for the rates, fits and Bradley-Terry; "cannot tell" is none.
        "comparisons": len(comparisons),
        "decided": decided,
        "cannot_tell": len(comparisons) - decided,
        "rates": rate_rows,
        "psychometric": fits,
        "bradley_terry": _bradley_terry(bt_pairs),
        "experts": _per_expert(responses),
        "agreement": _agreement(comparisons),
        "new_quality_reports": sum(r.new_quality for r in responses),
    }


def _per_expert(responses: list[Response]) -> list[dict[str, Any]]:
    by_expert: dict[str, list[Response]] = defaultdict(list)
    for r in responses:
        by_expert[r.expert.username].append(r)
    out = []
    for name, rows in sorted(by_expert.items()):
        checks = [r for r in rows if r.question.kind != Question.Kind.COMPARISON]
        passed = sum(
            (r.choice == Response.Choice.CANNOT_TELL)
            if r.question.kind == Question.Kind.IDENTICAL
            else bool(r.chose_generated)
            for r in checks
        )
        repeats: dict[tuple[int, float, str], list[bool | None]] = defaultdict(list)
        for r in rows:
            if r.question.kind == Question.Kind.COMPARISON:
                q = r.question
                repeats[(q.segment_id, q.alpha, q.control_kind)].append(r.chose_generated)
        groups = [v for v in repeats.values() if len(v) > 1]
        consistent = sum(len(set(v)) == 1 for v in groups)
        times = [r.response_ms for r in rows if r.response_ms is not None]
        out.append(
            {
                "expert": name,
                "answered": len(rows),
                "attention_checks": len(checks),
                "attention_passed": passed,
                "repeated_items": len(groups),
                "repeated_consistent": consistent,
                "median_response_ms": float(np.median(times)) if times else None,
            }
        )
    return out


def _agreement(comparisons: list[Response]) -> dict[str, Any]:
    """Krippendorff's alpha (nominal: generated, control, cannot tell) over the comparison
    items two or more experts answered, the only ones alpha can use. ``items`` and
    ``experts`` count those items and the experts who answered at least one of them;
    ``items_answered`` counts every item anyone answered."""
    by_item: dict[int, dict[str, Response]] = defaultdict(dict)
    for r in comparisons:
        by_item[r.question_id][r.expert.username] = r
    shared = sorted(q for q, answers in by_item.items() if len(answers) >= 2)
    experts = sorted({e for q in shared for e in by_item[q]})
    out: dict[str, Any] = {
        "experts": len(experts),
        "items": len(shared),
        "items_answered": len(by_item),
        "krippendorff_alpha": None,
    }
    if len(experts) < 2 or not shared:
        return out
    col = {q: i for i, q in enumerate(shared)}
    row = {e: i for i, e in enumerate(experts)}
    data = np.full((len(experts), len(shared)), np.nan)
    for q in shared:
        for name, r in by_item[q].items():
            data[row[name], col[q]] = {True: 1.0, False: 0.0, None: 2.0}[r.chose_generated]
    out["krippendorff_alpha"] = krippendorff_alpha(data, "nominal")
    return out


def responses_csv(campaign: Campaign) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(
        [
            "response",
            "question",
            "kind",
            "segment",
            "factor",
            "pole",
            "alpha",
            "control",
            "expert",
            "choice",
            "chose_generated",
            "response_ms",
            "new_quality",
            "note",
            "created_at",
        ]
    )
    for r in _responses(campaign):
        q = r.question
        row = [
            r.pk,
            q.pk,
            q.kind,
            q.segment.name,
            q.factor,
            q.pole,
            q.alpha,
            q.control_kind,
            r.expert.username,
            r.choice,
            "" if r.chose_generated is None else int(r.chose_generated),
            "" if r.response_ms is None else r.response_ms,  # 0 ms is a time, not a blank
            int(r.new_quality),
            r.note,
            r.created_at.isoformat(),
        ]
        writer.writerow([csvsafe.cell(v) for v in row])
    return buf.getvalue()
