"""Laban intensity features and classification (dissertation 6.3, 7.4, 7.4.1, 7.4.2).

Synthetic tests use :mod:`motionlab.synthetic` (labelled synthetic) and hand-built standard
motions; the real-data tests use the Bandai Namco captures under the data folder.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.ndimage import uniform_filter1d
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

from motionlab import rotations as rot
from motionlab import synthetic
from motionlab.io import read_bvh
from motionlab.kinematics import STANDARD_JOINTS, Motion, standard_skeleton
from motionlab.laban import features as lf
from motionlab.laban.intensity import (
    NEUTRAL_REFERENCE_CANDIDATES,
    NEUTRAL_REFERENCE_MODEL,
    IntensityClassifier,
    MeanSpeedClassifier,
    evaluate,
    evaluate_transfer,
    fisher_discriminant,
    fisher_ratio,
    lle_embedding,
    projection,
    select_model,
)
from tests.conftest import data_files

J = {name: i for i, name in enumerate(STANDARD_JOINTS)}


def standard_motion(rotations: np.ndarray, fps: float = 30.0) -> Motion:
    T = rotations.shape[0]
    return Motion(
        skeleton=standard_skeleton(),
        frame_time=1.0 / fps,
        rotations=rotations,
        translations=np.zeros((T, 17, 3)),
    )


def random_standard_motion(T: int = 20, seed: int = 0) -> Motion:
    rng = np.random.default_rng(seed)
    return standard_motion(rot.normalize(rng.normal(size=(T, 17, 4))))


def synthetic_takes(phrases: tuple[str, ...] = ("wave", "reach", "punch"), seeds: int = 3):
    motions, labels, groups = [], [], []
    for name in phrases:
        for seed in range(seeds):
            for intensity, label in ((0.5, "low"), (1.5, "high")):
                motions.append(synthetic.phrase(name, intensity=intensity, seconds=3, seed=seed))
                labels.append(label)
                groups.append(f"{name}-{seed}-{label}")
    return motions, labels, groups


# --------------------------------------------------------------------------- features


def test_the_synthetic_humanoid_reduces_to_the_17_joint_standard_skeleton():
    m = synthetic.phrase("wave", seconds=1)
    std = lf.to_standard(m)
    assert std.skeleton.names == STANDARD_JOINTS
    assert std.n_frames == m.n_frames
    assert lf.to_standard(std) is std


def test_arm_metric_is_the_squared_chordal_distance_of_local_quaternions_at_t_and_t_minus_1():
    m = random_standard_motion(T=12, seed=1)
    X, index = lf.arm_metric(m, side="right")
    assert X.shape == (11, 6)
    assert_array_equal(index, np.arange(1, 12))
    q = m.rotations
    chain = [J["RIGHT_CLAVICLE"], J["RIGHT_HUMERUS"], J["RIGHT_RADIUS"], J["RIGHT_HAND"]]
    for row, t in enumerate(index):
        for k in range(3):
            a, b = q[t, chain[k]], q[t, chain[k + 1]]
            expected = min(np.sum((a - b) ** 2), np.sum((a + b) ** 2))
            assert_allclose(X[row, k], expected, atol=1e-12)
            a, b = q[t - 1, chain[k]], q[t - 1, chain[k + 1]]
            expected = min(np.sum((a - b) ** 2), np.sum((a + b) ** 2))
            assert_allclose(X[row, 3 + k], expected, atol=1e-12)


def test_arm_metric_does_not_change_when_quaternions_flip_sign():
    m = random_standard_motion(T=15, seed=2)
    flipped = m.rotations.copy()
    mask = np.random.default_rng(3).random(flipped.shape[:2]) < 0.5
    flipped[mask] *= -1
    X, _ = lf.arm_metric(m)
    Y, _ = lf.arm_metric(standard_motion(flipped))
    assert X.shape == (14, 12)
    assert_allclose(X, Y, atol=1e-12)


def test_speed_features_are_log_angular_speeds_and_accelerations_centred_on_each_frame():
    T, omega = 30, 2.0  # rad/s about z, constant
    angles = omega * np.arange(T) / 30.0
    q = np.tile(rot.identity(), (T, 17, 1))
    q[:, J["RIGHT_HUMERUS"]] = rot.from_axis_angle([0.0, 0.0, 1.0], angles)
    X, index = lf.speed_features(standard_motion(q), side="right")
    assert_array_equal(index, np.arange(1, T - 1))
    n = 4 + 3  # arm chain + THORAX, HEAD, PELVIS
    assert X.shape == (T - 2, 2 * n)
    assert_allclose(X[:, 1], np.log(omega + lf.SPEED_FLOOR), atol=1e-9)
    assert_allclose(X[:, 0], np.log(lf.SPEED_FLOOR), atol=1e-9)
    assert_allclose(X[:, n + 1], np.log(lf.ACCELERATION_FLOOR), atol=1e-6)


def test_every_registered_feature_set_returns_finite_rows_aligned_with_frames():
    m = synthetic.phrase("punch", seconds=1.5)
    for name in lf.FEATURE_SETS:
        for side in ("right", "left", "both"):
            X, index = lf.compute_features(m, name, side)
            assert X.ndim == 2 and X.shape[0] == index.shape[0] > 0, name
            assert np.all(np.isfinite(X)), name
            assert np.all(np.diff(index) == 1) and index[0] >= 0 and index[-1] < m.n_frames


def test_moving_mask_leaves_frames_at_rest_out():
    T = 40
    q = np.tile(rot.identity(), (T, 17, 1))
    angles = np.zeros(T)
    angles[20:] = 3.0 * np.arange(20) / 30.0  # right arm still, then turning at 3 rad/s
    for name in ("RIGHT_HUMERUS", "RIGHT_RADIUS"):
        q[:, J[name]] = rot.from_axis_angle([1.0, 0.0, 0.0], angles)
    mask = lf.moving_mask(standard_motion(q), side="right", threshold=0.5)
    assert mask.shape == (T,)
    assert not mask[:19].any()
    assert mask[21:].all()


def test_feature_functions_reject_an_unknown_side_or_feature_set():
    m = synthetic.phrase("wave", seconds=1)
    with pytest.raises(ValueError, match="side"):
        lf.arm_metric(m, side="middle")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown feature set"):
        lf.compute_features(m, "nope")
    with pytest.raises(ValueError, match="threshold"):
        lf.moving_mask(m, threshold=-1.0)


# --------------------------------------------------------------------------- discriminants


def test_fisher_ratio_matches_a_hand_computation_on_a_2d_toy():
    X0 = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0], [2.0, 2.0]])
    X1 = X0 + np.array([4.0, 1.0])
    X = np.concatenate([X0, X1])
    y = np.array([0] * 4 + [1] * 4)
    # Each class: covariance diag(1, 1) (1/N), so Sw = 2 I; m1 - m0 = (4, 1).
    w, c = fisher_discriminant(X, y)
    assert_allclose(w, [2.0, 0.5])
    assert_allclose(c, 0.5 * (w @ (X0.mean(0) + X1.mean(0))))
    # J(w) = (w·Δm)² / wᵀ Sw w = (8 + 0.5)² / (2 (4 + 0.25)) = 8.5
    assert_allclose(fisher_ratio(w, X, y), 8.5)
    # Any other direction does worse: along x only, J = 16 / 2 = 8.
    assert_allclose(fisher_ratio([1.0, 0.0], X, y), 8.0)
    assert fisher_ratio([1.0, 0.0], X, y) < fisher_ratio(w, X, y)


def test_lda_frame_labels_agree_with_sklearn_linear_discriminant_analysis():
    motions, labels, _ = synthetic_takes(("wave", "punch"), seeds=2)
    clf = IntensityClassifier(features="speed").fit(motions, labels)
    X, y = [], []
    for m, label in zip(motions, labels, strict=True):
        Xt, index = lf.compute_features(m, "speed")
        moving = lf.moving_mask(m)[index]
        X.append(Xt[moving])
        y.extend([label == "high"] * int(moving.sum()))
    sk = LinearDiscriminantAnalysis().fit(np.concatenate(X), np.array(y))
    for m in motions:
        frames = clf.predict_frames(m)
        Xt, _ = lf.compute_features(m, "speed")
        assert_allclose(frames["score"], sk.decision_function(Xt), rtol=1e-10, atol=1e-10)
        expected = ["high" if v else "low" for v in sk.predict(Xt)]
        got = frames["label"]
        assert [g for g in got if g] == [e for e, g in zip(expected, got, strict=True) if g]


def test_fisher_discriminant_points_from_low_to_high_and_maximises_the_ratio():
    motions, labels, _ = synthetic_takes(("reach",), seeds=2)
    fisher = IntensityClassifier(features="arm_speed", discriminant="fisher").fit(motions, labels)
    lda = IntensityClassifier(features="arm_speed", discriminant="lda").fit(motions, labels)
    assert fisher.fisher_ratio_ >= lda.fisher_ratio_ - 1e-9
    assert [fisher.classify_take(m)["label"] for m in motions] == labels


def test_synthetic_low_and_high_phrases_are_separable_by_take():
    motions, labels, groups = synthetic_takes()
    result = evaluate(motions, labels, groups, n_splits=3)
    assert result["cv_accuracy"] >= 0.95
    assert result["take_accuracy"] == 1.0
    assert result["fisher_ratio"] > 1.0
    assert set(result["baseline"]) >= {"cv_accuracy", "take_accuracy", "confusion"}
    assert np.sum(result["confusion"]) == len(motions)


def test_rest_frames_are_labelled_neither_high_nor_low():
    motions, labels, _ = synthetic_takes(("wave",), seeds=2)
    clf = IntensityClassifier().fit(motions, labels)
    T = 40
    q = np.tile(synthetic.phrase("wave", seconds=1).rotations[:1], (T, 1, 1))
    still = Motion(
        skeleton=motions[0].skeleton,
        frame_time=1 / 30,
        rotations=q,
        translations=np.tile(motions[0].translations[:1], (T, 1, 1)),
    )
    frames = clf.predict_frames(still)
    assert not frames["moving"].any()
    assert all(label is None for label in frames["label"])
    assert clf.classify_take(still)["n_moving"] == 0


def test_to_dict_from_dict_round_trip_through_json_gives_identical_predictions():
    motions, labels, _ = synthetic_takes(("punch", "wave"), seeds=2)
    for discriminant in ("lda", "fisher"):
        clf = IntensityClassifier(discriminant=discriminant).fit(motions, labels)
        again = IntensityClassifier.from_dict(json.loads(json.dumps(clf.to_dict())))
        assert again.get_params() == clf.get_params()
        for m in motions:
            a, b = clf.predict_frames(m), again.predict_frames(m)
            assert_array_equal(a["score"], b["score"])
            assert a["label"] == b["label"]
            assert clf.classify_take(m) == again.classify_take(m)
    base = MeanSpeedClassifier().fit(motions, labels)
    base_again = MeanSpeedClassifier.from_dict(json.loads(json.dumps(base.to_dict())))
    assert base_again.predict(motions) == base.predict(motions)


def test_from_dict_rejects_something_that_is_not_a_model():
    with pytest.raises(ValueError, match="format"):
        IntensityClassifier.from_dict({"format": "pickle"})


def test_fit_rejects_labels_other_than_high_and_low():
    m = synthetic.phrase("wave", seconds=1)
    with pytest.raises(ValueError, match="'high' or 'low'"):
        IntensityClassifier().fit([m, m], ["high", "medium"])
    with pytest.raises(ValueError, match="one label per take"):
        IntensityClassifier().fit([m, m], ["high"])


def test_projection_gives_one_value_per_feature_row_for_figure_7_17():
    motions, labels, _ = synthetic_takes(("wave",), seeds=2)
    clf = IntensityClassifier().fit(motions, labels)
    data = projection(clf, motions[1])
    assert data["projection"].shape == data["frame_index"].shape == data["moving"].shape
    assert_allclose(data["time"], data["frame_index"] / 30.0)
    scores = clf.predict_frames(motions[1])["score"]
    assert_allclose(data["projection"] - data["threshold"], scores, atol=1e-12)


def test_lle_embedding_subsamples_with_a_seed_and_keeps_labels():
    rng = np.random.default_rng(0)
    X = np.concatenate([rng.normal(size=(300, 5)), rng.normal(3.0, 1.0, size=(300, 5))])
    labels = np.array(["low"] * 300 + ["high"] * 300)
    Y, sub_labels, index = lle_embedding(X, labels, n_neighbors=10, max_points=200)
    assert Y.shape == (index.shape[0], 2) and 190 <= index.shape[0] <= 210
    assert_array_equal(sub_labels, labels[index])
    Y2, _, index2 = lle_embedding(X, labels, n_neighbors=10, max_points=200)
    assert_array_equal(index, index2)
    assert_allclose(Y, Y2)


# --------------------------------------------------------------------------- transfer options

NEUTRAL = {"reference": "neutral", "aggregate": "mean", "window": 0.5}


def neutral_takes(phrases: tuple[str, ...] = ("wave", "reach", "punch"), seeds: int = 3):
    """:func:`synthetic_takes` plus, per take, the neutral (intensity 1) rendition of its phrase."""
    motions, labels, groups = synthetic_takes(phrases, seeds)
    neutral = {
        name: [synthetic.phrase(name, intensity=1.0, seconds=3, seed=99)] for name in phrases
    }
    references = [neutral[g.split("-")[0]] for g in groups]
    return motions, labels, groups, references


def test_window_replaces_every_feature_column_by_its_centred_moving_average():
    motions, labels, _ = synthetic_takes(("punch",), seeds=2)
    clf = IntensityClassifier(features="speed", window=0.5).fit(motions, labels)
    m = lf.to_standard(motions[0])
    X, _ = lf.compute_features(m, "speed")
    expected = uniform_filter1d(X, size=15, axis=0, mode="nearest") @ clf.coef_ + clf.intercept_
    assert_allclose(clf.predict_frames(m)["score"], expected, atol=1e-10)
    plain = IntensityClassifier(features="speed", window=0.0).fit(motions, labels)
    default = IntensityClassifier(features="speed").fit(motions, labels)
    assert_array_equal(plain.predict_frames(m)["score"], default.predict_frames(m)["score"])


def test_a_neutral_reference_model_scores_takes_relative_to_the_reference():
    motions, labels, _, references = neutral_takes(("wave", "punch"), seeds=2)
    clf = IntensityClassifier(**NEUTRAL).fit(motions, labels, references)
    assert clf.intercept_ == 0.0 and clf.threshold_ == 0.0
    m, ref = motions[1], references[1]
    with pytest.raises(ValueError, match="reference"):
        clf.classify_take(m)
    # Rows are centred on the reference's mean moving-frame row: a take scored against itself
    # has a mean moving-frame score of zero, i.e. it sits on the threshold.
    frames = clf.predict_frames(ref[0], reference=ref)
    scale = np.abs(frames["score"]).max()
    assert abs(frames["score"][frames["moving"]].mean()) < 1e-9 * scale
    X, _ = lf.compute_features(lf.to_standard(m), clf.features)
    X = uniform_filter1d(X, size=15, axis=0, mode="nearest")
    R, ri = lf.compute_features(lf.to_standard(ref[0]), clf.features)
    R = uniform_filter1d(R, size=15, axis=0, mode="nearest")[lf.moving_mask(ref[0])[ri]]
    assert_allclose(clf.predict_frames(m, ref)["score"], (X - R.mean(0)) @ clf.coef_, atol=1e-9)
    assert clf.predict(motions, references) == labels


def test_mean_aggregation_labels_a_take_by_the_sign_of_its_mean_moving_frame_score():
    motions, labels, _, references = neutral_takes(("reach",), seeds=2)
    clf = IntensityClassifier(**NEUTRAL).fit(motions, labels, references)
    for m, ref in zip(motions, references, strict=True):
        frames = clf.predict_frames(m, ref)
        verdict = clf.classify_take(m, ref)
        mean = frames["score"][frames["moving"]].mean()
        assert verdict["label"] == ("high" if mean > 0 else "low")
        assert_allclose(verdict["high_fraction"], np.mean(frames["score"][frames["moving"]] > 0))


def test_a_neutral_reference_model_carries_over_to_a_movement_that_is_faster_throughout():
    """Train on waves; test on punches and reaches played 3x faster (frame time / 3), so even
    their low renditions outpace the training highs: absolute speeds fail, speed ratios to the
    movement's own neutral rendition do not."""
    motions, labels, _, references = neutral_takes(("wave",), seeds=3)
    other, other_labels, _, other_refs = neutral_takes(("punch", "reach"), seeds=2)

    def fast(m: Motion) -> Motion:
        return Motion(
            skeleton=m.skeleton,
            frame_time=m.frame_time / 3,
            rotations=m.rotations,
            translations=m.translations,
        )

    other = [fast(m) for m in other]
    other_refs = [[fast(m) for m in refs] for refs in other_refs]
    results = {
        name: evaluate_transfer(
            motions,
            labels,
            other,
            other_labels,
            classifier=IntensityClassifier(**params),
            train_references=references,
            test_references=other_refs,
        )
        for name, params in (("absolute", {}), ("neutral", NEUTRAL))
    }
    assert results["neutral"]["take_accuracy"] == 1.0
    assert results["neutral"]["model"]["params"]["reference"] == "neutral"
    assert results["absolute"]["take_accuracy"] <= 0.5
    assert results["neutral"]["baseline"]["take_accuracy"] <= 0.5


