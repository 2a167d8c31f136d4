"""Gwet's AC1/AC2 beside Krippendorff's alpha and rwg: hand-computed tables and the paradox
of ratings that crowd one pole (laban.selectors, the annotate page and the dashboard)."""

from __future__ import annotations

import numpy as np
import pytest

from laban.selectors import (
    EFFORT_SCALE,
    agreement_weights,
    gwet_ac,
    gwet_ac1_states,
    gwet_ac2,
    krippendorff_alpha,
)

from .conftest import expert_client

nan = np.nan

#: Three raters (rows), four units (columns), categories -1, 0, 1; rater 3 skips unit 3.
TABLE = np.array(
    [
        [1, 1, 0, -1],
        [1, 1, 0, 0],
        [1, 0, nan, 1],
    ]
)
THREE = np.array([-1.0, 0.0, 1.0])


def test_ac2_with_quadratic_weights_matches_the_hand_computation():
    """Counts r_ik per unit (categories -1, 0, 1) and r_i:
    u1 (0, 0, 3) r=3; u2 (0, 1, 2) r=3; u3 (0, 2, 0) r=2; u4 (1, 1, 1) r=3.
    Quadratic weights on a range of 2: 1 same, 1 - (1/2)² = 0.75 adjacent, 0 opposite.
    r*_ik = Σ_l w_kl r_il, and per unit Σ_k r_ik (r*_ik - 1) / (r_i (r_i - 1)):
    u1: 3·2 / 6 = 1
    u2: r*_0 = 1 + 2·0.75 = 2.5, r*_1 = 0.75 + 2 = 2.75: (1·1.5 + 2·1.75) / 6 = 5/6
    u3: 2·1 / 2 = 1
    u4: r* = (1.75, 2.5, 1.75): (0.75 + 1.5 + 0.75) / 6 = 1/2
    p_a = (1 + 5/6 + 1 + 1/2) / 4 = 5/6.
    π = mean of r_ik / r_i = ((0+0+0+1/3), (0+1/3+1+1/3), (1+2/3+0+1/3)) / 4 = (1, 5, 6)/12;
    Σ π(1 - π) = (11 + 35 + 36) / 144 = 82/144; T_w = 3 + 4·0.75 = 6, q(q-1) = 6:
    p_e = 82/144 = 41/72.  AC2 = (5/6 - 41/72) / (1 - 41/72) = 19/31."""
    assert gwet_ac(TABLE, THREE, "quadratic") == pytest.approx(19 / 31, abs=1e-12)


def test_ac2_with_linear_weights_and_ac1_match_the_hand_computation():
    """Linear weights: 0.5 adjacent, so T_w = 5 and T_w / (q(q-1)) = 5/6.
    u1 1; u2 r* = (·, 2, 2.5): (1 + 2·1.5) / 6 = 2/3; u3 1; u4 r* = (1.5, 2, 1.5): 2/6 = 1/3.
    p_a = 3/4, p_e = 5/6 · 82/144 = 205/432: AC2 = (324 - 205) / (432 - 205) = 119/227.
    AC1 (identity weights, T_w = 3, factor 1/2): p_a = (1 + 2/6 + 1 + 0) / 4 = 7/12,
    p_e = 41/144: AC1 = (84 - 41) / (144 - 41) = 43/103."""
    assert gwet_ac(TABLE, THREE, "linear") == pytest.approx(119 / 227, abs=1e-12)
    assert gwet_ac(TABLE, THREE, "identity") == pytest.approx(43 / 103, abs=1e-12)


def test_the_effort_scale_has_41_points_and_its_chance_factor_in_closed_form():
    """For q equally spaced categories with quadratic weights, Σ_kl (k - l)² = q²(q² - 1)/6,
    so T_w = q² (1 - (q + 1) / (6 (q - 1))); for q = 41: 1681 · (1 - 42/240) = 1386.825 and
    T_w / (q (q - 1)) = 1386.825 / 1640 = 0.845625."""
    assert EFFORT_SCALE.size == 41 and EFFORT_SCALE[0] == -1 and EFFORT_SCALE[-1] == 1
    w = agreement_weights(EFFORT_SCALE, "quadratic")
    assert w.sum() == pytest.approx(1386.825)
    assert w.sum() / (41 * 40) == pytest.approx(0.845625)
    # A value off the grid counts for the nearest point: 0.51 and 0.5 agree exactly.
    assert gwet_ac2(np.array([[0.51, -0.5], [0.5, -0.49]])) == pytest.approx(1.0)


