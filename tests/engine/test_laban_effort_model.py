"""Effort models: the descriptor prior, the learned ridge model, grouped CV and training."""

from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from motionlab import synthetic
from motionlab.laban.effort import (
    DESCRIPTORS,
    FACTOR_DESCRIPTORS,
    FACTORS,
    DescriptorPrior,
    EffortRegressor,
    cross_validate_effort,
    effort_descriptors,
    effort_features,
    model_from_dict,
    synthetic_effort_takes,
    train_effort_model,
)


@pytest.fixture(scope="module")
def reference():
    return [synthetic.phrase(n, intensity=i, seed=s) for n in ("reach", "punch", "wave")
            for i, s in ((0.6, 1), (1.0, 2), (1.4, 3))]  # fmt: skip


@pytest.fixture(scope="module")
def prior(reference):
    return DescriptorPrior().fit(reference)


def test_the_prior_reads_values_in_range_and_reports_its_correlations(prior, reference):
    for m in reference[:3]:
        v = prior.predict_take(m)
        assert set(v) == set(FACTORS) and all(-1 < x < 1 for x in v.values())
        curves = prior.predict_frames(m)
        assert curves.shape == (m.n_frames, 4) and np.all(np.abs(curves) < 1)
    rep = prior.report()
    C = np.array(rep["descriptor_correlation"])
    assert C.shape == (4, 4) and and_allclose_diag(C)
    assert np.all(prior.reference_sd_ > 0)


def and_allclose_diag(C: np.ndarray) -> bool:
    assert_allclose(np.diag(C), 1.0)
    assert_allclose(C, C.T)
    return True


def test_a_more_intense_rendition_reads_stronger(prior):
    low, high = (synthetic.phrase("punch", intensity=i, seed=9) for i in (0.6, 1.4))
    lo, hi = prior.predict_take(low), prior.predict_take(high)
    assert hi["weight"] > lo["weight"]


@pytest.mark.xfail(
    strict=True,
    reason="measured: the phrase's per-frame jitter grows with "
    "intensity and the prior's Time (time_rate) reads the high rendition as more Sustained "
    "(-0.26 against -0.13); time_tempo, which smooths the jitter away, reads it right (see "
    "test_laban_effort_descriptors) but as the prior's Time cost the real-take knob figures",
)
def test_a_more_intense_rendition_reads_more_sudden(prior):
    low, high = (synthetic.phrase("punch", intensity=i, seed=9) for i in (0.6, 1.4))
    assert prior.predict_take(high)["time"] > prior.predict_take(low)["time"]


def test_the_prior_reads_the_descriptors_it_was_scaled_on_and_stores_them(prior, reference):
    assert prior.descriptors_ == tuple(FACTOR_DESCRIPTORS[f] for f in FACTORS)
    assert prior.report()["descriptors"] == list(prior.descriptors_)
    stored = json.loads(json.dumps(prior.to_dict()))
    assert stored["fitted"]["descriptors"] == list(prior.descriptors_)
    # A prior stored before it recorded its descriptors read the first decorrelated set, and
    # keeps reading it: its centre and scale are of those descriptors.
    legacy = json.loads(json.dumps(stored))
    del legacy["fitted"]["descriptors"]
    old = model_from_dict(legacy)
    assert old.descriptors_ == ("space_path", "weight_energy", "time_rate", "flow_jerk_ratio")
    d = effort_descriptors(reference[0], bands=False)
    expected = np.tanh((d.take[[d.names.index(n) for n in old.descriptors_]] - old.center_)
                       / old.scale_ / old.squash)  # fmt: skip
    assert_allclose(old.factor_values(d), expected)
    bad = json.loads(json.dumps(stored))
    bad["fitted"]["descriptors"] = ["time_rate", "weight_energy", "space_path", "flow_detail"]
    with pytest.raises(ValueError, match="one descriptor of each factor"):
        model_from_dict(bad)


def test_models_round_trip_through_json(prior, reference):
    back = model_from_dict(json.loads(json.dumps(prior.to_dict())))
    assert isinstance(back, DescriptorPrior)
    assert_allclose(back.predict_frames(reference[0]), prior.predict_frames(reference[0]))
    with pytest.raises(ValueError, match="unknown Effort model kind"):
        model_from_dict({"kind": "pickle"})
    with pytest.raises(NotFittedError):
        DescriptorPrior().predict_take(reference[0])


def test_the_regressor_follows_the_sklearn_contract():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 28))
    Y = np.tanh(X[:, :4] * 0.5)
    Y[:20, 1] = np.nan
    model = EffortRegressor(alpha=1.0)
    assert model.fit(X, Y, groups=np.repeat(np.arange(10), 20)) is model
    assert clone(model).get_params() == model.get_params()
    P = model.predict(X)
    assert P.shape == (200, 4) and np.all(np.abs(P) < 1)
    assert model.n_frames_[1] == 180
    assert np.corrcoef(P[:, 0], Y[:, 0])[0, 1] > 0.9
    with pytest.raises(NotFittedError):
        EffortRegressor().predict(X)
    Y2 = Y.copy()
    Y2[:, 2] = 0.5
    with pytest.raises(ValueError, match="'time'"):
        EffortRegressor().fit(X, Y2)


