"""High versus low intensity classification of takes (dissertation 7.4, 7.4.1, 7.4.2).

7.4 separates high and low intensity renditions of a phrase linearly, frame by frame, from the
arm's kinematic chain, with Linear Discriminant Analysis or Fisher's discriminant (7.4.1), and
plots the projection onto the discriminant across frames (Figure 7.17): "during periods of
action ... the classes are clearly separated. As the movement lulls to more normal and static
phases, the classification, as expected, converges." Hence:

* :class:`IntensityClassifier` scores every frame with a linear discriminant on a feature set of
  :mod:`motionlab.laban.features`, labels only *moving* frames (:func:`~.features.moving_mask`)
  and calls a take high when at least half of its moving frames are high; optionally it scores
  takes relative to neutral takes of the same movement from window-averaged features (see
  "Transfer" below).
* :class:`MeanSpeedClassifier` is the baseline: one threshold on the mean arm angular speed,
  fitted on the training frames, evaluated the same way.
* :func:`evaluate` is grouped cross-validation by take (scikit-learn ``GroupKFold``);
  :func:`evaluate_transfer` trains on one set of takes (one movement) and tests on others;
  :func:`select_model` picks parameters by grouped CV on the training takes alone.
* :func:`projection` gives Figure 7.17's plot data; :func:`lle_embedding` the 7.4.2 embedding.

Discriminants. ``"lda"`` is scikit-learn's ``LinearDiscriminantAnalysis`` (shared covariance
``Σ``, ``w = Σ⁻¹(μ1 - μ0)`` plus the Gaussian-prior threshold). ``"fisher"`` is computed here:
``w = Sw⁻¹ (m1 - m0)`` with ``Sw = Σ0 + Σ1`` the sum of the class covariance matrices, exactly the
denominator of 7.4.1's ratio ``S = (w · (μ1 - μ0))² / (wᵀ(Σ0 + Σ1)w)``, thresholded halfway
between the projected class means. Both report the Fisher ratio ``J = wᵀSb w / wᵀSw w`` with
``Sb = (m1 - m0)(m1 - m0)ᵀ`` on the training frames (equal to 7.4.1's ``S``).

Choice of the default feature set (measured with LDA, moving threshold 0.5 rad/s). Trained on
the Bandai Namco "raise-up-both-hands" takes (dataset 2, 10 active vs 10 exhausted) and tested on
dataset 1's 14 active vs tired takes of six other movements (bow, byebye, dash, guide, run,
walk), correct takes: ``arm_metric`` 7/14 (chance: within the movement it reaches 0.88 of moving
frames, but it learns the posture of the raised arms), ``arm_metric+speed`` 8/14, ``speed``
9/14, ``arm_speed`` 10/14, ``posture`` 12/14, ``speed+posture`` and ``arm_speed+posture`` 12/14
(``speed+posture`` has the most moving frames right, 0.79); the mean-speed baseline gets 8/14.
The candidate sets were fixed before the comparison and nothing was fitted on dataset 1, but
the choice among them was made on that transfer set, so its score is optimistic. The two
misses are tired "dash" and tired "run": their arms swing nearly as fast as the active ones.
Within raise-up-both-hands (GroupKFold by take) ``speed+posture`` gets 0.999 of moving frames
and every take.

Transfer to other movements. Intensity is relative: a tired dash still swings its arms faster
(mean log arm speed 0.83) than an active bow (-0.02), so no absolute threshold or frame-level
discriminant learnt on one movement can hold for all. Two further families were each chosen
*on training data only* and then scored once on the 14 dataset-1 takes (the second was designed
after the first had been scored there, knowing only which takes it missed):

* neutral reference, frame level (``reference="neutral"``, the default feature set): frames are
  centred on the movement's ``normal`` take(s); 12/14 (tired dash and run still high).
* neutral reference, take level (``reference="neutral"``, ``aggregate="mean"``, ``window``):
  one mean row per take, LDA with shrinkage, the neutral rendition as the threshold. Selected by
  :func:`select_model` among :data:`NEUTRAL_REFERENCE_CANDIDATES` (grouped CV on
  raise-up-both-hands, references: its 10 normal takes): :data:`NEUTRAL_REFERENCE_MODEL`
  (``arm_speed+posture``, 2 s) with 0.984 of moving frames and every take (fisher ratio 23).
  Checked, still before the transfer set, on CMU subject 7 relative to his normal walk: brisk
  high, both slow walks low (3/3; the frame-level family got 1/3 there). On the transfer set,
  against each movement's ``normal`` take(s): 13/14 takes (0.929; per movement 1.0 except run,
  1/2), 0.882 of moving frames; the mean-speed baseline 8/14 and 0.624. The miss is tired
  "run": the only normal run is a 24-frame (0.8 s) clip with slower arms (mean log speed 0.16)
  than the tired run (0.55): against it the tired run is the livelier one, and whether that clip
  is unrepresentative cannot be told from these data.

A reference-free family of scale-free take statistics (trunk posture, fraction of time near
peak speed, peak-to-mean speed, dimensionless jerk, hand-to-humerus speed ratio) separated the
training takes (LOO 0.95-1.0) but its scores on the CMU walks were offset by the movement (all
positive or all negative), so it was not taken to the transfer set. A post-hoc variant, found
after the run miss was seen and therefore not a fair test, which pools the movement's 13 other
renditions (normal and 12 other styles) as the reference, fixes run but misses bow and guide
(12/14). More training movements do not change the picture either: training on
raise-up-both-hands plus five of the six dataset-1 movements and testing the sixth, each in
turn (parameters chosen by leave-one-movement-out CV inside the training movements), again
gives 13/14, the tired run still high (0.51 of its moving frames); the baseline 8/14.

Models serialise with :meth:`IntensityClassifier.to_dict` / :meth:`~IntensityClassifier.from_dict`
to JSON-able dicts, never pickle.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import uniform_filter1d
from scipy.sparse.csgraph import connected_components
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.manifold import LocallyLinearEmbedding
from sklearn.model_selection import GroupKFold
from sklearn.neighbors import kneighbors_graph

from motionlab.kinematics import Motion
from motionlab.laban.features import (
    DEFAULT_FEATURES,
    DEFAULT_MOVING_THRESHOLD,
    FEATURE_SETS,
    Side,
    arm_speed,
    compute_features,
    moving_mask,
    to_standard,
)

__all__ = [
    "HIGH",
    "LOW",
    "NEUTRAL_REFERENCE_CANDIDATES",
    "NEUTRAL_REFERENCE_MODEL",
    "IntensityClassifier",
    "MeanSpeedClassifier",
    "cv_folds",
    "evaluate",
    "evaluate_transfer",
    "fisher_discriminant",
    "fisher_ratio",
    "lle_embedding",
    "projection",
    "select_model",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
Discriminant = Literal["lda", "fisher"]
Reference = Literal["none", "neutral"]
Aggregate = Literal["frames", "mean"]
#: Per-take neutral references: one list of motions per take (or ``None`` for none).
References = Sequence[Sequence[Motion] | Motion | None] | None

HIGH = "high"
LOW = "low"
_LABELS = (LOW, HIGH)
_FORMAT = "motionlab.laban.IntensityClassifier"
_BASELINE_FORMAT = "motionlab.laban.MeanSpeedClassifier"

#: The candidates of the neutral-reference family (module docstring, "Transfer"), fixed before
#: any of them was scored on the transfer set: four speed-based feature sets times three windows
#: (seconds; added because without a window no set reached 0.9 of training frames).
NEUTRAL_REFERENCE_CANDIDATES: tuple[dict[str, Any], ...] = tuple(
    {"features": features, "window": window, "reference": "neutral", "aggregate": "mean"}
    for features in ("arm_speed", "speed", "arm_speed+posture", "speed+posture")
    for window in (0.5, 1.0, 2.0)
)
#: The one :func:`select_model` picks from them on raise-up-both-hands (grouped CV by take).
NEUTRAL_REFERENCE_MODEL: dict[str, Any] = {
    "features": "arm_speed+posture",
    "window": 2.0,
    "reference": "neutral",
    "aggregate": "mean",
}


# --------------------------------------------------------------------------- discriminants


def _as_two_class(X: ArrayLike, y: ArrayLike) -> tuple[FloatArray, NDArray[np.bool_]]:
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y).astype(bool)
    if X.ndim != 2 or y.shape != (X.shape[0],):
        raise ValueError(f"X must be (N, D) and y (N,); got {X.shape} and {y.shape}")
    if y.all() or not y.any():
        raise ValueError("both classes need at least one sample")
    return X, y


def fisher_ratio(w: ArrayLike, X: ArrayLike, y: ArrayLike) -> float:
    """Fisher's ratio ``J = wᵀSb w / wᵀSw w`` of direction ``w`` on samples ``X`` (7.4.1).

    ``y`` is boolean (or 0/1), True for class 1; ``Sb = (m1 - m0)(m1 - m0)ᵀ`` and
    ``Sw = Σ0 + Σ1`` with ``Σc`` the (1/N_c) covariance matrix of class ``c``.
    """
    X, y = _as_two_class(X, y)
    w = np.asarray(w, dtype=np.float64).reshape(-1)
    if w.shape != (X.shape[1],):
        raise ValueError(f"w must have shape ({X.shape[1]},); got {w.shape}")
    p0, p1 = X[~y] @ w, X[y] @ w
    within = p0.var() + p1.var()  # = wᵀ(Σ0 + Σ1)w
    between = (p1.mean() - p0.mean()) ** 2  # = wᵀ Sb w
    return float(between / within) if within > 0 else float("inf")


def fisher_discriminant(X: ArrayLike, y: ArrayLike) -> tuple[FloatArray, float]:
    """Fisher's direction ``w = Sw⁻¹(m1 - m0)`` and its threshold (7.4.1).

    Returns ``(w, c)``: a sample is class 1 when ``w · x > c``, ``c`` being the midpoint of the
    projected class means. A singular ``Sw`` (constant or collinear features) is inverted in the
    least-squares sense (pseudo-inverse).
    """
    X, y = _as_two_class(X, y)
    m0, m1 = X[~y].mean(axis=0), X[y].mean(axis=0)
    Sw = np.cov(X[~y], rowvar=False, bias=True).reshape(X.shape[1], -1)
    Sw = Sw + np.cov(X[y], rowvar=False, bias=True).reshape(X.shape[1], -1)
    w = np.linalg.lstsq(Sw, m1 - m0, rcond=None)[0]
    c = 0.5 * float(w @ (m0 + m1))
    return w, c


# --------------------------------------------------------------------------- data handling


def _check_labels(labels: Sequence[str], n: int) -> NDArray[np.bool_]:
    labels = list(labels)
    if len(labels) != n:
        raise ValueError(f"need one label per take: {n} takes, {len(labels)} labels")
    bad = sorted({str(v) for v in labels if v not in _LABELS})
    if bad:
        raise ValueError(f"labels must be 'high' or 'low'; got {bad}")
    return np.array([v == HIGH for v in labels])


def _check_motions(motions: Sequence[Motion]) -> list[Motion]:
    motions = list(motions)
    if not motions:
        raise ValueError("need at least one take")
    for i, m in enumerate(motions):
        if not isinstance(m, Motion):
            raise ValueError(f"take {i} must be a Motion; got {type(m).__name__}")
    return [to_standard(m) for m in motions]


def _stack(
    per_take: list[tuple[FloatArray, NDArray[np.bool_]]], y_take: NDArray[np.bool_]
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Moving frames of all takes with their take's label."""
    X = np.concatenate([Xt[mk] for Xt, mk in per_take])
    y = np.concatenate(
        [np.full(int(mk.sum()), yt) for (_, mk), yt in zip(per_take, y_take, strict=True)]
    )
    return X, y