def test_transfer_options_round_trip_through_json_and_reject_bad_values():
    motions, labels, _, references = neutral_takes(("punch",), seeds=2)
    clf = IntensityClassifier(features="arm_speed+posture", **NEUTRAL)
    clf.fit(motions, labels, references)
    again = IntensityClassifier.from_dict(json.loads(json.dumps(clf.to_dict())))
    assert again.get_params() == clf.get_params()
    for m, ref in zip(motions, references, strict=True):
        assert clf.classify_take(m, ref) == again.classify_take(m, ref)
    old = clf.to_dict()
    for key in ("window", "reference", "aggregate"):
        del old["params"][key]  # a model stored before these options existed
    assert IntensityClassifier.from_dict(old).get_params()["reference"] == "none"
    for bad, match in (
        ({"window": -1.0}, "window"),
        ({"window": float("nan")}, "window"),
        ({"reference": "mean"}, "reference"),
        ({"aggregate": "median"}, "aggregate"),
    ):
        with pytest.raises(ValueError, match=match):
            IntensityClassifier(**bad).fit(motions, labels, references)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="one reference list per take"):
        clf.fit(motions, labels, references[:1])


def test_select_model_keeps_the_candidate_with_the_best_grouped_cv_on_frames():
    motions, labels, groups, references = neutral_takes(("wave", "punch"), seeds=2)
    candidates = [
        {"features": "arm_metric"},
        {"features": "speed", **NEUTRAL},
        {"features": "speed", "window": 1.0, "reference": "neutral", "aggregate": "mean"},
    ]
    best, table = select_model(
        motions, labels, groups, candidates, n_splits=4, references=references
    )
    assert [row["params"] for row in table] == candidates
    scores = [(row["cv_accuracy"], row["take_accuracy"]) for row in table]
    assert best == candidates[max(range(3), key=lambda i: (*scores[i], -i))]
    with pytest.raises(ValueError, match="candidate"):
        select_model(motions, labels, groups, [])


