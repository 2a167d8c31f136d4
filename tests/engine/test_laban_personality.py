"""Personality division: segmentation, style classification and transfer (7.6, 4.5)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from sklearn.base import clone
from sklearn.model_selection import LeaveOneGroupOut, cross_val_score
from sklearn.utils.estimator_checks import check_estimator

from motionlab import rotations, synthetic
from motionlab.io import read_bvh
from motionlab.kinematics import Motion
from motionlab.laban import personality as pers
from motionlab.laban.features import to_standard
from tests.conftest import data_files

PHRASES = ("walk", "wave", "reach", "punch")


def styled(phrase: str, style: str, seed: int) -> Motion:
    """A synthetic take with a made-up signature: "slumped" (bent, slow) or "perky" (tremor)."""
    rng = np.random.default_rng(seed)
    base = synthetic.phrase(phrase, intensity=0.7 if style == "slumped" else 1.3, seed=seed)
    q = base.rotations.copy()
    sk = base.skeleton
    if style == "slumped":
        bend = rotations.from_euler([0.0, 25.0, 0.0], "ZXY", degrees=True)
        for name in ("Chest", "Head"):
            j = sk.index(name)
            q[:, j] = rotations.multiply(bend, q[:, j])
    else:
        arms = [sk.index(n) for n in ("LeftForeArm", "RightForeArm", "LeftHand", "RightHand")]
        tremor = rotations.exp(rng.normal(scale=0.02, size=(q.shape[0], len(arms), 3)))
        q[:, arms] = rotations.multiply(q[:, arms], tremor)
    return Motion(sk, base.frame_time, rotations.normalize(q), base.translations)


@pytest.fixture(scope="module")
def synthetic_styles() -> tuple[list[Motion], list[str], list[str]]:
    takes: list[Motion] = []
    labels: list[str] = []
    groups: list[str] = []
    for phrase in PHRASES:
        for style in ("slumped", "perky"):
            for seed in range(3):
                takes.append(styled(phrase, style, seed + 10 * len(takes)))
                labels.append(style)
                groups.append(phrase)
    return takes, labels, groups


# ------------------------------------------------------------------------------ segmentation


def test_segment_points_fall_where_the_angular_speed_has_its_minima() -> None:
    take = synthetic.phrase("reach", seconds=4.0, seed=0)
    T, fps = 120, 30.0
    t = np.arange(T) / fps
    period = 1.0  # speed 1 - cos(2 pi t): zero every second
    angle = t - np.sin(2 * np.pi * t / period) * period / (2 * np.pi)
    q = np.tile(rotations.identity(), (T, take.n_joints, 1))
    q[:, take.skeleton.index("RightForeArm")] = rotations.from_axis_angle([1.0, 0, 0], angle)
    m = Motion(take.skeleton, 1 / fps, q, take.translations[:T])
    pts = pers.segment_points(m, smooth=0.05)
    assert pts[0] == 0 and pts[-1] == T - 1
    assert_allclose(pts[1:-1], [30, 60, 90], atol=2)


def test_segment_points_respect_the_minimum_segment_length() -> None:
    take = synthetic.phrase("wave", intensity=1.5, seconds=4.0, seed=0)
    pts = pers.segment_points(take, min_segment=0.5)
    assert (np.diff(pts) >= 15).all()


def test_segment_features_give_one_time_normalised_row_per_segment() -> None:
    take = synthetic.phrase("punch", seconds=4.0, seed=0)
    pts = np.array([0, 40, 80, 119])
    X = pers.segment_features(take, pts, n=8)
    assert X.shape == (3, 1 + 8 * 19 * 4)
    assert_allclose(X[:, 0], np.diff(pts) * take.frame_time)
    with pytest.raises(ValueError, match="segments"):
        pers.segment_features(take, [0, 50, 40])


# -------------------------------------------------------------------------------- classifier


@pytest.mark.filterwarnings("ignore:Skipping check")
def test_the_classifier_follows_the_scikit_learn_estimator_contract() -> None:
    check_estimator(pers.PersonalityClassifier(method="lda"))
    check_estimator(pers.PersonalityClassifier(method="forest", n_estimators=10, random_state=0))


def test_the_classifier_works_with_sklearn_model_selection(synthetic_styles) -> None:
    takes, labels, groups = synthetic_styles
    X = np.stack([pers.take_features(m) for m in takes])
    clf = pers.PersonalityClassifier(method="lda")
    assert clone(clf).get_params()["method"] == "lda"
    scores = cross_val_score(clf, X, labels, groups=groups, cv=LeaveOneGroupOut())
    assert scores.mean() > 0.9


def test_take_features_have_named_columns(synthetic_styles) -> None:
    x = pers.take_features(synthetic_styles[0][0])
    assert x.shape == (len(pers.take_feature_names()),) and np.isfinite(x).all()


def test_leave_one_content_out_evaluation_reports_accuracy_chance_and_confusion(
    synthetic_styles,
) -> None:
    takes, labels, groups = synthetic_styles
    out = pers.evaluate_leave_one_group_out(takes, labels, groups, method="lda")
    assert out["chance"] == 0.5 and out["n_classes"] == 2
    assert out["accuracy"] > 0.9
    assert np.sum(out["confusion"]) == len(takes)
    assert set(out["per_group"]) == set(PHRASES)


def test_it_rejects_mismatched_labels_and_groups(synthetic_styles) -> None:
    takes, labels, groups = synthetic_styles
    with pytest.raises(ValueError, match="same length"):
        pers.evaluate_leave_one_group_out(takes, labels[:-1], groups)


# ------------------------------------------------------------------------------ transfer


def test_applying_a_personality_with_amount_zero_returns_the_take(synthetic_styles) -> None:
    takes, labels, _ = synthetic_styles
    examples = [m for m, lab in zip(takes, labels, strict=True) if lab == "perky"][:3]
    out = pers.apply_personality(takes[0], examples, amount=0.0)
    assert rotations.distance(out.rotations, takes[0].rotations).max() < 1e-9
    assert_allclose(out.translations, takes[0].translations)


def test_applying_a_personality_moves_the_classifier_toward_the_requested_class(
    synthetic_styles,
) -> None:
    takes, labels, groups = synthetic_styles
    X = np.stack([pers.take_features(m) for m in takes])
    y, g = np.array(labels), np.array(groups)
    train = g != "reach"  # the transformed take's content is unseen by the classifier
    clf = pers.PersonalityClassifier(method="lda").fit(X[train], y[train])
    perky = list(clf.classes_).index("perky")
    source = next(
        m for m, lab, grp in zip(takes, y, g, strict=True) if lab == "slumped" and grp == "reach"
    )
    examples = [
        m for m, lab, grp in zip(takes, y, g, strict=True) if lab == "perky" and grp != "reach"
    ]
    before = clf.predict_proba(pers.take_features(source)[None])[0, perky]
    out = pers.apply_personality(source, examples)
    after = clf.predict_proba(pers.take_features(out)[None])[0, perky]
    assert after > before + 0.5


def test_without_posture_the_transfer_still_brings_the_examples_high_band_texture(
    synthetic_styles,
) -> None:
    # The detail bands alone: the perky tremor (high bands of the forearms) is carried over.
    takes, labels, groups = synthetic_styles
    source = next(
        m
        for m, lab, grp in zip(takes, labels, groups, strict=True)
        if lab == "slumped" and grp == "reach"
    )
    examples = [
        m
        for m, lab, grp in zip(takes, labels, groups, strict=True)
        if lab == "perky" and grp != "reach"
    ]
    out = pers.apply_personality(source, examples, posture=False)

    def tremor(m: Motion) -> float:
        j = m.skeleton.index("RightForeArm")
        return float(np.mean(np.abs(rotations.angular_acceleration(m.rotations[:, j], 1 / 30))))

    assert tremor(out) > 2 * tremor(source)
    # Only L_0 and L_1 are carried (style_bands=2), so part of the white tremor stays behind.
    assert tremor(out) < max(tremor(e) for e in examples)


def test_apply_personality_rejects_examples_on_another_skeleton() -> None:
    take = synthetic.phrase("wave", seed=0)
    with pytest.raises(ValueError, match="share a skeleton"):
        pers.apply_personality(take, [to_standard(take)])


# ------------------------------------------------------------------------------ real data

DATASET_1 = "bandai-namco-motiondataset-1/data/dataset-1_*.bvh"


@pytest.fixture(scope="module")
def dataset_1(motion_data_dir: Path) -> dict[str, object]:
    """Every dataset-1 take loaded once: (motions, style labels, contents, features)."""
    paths = data_files(DATASET_1)
    if len(paths) < 90:
        pytest.fail(f"expected the 105 dataset-1 takes under {motion_data_dir}")
    motions = [read_bvh(p) for p in paths]
    styles = np.array([p.stem.split("_")[2] for p in paths])
    contents = np.array([p.stem.split("_")[1] for p in paths])
    X = np.stack([pers.take_features(m) for m in motions])
    return {"motions": motions, "styles": styles, "contents": contents, "X": X}


@pytest.mark.data
def test_styles_of_dataset_1_are_recognised_in_unseen_contents_at_three_times_chance(
    dataset_1: dict,
) -> None:
    out = pers.evaluate_leave_one_group_out(
        None, dataset_1["styles"], dataset_1["contents"], features=dataset_1["X"], method="lda"
    )
    assert out["n_classes"] == 15 and len(out["per_group"]) == 6
    print(
        f"\ndataset-1 style, leave-one-content-out LDA accuracy {out['accuracy']:.3f} "
        f"(chance {out['chance']:.3f}); per content {out['per_group']}"
    )
    assert out["accuracy"] >= 3 * out["chance"]


@pytest.mark.data
def test_applying_old_to_a_normal_real_take_moves_the_classifier_toward_old(
    dataset_1: dict,
) -> None:
    styles, contents, X = dataset_1["styles"], dataset_1["contents"], dataset_1["X"]
    train = contents != "guide"
    clf = pers.PersonalityClassifier().fit(X[train], styles[train])
    k = list(clf.classes_).index("old")
    i = int(np.flatnonzero((contents == "guide") & (styles == "normal"))[0])
    examples = [
        m
        for m, s, c in zip(dataset_1["motions"], styles, contents, strict=True)
        if s == "old" and c != "guide"
    ]
    out = pers.apply_personality(dataset_1["motions"][i], examples)
    before = clf.predict_proba(X[i][None])[0, k]
    after = clf.predict_proba(pers.take_features(out)[None])[0, k]
    assert after > before + 0.3
