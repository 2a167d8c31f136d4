"""The survey analysis headline figures on a fixture with known counts.

Two experts, 27 comparison items: both answer items 0-10 (11 shared), one also 11-18 and the
other 19-26 (27 answered by either), 38 comparison answers of which 7 are "cannot tell" (31
decided), plus one attention check.
"""

from __future__ import annotations

import krippendorff
import numpy as np
import pytest

from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from surveys.analysis import analyse
from surveys.models import Campaign, Clip, Question, Response, SurveySegment

from .conftest import make_user

pytestmark = pytest.mark.django_db

SHARED = range(0, 11)
ONLY_A = range(11, 19)
ONLY_B = range(19, 27)
# (expert, item) answered "cannot tell": 7 of the 38 comparison answers.
CANNOT_TELL = {("a", 0), ("b", 0), ("a", 3), ("b", 5), ("a", 12), ("b", 20), ("b", 26)}


def choice_of(expert: str, item: int) -> bool | None:
    if (expert, item) in CANNOT_TELL:
        return None
    return (item % 3 != 0) if expert == "a" else (item % 2 == 0)


@pytest.fixture
def campaign(db) -> Campaign:
    take = motion_services.create_take_from_motion(
        motion=synthetic.phrase("wave", seconds=0.5),
        meta=motion_services.TakeMeta(name="synthetic fixture"),
        source=Take.Source.SYNTHETIC,
    )
    campaign = Campaign.objects.create(
        name="fixture",
        low_take=take,
        high_take=take,
        alphas=[0.5],
        factor="weight",
        pole="strong",
        state=Campaign.State.READY,
    )
    seg = SurveySegment.objects.create(
        campaign=campaign,
        name="s",
        low_start=0,
        low_end=10,
        high_start=0,
        high_end=10,
        factor="weight",
        pole="strong",
    )
    clips = {a: Clip.objects.create(segment=seg, alpha=a, take=take) for a in (0.0, 0.5, 1.0)}
    experts = {"a": make_user("laban_expert", "a"), "b": make_user("laban_expert", "b")}
    for item in range(27):
        q = Question.objects.create(
            campaign=campaign,
            segment=seg,
            generated=clips[0.5],
            control=clips[1.0],
            control_kind="high",
            alpha=0.25 + 0.05 * item,
            factor="weight",
            pole="strong",
        )
        who = ["a", "b"] if item in SHARED else ["a"] if item in ONLY_A else ["b"]
        for name in who:
            chose = choice_of(name, item)
            Response.objects.create(
                question=q,
                expert=experts[name],
                choice=Response.Choice.CANNOT_TELL if chose is None else Response.Choice.LEFT,
                chose_generated=chose,
            )
    check = Question.objects.create(
        campaign=campaign,
        segment=seg,
        kind=Question.Kind.IDENTICAL,
        generated=clips[1.0],
        control=clips[1.0],
        control_kind="high",
        alpha=1.0,
        factor="weight",
        pole="strong",
    )
    Response.objects.create(question=check, expert=experts["a"], choice=Response.Choice.CANNOT_TELL)
    return campaign


def test_comparisons_split_into_decided_and_cannot_tell(campaign):
    report = analyse(campaign)
    assert report["responses"] == 39
    assert report["comparisons"] == 38
    assert report["decided"] == 31
    assert report["cannot_tell"] == 7
    assert sum(r["decided"] for r in report["rates"]) == 31


def test_agreement_counts_only_the_items_more_than_one_expert_answered(campaign):
    agreement = analyse(campaign)["agreement"]
    assert agreement["experts"] == 2
    assert agreement["items"] == 11
    assert agreement["items_answered"] == 27
    code = {True: 1.0, False: 0.0, None: 2.0}
    data = np.array([[code[choice_of(e, i)] for i in SHARED] for e in ("a", "b")])
    reference = krippendorff.alpha(reliability_data=data, level_of_measurement="nominal")
    assert agreement["krippendorff_alpha"] == pytest.approx(reference, abs=1e-12)
    # Gwet's AC1 by its definition for two raters who rated every item: observed agreement
    # against (1 / (q - 1)) * sum_k pi_k (1 - pi_k), pi_k the share of ratings in category k.
    observed = float(np.mean(data[0] == data[1]))
    pi = np.array([np.mean(data == k) for k in (0.0, 1.0, 2.0)])
    chance = float(np.sum(pi * (1 - pi)) / 2)
    assert agreement["gwet_ac1"] == pytest.approx((observed - chance) / (1 - chance), abs=1e-12)