# --------------------------------------------------------------------------- real captures

DATASET_2 = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_{}_*.bvh"
DATASET_1 = "bandai-namco-motiondataset-1/data/dataset-1_*_{}_*.bvh"


def _parts(path: Path) -> tuple[str, str, str]:
    _, content, style, take = path.stem.split("_")
    return content, style, take


CMU_WALKS = "cmu-mocap/bvh-iclone-ccrig/007_{}.bvh"


@pytest.fixture(scope="module")
def bandai(motion_data_dir: Path) -> dict[str, list]:
    """Real takes, loaded once: training (dataset 2) and transfer (dataset 1) sets.

    ``tr`` are the neutral (``normal``) raise-up-both-hands takes, the reference of every
    training take; ``er`` holds, for each transfer take, the ``normal`` take(s) of its movement.
    Neither is labelled or scored; they only anchor ``reference="neutral"`` models.
    """
    train = data_files(DATASET_2.format("active")) + data_files(DATASET_2.format("exhausted"))
    test = data_files(DATASET_1.format("active")) + data_files(DATASET_1.format("tired"))
    normal_2 = data_files(DATASET_2.format("normal"))
    normal_1 = data_files(DATASET_1.format("normal"))
    if len(train) < 20 or len(test) < 12 or len(normal_2) < 10 or len(normal_1) < 6:
        pytest.fail(f"expected the Bandai Namco takes under {motion_data_dir}")
    intensity = {"active": "high", "exhausted": "low", "tired": "low"}
    out: dict[str, list] = {k: [] for k in ("tm", "tl", "tg", "em", "el", "eg", "er")}
    for path in train:
        _, style, take = _parts(path)
        out["tm"].append(lf.to_standard(read_bvh(path)))
        out["tl"].append(intensity[style])
        out["tg"].append(f"{style}-{take}")
    out["tr"] = [lf.to_standard(read_bvh(path)) for path in normal_2]
    neutral: dict[str, list] = {}
    for path in normal_1:
        neutral.setdefault(_parts(path)[0], []).append(lf.to_standard(read_bvh(path)))
    for path in test:
        content, style, _ = _parts(path)
        out["em"].append(lf.to_standard(read_bvh(path)))
        out["el"].append(intensity[style])
        out["eg"].append(content)
        out["er"].append(neutral[content])
    return out


