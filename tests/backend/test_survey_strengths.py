"""Bradley-Terry strengths with ties (Davidson 1970), their intervals and the per-expert effect.

The fitter is checked against a closed form (two levels), against choix on tie-free data and
against an independent maximum-likelihood fit with ties; the intervals against the truth of
simulated campaigns; the leave-one-expert-out check against a campaign one expert decides.
"""

from __future__ import annotations

import choix
import numpy as np
import pytest
from scipy import optimize

from surveys import analysis
from surveys.analysis import davidson_fit, expert_effects, logistic_slope
from surveys.models import Question, Response


def test_two_levels_have_the_closed_form_of_the_multinomial():
    """With two levels the model is saturated: P(A) = W/n, P(B) = L/n, P(tie) = T/n, so
    s_A - s_B = log(W / L) and nu = T / sqrt(W L)."""
    wins = np.array([[0.0, 6.0], [2.0, 0.0]])
    ties = np.array([[0.0, 4.0], [0.0, 0.0]])
    fit = davidson_fit(wins, ties, penalty=0.0)
    s = fit["strengths"]
    assert s[0] - s[1] == pytest.approx(np.log(3.0), abs=1e-5)
    assert s.sum() == pytest.approx(0.0, abs=1e-12)
    assert fit["nu"] == pytest.approx(4 / np.sqrt(12), rel=1e-5)


def random_comparisons(rng, levels: int, n: int) -> list[tuple[int, int, int]]:
    """(i, j, outcome): 1 i won, -1 j won, 0 tie, from a known Davidson model."""
    truth = np.linspace(-1.2, 1.2, levels)
    nu = 0.6
    out = []
    for _ in range(n):
        i, j = rng.choice(levels, 2, replace=False)
        a, b, t = np.exp(truth[i]), np.exp(truth[j]), nu * np.exp((truth[i] + truth[j]) / 2)
        out.append((i, j, int(rng.choice([1, -1, 0], p=np.array([a, b, t]) / (a + b + t)))))
    return out


def counts(comparisons, levels: int, ties_as_ties: bool = True):
    wins = np.zeros((levels, levels))
    ties = np.zeros((levels, levels))
    for i, j, outcome in comparisons:
        if outcome == 1:
            wins[i, j] += 1
        elif outcome == -1:
            wins[j, i] += 1
        else:
            ties[i, j] += 1
    return wins, ties


def test_without_ties_it_is_choix_bradley_terry_with_the_same_penalty():
    rng = np.random.default_rng(3)
    decided = [c for c in random_comparisons(rng, 5, 400) if c[2] != 0]
    wins, ties = counts(decided, 5)
    fit = davidson_fit(wins, ties, penalty=0.01)
    data = [(i, j) if outcome == 1 else (j, i) for i, j, outcome in decided]
    reference = choix.opt_pairwise(5, data, alpha=0.01)
    assert fit["nu"] == 0.0
    np.testing.assert_allclose(fit["strengths"], reference, atol=1e-4)
    # ILSR (another algorithm, its own regularisation) lands on nearly the same strengths.
    np.testing.assert_allclose(
        fit["strengths"], choix.ilsr_pairwise(5, data, alpha=1e-6), atol=0.02
    )


def test_with_ties_it_matches_an_independent_maximum_likelihood_fit():
    """Written from the model's probabilities directly (level 0 fixed at 0, no logs of sums,
    Nelder-Mead): nothing shared with the fitter but the model."""
    rng = np.random.default_rng(7)
    comparisons = random_comparisons(rng, 4, 600)
    wins, ties = counts(comparisons, 4)
    assert ties.sum() > 50

    def negative_log_likelihood(theta):
        s = np.concatenate([[0.0], theta[:3]])
        nu = np.exp(theta[3])
        total = 0.0
        for i, j, outcome in comparisons:
            a, b, t = np.exp(s[i]), np.exp(s[j]), nu * np.sqrt(np.exp(s[i]) * np.exp(s[j]))
            total -= np.log({1: a, -1: b, 0: t}[outcome] / (a + b + t))
        return total

    reference = optimize.minimize(
        negative_log_likelihood,
        np.zeros(4),
        method="Nelder-Mead",
        options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 20_000},
    )
    expected = np.concatenate([[0.0], reference.x[:3]])
    fit = davidson_fit(wins, ties, penalty=0.0)
    np.testing.assert_allclose(fit["strengths"], expected - expected.mean(), atol=1e-3)
    assert fit["nu"] == pytest.approx(np.exp(reference.x[3]), rel=1e-3)


