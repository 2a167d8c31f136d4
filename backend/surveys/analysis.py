"""Analysis of a campaign's responses (7.5).

* choice rate of the generated motion over the control per factor, control and alpha, with a
  Wilson 95% interval (decided answers: "cannot tell" is counted beside them, not in the rate);
* Bradley-Terry strengths of the alpha levels, where each comparison answer is one comparison
  of two alpha levels (the control is alpha 0 or 1) and a "cannot tell" answer is a **tie**:
  Davidson's (1970) model with ties (:func:`davidson_fit`), with 95% intervals from a bootstrap
  over experts and from the observed information;
* a logistic psychometric fit of P(generated chosen) on alpha per control (decided answers), and
  a likelihood-ratio test of linearity (adding alpha^2);
* per expert: attention checks passed, consistency over repeated items, answer counts and median
  response time; a leave-one-expert-out check of how much each expert moves the strengths and
  the slopes (:func:`expert_effects`); inter-expert agreement as Krippendorff's alpha (nominal)
  over the items.

Why Davidson and not Rao-Kupper (1967): Davidson keeps Bradley-Terry's win odds exactly,
P(i beats j) / P(j beats i) = pi_i / pi_j, so the strengths mean what they mean without ties
and the tie-free case is plain Bradley-Terry (nu = 0); a tie is most likely between equal
strengths, and nu itself reads as P(tie) / P(win) for two equal levels. Rao-Kupper's threshold
theta changes the win odds of unequal levels as ties grow more common, so its strengths are not
comparable with a tie-free fit. Both are named in choix; the fit here is our own (ties are
not duplicated wins), and the tests check it against ``choix.opt_pairwise`` on tie-free data
and against an independent maximum-likelihood fit with ties.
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
from laban.selectors import gwet_ac, krippendorff_alpha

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


#: Ridge on the log-strengths, ``penalty * sum(s ** 2)`` as choix writes it: without it a level
#: that won every comparison would have an infinite strength (no maximum of the likelihood).
BT_PENALTY = 0.01
#: Bootstrap over experts: resamples and the fixed seed (the same answers give the same intervals).
BOOTSTRAP_RESAMPLES = 300
BOOTSTRAP_SEED = 20261222
_Z95 = 1.959964
_LOG_NU_BOUNDS = (-20.0, 12.0)  # log nu: all ties (or none in a resample) stay finite


def davidson_fit(
    wins: np.ndarray,
    ties: np.ndarray,
    *,
    penalty: float = BT_PENALTY,
    start: np.ndarray | None = None,
    information: bool = False,
) -> dict[str, Any]:
    """Davidson's (1970) Bradley-Terry model with ties, by (penalised) maximum likelihood.

    For levels i and j with log-strengths s_i, s_j and tie parameter nu >= 0::

        P(i beats j) = e^s_i / D,  P(tie) = nu e^((s_i + s_j) / 2) / D,
        D = e^s_i + e^s_j + nu e^((s_i + s_j) / 2)

    Parameters
    ----------
    wins : (K, K) array
        ``wins[i, j]``: how often level i was chosen over level j.
    ties : (K, K) array
        ``ties[i, j]``: "cannot tell" answers between i and j (either triangle, summed).
    penalty : float
        ``penalty * sum(s ** 2)`` is added to the negative log-likelihood (choix's convention).
    start : (K + 1,) array, optional
        Starting log-strengths and log nu (a bootstrap starts from the full fit).
    information : bool
        Also return ``cov``: the inverse observed information of the penalised likelihood in
        (centred log-strengths, log nu), for Wald intervals.

    Returns
    -------
    dict with ``strengths`` (log-strengths, centred to mean 0, as choix returns them), ``nu``
    (0 when there are no ties), ``x`` (the optimum, for warm starts), ``converged`` and
    optionally ``cov``.
    """
    from scipy import optimize

    wins = np.asarray(wins, dtype=float)
    ties = np.asarray(ties, dtype=float)
    if wins.ndim != 2 or wins.shape[0] != wins.shape[1] or ties.shape != wins.shape:
        raise ValueError(f"wins and ties must be square and alike, got {wins.shape}, {ties.shape}")
    k = wins.shape[0]
    tie_sym = ties + ties.T
    total = wins + wins.T + tie_sym
    rows, cols = np.nonzero(np.triu(total, 1) > 0)
    w1, w2, tt = wins[rows, cols], wins[cols, rows], tie_sym[rows, cols]
    n = w1 + w2 + tt
    has_ties = bool(tt.sum() > 0)

    def unpack(x: np.ndarray) -> tuple[np.ndarray, float]:
        return x[:k], (x[k] if has_ties else -np.inf)

    def objective(x: np.ndarray) -> tuple[float, np.ndarray]:
        s, log_nu = unpack(x)
        a, b = s[rows], s[cols]
        mid = (a + b) / 2
        log_d = np.logaddexp(a, b)
        if has_ties:
            log_d = np.logaddexp(log_d, log_nu + mid)
        ll = np.sum(w1 * a + w2 * b - n * log_d)
        grad = 2 * penalty * s
        pa, pb = np.exp(a - log_d), np.exp(b - log_d)
        pt = np.exp(log_nu + mid - log_d) if has_ties else np.zeros_like(pa)
        if has_ties:
            ll += np.sum(tt * (log_nu + mid))
        np.add.at(grad, rows, -(w1 + tt / 2 - n * (pa + pt / 2)))
        np.add.at(grad, cols, -(w2 + tt / 2 - n * (pb + pt / 2)))
        value = -ll + penalty * float(np.sum(s**2))
        if not has_ties:
            return value, grad
        return value, np.append(grad, -(tt.sum() - np.sum(n * pt)))

    size = k + 1 if has_ties else k
    x0 = np.zeros(size)
    if start is not None and len(start) == k + 1:
        x0[:k] = start[:k]
        if has_ties:
            x0[k] = start[k] if np.isfinite(start[k]) else 0.0
    bounds = [(None, None)] * k + ([_LOG_NU_BOUNDS] if has_ties else [])
    result = optimize.minimize(
        objective, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 500}
    )
    s, log_nu = unpack(result.x)
    centred = s - s.mean()
    out: dict[str, Any] = {
        "strengths": centred,
        "nu": float(np.exp(log_nu)) if has_ties else 0.0,
        "x": np.append(centred, log_nu),
        "converged": bool(result.success),
    }
    if information:
        out["cov"] = _inverse_information(lambda x: objective(x)[1], result.x, k)
    return out


def _inverse_information(gradient: Any, x: np.ndarray, k: int) -> np.ndarray | None:
    """Inverse Hessian (central differences of the exact gradient), the strengths centred."""
    step = 1e-5
    size = x.size
    hess = np.empty((size, size))
    for i in range(size):
        e = np.zeros(size)
        e[i] = step
        hess[:, i] = (gradient(x + e) - gradient(x - e)) / (2 * step)
    hess = (hess + hess.T) / 2
    try:
        cov = np.linalg.inv(hess)
    except np.linalg.LinAlgError:
        return None
    centre = np.eye(size)
    centre[:k, :k] -= 1.0 / k
    return centre @ cov @ centre.T


def _levels(responses: list[Response]) -> list[float]:
    return sorted({a for r in responses for a in _pair(r)})


def _pair(r: Response) -> tuple[float, float]:
    """(generated alpha, control alpha) of a comparison answer."""
    return r.question.alpha, 1.0 if r.question.control_kind == "high" else 0.0


def _count_tensors(
    by_expert: dict[str, list[Response]], levels: list[float]
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Per expert, (K, K) counts of wins (row chosen over column) and ties."""
    index = {a: i for i, a in enumerate(levels)}
    names = sorted(by_expert)
    wins = np.zeros((len(names), len(levels), len(levels)))
    ties = np.zeros_like(wins)
    for e, name in enumerate(names):
        for r in by_expert[name]:
            gen, ctl = (index[a] for a in _pair(r))
            if gen == ctl:
                continue  # a clip against its own level compares nothing
            if r.chose_generated is None:
                ties[e, gen, ctl] += 1
            elif r.chose_generated:
                wins[e, gen, ctl] += 1
            else:
                wins[e, ctl, gen] += 1
    return names, wins, ties


def _strengths(by_expert: dict[str, list[Response]]) -> dict[str, Any] | None:
    """Davidson strengths per alpha level with both kinds of 95% interval, and nu."""
    levels = _levels([r for rows in by_expert.values() for r in rows])
    if len(levels) < 2:
        return None
    names, wins, ties = _count_tensors(by_expert, levels)
    w, t = wins.sum(axis=0), ties.sum(axis=0)
    fit = davidson_fit(w, t, information=True)
    k = len(levels)
    cov = fit["cov"]
    se = np.sqrt(np.clip(np.diag(cov), 0, None)) if cov is not None else None
    boot = _bootstrap(wins, ties, fit["x"]) if len(names) >= 2 else None
    rows = []
    for i, a in enumerate(levels):
        s = float(fit["strengths"][i])
        rows.append(
            {
                "alpha": a,
                "strength": s,
                "ci95": None if boot is None else [float(v) for v in boot["ci"][:, i]],
                "se": None if se is None else float(se[i]),
                "wald_ci95": None if se is None else [s - _Z95 * se[i], s + _Z95 * se[i]],
                "wins": int(w[i].sum()),
                "losses": int(w[:, i].sum()),
                "ties": int(t[i].sum() + t[:, i].sum()),
            }
        )
    nu = fit["nu"]
    nu_wald = None
    if se is not None and nu > 0:
        nu_wald = [float(nu * np.exp(-_Z95 * se[k])), float(nu * np.exp(_Z95 * se[k]))]
    return {
        "model": "davidson",
        "levels": rows,
        "tie_parameter": nu,
        "tie_parameter_ci95": None if boot is None else [float(v) for v in boot["nu_ci"]],
        "tie_parameter_wald_ci95": nu_wald,
        "comparisons": int(w.sum() + t.sum()),
        "ties": int(t.sum()),
        "penalty": BT_PENALTY,
        "converged": fit["converged"],
        "experts": len(names),
        "interval": (
            f"ci95: percentile bootstrap over experts (whole experts resampled, "
            f"{BOOTSTRAP_RESAMPLES} resamples, seed {BOOTSTRAP_SEED}); wald_ci95: observed "
            "information of the penalised likelihood (answers taken as independent)"
        ),
        "bootstrap_resamples": BOOTSTRAP_RESAMPLES if boot is not None else 0,
        "_fit": fit,
        "_levels": levels,
        "_counts": (names, wins, ties),
    }


def _bootstrap(wins: np.ndarray, ties: np.ndarray, start: np.ndarray) -> dict[str, np.ndarray]:
    """Resample whole experts with replacement: an expert's answers are not independent of one
    another (one expert's bias moves all of them), so intervals over answers would be too
    narrow."""
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    experts = wins.shape[0]
    strengths, nus = [], []
    for _ in range(BOOTSTRAP_RESAMPLES):
        weight = np.bincount(rng.integers(0, experts, experts), minlength=experts)
        fit = davidson_fit(
            np.tensordot(weight, wins, axes=1), np.tensordot(weight, ties, axes=1), start=start
        )
        strengths.append(fit["strengths"])
        nus.append(fit["nu"])
    return {
        "ci": np.percentile(np.array(strengths), [2.5, 97.5], axis=0),
        "nu_ci": np.percentile(np.array(nus), [2.5, 97.5]),
    }


def logistic_slope(alpha: np.ndarray, y: np.ndarray) -> dict[str, Any] | None:
    """The psychometric slope by Newton's method (the same maximum likelihood as
    :func:`_logistic`'s statsmodels fit, at a fraction of its cost: the leave-one-out check
    refits once per expert). ``None`` where :func:`_logistic` reports no fit."""
    alpha, y = np.asarray(alpha, dtype=float), np.asarray(y, dtype=float)
    if y.size < 5 or y.min() == y.max() or np.unique(alpha).size < 3:
        return None
    design = np.column_stack([np.ones_like(alpha), alpha])
    beta = np.zeros(2)
    converged = False
    for _ in range(100):
        p = 1 / (1 + np.exp(-(design @ beta)))
        info = design.T @ (design * (p * (1 - p))[:, None])
        try:
            step = np.linalg.solve(info, design.T @ (y - p))
        except np.linalg.LinAlgError:
            break
        beta = beta + step
        if not np.all(np.isfinite(beta)) or np.abs(beta).max() > 50:
            break  # separated answers: the likelihood has no maximum
        if np.abs(step).max() < 1e-10:
            converged = True
            break
    if not converged:
        return {"slope": None, "slope_ci95": None, "converged": False}
    p = 1 / (1 + np.exp(-(design @ beta)))
    info = design.T @ (design * (p * (1 - p))[:, None])
    se = float(np.sqrt(np.linalg.inv(info)[1, 1]))
    slope = float(beta[1])
    return {"slope": slope, "slope_ci95": [slope - _Z95 * se, slope + _Z95 * se], "converged": True}


#: Log-strengths closer than this are level (the strongest alpha is then no conclusion).
LEAD_TOLERANCE = 1e-3


def _leader(strengths: np.ndarray) -> int | None:
    """The index of the strongest level, or ``None`` when another is level with it."""
    if strengths.size < 2:
        return None
    first, second = np.sort(strengths)[::-1][:2]
    return int(np.argmax(strengths)) if first - second > LEAD_TOLERANCE else None


def _trend(fit: dict[str, Any] | None) -> str | None:
    """The conclusion a slope supports: "increasing", "decreasing" or "flat" (its 95%
    interval holds 0); ``None`` when there is no converged fit to conclude from."""
    if not fit or not fit.get("converged") or fit.get("slope_ci95") is None:
        return None
    lo, hi = fit["slope_ci95"]
    return "increasing" if lo > 0 else "decreasing" if hi < 0 else "flat"


def _slope_data(
    by_expert: dict[str, list[Response]], names: list[str]
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per control, the decided answers as (alpha, chose generated, expert index) arrays."""
    out = {}
    for control in ("high", "low"):
        rows = [
            (r.question.alpha, int(bool(r.chose_generated)), e)
            for e, name in enumerate(names)
            for r in by_expert[name]
            if r.question.control_kind == control and r.chose_generated is not None
        ]
        if rows:
            alpha, y, owner = (np.array(col) for col in zip(*rows, strict=True))
            out[control] = (alpha.astype(float), y, owner)
    return out


def expert_effects(
    by_expert: dict[str, list[Response]], strengths: dict[str, Any] | None
) -> dict[str, Any]:
    """Leave one expert out: refit without each expert and report how far the strengths and
    the psychometric slopes move, and whether a conclusion changes: the strongest alpha level,
    or a slope's trend (increasing / decreasing / flat by its 95% interval)."""
    method = (
        "leave-one-expert-out: strengths (Davidson, as above) and slopes (logistic, decided "
        "answers) refitted without the expert; shifts are the refit minus the full fit"
    )
    out: dict[str, Any] = {"method": method, "rows": [], "flagged": []}
    if len(by_expert) < 2:
        out["note"] = "needs answers from two or more experts"
        return out
    names = sorted(by_expert)
    slope_data = _slope_data(by_expert, names)
    full_slopes = {c: logistic_slope(a, y) for c, (a, y, _) in slope_data.items()}
    full: dict[str, Any] | None = strengths["_fit"] if strengths else None
    if strengths is not None and full is not None:
        levels = strengths["_levels"]
        _, wins, ties = strengths["_counts"]
        total_w, total_t = wins.sum(axis=0), ties.sum(axis=0)
        top = _leader(full["strengths"])
    for e, name in enumerate(names):
        row: dict[str, Any] = {
            "expert": name,
            "comparisons": len(by_expert[name]),
            "max_strength_shift": None,
            "max_shift_alpha": None,
            "strongest_alpha": None,
            "tie_parameter": None,
            "slopes": {},
            "changes": [],
        }
        if full is not None:
            w, t = total_w - wins[e], total_t - ties[e]
            seen = (w + w.T + t + t.T).sum(axis=1) > 0
            if seen.sum() >= 2:
                refit = davidson_fit(w, t, start=full["x"])
                shift = np.where(seen, refit["strengths"] - full["strengths"], 0.0)
                at = int(np.argmax(np.abs(shift)))
                row["max_strength_shift"] = float(abs(shift[at]))
                row["max_shift_alpha"] = levels[at]
                refit_s = np.where(seen, refit["strengths"], -np.inf)
                strongest = int(np.argmax(refit_s))
                row["strongest_alpha"] = levels[strongest]
                row["tie_parameter"] = refit["nu"]
                # Changed only when the full fit's leader is no longer (near) the top: another
                # level drawing level with it is no new conclusion.
                if top is not None and refit_s[top] < refit_s[strongest] - LEAD_TOLERANCE:
                    row["changes"].append(
                        f"strongest alpha {levels[top]:g} → {levels[strongest]:g}"
                    )
            else:
                row["changes"].append("too few levels compared without this expert")
        for control, (alpha, y, owner) in slope_data.items():
            keep = owner != e
            if not keep.any():
                continue
            fit = logistic_slope(alpha[keep], y[keep])
            base = full_slopes.get(control)
            slope = fit["slope"] if fit else None
            base_slope = base["slope"] if base else None
            row["slopes"][control] = {
                "slope": slope,
                "shift": None if slope is None or base_slope is None else slope - base_slope,
                "trend": _trend(fit),
            }
            before, after = _trend(base), _trend(fit)
            if before is not None and after is not None and before != after:
                row["changes"].append(f"{control} control slope {before} → {after}")
        row["flagged"] = bool(row["changes"])
        if row["flagged"]:
            out["flagged"].append(name)
        out["rows"].append(row)
    return out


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
    by_expert: dict[str, list[Response]] = defaultdict(list)
    for r in comparisons:
        by_expert[r.expert.username].append(r)
    strengths = _strengths(by_expert)
    effects = expert_effects(by_expert, strengths)
    if strengths is not None:
        levels = strengths.pop("_levels")
        fit = strengths.pop("_fit")
        strengths.pop("_counts")
        bradley_terry = {f"{a:g}": float(p) for a, p in zip(levels, fit["strengths"], strict=True)}
    else:
        bradley_terry = None
    return {
        "campaign": campaign.pk,
        "responses": len(responses),
        # Answers to comparison questions, and how they split: a decided answer (one side
        # chosen) is one pair for the rates and fits; "cannot tell" is none there, and a tie
        # for the Bradley-Terry strengths (Davidson's model: ``strengths``).
        "comparisons": len(comparisons),
        "decided": decided,
        "cannot_tell": len(comparisons) - decided,
        "rates": rate_rows,
        "psychometric": fits,
        # alpha -> centred log-strength of the Davidson fit (ties included); details, the tie
        # parameter and intervals in "strengths".
        "bradley_terry": bradley_terry,
        "strengths": strengths,
        "expert_effects": effects,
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
    ``items_answered`` counts every item anyone answered. ``gwet_ac1`` (Gwet 2008, the same
    three categories) stands beside alpha: when nearly every answer picks one side, alpha
    falls towards 0 or below although the experts agree, and AC1 does not."""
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
        "gwet_ac1": None,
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
    out["gwet_ac1"] = gwet_ac(data, np.arange(3.0), "identity")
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