@pytest.fixture(scope="module")
def transfer(bandai: dict[str, list]) -> dict:
    return evaluate_transfer(bandai["tm"], bandai["tl"], bandai["em"], bandai["el"], bandai["eg"])


@pytest.fixture(scope="module")
def transfer_neutral(bandai: dict[str, list]) -> dict:
    return evaluate_transfer(
        bandai["tm"],
        bandai["tl"],
        bandai["em"],
        bandai["el"],
        bandai["eg"],
        classifier=IntensityClassifier(**NEUTRAL_REFERENCE_MODEL),
        train_references=[bandai["tr"]] * len(bandai["tm"]),
        test_references=bandai["er"],
    )


def _worse_than_baseline(result: dict, groups: list[str]) -> dict[str, int]:
    worse: dict[str, int] = {}
    for ok, base_ok, group in zip(
        result["correct"], result["baseline"]["correct"], groups, strict=True
    ):
        worse[group] = worse.get(group, 0) + int(base_ok and not ok)
    return worse


def test_raise_up_both_hands_is_classified_by_take_in_grouped_cross_validation(bandai):
    result = evaluate(bandai["tm"], bandai["tl"], bandai["tg"], n_splits=5)
    assert result["cv_accuracy"] >= 0.9
    assert result["take_accuracy"] >= 0.95