def _check_references(references: References, n: int) -> list[list[Motion] | None]:
    """One list of neutral reference takes (or ``None``) per take, reduced to the standard."""
    if references is None:
        return [None] * n
    refs = list(references)
    if len(refs) != n:
        raise ValueError(f"need one reference list per take: {n} takes, {len(refs)} references")
    out: list[list[Motion] | None] = []
    for r in refs:
        if r is None:
            out.append(None)
        elif isinstance(r, Motion):
            out.append(_check_motions([r]))
        else:
            out.append(_check_motions(r))
    return out


class _TakeClassifier(ClassifierMixin, BaseEstimator):
    """Shared take-level logic: per-frame scores, moving frames, majority of moving frames."""

    side: Side
    moving_threshold: float

    def _frame_rows(self, motion: Motion) -> tuple[FloatArray, IntArray]:  # pragma: no cover
        raise NotImplementedError

    def _scores(self, X: FloatArray) -> FloatArray:  # pragma: no cover
        raise NotImplementedError

    def _offset(self, reference: Sequence[Motion] | None) -> FloatArray | None:
        """Feature offset subtracted from every row (None: rows are used as they are)."""
        return None

    def _take_rows(
        self, motion: Motion, reference: Sequence[Motion] | None = None
    ) -> tuple[FloatArray, IntArray, NDArray[np.bool_]]:
        X, index = self._frame_rows(motion)
        moving = moving_mask(motion, self.side, self.moving_threshold)[index]
        offset = self._offset(reference)
        if offset is not None:
            X = X - offset
        return X, index, moving

    def predict_frames(
        self, motion: Motion, reference: Sequence[Motion] | None = None
    ) -> dict[str, Any]:
        """Per-frame scores and labels of one take.

        Returns ``frame_index`` (T',) frames of ``motion`` the rows describe, ``score`` (T',)
        signed distance from the decision threshold (positive = high), ``moving`` (T',) bool,
        and ``label``: a list with ``"high"``/``"low"`` for moving frames and ``None`` for rest
        frames, which count as neither (7.4). ``reference``: the neutral takes of the same
        movement, needed by (and only used by) models with ``reference="neutral"``.
        """
        motion = to_standard(motion)
        X, index, moving = self._take_rows(motion, _one_reference(reference))
        score = self._scores(X)
        label = [
            (HIGH if s > 0 else LOW) if mv else None for s, mv in zip(score, moving, strict=True)
        ]
        return {"frame_index": index, "score": score, "moving": moving, "label": label}

    def _classify_rows(self, X: FloatArray, moving: NDArray[np.bool_]) -> dict[str, Any]:
        rows = moving if moving.any() else np.ones_like(moving)
        scores = self._scores(X[rows])
        fraction = float((scores > 0).mean())
        if getattr(self, "aggregate", "frames") == "mean":
            high = bool(scores.mean() > 0)
        else:
            high = fraction >= 0.5
        return {
            "label": HIGH if high else LOW,
            "high_fraction": fraction,
            "n_moving": int(moving.sum()),
        }

    def classify_take(
        self, motion: Motion, reference: Sequence[Motion] | None = None
    ) -> dict[str, Any]:
        """``{"label": "high"|"low", "high_fraction": f, "n_moving": n}`` for one take.

        ``high_fraction`` is the share of moving frames labelled high. With ``aggregate="frames"``
        the take is high when it is at least 0.5; with ``aggregate="mean"`` when the mean score
        of its moving frames is positive. A take with no moving frame is judged on all frames.
        """
        motion = to_standard(motion)
        X, _, moving = self._take_rows(motion, _one_reference(reference))
        return self._classify_rows(X, moving)

    def predict(self, motions: Sequence[Motion], references: References = None) -> list[str]:
        """Take labels (scikit-learn contract; ``score`` is then take accuracy)."""
        refs = _check_references(references, len(list(motions)))
        return [self.classify_take(m, r)["label"] for m, r in zip(motions, refs, strict=True)]

    def fit(
        self, motions: Sequence[Motion], labels: Sequence[str], references: References = None
    ) -> _TakeClassifier:
        """Fit on whole takes with one ``"high"``/``"low"`` label each; returns ``self``.

        ``references`` (one list of neutral takes per take) is needed by models with
        ``reference="neutral"`` and ignored by the others.
        """
        motions = _check_motions(motions)
        y_take = _check_labels(labels, len(motions))
        refs = _check_references(references, len(motions))
        rows = [self._take_rows(m, r) for m, r in zip(motions, refs, strict=True)]
        return self._fit_rows(rows, y_take)

    def _fit_rows(
        self,
        rows: list[tuple[FloatArray, IntArray, NDArray[np.bool_]]],
        y_take: NDArray[np.bool_],
    ) -> _TakeClassifier:
        X, y = _stack([(Xt, mk) for Xt, _, mk in rows], y_take)
        return self._fit_frames(X, y)

    def _fit_frames(self, X: FloatArray, y: NDArray[np.bool_]) -> _TakeClassifier:
        raise NotImplementedError  # pragma: no cover