def test_ac_is_undefined_without_a_unit_two_raters_rate():
    assert gwet_ac2(np.array([[0.5, nan], [nan, 0.5]])) is None
    assert gwet_ac2(np.array([[0.5, 0.2]])) is None  # one rater
    assert gwet_ac1_states(np.full((2, 3), nan)) is None
    with pytest.raises(ValueError, match="unknown weights"):
        agreement_weights(THREE, "cubic")  # type: ignore[arg-type]


def test_perfect_agreement_on_one_value_is_one_for_every_statistic():
    data = np.full((3, 5), 0.75)
    assert gwet_ac2(data) == 1.0 and krippendorff_alpha(data) == 1.0
    assert gwet_ac1_states(np.zeros((2, 4))) == 1.0


def test_ratings_that_crowd_one_pole_make_alpha_paradoxical_but_not_ac2():
    """Three experts rate Space "Direct" throughout (0.6 to 1.0), in three spans: alpha's
    expected disagreement comes from the same crowded values, so it is negative, while AC2
    (chance agreement small when ratings concentrate) stays high."""
    spans = np.array([[0.9, 0.6, 0.8], [0.7, 1.0, 0.9], [1.0, 0.8, 0.6]]).repeat(5, axis=1)
    alpha = krippendorff_alpha(spans)
    assert alpha is not None and alpha < 0
    ac2 = gwet_ac2(spans)
    assert ac2 is not None and ac2 > 0.9


def annotate(client, take, start, end, **values):
    span = {"take": take.pk, "start_frame": start, "end_frame": end, "body_region": "whole_body"}
    response = client.post("/api/annotations/", {**span, **values})
    assert response.status_code == 201, response.json()


@pytest.mark.django_db
def test_the_api_and_the_dashboard_report_ac2_beside_alpha_and_rwg(take, researcher):
    """The paradox through the API: three experts all rate Space Direct in three spans of the
    60-frame take. Alpha is negative, rwg (their mean values 0.77, 0.87, 0.8) and AC2 are high,
    and the dashboard shows the same three numbers. States: two of three agree on one
    frame range, AC1 beside nominal alpha."""
    spans = ((0, 20), (20, 40), (40, 60))
    values = {"ann": (0.9, 0.6, 0.8), "bob": (0.7, 1.0, 0.9), "cy": (1.0, 0.8, 0.6)}
    for name, row in values.items():
        client = expert_client(name)
        for (start, end), v in zip(spans, row, strict=True):
            state = "awake" if name != "cy" else "dream"
            annotate(client, take, start, end, space=v, state_drive=state)
    report = researcher.get(f"/api/takes/{take.pk}/agreement/").json()
    space = report["segments"][0]["factors"]["space"]
    assert space["alpha"] < 0
    means = [np.mean(v) for v in values.values()]
    assert space["rwg"] == pytest.approx(1 - np.var(means, ddof=1) * 3) and space["rwg"] > 0.9
    data = np.array(list(values.values())).repeat(20, axis=1)
    assert space["ac2"] == pytest.approx(gwet_ac2(data)) and space["ac2"] > 0.9
    states = report["segments"][0]["state_drive"]
    # Per frame two "awake" and one "dream": p_a = 2/6 = 1/3 everywhere; π = (2/3, 1/3) over
    # two of ten categories: p_e = 10/90 · (2/9 + 2/9) = 4/81; AC1 = (1/3 - 4/81)/(77/81).
    assert states["ac1"] == pytest.approx((27 - 4) / 77)
    assert "alpha_nominal" in states and "fleiss_kappa" in states
    (row,) = researcher.get("/api/dashboard/").json()["agreement"]
    assert row["ac2"]["space"] == pytest.approx(space["ac2"])
    assert row["alpha"]["space"] == pytest.approx(space["alpha"])
    assert row["rwg"]["space"] == pytest.approx(space["rwg"])
    assert set(row["ac2"]) == {"space", "weight", "time", "flow"}