def test_the_7_4_arm_metric_separates_raise_up_both_hands_within_the_movement(bandai):
    clf = IntensityClassifier(features="arm_metric")
    result = evaluate(bandai["tm"], bandai["tl"], bandai["tg"], classifier=clf, n_splits=5)
    assert result["cv_accuracy"] >= 0.85
    assert result["take_accuracy"] >= 0.95


def test_the_default_model_transfers_to_other_movements_better_than_mean_speed(transfer):
    """Measured levels (train raise-up-both-hands, test 14 dataset-1 takes): 12/14 takes."""
    assert transfer["take_accuracy"] >= 0.85
    assert transfer["take_accuracy"] > transfer["baseline"]["take_accuracy"]
    assert transfer["cv_accuracy"] > transfer["baseline"]["cv_accuracy"]


def test_the_default_model_is_never_more_than_one_take_per_movement_worse_than_mean_speed(
    transfer, bandai
):
    assert max(_worse_than_baseline(transfer, bandai["eg"]).values()) <= 1


def test_the_neutral_reference_model_is_what_grouped_cv_on_the_training_movement_picks(bandai):
    """The selection sees raise-up-both-hands (and its normal takes) only. Measured: 0.984 of
    moving frames and 20/20 takes for arm_speed+posture over 2 s; the baseline 0.784."""
    references = [bandai["tr"]] * len(bandai["tm"])
    best, table = select_model(
        bandai["tm"],
        bandai["tl"],
        bandai["tg"],
        NEUTRAL_REFERENCE_CANDIDATES,
        references=references,
    )
    assert best == NEUTRAL_REFERENCE_MODEL
    row = next(r for r in table if r["params"] == best)
    assert row["cv_accuracy"] >= 0.95 and row["take_accuracy"] == 1.0
    result = evaluate(
        bandai["tm"],
        bandai["tl"],
        bandai["tg"],
        classifier=IntensityClassifier(**best),
        references=references,
    )
    assert result["cv_accuracy"] >= 0.9 and result["take_accuracy"] >= 0.95
    assert result["cv_accuracy"] > result["baseline"]["cv_accuracy"]