def _one_reference(reference: Sequence[Motion] | Motion | None) -> list[Motion] | None:
    if reference is None:
        return None
    return _check_references([reference], 1)[0]


# --------------------------------------------------------------------------- the classifier


class IntensityClassifier(_TakeClassifier):
    """Linear discriminant between high and low intensity (7.4.1), scored frame by frame.

    Parameters: ``features`` a key of :data:`~motionlab.laban.features.FEATURE_SETS`; ``side``
    which arm(s); ``discriminant`` ``"lda"`` (scikit-learn) or ``"fisher"`` (computed here);
    ``moving_threshold`` the arm speed (rad/s) below which frames are rest and ignored, both in
    training and prediction. Three options change how takes of *other* movements are scored
    (see the module docstring, "Transfer"):

    ``window`` (seconds, default 0 = off)
        Every feature column is replaced by its centred moving average over ``window`` seconds
        (``scipy.ndimage.uniform_filter1d``, edges repeated) before anything else: effort is a
        quality of a phrase, not of an instant.
    ``reference`` ``"none"`` (default) or ``"neutral"``
        With ``"neutral"`` every take is scored relative to neutral (``normal``) renditions of the
        same movement, passed to :meth:`fit` / :meth:`classify_take` as ``reference``: the mean
        moving-frame feature row of the references is subtracted from every row, so log speeds
        become log speed ratios to the neutral and postures offsets from the neutral posture,
        and the decision threshold is the neutral itself (no intercept).
    ``aggregate`` ``"frames"`` (default) or ``"mean"``
        ``"frames"`` fits the discriminant on moving frames and calls a take high when at least
        half its moving frames are high (7.4). ``"mean"`` fits it on one row per take (the mean
        of its moving frames; LDA with Ledoit-Wolf shrinkage, ``solver="lsqr"``) and calls a
        take high when the mean score of its moving frames is positive.

    Learned attributes: ``coef_`` (D,) the discriminant direction ``w``, ``intercept_`` so that
    ``score = X @ coef_ + intercept_`` (positive = high), ``threshold_ = -intercept_`` on the
    projection ``X @ coef_``, ``fisher_ratio_`` of ``coef_`` on the training frames,
    ``n_features_`` and ``n_frames_fit_``.
    """

    def __init__(
        self,
        features: str = DEFAULT_FEATURES,
        side: Side = "both",
        discriminant: Discriminant = "lda",
        moving_threshold: float = DEFAULT_MOVING_THRESHOLD,
        window: float = 0.0,
        reference: Reference = "none",
        aggregate: Aggregate = "frames",
    ) -> None:
        self.features = features
        self.side = side
        self.discriminant = discriminant
        self.moving_threshold = moving_threshold
        self.window = window
        self.reference = reference
        self.aggregate = aggregate

    def _check_params(self) -> None:
        if self.features not in FEATURE_SETS:
            raise ValueError(
                f"unknown feature set {self.features!r}; known: {sorted(FEATURE_SETS)}"
            )
        if self.discriminant not in ("lda", "fisher"):
            raise ValueError(f"discriminant must be 'lda' or 'fisher'; got {self.discriminant!r}")
        if self.side not in ("left", "right", "both"):
            raise ValueError(f"side must be 'right', 'left' or 'both'; got {self.side!r}")
        if not (isinstance(self.window, int | float) and np.isfinite(self.window)):
            raise ValueError(f"window must be a finite number of seconds; got {self.window!r}")
        if self.window < 0:
            raise ValueError(f"window must be >= 0 seconds; got {self.window!r}")
        if self.reference not in ("none", "neutral"):
            raise ValueError(f"reference must be 'none' or 'neutral'; got {self.reference!r}")
        if self.aggregate not in ("frames", "mean"):
            raise ValueError(f"aggregate must be 'frames' or 'mean'; got {self.aggregate!r}")

    def _frame_rows(self, motion: Motion) -> tuple[FloatArray, IntArray]:
        self._check_params()
        X, index = compute_features(motion, self.features, self.side)
        n = round(self.window / motion.frame_time)
        if n > 1:
            X = uniform_filter1d(X, size=n, axis=0, mode="nearest")
        return X, index

    def _offset(self, reference: Sequence[Motion] | None) -> FloatArray | None:
        if self.reference == "none":
            return None
        if not reference:
            raise ValueError(
                "this model scores takes relative to neutral takes of the same movement "
                "(reference='neutral'); pass them as reference"
            )
        blocks = []
        for ref in reference:
            std = to_standard(ref)
            X, index = self._frame_rows(std)
            moving = moving_mask(std, self.side, self.moving_threshold)[index]
            blocks.append(X[moving] if moving.any() else X)
        return np.asarray(np.concatenate(blocks).mean(axis=0), dtype=np.float64)

    def _fit_rows(
        self,
        rows: list[tuple[FloatArray, IntArray, NDArray[np.bool_]]],
        y_take: NDArray[np.bool_],
    ) -> IntensityClassifier:
        if self.aggregate == "frames":
            X, y = _stack([(Xt, mk) for Xt, _, mk in rows], y_take)
            return self._fit_frames(X, y)
        D = np.stack([(Xt[mk] if mk.any() else Xt).mean(axis=0) for Xt, _, mk in rows])
        D, y_d = _as_two_class(D, y_take)
        if self.discriminant == "lda":
            lda = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto").fit(D, y_d)
            w = lda.coef_[0].astype(np.float64)
            b = float(lda.intercept_[0])
        else:
            w, c = fisher_discriminant(D, y_d)
            b = -c
        if self.reference == "neutral":
            b = 0.0  # the neutral rendition of each movement is the decision threshold
        X, y = _stack([(Xt, mk) for Xt, _, mk in rows], y_take)
        return self._set_fit(w, b, X, y)

    def _fit_frames(self, X: FloatArray, y: NDArray[np.bool_]) -> IntensityClassifier:
        X, y = _as_two_class(X, y)
        if self.discriminant == "lda":
            lda = LinearDiscriminantAnalysis(solver="svd").fit(X, y)
            w = lda.coef_[0].astype(np.float64)
            b = float(lda.intercept_[0])
        else:
            w, c = fisher_discriminant(X, y)
            b = -c
        if self.reference == "neutral":
            b = 0.0
        return self._set_fit(w, b, X, y)

    def _set_fit(
        self, w: FloatArray, b: float, X: FloatArray, y: NDArray[np.bool_]
    ) -> IntensityClassifier:
        self.coef_ = w
        self.intercept_ = b
        self.threshold_ = -b
        self.fisher_ratio_ = fisher_ratio(w, X, y) if y.any() and not y.all() else float("nan")
        self.n_features_ = int(X.shape[1])
        self.n_frames_fit_ = int(X.shape[0])
        self.classes_ = np.array(_LABELS)
        return self

    def _scores(self, X: FloatArray) -> FloatArray:
        if not hasattr(self, "coef_"):
            raise ValueError("this IntensityClassifier is not fitted yet; call fit first")
        if X.shape[1] != self.n_features_:
            raise ValueError(f"expected {self.n_features_} features per frame; got {X.shape[1]}")
        return np.asarray(X @ self.coef_ + self.intercept_, dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able description of the fitted model (lists and numbers, no pickle)."""
        if not hasattr(self, "coef_"):
            raise ValueError("this IntensityClassifier is not fitted yet; call fit first")
        return {
            "format": _FORMAT,
            "version": 1,
            "params": {k: v for k, v in self.get_params().items()},
            "coef": [float(v) for v in self.coef_],
            "intercept": float(self.intercept_),
            "fisher_ratio": float(self.fisher_ratio_),
            "n_frames_fit": self.n_frames_fit_,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> IntensityClassifier:
        """Rebuild a model written by :meth:`to_dict`; predictions are identical."""
        if not isinstance(data, dict) or data.get("format") != _FORMAT:
            raise ValueError(f"not a serialised IntensityClassifier (format must be {_FORMAT!r})")
        if data.get("version") != 1:
            raise ValueError(f"unsupported IntensityClassifier version {data.get('version')!r}")
        model = cls(**data["params"])
        model._check_params()
        coef = np.asarray(data["coef"], dtype=np.float64)
        if coef.ndim != 1 or not np.all(np.isfinite(coef)):
            raise ValueError("coef must be a finite 1-D list")
        model.coef_ = coef
        model.intercept_ = float(data["intercept"])
        model.threshold_ = -model.intercept_
        model.fisher_ratio_ = float(data["fisher_ratio"])
        model.n_features_ = int(coef.shape[0])
        model.n_frames_fit_ = int(data.get("n_frames_fit", 0))
        model.classes_ = np.array(_LABELS)
        return model


class MeanSpeedClassifier(_TakeClassifier):
    """Baseline: a frame is high when its mean arm angular speed (rad/s, 6.3) exceeds
    ``threshold_``, the cut that classifies the training frames best. Same moving frames and
    take rule as :class:`IntensityClassifier`."""

    def __init__(
        self, side: Side = "both", moving_threshold: float = DEFAULT_MOVING_THRESHOLD
    ) -> None:
        self.side = side
        self.moving_threshold = moving_threshold

    def _frame_rows(self, motion: Motion) -> tuple[FloatArray, IntArray]:
        speed = arm_speed(motion, self.side)
        return speed[:, None], np.arange(speed.shape[0], dtype=np.int64)

    def _fit_frames(self, X: FloatArray, y: NDArray[np.bool_]) -> MeanSpeedClassifier:
        X, y = _as_two_class(X, y)
        s = X[:, 0]
        order = np.argsort(s)
        s_sorted, y_sorted = s[order], y[order]
        # Cut after k sorted samples: frames above are high. Correct = lows below + highs above.
        lows_below = np.concatenate([[0], np.cumsum(~y_sorted)])
        highs_above = y_sorted.sum() - np.concatenate([[0], np.cumsum(y_sorted)])
        k = int(np.argmax(lows_below + highs_above))
        lo = s_sorted[k - 1] if k > 0 else s_sorted[0] - 1.0
        hi = s_sorted[k] if k < s_sorted.size else s_sorted[-1] + 1.0
        self.threshold_ = 0.5 * float(lo + hi)
        self.classes_ = np.array(_LABELS)
        return self

    def _scores(self, X: FloatArray) -> FloatArray:
        if not hasattr(self, "threshold_"):
            raise ValueError("this MeanSpeedClassifier is not fitted yet; call fit first")
        return np.asarray(X[:, 0] - self.threshold_, dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able description of the fitted baseline."""
        return {
            "format": _BASELINE_FORMAT,
            "version": 1,
            "params": self.get_params(),
            "threshold": float(self.threshold_),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MeanSpeedClassifier:
        """Rebuild a baseline written by :meth:`to_dict`."""
        if not isinstance(data, dict) or data.get("format") != _BASELINE_FORMAT:
            raise ValueError(f"not a serialised MeanSpeedClassifier ({_BASELINE_FORMAT!r})")
        model = cls(**data["params"])
        model.threshold_ = float(data["threshold"])
        model.classes_ = np.array(_LABELS)
        return model


# --------------------------------------------------------------------------- evaluation


def _confusion(truth: NDArray[np.bool_], predicted: NDArray[np.bool_]) -> list[list[int]]:
    """Rows true [high, low], columns predicted [high, low]."""
    return [
        [int(np.sum(truth & predicted)), int(np.sum(truth & ~predicted))],
        [int(np.sum(~truth & predicted)), int(np.sum(~truth & ~predicted))],
    ]


def _fold_metrics(
    model: _TakeClassifier,
    rows: list[tuple[FloatArray, IntArray, NDArray[np.bool_]]],
    y_take: NDArray[np.bool_],
    train: IntArray,
    test: IntArray,
) -> tuple[list[bool], list[bool], list[dict[str, Any]]]:
    model._fit_rows([rows[i] for i in train], y_take[train])
    frame_ok: list[bool] = []
    takes: list[dict[str, Any]] = []
    take_ok: list[bool] = []
    for i in test:
        Xt, _, moving = rows[i]
        if moving.any():
            frame_ok.extend((model._scores(Xt[moving]) > 0) == y_take[i])
        result = model._classify_rows(Xt, moving)
        takes.append(result)
        take_ok.append((result["label"] == HIGH) == y_take[i])
    return frame_ok, take_ok, takes


def _summary(
    frame_ok: list[bool], take_ok: list[bool], truth: NDArray[np.bool_], predicted: list[bool]
) -> dict[str, Any]:
    return {
        "cv_accuracy": float(np.mean(frame_ok)) if frame_ok else float("nan"),
        "take_accuracy": float(np.mean(take_ok)),
        "confusion": _confusion(truth, np.array(predicted, dtype=bool)),
        "n_moving_frames": len(frame_ok),
    }


def evaluate(
    motions: Sequence[Motion],
    labels: Sequence[str],
    groups: Sequence[Any],
    *,
    classifier: IntensityClassifier | None = None,
    n_splits: int = 5,
    references: References = None,
) -> dict[str, Any]:
    """Grouped cross-validation (``GroupKFold`` on ``groups``, one group per take or session).

    Returns ``cv_accuracy`` (moving frames of the held-out takes), ``take_accuracy``,
    ``fisher_ratio`` (mean over folds, on the training frames), ``confusion`` of takes (rows true
    [high, low], columns predicted [high, low]), ``predictions`` per take (in input order) and
    ``baseline``: the same metrics for :class:`MeanSpeedClassifier` fitted on the same folds.
    ``references`` (one list of neutral takes per take) is needed when the classifier has
    ``reference="neutral"``; the baseline never uses it.
    """
    clf = IntensityClassifier() if classifier is None else clone(classifier)
    std = _check_motions(motions)
    y_take = _check_labels(labels, len(std))
    refs = _check_references(references, len(std))
    groups = list(groups)
    if len(groups) != len(std):
        raise ValueError(f"need one group per take: {len(std)} takes, {len(groups)} groups")
    n_groups = len(set(groups))
    if not 2 <= n_splits <= n_groups:
        raise ValueError(f"n_splits must be in 2..{n_groups} (the number of groups)")
    base = MeanSpeedClassifier(side=clf.side, moving_threshold=clf.moving_threshold)
    out: dict[str, Any] = {}
    for name, model in (("model", clf), ("baseline", base)):
        rows = [model._take_rows(m, r) for m, r in zip(std, refs, strict=True)]
        frame_ok: list[bool] = []
        take_ok = np.zeros(len(std), dtype=bool)
        predicted = np.zeros(len(std), dtype=bool)
        results: list[dict[str, Any]] = [{} for _ in std]
        ratios = []
        for train, test in cv_folds(groups, n_splits):
            f_ok, t_ok, takes = _fold_metrics(model, rows, y_take, train, test)
            frame_ok.extend(f_ok)
            take_ok[test] = t_ok
            for i, r in zip(test, takes, strict=True):
                results[i] = r
                predicted[i] = r["label"] == HIGH
            if isinstance(model, IntensityClassifier):
                ratios.append(model.fisher_ratio_)
        summary = _summary(frame_ok, list(take_ok), y_take, list(predicted))
        summary["predictions"] = results
        if ratios:
            summary["fisher_ratio"] = float(np.mean(ratios))
        out[name] = summary
    result = out["model"]
    result["baseline"] = out["baseline"]
    return result


def cv_folds(groups: Sequence[Any], n_splits: int) -> list[tuple[IntArray, IntArray]]:
    """The ``(train, test)`` take indices of :func:`evaluate`'s folds: ``GroupKFold`` on one
    row per take, so they depend on the groups alone. A job checks them before it queues:
    a fold whose training takes lack a class cannot be fitted."""
    n = len(groups)
    return [
        (np.asarray(train, dtype=np.int64), np.asarray(test, dtype=np.int64))
        for train, test in GroupKFold(n_splits=n_splits).split(np.zeros(n), None, list(groups))
    ]


def evaluate_transfer(
    train_motions: Sequence[Motion],
    train_labels: Sequence[str],
    test_motions: Sequence[Motion],
    test_labels: Sequence[str],
    test_groups: Sequence[Any] | None = None,
    *,
    classifier: IntensityClassifier | None = None,
    train_references: References = None,
    test_references: References = None,
) -> dict[str, Any]:
    """Train on one set of takes, test on another (e.g. other movements).

    Returns the :func:`evaluate` metrics for the test takes plus ``per_group`` (take accuracy
    per ``test_groups`` value, e.g. per movement), ``correct`` per take, ``fisher_ratio`` on the
    training frames, the fitted ``model`` (as :meth:`IntensityClassifier.to_dict`), and
    ``baseline`` with the same keys for :class:`MeanSpeedClassifier`. ``train_references`` and
    ``test_references`` (one list of neutral takes per take) feed ``reference="neutral"``
    classifiers; the baseline ignores them.
    """
    clf = IntensityClassifier() if classifier is None else clone(classifier)
    base = MeanSpeedClassifier(side=clf.side, moving_threshold=clf.moving_threshold)
    train = _check_motions(train_motions)
    y_train = _check_labels(train_labels, len(train))
    test = _check_motions(test_motions)
    y_test = _check_labels(test_labels, len(test))
    refs = [
        *_check_references(train_references, len(train)),
        *_check_references(test_references, len(test)),
    ]
    groups = list(test_groups) if test_groups is not None else ["all"] * len(test)
    if len(groups) != len(test):
        raise ValueError(f"need one group per test take: {len(test)} takes, {len(groups)} groups")
    out: dict[str, Any] = {}
    n_train = len(train)
    for name, model in (("model", clf), ("baseline", base)):
        rows = [model._take_rows(m, r) for m, r in zip([*train, *test], refs, strict=True)]
        y_all = np.concatenate([y_train, y_test])
        frame_ok, take_ok, takes = _fold_metrics(
            model, rows, y_all, np.arange(n_train), np.arange(n_train, n_train + len(test))
        )
        predicted = [t["label"] == HIGH for t in takes]
        summary = _summary(frame_ok, take_ok, y_test, predicted)
        summary["predictions"] = takes
        summary["correct"] = [bool(v) for v in take_ok]
        summary["per_group"] = {
            g: float(np.mean([ok for ok, gg in zip(take_ok, groups, strict=True) if gg == g]))
            for g in dict.fromkeys(groups)
        }
        if isinstance(model, IntensityClassifier):
            summary["fisher_ratio"] = model.fisher_ratio_
        summary["model"] = model.to_dict()
        out[name] = summary
    result = out["model"]
    result["baseline"] = out["baseline"]
    return result


def select_model(
    motions: Sequence[Motion],
    labels: Sequence[str],
    groups: Sequence[Any],
    candidates: Sequence[dict[str, Any]],
    *,
    n_splits: int = 5,
    references: References = None,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Pick the :class:`IntensityClassifier` parameters that do best in grouped CV.

    Every ``candidates`` entry (keyword arguments of :class:`IntensityClassifier`) is scored with
    :func:`evaluate` on the training takes only; the best has the highest ``cv_accuracy`` (moving
    frames), ties broken by ``take_accuracy`` and then by order in ``candidates``. Returns
    ``(best_params, table)`` with one ``{"params", "cv_accuracy", "take_accuracy"}`` per
    candidate. Nothing outside the training takes (and their references) is looked at.
    """
    candidates = list(candidates)
    if not candidates:
        raise ValueError("need at least one candidate")
    table = []
    for params in candidates:
        clf = IntensityClassifier(**params)
        report = evaluate(
            motions, labels, groups, classifier=clf, n_splits=n_splits, references=references
        )
        table.append(
            {
                "params": dict(params),
                "cv_accuracy": report["cv_accuracy"],
                "take_accuracy": report["take_accuracy"],
            }
        )
    best = max(
        range(len(table)),
        key=lambda i: (table[i]["cv_accuracy"], table[i]["take_accuracy"], -i),
    )
    return dict(candidates[best]), table


# --------------------------------------------------------------------------- plots


def projection(
    model: IntensityClassifier, motion: Motion, reference: Sequence[Motion] | None = None
) -> dict[str, Any]:
    """Figure 7.17's plot data: the projection ``w · x`` of every frame onto the discriminant.

    Returns ``frame_index`` (T',), ``time`` (T',) seconds, ``projection`` (T',), the decision
    ``threshold`` (frames above are high) and ``moving`` (T',).
    """
    if not isinstance(model, IntensityClassifier) or not hasattr(model, "coef_"):
        raise ValueError("model must be a fitted IntensityClassifier")
    motion = to_standard(motion)
    X, index, moving = model._take_rows(motion, _one_reference(reference))
    return {
        "frame_index": index,
        "time": index * motion.frame_time,
        "projection": np.asarray(X @ model.coef_, dtype=np.float64),
        "threshold": float(model.threshold_),
        "moving": moving,
    }


def lle_embedding(
    X: ArrayLike,
    labels: ArrayLike,
    n_neighbors: int = 12,
    n_components: int = 2,
    *,
    max_points: int = 800,
    random_state: int = 0,
) -> tuple[FloatArray, NDArray[Any], IntArray]:
    """Locally Linear Embedding (7.4.2) of frame features, for a plot coloured by class.

    ``X`` (N, D) is standardised per column (features differ in units) and, when ``N >
    max_points``, subsampled without replacement (seeded, stratified by label) to keep the
    neighbourhood search and eigenproblem fast. Returns ``(Y (n, n_components), labels (n,),
    index (n,))``, ``index`` naming the rows of ``X`` that were embedded.
    """
    X = np.asarray(X, dtype=np.float64)
    labels = np.asarray(labels)
    if X.ndim != 2 or labels.shape != (X.shape[0],):
        raise ValueError(f"X must be (N, D) and labels (N,); got {X.shape} and {labels.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X must be finite")
    if n_neighbors < 1 or n_components < 1 or X.shape[0] <= n_neighbors:
        raise ValueError(
            f"need n_neighbors >= 1, n_components >= 1 and more than n_neighbors rows; got "
            f"n_neighbors={n_neighbors}, n_components={n_components}, N={X.shape[0]}"
        )
    rng = np.random.default_rng(random_state)
    index = np.arange(X.shape[0])
    if X.shape[0] > max_points:
        picked = []
        for value in np.unique(labels):
            rows = np.flatnonzero(labels == value)
            k = max(1, round(max_points * rows.size / X.shape[0]))
            picked.append(rng.choice(rows, size=min(k, rows.size), replace=False))
        index = np.sort(np.concatenate(picked))
    Z = X[index]
    std = Z.std(axis=0)
    Z = (Z - Z.mean(axis=0)) / np.where(std > 0, std, 1.0)
    Y = _embed_by_component(Z, n_neighbors, n_components, random_state)
    return Y, labels[index], index.astype(np.int64)


def _embed_by_component(
    Z: FloatArray, n_neighbors: int, n_components: int, random_state: int
) -> FloatArray:
    """LLE of each connected part of the ``n_neighbors`` graph, laid out side by side.

    When the neighbourhood graph falls apart (two intensity classes whose frames are far
    apart do), the indicator vector of each part lies in the null space of LLE's cost matrix,
    and the bottom eigenvectors the embedding takes are those indicators: every frame of a
    part lands on one point (all high frames on one spot). Each part is therefore embedded on
    its own, scaled to unit spread, and placed beside the previous one along component 1 (the
    parts have no geometry relative to each other in LLE, only the gap says they are apart).
    """
    graph = kneighbors_graph(Z, n_neighbors, include_self=False)
    n_parts, part = connected_components(graph, directed=False)
    Y = np.zeros((Z.shape[0], n_components), dtype=np.float64)
    start = 0.0
    for p in range(n_parts):
        rows = np.flatnonzero(part == p)
        Yp = _embed_part(Z[rows], n_neighbors, n_components, random_state)
        spread = Yp.std(axis=0)
        Yp = (Yp - Yp.mean(axis=0)) / np.where(spread > 1e-12, spread, 1.0)
        lo = Yp[:, 0].min() if rows.size else 0.0
        Yp[:, 0] += start - lo
        start = Yp[:, 0].max() + 2.0  # a gap of two standard deviations between parts
        Y[rows] = Yp
    return Y


def _embed_part(
    Z: FloatArray, n_neighbors: int, n_components: int, random_state: int
) -> FloatArray:
    """One connected part: LLE when it has the points for it, else its principal axes."""
    n = Z.shape[0]
    k = min(n_neighbors, n - 1)
    if k > n_components:
        lle = LocallyLinearEmbedding(
            n_neighbors=k, n_components=n_components, random_state=random_state,
            eigen_solver="dense",
        )  # fmt: skip
        return np.asarray(lle.fit_transform(Z), dtype=np.float64)
    # Too few frames for a local fit: their own principal axes (zeros for a single frame).
    centred = Z - Z.mean(axis=0)
    out = np.zeros((n, n_components), dtype=np.float64)
    if n > 1:
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        m = min(n_components, vt.shape[0])
        out[:, :m] = centred @ vt[:m].T
    return out