def test_ties_are_not_the_same_as_dropping_them():
    """Two levels with the same decided answers: many ties pull nu up and leave the win odds."""
    wins = np.array([[0.0, 8.0], [4.0, 0.0]])
    none = davidson_fit(wins, np.zeros((2, 2)), penalty=0.0)
    many = davidson_fit(wins, np.array([[0.0, 30.0], [0.0, 0.0]]), penalty=0.0)
    gap = np.diff(none["strengths"])[0]
    assert np.diff(many["strengths"])[0] == pytest.approx(gap, abs=1e-5)  # log(8 / 4)
    assert (none["nu"], many["nu"]) == (0.0, pytest.approx(30 / np.sqrt(32), rel=1e-5))


def fake_comparison(expert: str, alpha: float, control: str, outcome: int | None) -> Response:
    """An unsaved answer: what the analysis reads from one (its question's alpha and control,
    and whether the generated side was chosen; None is "cannot tell")."""
    response = Response(
        question=Question(alpha=alpha, control_kind=control, kind=Question.Kind.COMPARISON),
        chose_generated=outcome,
        choice=Response.Choice.CANNOT_TELL if outcome is None else Response.Choice.LEFT,
    )
    return response


ALPHAS = (-1.0, 0.5, 2.0)
TRUTH = {-1.0: -1.0, 0.0: -0.4, 0.5: 0.1, 1.0: 0.5, 2.0: 0.8}  # log-strength per alpha level


def simulated_campaign(rng, experts: int, per_pair: int, nu: float = 0.5, spread: float = 0.0):
    """Each expert answers every (alpha, control) pair ``per_pair`` times from the Davidson
    model, their strengths moved by ``spread`` (an expert's own habit)."""
    by_expert: dict[str, list[Response]] = {}
    for e in range(experts):
        own = {a: s + spread * rng.normal() for a, s in TRUTH.items()}
        rows = []
        for alpha in ALPHAS:
            for control, c_alpha in (("high", 1.0), ("low", 0.0)):
                for _ in range(per_pair):
                    a, b = np.exp(own[alpha]), np.exp(own[c_alpha])
                    t = nu * np.sqrt(a * b)
                    pick = rng.choice(3, p=np.array([a, b, t]) / (a + b + t))
                    outcome = {0: True, 1: False, 2: None}[int(pick)]
                    rows.append(fake_comparison(f"e{e}", alpha, control, outcome))
        by_expert[f"e{e}"] = rows
    return by_expert


def test_the_intervals_cover_the_true_strengths(monkeypatch):
    """Simulated campaigns from known strengths: the 95% intervals (bootstrap over experts and
    observed information) hold the truth about 95% of the time, not far less."""
    monkeypatch.setattr(analysis, "BOOTSTRAP_RESAMPLES", 120)
    rng = np.random.default_rng(11)
    truth = np.array([TRUTH[a] for a in sorted(TRUTH)])
    truth = truth - truth.mean()
    covered = {"ci95": 0, "wald_ci95": 0}
    cells = 0
    for _ in range(16):
        result = analysis._strengths(simulated_campaign(rng, experts=10, per_pair=4))
        assert result is not None and [lv["alpha"] for lv in result["levels"]] == sorted(TRUTH)
        for level, true in zip(result["levels"], truth, strict=True):
            cells += 1
            for key in covered:
                lo, hi = level[key]
                covered[key] += lo <= true <= hi
            lo, hi = level["wald_ci95"]
            assert lo < level["strength"] < hi
    assert covered["ci95"] / cells >= 0.85, covered
    assert covered["wald_ci95"] / cells >= 0.85, covered


def test_the_bootstrap_resamples_experts_so_one_experts_habits_widen_it(monkeypatch):
    """Experts who disagree among themselves (each their own strengths) give wider bootstrap
    intervals than the answer-level Wald intervals, which take every answer as independent."""
    monkeypatch.setattr(analysis, "BOOTSTRAP_RESAMPLES", 150)
    rng = np.random.default_rng(5)
    result = analysis._strengths(simulated_campaign(rng, experts=8, per_pair=12, spread=0.8))
    assert result is not None
    boot = np.mean([np.diff(lv["ci95"])[0] for lv in result["levels"]])
    wald = np.mean([np.diff(lv["wald_ci95"])[0] for lv in result["levels"]])
    assert boot > 1.3 * wald
    # fixed seed: the same answers give the same intervals
    again = analysis._strengths(
        simulated_campaign(np.random.default_rng(5), experts=8, per_pair=12, spread=0.8)
    )
    assert again is not None and again["levels"] == result["levels"]