def test_the_neutral_reference_model_tells_brisk_from_slow_cmu_walks(bandai, motion_data_dir):
    """The check made before the transfer set: CMU subject 7 (another performer, rig and frame
    rate), each walk against his normal walk 07_02."""
    paths = {n: data_files(CMU_WALKS.format(n)) for n in ("02", "04", "05", "12")}
    if not all(paths.values()):
        pytest.fail(f"expected the CMU subject 7 walks under {motion_data_dir}")
    walks = {n: lf.to_standard(read_bvh(p[0])) for n, p in paths.items()}
    clf = IntensityClassifier(**NEUTRAL_REFERENCE_MODEL)
    clf.fit(bandai["tm"], bandai["tl"], [bandai["tr"]] * len(bandai["tm"]))
    labels = {n: clf.classify_take(walks[n], [walks["02"]])["label"] for n in ("04", "05", "12")}
    assert labels == {"04": "low", "05": "low", "12": "high"}


def test_the_neutral_reference_model_transfers_to_other_movements(transfer_neutral, bandai):
    """Measured (train raise-up-both-hands, test 14 dataset-1 takes against each movement's
    normal take): 13/14 takes, 0.882 of moving frames; every movement but run 2/2 (tired run is
    called high: its only normal reference is a 24-frame clip with slower arms); the mean-speed
    baseline 8/14 and 0.624 of frames."""
    result = transfer_neutral
    assert result["take_accuracy"] >= 0.9
    assert result["take_accuracy"] > result["baseline"]["take_accuracy"]
    assert result["cv_accuracy"] > result["baseline"]["cv_accuracy"]
    assert max(_worse_than_baseline(result, bandai["eg"]).values()) <= 1
    assert sorted(result["per_group"].values())[1] == 1.0  # all movements but one fully right
