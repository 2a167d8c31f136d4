"""Personality ("motion signature") division: segmentation, classification, transfer (7.6, 4.5).

4.5 and 7.6 propose the future work this module implements on captured data. Peggy Hackney
observed that "most almost all people have a 'motion signature'", 2 or 3 Effort factors in which
"the majority of a person's actions fall" (the 10 states and drives of 7.6). The plan:

1. "Segment the motions according to natural endpoints (zero crossings in velocity / angular
   velocity or other means)" - :func:`segment_points`: minima of the smoothed total angular
   speed (captured speed is never exactly zero; a minimum is where its derivative crosses zero).
2. "gather segments into vectors of similar size (or apply Fourier transform to normalize in
   time)" - :func:`segment_features`.
3. "since it is a supervised learning problem, a linear classifier could be constructed" -
   :class:`PersonalityClassifier` (LDA, as 7.4 used, or a random forest / logistic regression)
   over take-level style features (:func:`take_features`) or segment features, evaluated by
   :func:`evaluate_leave_one_group_out` across *contents* so the score measures style, not
   what was performed.
4. "A new personality can be applied to an individual by applying frequency decomposition to the
   motion in question with a method similar to the technique used by Kathy Pullen. The low band
   frequencies of the new motion, which represent the content of the motion, can be compared to
   motions in the personality database. Motions in the desired database with similar
   frequencies as the sample motion can be time warped or blended together" -
   :func:`apply_personality`.

No Laban-annotated personality data exists here, so the platform's measurable stand-in is the
Bandai-Namco datasets' acted *styles* (15 in dataset-1: active, tired, old, childish, ...), which
are exactly "a person's actions" coloured by one signature across different contents.
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.ensemble import RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import confusion_matrix
from sklearn.model_selection import LeaveOneGroupOut
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.multiclass import check_classification_targets, unique_labels
from sklearn.utils.validation import check_is_fitted, validate_data

from motionlab import rotations
from motionlab.kinematics import Motion, forward_kinematics, normalize_root
from motionlab.laban.features import to_standard
from motionlab.laban.interpolation import check_compatible
from motionlab.signal import bands as sbands
from motionlab.signal import dtw as sdtw
from motionlab.signal import timenorm

__all__ = [
    "PersonalityClassifier",
    "apply_personality",
    "evaluate_leave_one_group_out",
    "segment_features",
    "segment_points",
    "take_features",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
Method = Literal["lda", "forest", "logistic"]


def _check_motion(m: object, name: str = "motion") -> Motion:
    if not isinstance(m, Motion):
        raise ValueError(f"{name} must be a Motion; got {type(m).__name__}")
    return m


def _non_root(motion: Motion) -> IntArray:
    return np.flatnonzero(motion.skeleton.parents >= 0).astype(np.intp)


# ------------------------------------------------------------------------------ segmentation


def _smoothed_speed(motion: Motion, smooth: float) -> FloatArray:
    joints = _non_root(motion)
    speed = timenorm.angular_speed(
        motion.rotations[:, joints], motion.frame_time, kind="quaternion", reduce="sum"
    )
    sigma = smooth / motion.frame_time
    return gaussian_filter1d(speed, sigma, mode="nearest") if sigma > 0 else speed


def segment_points(
    motion: Motion,
    smooth: float = 0.1,
    min_segment: float = 0.3,
    prominence: float = 0.05,
) -> IntArray:
    """Natural end points of a take: minima of its smoothed angular speed (7.6).

    The speed is the sum over non-root joints of the local angular speed (6.3), smoothed by a
    Gaussian of ``smooth`` seconds. A minimum (the speed's derivative crossing zero from negative
    to positive) is an end point when it lies at least ``min_segment`` seconds from the previous
    one and from the take's ends and dips by at least ``prominence`` times the speed range
    (so sensor jitter on a held pose does not cut it up). Interval ``t`` of the speed lies
    between frames ``t`` and ``t + 1``; its minimum is reported as frame ``t + 1``, the first
    frame of the new segment.

    Returns sorted frame indices starting with 0 and ending with ``T - 1``; consecutive pairs
    are the segments (they share their end frames).
    """
    m = _check_motion(motion)
    if m.n_frames < 3:
        return np.array([0, m.n_frames - 1], dtype=np.intp)
    if smooth < 0 or min_segment <= 0 or prominence < 0:
        raise ValueError("smooth and prominence must be >= 0 and min_segment > 0")
    s = _smoothed_speed(m, smooth)
    gap = max(round(min_segment / m.frame_time), 1)
    span = float(s.max() - s.min())
    peaks, _ = find_peaks(-s, distance=gap, prominence=prominence * span if span > 0 else None)
    frames = peaks + 1
    frames = frames[(frames >= gap) & (frames <= m.n_frames - 1 - gap)]
    return np.unique(np.concatenate([[0], frames, [m.n_frames - 1]])).astype(np.intp)


def segment_features(
    motion: Motion,
    segments: ArrayLike | None = None,
    n: int = 8,
    n_harmonics: int = 3,
) -> FloatArray:
    """Time-normalised descriptors of a take's segments, one row per segment (7.6).

    "gather segments into vectors of similar size (or apply Fourier transform to normalize in
    time)": every segment ``[p_i, p_{i+1}]`` of ``segments`` (end points as
    :func:`segment_points` returns them, computed if omitted) is described by

    * its duration in seconds (timing is part of a signature; DTW would discard it),
    * the local rotations of the non-root joints as log-map vectors at the identity (the rest
      pose, so posture is kept), time-normalised with ``n_harmonics`` Fourier harmonics to ``n``
      samples (:func:`~motionlab.signal.timenorm.time_normalize`, no clipping),
    * the per-joint angular speed profile, time-normalised the same way.

    Row length: ``1 + n * J' * 4`` for ``J'`` non-root joints.
    """
    m = _check_motion(motion)
    pts = segment_points(m) if segments is None else np.asarray(segments, dtype=np.intp)
    if pts.ndim != 1 or pts.shape[0] < 2 or np.any(np.diff(pts) < 1):
        raise ValueError(f"segments must be >= 2 increasing frame indices; got {pts.tolist()}")
    if pts[0] < 0 or pts[-1] >= m.n_frames:
        raise ValueError(f"segments must lie in 0..{m.n_frames - 1}; got {pts.tolist()}")
    joints = _non_root(m)
    v = rotations.log(rotations.canonicalize(m.rotations[:, joints]))
    w = np.linalg.norm(rotations.angular_velocity(m.rotations[:, joints], m.frame_time), axis=-1)
    w = np.concatenate([w[:1], w])  # frame t carries the speed of the interval ending at t
    rows = []
    for s, e in itertools.pairwise(pts):
        seg_v, seg_w = v[s : e + 1], w[s : e + 1]
        if seg_v.shape[0] < 2:
            seg_v, seg_w = np.repeat(seg_v, 2, axis=0), np.repeat(seg_w, 2, axis=0)
        tv = timenorm.time_normalize(seg_v, n_harmonics, n, clip=False)
        tw = timenorm.time_normalize(seg_w, n_harmonics, n, clip=False)
        rows.append(np.concatenate([[(e - s) * m.frame_time], tv.ravel(), tw.ravel()]))
    return np.asarray(rows)


# -------------------------------------------------------------------------- take features


#: Joint groups of the standard skeleton (5.2) whose statistics make up :func:`take_features`.
BODY_GROUPS: dict[str, tuple[str, ...]] = {
    "trunk": ("THORAX", "HEAD"),
    "left_arm": ("LEFT_CLAVICLE", "LEFT_HUMERUS", "LEFT_RADIUS", "LEFT_HAND"),
    "right_arm": ("RIGHT_CLAVICLE", "RIGHT_HUMERUS", "RIGHT_RADIUS", "RIGHT_HAND"),
    "left_leg": ("LEFT_FEMUR", "LEFT_TIBIA", "LEFT_FOOT"),
    "right_leg": ("RIGHT_FEMUR", "RIGHT_TIBIA", "RIGHT_FOOT"),
}
#: Joints whose heading-free world positions (relative to the pelvis) describe the posture.
POSTURE_POINTS = ("HEAD", "LEFT_HAND", "RIGHT_HAND", "LEFT_FOOT", "RIGHT_FOOT", "THORAX")
#: Band-pass bands whose log energy is a feature (all takes have at least 2^4 frames).
FEATURE_BANDS = 4


def take_features(motion: Motion) -> FloatArray:
    """A fixed-length style descriptor of a whole take (7.6), for :class:`PersonalityClassifier`.

    Style, unlike content, should show in *how* any movement is done, so the descriptor favours
    quantities that do not depend much on what is performed. The take is first reduced to the
    17-joint standard skeleton (5.2) with :func:`motionlab.laban.features.to_standard` (rigs
    known to :func:`~motionlab.kinematics.detect_rig`, and the synthetic humanoid) and
    its root heading removed per frame (:func:`~motionlab.kinematics.normalize_root`), so the
    direction of travel does not matter. Features, in order:

    * per body group of :data:`BODY_GROUPS` (trunk, arms, legs), from the joints' local angular
      speed and acceleration (6.3): log of the mean, the 90th percentile and the standard
      deviation of the speed, log mean acceleration, and the speed's coefficient of variation
      (smooth versus jerky, the Flow and Time factors) - 5 values per group;
    * per group, the log energy of the log-map bands ``L_0 .. L_3`` (3.1, 7.3; Weight and Time
      live in the high bands) and their share of the total (4 + 4 values);
    * posture: mean and standard deviation of the heading-free positions of
      :data:`POSTURE_POINTS` relative to the pelvis, in units of leg length (hunched, wide,
      hands high: 6 x 6 values), and of the pelvis height and its vertical bounce;
    * trunk orientation: the mean log-map of the pelvis (tilt only, heading removed) and of the
      THORAX and HEAD local rotations (9 values).

    Returns a 1-d float array (length :func:`take_feature_names`).
    """
    m = to_standard(_check_motion(motion))
    if m.n_frames < 2**FEATURE_BANDS:
        raise ValueError(f"take_features needs >= {2**FEATURE_BANDS} frames; got {m.n_frames}")
    sk = m.skeleton
    m_local, _ = normalize_root(m)
    assert isinstance(m_local, Motion)
    dt = m.frame_time
    q = m_local.rotations
    w = np.linalg.norm(rotations.angular_velocity(q, dt), axis=-1)  # (T-1, J)
    acc = np.linalg.norm(rotations.angular_acceleration(q, dt), axis=-1)  # (T-2, J)
    pyr = sbands.quaternion_pyramid(q, levels=FEATURE_BANDS)
    energy = np.stack([np.mean(np.sum(b**2, axis=-1), axis=0) for b in pyr.bands[:-1]])  # (B, J)
    eps = 1e-6
    feats: list[FloatArray] = []
    for names in BODY_GROUPS.values():
        idx = [sk.index(n) for n in names]
        sp = w[:, idx].mean(axis=1)
        ac = acc[:, idx].mean(axis=1)
        feats.append(
            np.log(np.array([sp.mean(), np.percentile(sp, 90), sp.std(), ac.mean()]) + eps)
        )
        feats.append(np.array([sp.std() / (sp.mean() + eps)]))
        e = energy[:, idx].mean(axis=1)
        feats.append(np.log(e + 1e-9))
        feats.append(e / (e.sum() + 1e-9))
    pos, _ = forward_kinematics(sk.parents, m_local.rotations, m_local.translations)
    leg = sum(float(np.linalg.norm(sk.offsets[sk.index(n)])) for n in ("LEFT_TIBIA", "LEFT_FOOT"))
    leg = max(leg, 1e-6)
    pelvis = pos[:, 0]
    rel = (pos[:, [sk.index(n) for n in POSTURE_POINTS]] - pelvis[:, None]) / leg
    feats.append(rel.mean(axis=0).ravel())
    feats.append(rel.std(axis=0).ravel())
    height = (m.translations[:, 0, 1] - np.min(pos[:, :, 1], axis=1)) / leg
    feats.append(np.array([height.mean(), height.std()]))
    trunk = [0, sk.index("THORAX"), sk.index("HEAD")]
    tilt = rotations.log(rotations.canonicalize(q[:, trunk])).mean(axis=0)
    feats.append(tilt.ravel())
    return np.concatenate(feats)


def take_feature_names() -> tuple[str, ...]:
    """Column names of :func:`take_features`, in order."""
    names: list[str] = []
    for g in BODY_GROUPS:
        names += [f"{g}.log_speed_mean", f"{g}.log_speed_p90", f"{g}.log_speed_std"]
        names += [f"{g}.log_acc_mean", f"{g}.speed_cv"]
        names += [f"{g}.log_energy_L{k}" for k in range(FEATURE_BANDS)]
        names += [f"{g}.energy_share_L{k}" for k in range(FEATURE_BANDS)]
    for stat in ("mean", "std"):
        names += [f"{p}.{stat}_{ax}" for p in POSTURE_POINTS for ax in "xyz"]
    names += ["pelvis.height_mean", "pelvis.height_std"]
    names += [f"{j}.tilt_{ax}" for j in ("PELVIS", "THORAX", "HEAD") for ax in "xyz"]
    return tuple(names)


# ------------------------------------------------------------------------------ classifier


class PersonalityClassifier(ClassifierMixin, BaseEstimator):
    """Style / personality classifier over take or segment features (7.6, 7.4).

    Follows scikit-learn's estimator contract (parameters stored unchanged by ``__init__``,
    ``fit`` returns ``self``, learned attributes end in ``_``), so it works with
    ``cross_val_score``, ``GridSearchCV`` and :class:`~sklearn.model_selection.LeaveOneGroupOut`.

    ``method``:

    * ``"lda"`` - standardised features, linear discriminant analysis, the multi-class form of
      7.4.1's discriminant. With many features and few takes the pooled covariance is singular,
      so it is shrunk (``shrinkage="auto"``: Ledoit-Wolf); ``shrinkage=None`` is plain LDA.
    * ``"forest"`` - a random forest of ``n_estimators`` trees (non-linear, scale-free).
    * ``"logistic"`` - standardised features, multinomial logistic regression with ``C``.
    """

    def __init__(
        self,
        method: Method = "lda",
        shrinkage: float | str | None = "auto",
        n_estimators: int = 300,
        C: float = 1.0,
        random_state: int | None = None,
    ) -> None:
        self.method = method
        self.shrinkage = shrinkage
        self.n_estimators = n_estimators
        self.C = C
        self.random_state = random_state

    def _make_model(self) -> Pipeline | RandomForestClassifier:
        if self.method == "lda":
            return make_pipeline(
                StandardScaler(),
                LinearDiscriminantAnalysis(solver="lsqr", shrinkage=self.shrinkage),
            )
        if self.method == "forest":
            return RandomForestClassifier(
                n_estimators=self.n_estimators, random_state=self.random_state
            )
        if self.method == "logistic":
            return make_pipeline(
                StandardScaler(),
                LogisticRegression(C=self.C, max_iter=2000, random_state=self.random_state),
            )
        raise ValueError(f"method must be 'lda', 'forest' or 'logistic'; got {self.method!r}")

    def fit(self, X: ArrayLike, y: ArrayLike) -> PersonalityClassifier:
        """Fit on features ``X (n_samples, n_features)`` and labels ``y``; returns ``self``."""
        Xa, ya = validate_data(self, X, y)
        check_classification_targets(ya)
        self.classes_ = unique_labels(ya)
        if self.classes_.shape[0] < 2:
            raise ValueError("PersonalityClassifier needs at least 2 classes in y; got 1 class")
        self.model_ = self._make_model().fit(Xa, ya)
        return self

    def predict_proba(self, X: ArrayLike) -> FloatArray:
        """Class probabilities ``(n_samples, n_classes)`` in the order of ``classes_``."""
        check_is_fitted(self)
        Xa = validate_data(self, X, reset=False)
        return np.asarray(self.model_.predict_proba(Xa))

    def predict(self, X: ArrayLike) -> NDArray[Any]:
        """Most probable class per sample."""
        proba = self.predict_proba(X)
        return np.asarray(self.classes_[np.argmax(proba, axis=1)])


def _group_standardize(X: FloatArray, groups: NDArray[Any]) -> FloatArray:
    out = np.empty_like(X)
    for g in np.unique(groups):
        sel = groups == g
        mu, sd = X[sel].mean(axis=0), X[sel].std(axis=0)
        out[sel] = (X[sel] - mu) / np.where(sd > 1e-12, sd, 1.0)
    return out


def evaluate_leave_one_group_out(
    motions: Sequence[Motion] | None,
    labels: Sequence[Hashable],
    groups: Sequence[Hashable],
    *,
    method: Method = "lda",
    features: ArrayLike | None = None,
    group_standardize: bool = False,
    random_state: int = 0,
) -> dict[str, Any]:
    """Leave-one-group-out accuracy of :class:`PersonalityClassifier` (7.6).

    With ``groups`` the *content* of each take (walk, bow, ...), every fold trains on all other
    contents and tests on one never seen, so a high score means the style is recognised in new
    movements. ``features`` (``(n, D)``) may be given instead of ``motions`` (then computed with
    :func:`take_features`).

    ``group_standardize=True`` z-scores every feature within each group before the folds. That
    uses the *unlabelled* feature distribution of the held-out content (transductive, like
    per-subject normalisation in cross-subject studies): it removes what a content does to
    the features (running is faster than bowing for every style) and keeps how styles differ
    within it. It needs several styles per held-out content; report which setting was used.

    Returns ``{"accuracy", "chance", "majority", "n_classes", "labels", "confusion",
    "per_group", "method", "group_standardize", "n_samples"}``; ``confusion[i][k]`` counts takes
    of ``labels[i]`` predicted as ``labels[k]``; ``chance`` is ``1 / n_classes``, ``majority`` the
    accuracy of always predicting the most frequent class.
    """
    y = np.asarray(labels)
    g = np.asarray(groups)
    if features is None:
        if motions is None:
            raise ValueError("give motions or features")
        X = np.stack([take_features(m) for m in motions])
    else:
        X = np.asarray(features, dtype=np.float64)
    if not (X.shape[0] == y.shape[0] == g.shape[0]):
        raise ValueError(
            f"motions/features, labels and groups must have the same length; got "
            f"{X.shape[0]}, {y.shape[0]}, {g.shape[0]}"
        )
    if np.unique(g).shape[0] < 2:
        raise ValueError("leave-one-group-out needs at least 2 groups")
    if group_standardize:
        X = _group_standardize(X, g)
    pred = np.empty_like(y)
    per_group: dict[Hashable, float] = {}
    for train, test in LeaveOneGroupOut().split(X, y, g):
        clf = PersonalityClassifier(method=method, random_state=random_state)
        pred[test] = clf.fit(X[train], y[train]).predict(X[test])
        per_group[g[test][0].item()] = float(np.mean(pred[test] == y[test]))
    classes = unique_labels(y)
    _, counts = np.unique(y, return_counts=True)
    return {
        "accuracy": float(np.mean(pred == y)),
        "chance": 1.0 / classes.shape[0],
        "majority": float(counts.max() / counts.sum()),
        "n_classes": int(classes.shape[0]),
        "labels": [c.item() for c in classes],
        "confusion": confusion_matrix(y, pred, labels=classes).tolist(),
        "per_group": per_group,
        "method": method,
        "group_standardize": group_standardize,
        "n_samples": int(y.shape[0]),
    }


# --------------------------------------------------------------------- personality transfer


def _resample(x: FloatArray, n: int) -> FloatArray:
    src = np.linspace(0.0, 1.0, x.shape[0])
    dst = np.linspace(0.0, 1.0, n)
    flat = x.reshape(x.shape[0], -1)
    return np.stack([np.interp(dst, src, flat[:, c]) for c in range(flat.shape[1])], axis=1)


def apply_personality(
    motion: Motion,
    examples: Sequence[Motion],
    *,
    style_bands: int = 2,
    amount: float = 1.0,
    posture: bool = True,
    smooth: float = 0.1,
    match_frames: int = 16,
) -> Motion:
    """Give ``motion`` the style of ``examples`` (takes of the target class), Pullen-style (7.6).

    Following 7.6 (after Pullen and Bregler): a take's low frequency bands carry its *content*,
    the higher bands its texture. Every joint's local rotations are written as log-map vectors
    about the take's mean rotation (the examples about the same tangent points) and split at
    band ``style_bands``: ``content = G_s`` (the low-pass after ``s`` levels) and
    ``detail = L_0 + ... + L_{s-1}``.

    1. The take and every example are cut at their natural end points (:func:`segment_points`).
    2. Each segment of the take is matched with the example segment whose content, with its
       mean removed and resampled to ``match_frames`` frames, is nearest (Euclidean): the
       movement's shape, not where it happens.
    3. The matched segment is aligned to the take's segment by DTW on their contents, and its
       detail bands are warped onto the take's frames
       (:func:`~motionlab.signal.dtw.warp_to_reference`).
    4. The take keeps its content and gets ``(1 - amount) detail_take + amount detail_example``.
    5. ``posture=True`` also moves the content's mean by ``amount`` times the difference between
       the examples' mean log-map posture and the take's: an extension beyond Pullen's method,
       because acted styles (old, tired, proud) live largely in the lowest band, the posture,
       which the content bands otherwise keep. Roots are left out: their mean rotation is the
       direction the take faces.

    The root translation is kept. Returns a new Motion on ``motion``'s skeleton and clock.
    """
    m = _check_motion(motion)
    if not examples:
        raise ValueError("examples must hold at least one take of the target style")
    for i, ex in enumerate(examples):
        check_compatible(m, _check_motion(ex, f"examples[{i}]"), ("motion", f"examples[{i}]"))
    if int(style_bands) != style_bands or style_bands < 1:
        raise ValueError(f"style_bands must be a positive integer; got {style_bands!r}")
    if not np.isfinite(amount):
        raise ValueError(f"amount must be finite; got {amount!r}")
    s = int(style_bands)
    if sbands.band_count(m.n_frames) < s:
        raise ValueError(f"the take has fewer than {s} bands ({m.n_frames} frames)")
    mu = np.stack([rotations.mean(m.rotations[:, j]) for j in range(m.n_joints)])

    def split(take: Motion) -> tuple[FloatArray, FloatArray]:
        v = rotations.log_at(mu[None], take.rotations)
        content = sbands.lowpass_bands(v, levels=min(s, sbands.band_count(take.n_frames)))[-1]
        return content, v - content

    content, detail = split(m)
    candidates: list[tuple[FloatArray, FloatArray, FloatArray]] = []  # (key, content, detail)
    posture_means = []
    for ex in examples:
        c_ex, d_ex = split(ex)
        posture_means.append((c_ex + d_ex).mean(axis=0))
        pts = segment_points(ex, smooth=smooth)
        for a, b in itertools.pairwise(pts):
            seg = c_ex[a : b + 1]
            key = _resample(seg - seg.mean(axis=0), match_frames).ravel()
            candidates.append((key, seg, d_ex[a : b + 1]))
    keys = np.stack([c[0] for c in candidates])
    new_detail = np.empty_like(detail)
    pts = segment_points(m, smooth=smooth)
    for a, b in itertools.pairwise(pts):
        seg = content[a : b + 1]
        key = _resample(seg - seg.mean(axis=0), match_frames).ravel()
        best = int(np.argmin(np.sum((keys - key) ** 2, axis=1)))
        _, c_ex, d_ex = candidates[best]
        x = (seg - seg.mean(axis=0)).reshape(seg.shape[0], -1)
        y = (c_ex - c_ex.mean(axis=0)).reshape(c_ex.shape[0], -1)
        _, path = sdtw.dtw(x, y)
        new_detail[a : b + 1] = sdtw.warp_to_reference(d_ex, path, side=1)
    v = content + (1.0 - amount) * detail + amount * new_detail
    if posture:
        shift = np.mean(posture_means, axis=0) - (content + detail).mean(axis=0)
        shift[m.skeleton.parents < 0] = 0.0  # a root's mean rotation is its heading, not posture
        v = v + amount * shift
    q = rotations.normalize(rotations.multiply(mu[None], rotations.exp(v)))
    return Motion(m.skeleton, m.frame_time, q, m.translations.copy())