def test_the_newton_slope_is_statsmodels_maximum_likelihood():
    rng = np.random.default_rng(2)
    alpha = rng.choice([-1.0, -0.5, 0.0, 0.5, 1.5, 2.0], 80)
    y = (rng.random(80) < 1 / (1 + np.exp(-(0.3 + 1.1 * alpha)))).astype(int)
    fast = logistic_slope(alpha, y)
    reference = analysis._logistic(alpha, y)
    assert fast is not None and reference is not None and fast["converged"]
    assert fast["slope"] == pytest.approx(reference["slope"], rel=1e-6)
    np.testing.assert_allclose(fast["slope_ci95"], reference["slope_ci95"], rtol=1e-5)


def one_expert_decides(rng) -> dict[str, list[Response]]:
    """Three experts who see the quality grow with alpha (20 answers each) and one who answers
    far more (240) the other way round: the full data follow the fourth."""
    by_expert: dict[str, list[Response]] = {}
    for name in ("a", "b", "c"):
        rows = []
        for alpha in ALPHAS:
            for _ in range(7):
                p = 1 / (1 + np.exp(-2.5 * (alpha - 0.5)))
                rows.append(fake_comparison(name, alpha, "high", bool(rng.random() < p)))
        by_expert[name] = rows
    by_expert["d"] = [
        fake_comparison("d", alpha, "high", bool(rng.random() < (0.9 if alpha < 0 else 0.1)))
        for alpha in ALPHAS
        for _ in range(80)
    ]
    return by_expert


def test_leaving_out_the_expert_who_decides_the_result_is_flagged():
    by_expert = one_expert_decides(np.random.default_rng(4))
    effects = expert_effects(by_expert, analysis._strengths(by_expert))
    assert effects["flagged"] == ["d"]
    rows = {r["expert"]: r for r in effects["rows"]}
    assert rows["d"]["slopes"]["high"]["trend"] == "increasing"
    assert "high control slope decreasing → increasing" in rows["d"]["changes"]
    assert rows["d"]["strongest_alpha"] == 2.0
    assert any(c.startswith("strongest alpha -1 → 2") for c in rows["d"]["changes"])
    # d moves the strengths most; the others change no conclusion
    assert rows["d"]["max_strength_shift"] > max(rows[n]["max_strength_shift"] for n in "abc")
    assert all(not rows[n]["flagged"] and rows[n]["changes"] == [] for n in "abc")
    assert rows["a"]["slopes"]["high"]["shift"] == pytest.approx(
        rows["a"]["slopes"]["high"]["slope"]
        - logistic_slope(
            np.array([r.question.alpha for n in "abcd" for r in by_expert[n]]),
            np.array([int(r.chose_generated) for n in "abcd" for r in by_expert[n]]),
        )["slope"]
    )


def test_one_expert_has_no_leave_one_out_and_no_bootstrap():
    by_expert = {"a": one_expert_decides(np.random.default_rng(1))["a"]}
    strengths = analysis._strengths(by_expert)
    assert strengths is not None and strengths["bootstrap_resamples"] == 0
    assert all(lv["ci95"] is None and lv["wald_ci95"] is not None for lv in strengths["levels"])
    effects = expert_effects(by_expert, strengths)
    assert effects["rows"] == [] and "two or more experts" in effects["note"]


def test_levels_drawn_level_make_no_strongest_alpha_to_overturn():
    """Levels with the same wins + half their ties come out equal (Davidson's sufficient
    statistic); which of them argmax picks is rounding, not a conclusion an expert changes."""
    assert analysis._leader(np.array([0.25, 0.25 + 1e-6, -0.5])) is None
    assert analysis._leader(np.array([0.3, 0.1, -0.4])) == 0
    # against level 1, twelve answers each: 6 wins, 4 losses, 2 ties and 5, 3, 4 (6 + 1 = 5 + 2)
    wins = np.array([[0.0, 6.0, 0.0], [4.0, 0.0, 3.0], [0.0, 5.0, 0.0]])
    ties = np.array([[0.0, 2.0, 0.0], [0.0, 0.0, 0.0], [0.0, 4.0, 0.0]])
    fit = davidson_fit(wins, ties)
    assert fit["strengths"][0] == pytest.approx(fit["strengths"][2], abs=1e-4)
