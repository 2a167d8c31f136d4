"""Effort models: the descriptor prior and a model learned from annotations.

Both map :class:`~._descriptors.EffortDescriptors` of one body region to the four factors of
:data:`~._regions.FACTORS`, each in ``[-1, 1]``, and share one interface:

* ``predict_frames(motion) -> (T, 4)`` per-frame factor curves, ``predict_take(motion) ->
  {factor: value}`` a take-level value;
* ``factor_frames(descriptors)`` / ``factor_values(descriptors)``, the same from descriptors
  already computed (the knob editor evaluates thousands of candidate edits this way);
* ``reference_sd_`` ``(4,)``: the standard deviation of each factor's take-level prediction over
  the model's reference set (the prior's reference takes, the learned model's training takes).
  It fixes the knob unit: **a knob value of 1 asks for a change of 0.5 * reference_sd_**;
* ``to_dict()`` / ``from_dict()`` to and from JSON-ready dictionaries (no pickle), and
  :func:`model_from_dict` to read either kind back.

:class:`DescriptorPrior` needs no annotations. Each factor is its decorrelated descriptor
(:data:`~._descriptors.FACTOR_DESCRIPTORS`), with the literature's sign (a larger value is the
+1 pole), as a robust z-score over a reference set of takes (median and 1.4826 * MAD), squashed
by ``tanh(z / squash)`` into ``(-1, 1)``. It reports the correlation matrix of its four
descriptors over the reference set (and that of the literature forms, for comparison).

:class:`EffortRegressor` is a scikit-learn estimator: ridge regression on standardised window
descriptors (:func:`effort_features`), one per factor, fitted in the ``arctanh`` link space so
that predictions stay in ``(-1, 1)`` without clipping. Why ridge: annotations are few and
correlated descriptors are many (ridge stays stable where least squares does not); a linear map
is smooth, so the knob editor's Gauss-Newton solve sees a well-behaved model; and its
coefficients serialise to JSON exactly. A kernel or boosted model would fit a little more and
make every edit's sensitivity noisier.

:func:`train_effort_model` fits one from takes, per-frame targets and take ids, after a
cross-validation grouped by take (:func:`cross_validate_effort`; never frames of one take on
both sides) that also scores the descriptor prior on the same folds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import spearmanr
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.linear_model import Ridge
from sklearn.metrics import r2_score
from sklearn.model_selection import GroupKFold
from sklearn.utils.validation import check_is_fitted

from motionlab.kinematics import Motion

from ._descriptors import (
    DEFAULT_WINDOW,
    DESCRIPTOR_SIGNS,
    DESCRIPTORS,
    FACTOR_DESCRIPTORS,
    RAW_FACTOR_DESCRIPTORS,
    EffortDescriptors,
    effort_descriptors,
)
from ._regions import FACTORS, check_region

__all__ = [
    "MIN_ANNOTATED_FRAMES",
    "MIN_TAKES",
    "DescriptorPrior",
    "EffortRegressor",
    "EffortTraining",
    "cross_validate_effort",
    "effort_features",
    "model_from_dict",
    "train_effort_model",
]

FloatArray = NDArray[np.float64]

#: Fewest takes with annotations that :func:`train_effort_model` accepts (grouped CV needs them).
MIN_TAKES = 3
#: Fewest annotated frames per factor.
MIN_ANNOTATED_FRAMES = 30
#: Literature descriptors that are positive magnitudes; features take their logarithm.
_LOG_FEATURES = ("weight_kinetic", "time_acceleration", "flow_jerk")
_LINK_CLIP = 0.95
_MAD_TO_SD = 1.4826
#: The factor descriptors of priors stored before the prior recorded its own (they read
#: these, and keep reading them when loaded).
LEGACY_PRIOR_DESCRIPTORS: tuple[str, ...] = (
    "space_path",
    "weight_energy",
    "time_rate",
    "flow_jerk_ratio",
)


def _check_squash(squash: float) -> float:
    s = float(squash)
    if not (np.isfinite(s) and s > 0):
        raise ValueError(f"squash must be a positive number; got {squash!r}")
    return s


# --------------------------------------------------------------------------- the prior


class DescriptorPrior(BaseEstimator):
    """The descriptor prior: each factor from its own decorrelated descriptor (no annotations).

    Parameters
    ----------
    region : str, default "whole_body"
        Body region whose descriptors are read (:data:`~._regions.REGIONS`).
    window : float, default 1.0
        Seconds of the per-frame descriptor window.
    squash : float, default 3.0
        ``factor = tanh(z / squash)`` for a robust z-score ``z``: a take three robust SDs above
        the reference median reads ``tanh(1) = 0.76``. A gentle squash keeps takes at the
        edge of the reference set editable (a saturated tanh no longer moves).

    Attributes
    ----------
    center_ : ndarray of shape (4,)
        Median of each factor's descriptor over the reference takes.
    scale_ : ndarray of shape (4,)
        ``1.4826 * MAD`` of each (the SD when the MAD is 0; never below 1e-6).
    reference_sd_ : ndarray of shape (4,)
        SD of each factor's take-level prediction over the reference takes (the knob unit is
        half of it).
    descriptor_correlation_ : ndarray of shape (4, 4)
        Pearson correlation of the four factor descriptors over the reference takes.
    literature_correlation_ : ndarray of shape (4, 4)
        The same for the literature forms (:data:`~._descriptors.RAW_FACTOR_DESCRIPTORS`).
    n_reference_ : int
        Number of reference takes.
    descriptors_ : tuple of str
        The descriptor of each factor (:data:`FACTORS` order) the prior was scaled on: those of
        :data:`~._descriptors.FACTOR_DESCRIPTORS` when it was fitted (a stored prior keeps
        reading the descriptors it was scaled on).
    """

    kind = "descriptor_prior"
    needs_bands = False

    def __init__(
        self, region: str = "whole_body", window: float = DEFAULT_WINDOW, squash: float = 3.0
    ) -> None:
        self.region = region
        self.window = window
        self.squash = squash

    def descriptors(self, motion: Motion, *, frames: bool = True) -> EffortDescriptors:
        """The descriptors this model reads, of ``motion``."""
        return effort_descriptors(motion, self.region, self.window, bands=False, frames=frames)

    def fit(self, X: Sequence[Motion | EffortDescriptors], y: object = None) -> DescriptorPrior:
        """Scale the prior on reference takes ``X`` (Motions or descriptors); ``y`` is ignored."""
        check_region(self.region)
        _check_squash(self.squash)
        descs = [
            d if isinstance(d, EffortDescriptors) else self.descriptors(d, frames=False) for d in X
        ]
        if len(descs) < 2:
            raise ValueError(f"the prior needs at least 2 reference takes; got {len(descs)}")
        self.descriptors_ = tuple(FACTOR_DESCRIPTORS[f] for f in FACTORS)
        cols = [descs[0].names.index(n) for n in self.descriptors_]
        raw = [descs[0].names.index(RAW_FACTOR_DESCRIPTORS[f]) for f in FACTORS]
        D = np.array([d.take[cols] for d in descs])
        R = np.array([d.take[raw] for d in descs])
        center = np.median(D, axis=0)
        scale = _MAD_TO_SD * np.median(np.abs(D - center), axis=0)
        scale = np.where(scale > 1e-12, scale, D.std(axis=0))
        self.center_ = center
        self.scale_ = np.maximum(scale, 1e-6)
        self.n_reference_ = len(descs)
        values = self._squash_z(D)
        self.reference_sd_ = np.maximum(values.std(axis=0, ddof=1), 1e-3)
        self.descriptor_correlation_ = _corr(D)
        self.literature_correlation_ = _corr(R)
        return self

    def _squash_z(self, D: FloatArray) -> FloatArray:
        return np.tanh((D - self.center_) / self.scale_ / float(self.squash))

    def _columns(self, desc: EffortDescriptors) -> list[int]:
        if desc.region != self.region:
            raise ValueError(
                f"descriptors are of region {desc.region!r}; the model reads {self.region!r}"
            )
        return [desc.names.index(n) for n in self.descriptors_]

    def factor_values(self, desc: EffortDescriptors) -> FloatArray:
        """Take-level factor values ``(4,)`` from descriptors."""
        check_is_fitted(self, "center_")
        return self._squash_z(desc.take[self._columns(desc)])

    def factor_frames(self, desc: EffortDescriptors) -> FloatArray:
        """Per-frame factor curves ``(T, 4)`` from descriptors."""
        check_is_fitted(self, "center_")
        return self._squash_z(desc.frames[:, self._columns(desc)])

    def predict_frames(self, motion: Motion) -> FloatArray:
        """Per-frame factor curves ``(T, 4)`` of a take, columns :data:`FACTORS`."""
        return self.factor_frames(self.descriptors(motion))

    def predict_take(self, motion: Motion) -> dict[str, float]:
        """Take-level ``{factor: value}``."""
        v = self.factor_values(self.descriptors(motion, frames=False))
        return {f: float(x) for f, x in zip(FACTORS, v, strict=True)}

    def report(self) -> dict[str, Any]:
        """What the prior reports: reference size, knob unit and the correlation matrices."""
        check_is_fitted(self, "center_")
        return {
            "model": self.kind,
            "factors": list(FACTORS),
            "descriptors": list(self.descriptors_),
            "n_reference": int(self.n_reference_),
            "reference_sd": _floats(self.reference_sd_),
            "descriptor_correlation": self.descriptor_correlation_.tolist(),
            "literature_descriptors": [RAW_FACTOR_DESCRIPTORS[f] for f in FACTORS],
            "literature_correlation": self.literature_correlation_.tolist(),
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready parameters and fitted state."""
        check_is_fitted(self, "center_")
        return {
            "kind": self.kind,
            "params": {
                "region": self.region,
                "window": float(self.window),
                "squash": float(self.squash),
            },
            "fitted": {
                "center": _floats(self.center_),
                "scale": _floats(self.scale_),
                "reference_sd": _floats(self.reference_sd_),
                "descriptor_correlation": self.descriptor_correlation_.tolist(),
                "literature_correlation": self.literature_correlation_.tolist(),
                "n_reference": int(self.n_reference_),
                "descriptors": list(self.descriptors_),
            },
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DescriptorPrior:
        """The prior :meth:`to_dict` wrote (ValueError for another kind or missing keys)."""
        _check_kind(data, cls.kind)
        try:
            model = cls(**data["params"])
            f = data["fitted"]
            model.center_ = _vector(f["center"], "center", 4)
            model.scale_ = _vector(f["scale"], "scale", 4)
            model.reference_sd_ = _vector(f["reference_sd"], "reference_sd", 4)
            model.descriptor_correlation_ = np.asarray(f["descriptor_correlation"], dtype=float)
            model.literature_correlation_ = np.asarray(f["literature_correlation"], dtype=float)
            model.n_reference_ = int(f["n_reference"])
            model.descriptors_ = _prior_descriptors(f.get("descriptors", LEGACY_PRIOR_DESCRIPTORS))
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a complete {cls.kind} dictionary: {exc}") from exc
        check_region(model.region)
        return model


def _prior_descriptors(names: object) -> tuple[str, ...]:
    """A stored prior's factor descriptors, checked: one per factor, each of that factor."""
    out = tuple(str(n) for n in names) if isinstance(names, list | tuple) else ()
    if len(out) != len(FACTORS) or any(
        DESCRIPTOR_SIGNS.get(n, ("", 0))[0] != f for n, f in zip(out, FACTORS, strict=True)
    ):
        raise ValueError(
            f"descriptors must name one descriptor of each factor ({', '.join(FACTORS)}); "
            f"got {names!r}"
        )
    return out


# ------------------------------------------------------------------------ learned model


def effort_features(desc: EffortDescriptors, names: Sequence[str] = DESCRIPTORS) -> FloatArray:
    """The learned model's per-frame features ``(T, 2 D)`` from descriptors with band
    energies: each descriptor of ``names`` (default every one of
    :data:`~._descriptors.DESCRIPTORS`, ``D`` of them) over the frame's window, then the same
    over the whole take (the context an annotator sees); the positive literature magnitudes as
    logarithms. A model stored with fewer descriptors than this engine computes names its own."""
    if desc.names != DESCRIPTORS:
        raise ValueError("the learned model's features need descriptors with band energies")
    X = desc.frames.copy()
    for name in _LOG_FEATURES:
        k = DESCRIPTORS.index(name)
        X[:, k] = np.log(np.maximum(X[:, k], 1e-12))
    x = _take_features(desc)
    if tuple(names) != DESCRIPTORS:
        cols = [DESCRIPTORS.index(n) for n in names]
        X, x = X[:, cols], x[cols]
    return np.hstack([X, np.tile(x, (X.shape[0], 1))])


def _take_features(desc: EffortDescriptors) -> FloatArray:
    x = desc.take.copy()
    for name in _LOG_FEATURES:
        k = DESCRIPTORS.index(name)
        x[k] = np.log(max(x[k], 1e-12))
    return x


class EffortRegressor(RegressorMixin, BaseEstimator):
    """Ridge regression from window descriptors to the four Effort factors.

    One ridge model per factor on standardised features (:func:`effort_features`), fitted to
    ``arctanh(clip(y, -0.95, 0.95))`` and predicted through ``tanh``, so predictions lie in
    ``(-1, 1)``. Rows whose target is NaN for a factor are left out of that factor's fit.

    Parameters
    ----------
    alpha : float, default 10.0
        Ridge penalty on the standardised coefficients.
    region : str, default "whole_body"
        Body region whose descriptors are the features.
    window : float, default 1.0
        Seconds of the descriptor window.

    Attributes
    ----------
    mean_ : ndarray of shape (n_features,)
        Feature means over the training frames (``n_features = 2 * len(DESCRIPTORS)``).
    scale_ : ndarray of shape (n_features,)
        Feature SDs (1 where a feature is constant).
    coef_ : ndarray of shape (4, n_features)
        Coefficients on the standardised features, one row per factor.
    intercept_ : ndarray of shape (4,)
        Intercepts in link space.
    n_features_in_ : int
        Number of features seen in ``fit``.
    n_frames_ : ndarray of shape (4,)
        Annotated frames each factor was fitted on.
    reference_sd_ : ndarray of shape (4,)
        SD over the training takes (``groups``; all rows as one take without them: then the SD
        over frames) of each factor's take-level prediction; the knob unit is half of it.
    features_ : tuple of str
        Only on a model read by :meth:`from_dict`: the descriptors it was trained on (a model
        stored before this engine added descriptors reads the ones it knew; a fitted model
        reads every one of :data:`~._descriptors.DESCRIPTORS`).
    """

    kind = "effort_ridge"
    needs_bands = True

    def __init__(
        self, alpha: float = 10.0, region: str = "whole_body", window: float = DEFAULT_WINDOW
    ) -> None:
        self.alpha = alpha
        self.region = region
        self.window = window

    def descriptors(self, motion: Motion, *, frames: bool = True) -> EffortDescriptors:
        """The descriptors this model reads (per-frame ones are always needed)."""
        return effort_descriptors(motion, self.region, self.window, bands=True, frames=True)

    def fit(self, X: ArrayLike, y: ArrayLike, groups: ArrayLike | None = None) -> EffortRegressor:
        """Fit on features ``X`` (n, D) and targets ``y`` (n, 4), NaN where not annotated."""
        check_region(self.region)
        if not (np.isfinite(float(self.alpha)) and float(self.alpha) >= 0):
            raise ValueError(f"alpha must be a non-negative number; got {self.alpha!r}")
        Xa = np.asarray(X, dtype=np.float64)
        Y = np.asarray(y, dtype=np.float64)
        if Xa.ndim != 2 or Y.shape != (Xa.shape[0], len(FACTORS)):
            raise ValueError(
                f"X must have shape (n, D) and y (n, {len(FACTORS)}); got {Xa.shape} and {Y.shape}"
            )
        if not np.isfinite(Xa).all():
            raise ValueError("X contains NaN or infinite values")
        _check_targets_range(Y)
        self.mean_ = Xa.mean(axis=0)
        sd = Xa.std(axis=0)
        self.scale_ = np.where(sd > 1e-12, sd, 1.0)
        Z = (Xa - self.mean_) / self.scale_
        self.coef_ = np.zeros((len(FACTORS), Xa.shape[1]))
        self.intercept_ = np.zeros(len(FACTORS))
        self.n_frames_ = np.zeros(len(FACTORS), dtype=np.int64)
        for k, f in enumerate(FACTORS):
            ok = np.isfinite(Y[:, k])
            if ok.sum() < 2 or np.ptp(Y[ok, k]) == 0:
                raise ValueError(f"factor {f!r} needs at least 2 annotated frames that vary")
            t = np.arctanh(np.clip(Y[ok, k], -_LINK_CLIP, _LINK_CLIP))
            r = Ridge(alpha=float(self.alpha)).fit(Z[ok], t)
            self.coef_[k] = r.coef_
            self.intercept_[k] = r.intercept_
            self.n_frames_[k] = int(ok.sum())
        self.n_features_in_ = Xa.shape[1]
        link = self._link(Xa)
        g = (
            np.zeros(Xa.shape[0], dtype=int)
            if groups is None
            else _group_codes(groups, Xa.shape[0])
        )
        if np.unique(g).size >= 2:
            takes = np.tanh(np.array([link[g == k].mean(axis=0) for k in np.unique(g)]))
            sd_ref = takes.std(axis=0, ddof=1)
        else:
            sd_ref = np.tanh(link).std(axis=0, ddof=1)
        self.reference_sd_ = np.maximum(sd_ref, 1e-3)
        return self

    def _link(self, X: FloatArray) -> FloatArray:
        return ((X - self.mean_) / self.scale_) @ self.coef_.T + self.intercept_

    def predict(self, X: ArrayLike) -> FloatArray:
        """Factor values ``(n, 4)`` in ``(-1, 1)`` for features ``X`` (n, D)."""
        check_is_fitted(self, "coef_")
        Xa = np.asarray(X, dtype=np.float64)
        if Xa.ndim != 2 or Xa.shape[1] != self.n_features_in_:
            raise ValueError(f"X must have shape (n, {self.n_features_in_}); got {Xa.shape}")
        return np.tanh(self._link(Xa))

    def score(self, X: ArrayLike, y: ArrayLike, sample_weight: ArrayLike | None = None) -> float:
        """Mean R² over the factors, on annotated rows."""
        P = self.predict(X)
        Y = np.asarray(y, dtype=np.float64)
        scores = [
            r2_score(Y[ok, k], P[ok, k]) for k in range(4) if (ok := np.isfinite(Y[:, k])).any()
        ]
        return float(np.mean(scores))

    def factor_frames(self, desc: EffortDescriptors) -> FloatArray:
        """Per-frame factor curves ``(T, 4)`` from descriptors."""
        _same_region(desc, self.region)
        return self.predict(effort_features(desc, self._feature_names()))

    def factor_values(self, desc: EffortDescriptors) -> FloatArray:
        """Take-level values ``(4,)``: ``tanh`` of the mean per-frame link."""
        check_is_fitted(self, "coef_")
        _same_region(desc, self.region)
        return np.tanh(self._link(effort_features(desc, self._feature_names())).mean(axis=0))

    def _feature_names(self) -> tuple[str, ...]:
        return tuple(getattr(self, "features_", DESCRIPTORS))

    def predict_frames(self, motion: Motion) -> FloatArray:
        """Per-frame factor curves ``(T, 4)`` of a take."""
        return self.factor_frames(self.descriptors(motion))

    def predict_take(self, motion: Motion) -> dict[str, float]:
        """Take-level ``{factor: value}``."""
        v = self.factor_values(self.descriptors(motion))
        return {f: float(x) for f, x in zip(FACTORS, v, strict=True)}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready parameters and fitted state."""
        check_is_fitted(self, "coef_")
        return {
            "kind": self.kind,
            "params": {
                "alpha": float(self.alpha),
                "region": self.region,
                "window": float(self.window),
            },
            "fitted": {
                "features": list(self._feature_names()),
                "mean": _floats(self.mean_),
                "scale": _floats(self.scale_),
                "coef": self.coef_.tolist(),
                "intercept": _floats(self.intercept_),
                "n_frames": [int(n) for n in self.n_frames_],
                "reference_sd": _floats(self.reference_sd_),
            },
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EffortRegressor:
        """The model :meth:`to_dict` wrote (ValueError for another kind or missing keys)."""
        _check_kind(data, cls.kind)
        try:
            model = cls(**data["params"])
            f = data["fitted"]
            names = tuple(str(n) for n in f["features"])
            if not names or any(n not in DESCRIPTORS for n in names):
                raise ValueError("the model was trained on other descriptors than this engine's")
            D = 2 * len(names)
            model.features_ = names
            model.mean_ = _vector(f["mean"], "mean", D)
            model.scale_ = _vector(f["scale"], "scale", D)
            model.coef_ = np.asarray(f["coef"], dtype=np.float64).reshape(len(FACTORS), D)
            model.intercept_ = _vector(f["intercept"], "intercept", 4)
            model.n_frames_ = np.asarray(f["n_frames"], dtype=np.int64)
            model.reference_sd_ = _vector(f["reference_sd"], "reference_sd", 4)
            model.n_features_in_ = D
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a complete {cls.kind} dictionary: {exc}") from exc
        check_region(model.region)
        return model


EffortModel = DescriptorPrior | EffortRegressor


def model_from_dict(data: dict[str, Any]) -> EffortModel:
    """A :class:`DescriptorPrior` or :class:`EffortRegressor` from its ``to_dict``."""
    kind = data.get("kind") if isinstance(data, dict) else None
    for cls in (DescriptorPrior, EffortRegressor):
        if kind == cls.kind:
            return cls.from_dict(data)
    raise ValueError(
        f"unknown Effort model kind {kind!r}; known: {DescriptorPrior.kind}, {EffortRegressor.kind}"
    )


# ---------------------------------------------------------------------------- training


@dataclass(frozen=True, eq=False)
class EffortTraining:
    """What :func:`train_effort_model` returns: the model fitted on every take, and its scores.

    ``cv`` and ``baseline`` map each factor to ``{"spearman", "r2", "sign_accuracy",
    "n_frames"}`` (pooled out-of-fold frames); ``baseline`` is the descriptor prior's, on the
    same folds, scaled on each fold's training takes.
    """

    model: EffortRegressor
    cv: dict[str, dict[str, float | int]]
    baseline: dict[str, dict[str, float | int]]
    n_takes: int
    n_annotated_frames: int
    n_splits: int
    prior_report: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the model as :meth:`EffortRegressor.to_dict`)."""
        return {
            "model": self.model.to_dict(),
            "cv": self.cv,
            "baseline": self.baseline,
            "n_takes": self.n_takes,
            "n_annotated_frames": self.n_annotated_frames,
            "n_splits": self.n_splits,
            "prior": self.prior_report,
        }


def _check_inputs(
    motions: Sequence[Motion], targets: Sequence[ArrayLike], take_ids: Sequence[Any] | None
) -> tuple[list[Motion], list[FloatArray], list[Any]]:
    ms = list(motions)
    ts = [np.asarray(t, dtype=np.float64) for t in targets]
    ids = list(range(len(ms))) if take_ids is None else list(take_ids)
    if not (len(ms) == len(ts) == len(ids)):
        raise ValueError(
            f"motions, targets and take_ids must have one entry per take; got {len(ms)}, "
            f"{len(ts)} and {len(ids)}"
        )
    for i, (m, t) in enumerate(zip(ms, ts, strict=True)):
        if not isinstance(m, Motion):
            raise ValueError(f"motions[{i}] must be a Motion; got {type(m).__name__}")
        if t.shape != (m.n_frames, len(FACTORS)):
            raise ValueError(
                f"targets[{i}] must have shape ({m.n_frames}, {len(FACTORS)}) (frames x "
                f"{', '.join(FACTORS)}, NaN where not annotated); got {t.shape}"
            )
        _check_targets_range(t)
    return ms, ts, ids


def _check_targets_range(Y: FloatArray) -> None:
    ok = np.isfinite(Y)
    if np.isinf(Y).any() or (np.abs(Y[ok]) > 1).any():
        raise ValueError("targets must lie in [-1, 1] (NaN where not annotated)")


def _check_enough(Y: FloatArray, groups: NDArray[np.int64]) -> None:
    annotated = np.isfinite(Y).any(axis=1)
    n_takes = np.unique(groups[annotated]).size
    if n_takes < MIN_TAKES:
        raise ValueError(
            f"training needs annotated frames in at least {MIN_TAKES} takes; got {n_takes}"
        )
    for k, f in enumerate(FACTORS):
        ok = np.isfinite(Y[:, k])
        if ok.sum() < MIN_ANNOTATED_FRAMES:
            raise ValueError(
                f"factor {f!r} has {int(ok.sum())} annotated frames; at least "
                f"{MIN_ANNOTATED_FRAMES} are needed"
            )
        if np.ptp(Y[ok, k]) == 0:
            raise ValueError(f"factor {f!r} never varies (every annotation is {Y[ok, k][0]:g})")
        if np.unique(groups[ok]).size < 2:
            raise ValueError(f"factor {f!r} is annotated in a single take; grouped CV needs 2")


def _group_codes(groups: ArrayLike, n: int) -> NDArray[np.int64]:
    g = np.asarray(groups)
    if g.shape != (n,):
        raise ValueError(f"groups must have shape ({n},); got {g.shape}")
    return np.unique(g, return_inverse=True)[1].astype(np.int64)


def _scores(y: FloatArray, p: FloatArray) -> dict[str, dict[str, float | int]]:
    out: dict[str, dict[str, float | int]] = {}
    for k, f in enumerate(FACTORS):
        ok = np.isfinite(y[:, k])
        yt, yp = y[ok, k], p[ok, k]
        rho = spearmanr(yt, yp).statistic if np.ptp(yp) > 0 and np.ptp(yt) > 0 else 0.0
        nz = yt != 0
        out[f] = {
            "spearman": float(np.nan_to_num(rho)),
            "r2": float(r2_score(yt, yp)) if yt.size > 1 else 0.0,
            "sign_accuracy": float(np.mean(np.sign(yp[nz]) == np.sign(yt[nz])))
            if nz.any()
            else 0.0,
            "n_frames": int(ok.sum()),
        }
    return out


def cross_validate_effort(
    motions: Sequence[Motion],
    targets: Sequence[ArrayLike],
    take_ids: Sequence[Any] | None = None,
    *,
    region: str = "whole_body",
    window: float = DEFAULT_WINDOW,
    alpha: float = 10.0,
    n_splits: int = 5,
    _descriptors: list[EffortDescriptors] | None = None,
) -> dict[str, Any]:
    """Grouped cross-validation of :class:`EffortRegressor` and of the prior on the same folds.

    Parameters
    ----------
    motions : sequence of Motion
        The takes.
    targets : sequence of (T_i, 4) arrays
        Per-frame annotations of each take, columns :data:`FACTORS`, NaN where not annotated.
    take_ids : sequence, optional
        One id per take; entries with the same id form one group (default: each take its own).
    region, window, alpha
        As :class:`EffortRegressor`.
    n_splits : int, default 5
        Folds (at most the number of groups). Folds split groups, never frames of one group.

    Returns
    -------
    dict
        ``{"cv": {factor: {"spearman", "r2", "sign_accuracy", "n_frames"}}, "baseline": {...},
        "n_takes", "n_annotated_frames", "n_splits"}``.

    Raises
    ------
    ValueError
        Fewer than :data:`MIN_TAKES` annotated takes, fewer than :data:`MIN_ANNOTATED_FRAMES`
        frames of a factor, a factor that never varies, or badly shaped inputs.
    """
    ms, ts, ids = _check_inputs(motions, targets, take_ids)
    check_region(region)
    descs = (
        [effort_descriptors(m, region, window) for m in ms]
        if _descriptors is None
        else _descriptors
    )
    per_take_groups = _group_codes(np.array([str(i) for i in ids]), len(ids))
    X = np.concatenate([effort_features(d) for d in descs])
    Y = np.concatenate(ts)
    rows = np.concatenate([np.full(m.n_frames, i) for i, m in enumerate(ms)])
    groups = per_take_groups[rows]
    _check_enough(Y, groups)
    annotated_groups = np.unique(groups[np.isfinite(Y).any(axis=1)])
    k = int(min(n_splits, annotated_groups.size))
    if k < 2:
        raise ValueError(f"n_splits must be at least 2; got {n_splits}")
    P = np.full_like(Y, np.nan)
    B = np.full_like(Y, np.nan)
    for train, test in GroupKFold(n_splits=k).split(X, Y, groups):
        model = EffortRegressor(alpha=alpha, region=region, window=window)
        model.fit(X[train], Y[train], groups[train])
        P[test] = model.predict(X[test])
        train_takes = np.unique(rows[train])
        prior = DescriptorPrior(region=region, window=window).fit([descs[i] for i in train_takes])
        for i in np.unique(rows[test]):
            B[rows == i] = prior.factor_frames(descs[i])
    return {
        "cv": _scores(Y, P),
        "baseline": _scores(Y, B),
        "n_takes": int(annotated_groups.size),
        "n_annotated_frames": int(np.isfinite(Y).any(axis=1).sum()),
        "n_splits": k,
    }


def train_effort_model(
    motions: Sequence[Motion],
    targets: Sequence[ArrayLike],
    take_ids: Sequence[Any] | None = None,
    *,
    region: str = "whole_body",
    window: float = DEFAULT_WINDOW,
    alpha: float = 10.0,
    n_splits: int = 5,
) -> EffortTraining:
    """Cross-validate (:func:`cross_validate_effort`), then fit an :class:`EffortRegressor` on
    every annotated take. Arguments and errors as :func:`cross_validate_effort`."""
    ms, ts, ids = _check_inputs(motions, targets, take_ids)
    descs = [effort_descriptors(m, region, window) for m in ms]
    scores = cross_validate_effort(
        ms,
        ts,
        ids,
        region=region,
        window=window,
        alpha=alpha,
        n_splits=n_splits,
        _descriptors=descs,
    )
    X = np.concatenate([effort_features(d) for d in descs])
    Y = np.concatenate(ts)
    groups = np.concatenate([np.full(m.n_frames, str(i)) for i, m in zip(ids, ms, strict=True)])
    model = EffortRegressor(alpha=alpha, region=region, window=window).fit(X, Y, groups)
    prior = DescriptorPrior(region=region, window=window).fit(descs)
    return EffortTraining(
        model=model,
        cv=scores["cv"],
        baseline=scores["baseline"],
        n_takes=scores["n_takes"],
        n_annotated_frames=scores["n_annotated_frames"],
        n_splits=scores["n_splits"],
        prior_report=prior.report(),
    )


# ----------------------------------------------------------------------------- helpers


def _corr(D: FloatArray) -> FloatArray:
    sd = D.std(axis=0)
    Z = (D - D.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
    C = Z.T @ Z / D.shape[0]
    np.fill_diagonal(C, 1.0)
    return C


def _floats(a: ArrayLike) -> list[float]:
    return [float(x) for x in np.asarray(a, dtype=np.float64).ravel()]


def _vector(values: object, name: str, n: int) -> FloatArray:
    v = np.asarray(values, dtype=np.float64)
    if v.shape != (n,) or not np.isfinite(v).all():
        raise ValueError(f"{name} must be {n} finite numbers; got shape {v.shape}")
    return v


def _check_kind(data: object, kind: str) -> None:
    if not isinstance(data, dict) or data.get("kind") != kind:
        got = data.get("kind") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"expected a {kind!r} model dictionary; got {got!r}")


def _same_region(desc: EffortDescriptors, region: str) -> None:
    if desc.region != region:
        raise ValueError(f"descriptors are of region {desc.region!r}; the model reads {region!r}")