@pytest.fixture(scope="module")
def punches():
    return synthetic_effort_takes(40, seed=0, phrases=("punch",))


def test_grouped_cv_on_synthetic_takes_with_known_effort_ranks_weight_time_flow(punches):
    """Measured: Spearman space 0.67, weight 0.95, time 0.97, flow 0.97 (40 takes, 5 folds)."""
    motions, targets, ids, _ = punches
    result = train_effort_model(motions, targets, ids)
    print({f: round(result.cv[f]["spearman"], 3) for f in FACTORS})
    for f in ("weight", "time", "flow"):
        assert result.cv[f]["spearman"] >= 0.9, (f, result.cv[f])
        assert result.cv[f]["spearman"] > result.baseline[f]["spearman"] - 0.05
    assert result.n_takes == 40
    assert json.loads(json.dumps(result.to_dict()))["cv"].keys() == set(FACTORS)


@pytest.mark.xfail(
    strict=True,
    reason="measured Space CV Spearman 0.67 on 40 punches (was 0.52 before the space_movement, "
    "time_tempo and flow_detail features; weight 0.95, time 0.97, flow 0.97). The generator's "
    "Space rule does not move what a descriptor of straightness sees the way it sets: on one "
    "punch, straighten -1, 0, 1 alone gives space_movement 0.58, 0.61, 0.38 and space_path "
    "0.42, 0.41, 0.39; on a "
    "reach, whose hand loops with no clear stop, it collapses each loop onto its chord, a "
    "back-and-forth that every directness reads as less Direct (space_path 0.48 -> 0.15), "
    "while the Flow rule's high bands and the tempo move both by as much or more",
)
def test_grouped_cv_ranks_space_on_synthetic_takes(punches):
    motions, targets, ids, _ = punches
    assert cross_validate_effort(motions, targets, ids)["cv"]["space"]["spearman"] >= 0.9


@pytest.mark.xfail(
    strict=True,
    reason="measured on 40 mixed takes (reach, punch, wave): space 0.06, weight 0.88, "
    "time 0.83, flow 0.81 (before the three new features: 0.11, 0.90, 0.85, 0.84); Space as "
    "on punches, and the phrases' own directness (a wave 0.1, a punch 0.6) dwarfs the rule's",
)
def test_grouped_cv_ranks_every_factor_on_mixed_synthetic_phrases():
    motions, targets, ids, _ = synthetic_effort_takes(40, seed=0)
    cv = cross_validate_effort(motions, targets, ids)["cv"]
    assert all(cv[f]["spearman"] >= 0.9 for f in FACTORS), cv


def test_training_refuses_too_little_or_constant_annotation(punches):
    motions, targets, ids, _ = punches
    with pytest.raises(ValueError, match="at least 3 takes"):
        train_effort_model(motions[:2], targets[:2], ids[:2])
    flat = [t.copy() for t in targets[:6]]
    for t in flat:
        t[:, 3] = np.where(np.isnan(t[:, 3]), np.nan, 0.2)
    with pytest.raises(ValueError, match="'flow' never varies"):
        train_effort_model(motions[:6], flat, ids[:6])
    sparse = [np.full_like(t, np.nan) for t in targets[:6]]
    for t in sparse:
        t[10:12] = 0.5
    with pytest.raises(ValueError, match="annotated frames"):
        train_effort_model(motions[:6], sparse, ids[:6])
    with pytest.raises(ValueError, match="shape"):
        train_effort_model(motions[:4], [t[:-1] for t in targets[:4]], ids[:4])


def test_takes_sharing_an_id_stay_on_one_side_of_every_fold(punches):
    motions, targets, _, _ = punches
    ids = [f"take-{i // 2}" for i in range(12)]  # pairs of takes share an id
    out = cross_validate_effort(motions[:12], targets[:12], ids, n_splits=3)
    assert out["n_takes"] == 6


def test_a_learned_model_stored_with_fewer_descriptors_reads_the_ones_it_knew(punches):
    motions, targets, _, _ = punches
    old = DESCRIPTORS[:9] + DESCRIPTORS[-5:]  # the descriptors before space_movement & co.
    descs = [effort_descriptors(m) for m in motions[:6]]
    X = np.concatenate([effort_features(d, old) for d in descs])
    assert X.shape[1] == 2 * len(old)
    fitted = EffortRegressor().fit(X, np.concatenate(targets[:6]))
    stored = json.loads(json.dumps(fitted.to_dict()))
    stored["fitted"]["features"] = list(old)
    back = model_from_dict(stored)
    assert back.features_ == old
    assert_allclose(back.factor_frames(descs[0]), fitted.predict(effort_features(descs[0], old)))
    stored["fitted"]["features"] = ["grace", *old[1:]]
    with pytest.raises(ValueError, match="other descriptors"):
        model_from_dict(stored)


def test_features_have_frame_and_take_halves():
    m = synthetic.phrase("reach", seconds=2.0)
    X = effort_features(effort_descriptors(m))
    D = len(DESCRIPTORS)
    assert X.shape == (m.n_frames, 2 * D)
    assert_allclose(X[:, D:], np.tile(X[0, D:], (m.n_frames, 1)))