def test_an_expert_who_shares_no_item_is_not_counted_in_agreement(campaign):
    loner = make_user("laban_expert", "c")
    extra = Question.objects.filter(campaign=campaign, kind=Question.Kind.COMPARISON).last()
    assert extra is not None and extra.responses.count() == 1  # item 26: b only
    Response.objects.create(
        question=extra, expert=loner, choice=Response.Choice.LEFT, chose_generated=True
    )
    agreement = analyse(campaign)["agreement"]
    assert (agreement["experts"], agreement["items"]) == (3, 12)
    solo = Question.objects.create(
        campaign=campaign,
        segment=extra.segment,
        generated=extra.generated,
        control=extra.control,
        control_kind="high",
        alpha=2.0,
        factor="weight",
        pole="strong",
    )
    newcomer = make_user("laban_expert", "d")
    Response.objects.create(
        question=solo, expert=newcomer, choice=Response.Choice.LEFT, chose_generated=True
    )
    agreement = analyse(campaign)["agreement"]
    assert (agreement["experts"], agreement["items"], agreement["items_answered"]) == (3, 12, 28)


def test_the_analysis_endpoint_reports_the_same_figures(campaign, researcher):
    report = researcher.get(f"/api/surveys/{campaign.pk}/analysis/").json()
    assert (report["comparisons"], report["decided"], report["cannot_tell"]) == (38, 31, 7)
    assert (report["agreement"]["experts"], report["agreement"]["items"]) == (2, 11)


def test_cannot_tell_answers_are_ties_in_the_strengths_not_dropped(campaign):
    report = analyse(campaign)
    strengths = report["strengths"]
    assert strengths["model"] == "davidson"
    # 38 comparison answers; item 15 (alpha 1.0 against the high control, alpha 1.0) compares
    # a level with itself and is left out: 37, of which the 7 "cannot tell" are ties.
    assert (strengths["comparisons"], strengths["ties"]) == (37, 7)
    levels = {lv["alpha"]: lv for lv in strengths["levels"]}
    control = levels[1.0]
    assert control["ties"] == 7 and control["wins"] + control["losses"] == 30
    assert sum(lv["ties"] for lv in strengths["levels"]) == 2 * 7  # a tie counts at both levels
    chose_generated = sum(
        choice_of(e, i) is True
        for i in range(27)
        if i != 15
        for e in ("a", "b")
        if (i in SHARED) or (e == "a" and i in ONLY_A) or (e == "b" and i in ONLY_B)
    )
    assert control["losses"] == chose_generated
    assert strengths["tie_parameter"] > 0
    lo, hi = strengths["tie_parameter_ci95"]
    assert lo <= hi
    assert strengths["experts"] == 2 and strengths["bootstrap_resamples"] > 0
    assert report["bradley_terry"] == {f"{lv['alpha']:g}": lv["strength"] for lv in levels.values()}
    assert sum(report["bradley_terry"].values()) == pytest.approx(0.0, abs=1e-9)


def test_the_analysis_reports_a_leave_one_expert_out_row_per_expert(campaign):
    effects = analyse(campaign)["expert_effects"]
    assert [r["expert"] for r in effects["rows"]] == ["a", "b"]
    for row in effects["rows"]:
        assert row["max_strength_shift"] >= 0 and row["strongest_alpha"] is not None
        assert row["flagged"] == bool(row["changes"])
    assert effects["flagged"] == [r["expert"] for r in effects["rows"] if r["flagged"]]
