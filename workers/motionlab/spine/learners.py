"""Learners mapping rigid-skeleton inputs to spine outputs (dissertation 8.2, 8.3).

Every learner is a scikit-learn estimator (``fit(X, Y)`` returns ``self``, learned attributes
end in ``_``), so :func:`sklearn.model_selection.cross_val_score` and ``GridSearchCV`` work on
them. ``X`` rows are the input vectors of :func:`~.representation.rigid_features` (log maps are
treated as linear coordinates, 8.3 reconstruction step 1); ``Y`` rows are the output vectors of
:meth:`~.representation.SpineRepresentation.output_vectors`, whose quaternion log-map triples
start at the columns named by ``quaternion_blocks`` (:attr:`~.representation.OutputLayout.
quaternion_blocks`). Learners that know about quaternions (8.2.1, 8.2.2, 8.3) map those triples
to quaternions, average them with :func:`motionlab.rotations.mean` and work in the tangent space
at the mean; the prediction returns log maps again.

Model selection: neighbouring frames at 120 Hz are near duplicates, so leave-one-out (which the
dissertation used, 8.2.5) picks the adjacent frame and rewards over-fitting.
:func:`blocked_time_splits` holds out contiguous blocks with a gap on both sides instead.

Errors: :func:`spine_position_mse` is the mean squared control-point position error after
:func:`~.representation.decode` in **cm²** (pelvis point excluded, it is exact by construction);
:func:`representation_mse` is the mean squared error over the ratio and log-map columns of the
representation (dimensionless / half-radians squared).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, RegressorMixin, TransformerMixin, clone
from sklearn.cluster import kmeans_plusplus
from sklearn.compose import TransformedTargetRegressor
from sklearn.neighbors import NearestNeighbors
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from motionlab import rotations as rot
from motionlab.kinematics import STANDARD_JOINTS

from .representation import OutputLayout, SpineDataset

__all__ = [
    "TABLE_INPUTS",
    "BinaryPoseQuestions",
    "FinalSpineModel",
    "GlobalPCARegressor",
    "LocalLinearPCA",
    "MeanPredictor",
    "MixtureOfGaussiansRegressor",
    "NearestNeighbour",
    "PoseColumns",
    "QuaternionKMeans",
    "QuaternionPCA",
    "SpineRidge",
    "blocked_time_splits",
    "choose_by_cv",
    "default_learners",
    "dissertation_tables",
    "evaluate_learners",
    "make_mlp",
    "markdown_table",
    "posture_weights",
    "representation_mse",
    "spine_position_mse",
    "spine_scorer",
]

FloatArray = NDArray[np.float64]

#: Hierarchical joint weights of the posture metric (8.2.4): core before extremities.
JOINT_WEIGHTS: dict[str, float] = {
    "PELVIS": 3.0, "THORAX": 3.0, "HEAD": 2.0, "CLAVICLE": 2.0, "HUMERUS": 1.5, "RADIUS": 1.0,
    "HAND": 0.5, "FEMUR": 2.0, "TIBIA": 1.5, "FOOT": 1.0,
}  # fmt: skip


def posture_weights(dynamics: bool = True, dynamics_factor: float = 0.5) -> FloatArray:
    """Column weights ``w`` (sum 1) of the posture metric (8.2.4) for the rigid input vector.

    The torso and core joints weigh most, the extremities least, so "a misplaced hand" does not
    count as much as "a completely different thorax" (8.2.2). Dynamics columns get
    ``dynamics_factor`` times their joint's weight; the root velocity/acceleration weight 1.
    """
    jw = np.array([JOINT_WEIGHTS[n.split("_")[-1]] for n in STANDARD_JOINTS])
    parts = [np.ones(6), np.repeat(jw, 3)]
    if dynamics:
        parts += [np.repeat(jw, 3) * dynamics_factor] * 2
    w = np.concatenate(parts)
    return w / w.sum()


def _check_xy(X: ArrayLike, Y: ArrayLike | None = None) -> tuple[FloatArray, FloatArray | None]:
    Xa = np.asarray(X, dtype=np.float64)
    if Xa.ndim != 2:
        raise ValueError(f"X must have shape (N, F); got {Xa.shape}")
    if Y is None:
        return Xa, None
    Ya = np.asarray(Y, dtype=np.float64)
    if Ya.ndim != 2 or Ya.shape[0] != Xa.shape[0]:
        raise ValueError(f"Y must have shape ({Xa.shape[0]}, D); got {Ya.shape}")
    return Xa, Ya


#: Columns of the pose part of a :func:`~.representation.rigid_features` vector: the root's
#: velocity and acceleration (6) and the 17 joints' log maps (51); the rest are dynamics.
POSE_WIDTH = 57


def _select(X: FloatArray, pose_only: bool) -> FloatArray:
    """The pose columns of rigid-feature rows when ``pose_only`` (a view), else ``X``."""
    if not pose_only:
        return X
    if X.shape[-1] < POSE_WIDTH:
        raise ValueError(f"pose_only needs rigid_features rows (>= {POSE_WIDTH} columns)")
    return X[..., :POSE_WIDTH]


def _scaled(X: FloatArray, weights: ArrayLike | None) -> FloatArray:
    if weights is None:
        return X
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (X.shape[1],):
        raise ValueError(f"feature_weights must have shape ({X.shape[1]},); got {w.shape}")
    return X * np.sqrt(w)


def _block_columns(blocks: Sequence[int]) -> NDArray[np.intp]:
    return np.array([b + k for b in blocks for k in range(3)], dtype=np.intp)


def _to_quats(Z: FloatArray, blocks: Sequence[int]) -> FloatArray:
    """(N, B, 4) quaternions of the log-map triples at ``blocks``."""
    if not blocks:
        return np.zeros((Z.shape[0], 0, 4))
    return rot.exp(Z[:, _block_columns(blocks)].reshape(Z.shape[0], len(blocks), 3))


def _block_means(q: FloatArray) -> FloatArray:
    """Eigen mean (6.2.1) of each block of (N, B, 4) quaternions -> (B, 4)."""
    return np.stack([rot.mean(q[:, b]) for b in range(q.shape[1])]) if q.shape[1] else q[0]


# ------------------------------------------------------------------ binary pose questions (8.4.3)

#: Joints whose angles the binary questions of 8.4.3 ask about: core and proximal limbs.
QUESTION_JOINTS: tuple[str, ...] = (
    "PELVIS", "THORAX", "HEAD", "LEFT_HUMERUS", "RIGHT_HUMERUS", "LEFT_FEMUR", "RIGHT_FEMUR",
    "LEFT_TIBIA", "RIGHT_TIBIA",
)  # fmt: skip


class BinaryPoseQuestions(TransformerMixin, BaseEstimator):
    """The 'binary' query metric of 8.4.3: yes/no questions about the pose, asked automatically.

    8.4.3 replaces the comparison of every joint angle by questions "of the nature, is the
    right arm up? or is the right leg in front of the left?", "computed automatically by
    comparing the joint angles in each pose". Here every question compares one log-map
    component of one of :data:`QUESTION_JOINTS` (in :func:`~.representation.rigid_features`
    columns) with its training median - "is the right humerus raised about its X axis more
    than usual?" - plus, per limb pair, "is the left one further about X than the right one?"
    (the leg in front of the other). Comparing with the training median keeps the questions
    meaningful for any rig's rest pose. :meth:`transform` returns (N, Q) answers as 0/1.
    """

    def fit(self, X: ArrayLike, y: Any = None) -> BinaryPoseQuestions:
        Xa, _ = _check_xy(X)
        if Xa.shape[1] not in (57, 159):
            raise ValueError(
                f"binary questions need rigid_features columns (57 or 159); got {Xa.shape[1]}"
            )
        idx = [STANDARD_JOINTS.index(j) for j in QUESTION_JOINTS]
        self.columns_ = np.array([6 + 3 * j + c for j in idx for c in range(3)], dtype=np.intp)
        self.medians_ = np.median(Xa[:, self.columns_], axis=0)
        pairs = [("LEFT_HUMERUS", "RIGHT_HUMERUS"), ("LEFT_FEMUR", "RIGHT_FEMUR")]
        col = {j: 6 + 3 * STANDARD_JOINTS.index(j) for pair in pairs for j in pair}
        self.pairs_ = np.array([(col[a], col[b]) for a, b in pairs], dtype=np.intp)
        self.n_questions_ = int(self.columns_.size + self.pairs_.shape[0])
        return self

    def transform(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        a = Xa[:, self.columns_] > self.medians_
        # Left/right limbs are mirror images: "left further forward than right" compares the
        # left X component with the right one (the sagittal swing of both).
        b = Xa[:, self.pairs_[:, 0]] > Xa[:, self.pairs_[:, 1]]
        return np.hstack([a, b]).astype(np.float64)


# -------------------------------------------------------------------------------- baselines


class MeanPredictor(RegressorMixin, BaseEstimator):
    """Predicts the training mean of every output column (the floor any learner must beat)."""

    def fit(self, X: ArrayLike, Y: ArrayLike) -> MeanPredictor:
        _, Ya = _check_xy(X, Y)
        assert Ya is not None
        self.mean_ = Ya.mean(axis=0)
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        return np.tile(self.mean_, (Xa.shape[0], 1))


class NearestNeighbour(RegressorMixin, BaseEstimator):
    """The output of the nearest training input(s) under the weighted posture metric (8.2.4).

    ``binary_questions`` (a weight, default off) adds the 8.4.3 binary query metric: the
    squared distance gains ``binary_questions`` times the number of
    :class:`BinaryPoseQuestions` answered differently (their Hamming distance).
    ``pose_only`` uses the pose columns of the input only (:data:`POSE_WIDTH`), here and in
    the other learners; ``feature_weights`` then have that many entries.
    """

    def __init__(
        self,
        n_neighbors: int = 1,
        feature_weights: ArrayLike | None = None,
        binary_questions: float | None = None,
        pose_only: bool = False,
        clip_weights: float | None = None,
    ) -> None:
        self.n_neighbors = n_neighbors
        self.feature_weights = feature_weights
        self.binary_questions = binary_questions
        self.pose_only = pose_only
        self.clip_weights = clip_weights

    def _metric_space(self, Xa: FloatArray) -> FloatArray:
        Xa = _select(Xa, self.pose_only)
        Z = _scaled(Xa, self.feature_weights)
        if self.binary_questions:
            Z = np.hstack([Z, np.sqrt(self.binary_questions) * self.questions_.transform(Xa)])
        return Z

    def fit(self, X: ArrayLike, Y: ArrayLike) -> NearestNeighbour:
        Xa, Ya = _check_xy(X, Y)
        if self.binary_questions is not None and self.binary_questions < 0:
            raise ValueError(f"binary_questions must be >= 0; got {self.binary_questions}")
        if self.binary_questions:
            self.questions_ = BinaryPoseQuestions().fit(_select(Xa, self.pose_only))
        self.index_ = NearestNeighbors(n_neighbors=self.n_neighbors).fit(self._metric_space(Xa))
        self.Y_ = Ya
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        idx = self.index_.kneighbors(self._metric_space(Xa), return_distance=False)
        Y = np.asarray(self.Y_)
        return Y[idx].mean(axis=1)


class SpineRidge(RegressorMixin, BaseEstimator):
    """Ridge regression from the rigid input to the spine output (a baseline the dissertation
    did not have), on the pose columns by default (``pose_only``).

    Linear in the log maps, so it needs no quaternion handling beyond the tangent space the
    representation already uses. The penalty ``alpha`` acts on the centred, *unscaled* inputs
    (log maps in half-radians, ``τ``-scaled root dynamics): standardising them would give the
    nearly constant columns (a joint that hardly moves in training) the largest weights, and
    those are the ones that differ on an unseen subject.
    """

    def __init__(self, alpha: float = 1.0, pose_only: bool = True) -> None:
        self.alpha = alpha
        self.pose_only = pose_only

    def fit(self, X: ArrayLike, Y: ArrayLike) -> SpineRidge:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        if not self.alpha >= 0:
            raise ValueError(f"alpha must be >= 0; got {self.alpha}")
        Xa = _select(Xa, self.pose_only)
        x_mean = Xa.mean(axis=0)
        y_mean = Ya.mean(axis=0)
        Z = Xa - x_mean
        G = Z.T @ Z + self.alpha * np.eye(Z.shape[1])
        self.coef_ = np.linalg.solve(G, Z.T @ (Ya - y_mean))  # (F, D)
        self.intercept_ = y_mean - x_mean @ self.coef_
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        return _select(Xa, self.pose_only) @ self.coef_ + self.intercept_


class PoseColumns(TransformerMixin, BaseEstimator):
    """Keeps the pose columns (:data:`POSE_WIDTH`) of rigid-feature rows; stateless."""

    def fit(self, X: ArrayLike, y: ArrayLike | None = None) -> PoseColumns:
        _select(np.asarray(X, dtype=np.float64), True)  # checks the width
        return self

    def transform(self, X: ArrayLike) -> FloatArray:
        return np.asarray(_select(np.asarray(X, dtype=np.float64), True))


def make_mlp(
    hidden: tuple[int, ...] = (128,),
    random_state: int = 0,
    pose_only: bool = True,
    alpha: float = 1e-2,
) -> TransformedTargetRegressor:
    """The learner the dissertation could not make work (8.1): a small neural network.

    8.1 blames the failure on representing quaternions for a network; here it sees log maps
    (the tangent space, where linear operations are valid) and standardised inputs/outputs.
    With ``pose_only`` (default) it reads the pose columns only, like the other learners. With
    the dynamics columns too, a network trained on CMU subjects 01 and 85 (every 8th frame) was
    twice as far off as the mean predictor on subject 02 (196.7 against 92.8 cm²) with a
    jitter of 32,020 mm²/frame²; on the pose columns 57.6 cm² and 738 mm²/frame².
    """
    net = MLPRegressor(
        hidden_layer_sizes=hidden, alpha=alpha, early_stopping=True, max_iter=300,
        random_state=random_state,
    )  # fmt: skip
    steps = [PoseColumns()] if pose_only else []
    return TransformedTargetRegressor(
        regressor=make_pipeline(*steps, StandardScaler(), net), transformer=StandardScaler()
    )


# ---------------------------------------------------------------------------------- PCA (8.2.1)


class QuaternionPCA(TransformerMixin, BaseEstimator):
    """PCA of vectors mixing linear data and quaternions, 8.2.1's five steps.

    For each quaternion block (log-map triple at the columns ``quaternion_blocks``): (1) the
    closed-form eigen mean ``M_j``; (2) every quaternion moved to the mean's hemisphere; (3) the
    log map at the mean, ``ln(M_j* ∘ q)``; (4) recombined with the linear columns; (5) ordinary
    PCA (SVD of the centred matrix). :meth:`inverse_transform` maps back through
    ``M_j ∘ exp(·)`` and returns log maps about the identity, like the input.
    """

    def __init__(self, n_components: int = 8, quaternion_blocks: Sequence[int] = ()) -> None:
        self.n_components = n_components
        self.quaternion_blocks = quaternion_blocks

    def _tangent(self, Z: FloatArray) -> FloatArray:
        Zt = Z.copy()
        if self.quaternion_blocks:
            q = _to_quats(Z, self.quaternion_blocks)
            t = rot.log_at(self.quat_means_[None], q)
            Zt[:, _block_columns(self.quaternion_blocks)] = t.reshape(Z.shape[0], -1)
        return Zt

    def _untangent(self, Zt: FloatArray) -> FloatArray:
        Z = Zt.copy()
        if self.quaternion_blocks:
            cols = _block_columns(self.quaternion_blocks)
            t = Zt[:, cols].reshape(Zt.shape[0], -1, 3)
            q = rot.multiply(self.quat_means_[None], rot.exp(t))
            Z[:, cols] = rot.log(rot.canonicalize(q)).reshape(Zt.shape[0], -1)
        return Z

    def fit(self, Z: ArrayLike, y: Any = None) -> QuaternionPCA:
        Za, _ = _check_xy(Z)
        self.quat_means_ = _block_means(_to_quats(Za, self.quaternion_blocks))
        Zt = self._tangent(Za)
        self.mean_ = Zt.mean(axis=0)
        _, s, Vt = np.linalg.svd(Zt - self.mean_, full_matrices=False)
        d = int(min(self.n_components, Vt.shape[0]))
        if d < 1:
            raise ValueError(f"n_components must be >= 1; got {self.n_components}")
        self.components_ = Vt[:d]
        self.explained_variance_ = s[:d] ** 2 / max(Za.shape[0] - 1, 1)
        return self

    def transform(self, Z: ArrayLike) -> FloatArray:
        Za, _ = _check_xy(Z)
        return (self._tangent(Za) - self.mean_) @ self.components_.T

    def inverse_transform(self, W: ArrayLike) -> FloatArray:
        return self._untangent(np.asarray(W, dtype=np.float64) @ self.components_ + self.mean_)


def _lstsq_map(C: FloatArray, nx: int, rcond: float = 1e-6) -> FloatArray:
    """``A`` with ``y_t = (x - m_x) @ A``: least-squares PCA weights from the input part.

    ``C`` (d, nx + ny) are principal components of joint ``[x, y]`` vectors. The weights ``w``
    minimise ``|C_xᵀ w - (x - m_x)|`` (8.2.1 projects, ``w = C_x (x - m_x)``, which is the same
    only if ``C_x`` rows were orthonormal; they are not once ``y`` is cut off), and the output
    is ``m_y + C_yᵀ w``.
    """
    Cx, Cy = C[:, :nx], C[:, nx:]
    return np.linalg.pinv(Cx, rcond=rcond) @ Cy


def _ridge_map(C: FloatArray, lam: FloatArray, nx: int, alpha: float) -> FloatArray:
    """``A`` with ``y_t = (x - m_x) @ A``: PCA weights from the input part, regularised.

    ``C`` (d, nx + ny) are principal components of joint ``[x, y]`` vectors with variances
    ``lam`` (d,). The weights minimise ``|C_xᵀ w - (x - m_x)|² + alpha Σ w_i² / lam_i``, a
    Gaussian prior with the components' own variances (the posterior mean of probabilistic PCA
    with input noise ``alpha``); ``alpha -> 0`` gives :func:`_lstsq_map`. The map equals the
    conditional expectation ``Σ_yx (Σ_xx + alpha I)⁻¹`` of the rank-d joint covariance, so
    with all components kept it is ridge regression within the cluster.
    """
    Cx, Cy = C[:, :nx], C[:, nx:]
    lam = np.maximum(np.asarray(lam, dtype=np.float64), 1e-12)
    G = Cx @ Cx.T + alpha * np.diag(1.0 / lam)
    return Cx.T @ np.linalg.solve(G, Cy)


class GlobalPCARegressor(RegressorMixin, BaseEstimator):
    """PCA on joint ``[input, output]`` vectors; the output from the input part (8.2.1).

    The dissertation stacks input and output, finds the principal components and, for a new
    input, computes the component weights from the input part alone and reads the output part
    of the reconstruction (eq. 8.2-8.3). ``solve="lstsq"`` (default) finds those weights by
    least squares in the subspace; ``solve="project"`` is the dissertation's projection
    ``w_i = PC_i(1:|input|)ᵀ x``. Output quaternion blocks are handled by
    :class:`QuaternionPCA` when ``quaternion_blocks`` (output columns) are given.
    """

    def __init__(
        self,
        n_components: int = 8,
        quaternion_blocks: Sequence[int] = (),
        solve: str = "lstsq",
        pose_only: bool = False,
    ) -> None:
        self.n_components = n_components
        self.quaternion_blocks = quaternion_blocks
        self.solve = solve
        self.pose_only = pose_only

    def fit(self, X: ArrayLike, Y: ArrayLike) -> GlobalPCARegressor:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        Xa = _select(Xa, self.pose_only)
        nx = Xa.shape[1]
        self.pca_ = QuaternionPCA(
            self.n_components, tuple(nx + b for b in self.quaternion_blocks)
        ).fit(np.hstack([Xa, Ya]))
        C = self.pca_.components_
        if self.solve == "lstsq":
            self.map_ = _lstsq_map(C, nx)
        elif self.solve == "project":
            self.map_ = C[:, :nx].T @ C[:, nx:]
        else:
            raise ValueError(f"solve must be 'lstsq' or 'project'; got {self.solve!r}")
        self.n_inputs_ = nx
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        Xa = _select(Xa, self.pose_only)
        m = self.pca_.mean_
        nx = self.n_inputs_
        yt = m[nx:] + (Xa - m[:nx]) @ self.map_
        Z = np.hstack([Xa, yt])
        return self.pca_._untangent(Z)[:, nx:]


# ------------------------------------------------------------------------------ k-means (8.2.2)


class QuaternionKMeans(BaseEstimator):
    """K-means with quaternion means and the subdivision rule of 8.2.2.

    Squared distance: ``Σ w_c (z_c - c_c)²`` over linear columns plus, per quaternion block,
    ``w_b · (θ/2)²`` with ``θ/2 = arccos|m · q|`` the half-angle to the cluster's quaternion
    mean (the same units as a log-map coordinate). Centres are arithmetic means for the linear
    columns and eigen means (6.2.1) for the quaternions. With ``threshold`` set, any cluster
    holding a member farther than ``threshold`` (the square root of the distance above) is split
    in two (2-means on its members) until all are within it or ``max_clusters`` is reached.
    """

    def __init__(
        self,
        n_clusters: int = 16,
        threshold: float | None = None,
        quaternion_blocks: Sequence[int] = (),
        feature_weights: ArrayLike | None = None,
        max_iter: int = 30,
        max_clusters: int = 512,
        random_state: int = 0,
    ) -> None:
        self.n_clusters = n_clusters
        self.threshold = threshold
        self.quaternion_blocks = quaternion_blocks
        self.feature_weights = feature_weights
        self.max_iter = max_iter
        self.max_clusters = max_clusters
        self.random_state = random_state

    def _split(self, Z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Linear part, its weights, quaternions (N, B, 4) and block weights."""
        D = Z.shape[1]
        w = np.ones(D) if self.feature_weights is None else np.asarray(self.feature_weights)
        if w.shape != (D,):
            raise ValueError(f"feature_weights must have shape ({D},); got {w.shape}")
        qcols = _block_columns(self.quaternion_blocks)
        lin = np.setdiff1d(np.arange(D), qcols)
        qw = np.array([w[b : b + 3].mean() for b in self.quaternion_blocks])
        return Z[:, lin], w[lin], _to_quats(Z, self.quaternion_blocks), qw

    @staticmethod
    def _dist2(
        L: FloatArray, Q: FloatArray, lw: FloatArray, qw: FloatArray, cl: FloatArray, cq: FloatArray
    ) -> FloatArray:
        """(N, k) squared distances, computed in chunks to bound memory."""
        out = np.empty((L.shape[0], cl.shape[0]))
        for s in range(0, L.shape[0], 2048):
            sl = slice(s, s + 2048)
            d = (((L[sl, None, :] - cl[None]) ** 2) * lw).sum(-1)
            if Q.shape[1]:
                dots = np.abs(np.einsum("nbi,kbi->nkb", Q[sl], cq))
                d = d + (np.arccos(np.minimum(dots, 1.0)) ** 2 * qw).sum(-1)
            out[sl] = d
        return out

    def _centres(
        self, L: FloatArray, Q: FloatArray, labels: NDArray[np.intp], k: int
    ) -> tuple[FloatArray, FloatArray]:
        cl = np.empty((k, L.shape[1]))
        cq = np.empty((k, Q.shape[1], 4))
        for j in range(k):
            m = labels == j
            cl[j] = L[m].mean(axis=0)
            cq[j] = _block_means(Q[m])
        return cl, cq

    def _lloyd(
        self, L: FloatArray, Q: FloatArray, lw: FloatArray, qw: FloatArray, k: int, seed: int
    ) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
        k = min(k, L.shape[0])
        # k-means++ seeds in the weighted log-map coordinates (Euclidean approximation).
        flat = np.hstack(
            [
                L * np.sqrt(lw),
                (rot.log(rot.canonicalize(Q)) * np.sqrt(qw)[:, None]).reshape(L.shape[0], -1),
            ]
        )
        _, idx = kmeans_plusplus(flat, k, random_state=seed)
        cl, cq = L[idx].copy(), Q[idx].copy()
        labels = np.full(L.shape[0], -1)
        for _ in range(self.max_iter):
            new = np.argmin(self._dist2(L, Q, lw, qw, cl, cq), axis=1)
            # Keep every cluster non-empty: an emptied centre takes the worst-fitted point.
            for j in np.setdiff1d(np.arange(k), new):
                d = self._dist2(L, Q, lw, qw, cl, cq)[np.arange(L.shape[0]), new]
                new[np.argmax(d)] = j
            if np.array_equal(new, labels):
                break
            labels = new
            cl, cq = self._centres(L, Q, labels, k)
        return cl, cq, labels

    def fit(self, Z: ArrayLike, y: Any = None) -> QuaternionKMeans:
        Za, _ = _check_xy(Z)
        if self.n_clusters < 1:
            raise ValueError(f"n_clusters must be >= 1; got {self.n_clusters}")
        L, lw, Q, qw = self._split(Za)
        cl, cq, labels = self._lloyd(L, Q, lw, qw, self.n_clusters, self.random_state)
        if self.threshold is not None:
            t2 = float(self.threshold) ** 2
            changed = True
            while changed and cl.shape[0] < self.max_clusters:
                changed = False
                d = self._dist2(L, Q, lw, qw, cl, cq)[np.arange(L.shape[0]), labels]
                for j in range(cl.shape[0]):
                    m = np.flatnonzero(labels == j)
                    if m.size < 4 or d[m].max() <= t2 or cl.shape[0] >= self.max_clusters:
                        continue
                    c2l, c2q, lab2 = self._lloyd(L[m], Q[m], lw, qw, 2, self.random_state)
                    labels[m[lab2 == 1]] = cl.shape[0]
                    cl[j], cq[j] = c2l[0], c2q[0]
                    cl = np.vstack([cl, c2l[1:]])
                    cq = np.concatenate([cq, c2q[1:]])
                    changed = True
        self.linear_centers_, self.quaternion_centers_, self.labels_ = cl, cq, labels
        self.n_clusters_ = int(cl.shape[0])
        self._lw, self._qw = lw, qw
        return self

    def predict(self, Z: ArrayLike) -> NDArray[np.intp]:
        Za, _ = _check_xy(Z)
        L, _, Q, _ = self._split(Za)
        d = self._dist2(L, Q, self._lw, self._qw, self.linear_centers_, self.quaternion_centers_)
        return np.argmin(d, axis=1)


# -------------------------------------------------------------------- mixture of Gaussians (8.2.3)


def _softmax_rows(logp: FloatArray) -> FloatArray:
    e = np.exp(logp - logp.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


class MixtureOfGaussiansRegressor(RegressorMixin, BaseEstimator):
    """Mixture of Gaussians from k-means clusters, conditional expectation of ``y`` (8.2.3).

    As the dissertation finally did, the mixture is not found by EM (its covariances went
    singular) but approximated from :class:`QuaternionKMeans` clusters of the joint vectors:
    covariance ``U S² Uᵀ / n`` from the SVD of each centred cluster, plus ``reg`` times the
    average input variance on the diagonal so it can be inverted. The prediction is
    ``ŷ = Σ_i h_i(x) (μ_y,i + Σ_yx,i Σ_xx,i⁻¹ (x - μ_x,i))`` with responsibilities
    ``h_i ∝ π_i N(x; μ_x,i, Σ_xx,i)``.
    """

    def __init__(
        self, n_clusters: int = 16, reg: float = 0.1, feature_weights: ArrayLike | None = None,
        random_state: int = 0, pose_only: bool = False,
    ) -> None:  # fmt: skip
        self.n_clusters = n_clusters
        self.reg = reg
        self.feature_weights = feature_weights
        self.random_state = random_state
        self.pose_only = pose_only

    def fit(self, X: ArrayLike, Y: ArrayLike) -> MixtureOfGaussiansRegressor:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        Xa = _select(Xa, self.pose_only)
        nx = Xa.shape[1]
        Z = np.hstack([Xa, Ya])
        fw = None
        if self.feature_weights is not None:
            fw = np.concatenate(
                [np.asarray(self.feature_weights), np.full(Ya.shape[1], 1.0 / Z.shape[1])]
            )
        km = QuaternionKMeans(self.n_clusters, feature_weights=fw, random_state=self.random_state)
        labels = km.fit(Z).labels_
        k = km.n_clusters_
        floor = self.reg * Xa.var(axis=0).mean() + 1e-12
        self.mu_ = np.empty((k, Z.shape[1]))
        self.A_ = np.empty((k, nx, Ya.shape[1]))
        self.whiten_ = np.empty((k, nx, nx))
        self.logdet_ = np.empty(k)
        self.log_prior_ = np.empty(k)
        for j in range(k):
            Zj = Z[labels == j]
            self.mu_[j] = Zj.mean(axis=0)
            _, s, Vt = np.linalg.svd(Zj - self.mu_[j], full_matrices=False)
            cov = (Vt.T * (s**2 / Zj.shape[0])) @ Vt + floor * np.eye(Z.shape[1])
            Sxx, Sxy = cov[:nx, :nx], cov[:nx, nx:]
            Lc = np.linalg.cholesky(Sxx)
            self.A_[j] = np.linalg.solve(Sxx, Sxy)
            self.whiten_[j] = np.linalg.inv(Lc)
            self.logdet_[j] = 2.0 * np.log(np.diag(Lc)).sum()
            self.log_prior_[j] = np.log(Zj.shape[0] / Z.shape[0])
        self.n_inputs_ = nx
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        Xa = _select(Xa, self.pose_only)
        nx = self.n_inputs_
        out = np.zeros((Xa.shape[0], self.mu_.shape[1] - nx))
        logp = np.empty((Xa.shape[0], self.mu_.shape[0]))
        for j in range(self.mu_.shape[0]):
            d = Xa - self.mu_[j, :nx]
            m2 = ((d @ self.whiten_[j].T) ** 2).sum(axis=1)
            logp[:, j] = self.log_prior_[j] - 0.5 * (m2 + self.logdet_[j])
        h = _softmax_rows(logp)
        for j in range(self.mu_.shape[0]):
            yj = self.mu_[j, nx:] + (Xa - self.mu_[j, :nx]) @ self.A_[j]
            out += h[:, j : j + 1] * yj
        return out


# -------------------------------------------------------------------- local linear PCA (8.2.5)


class LocalLinearPCA(RegressorMixin, BaseEstimator):
    """PCA of the ``k`` nearest training frames of each query, output from input (8.2.5).

    Neighbours are found with the weighted posture metric (8.2.4) on the inputs; the joint
    ``[x, y]`` vectors of the neighbourhood are centred and decomposed, and the output is read
    off the ``d``-component reconstruction as in :class:`GlobalPCARegressor` (least squares).
    Within a neighbourhood the spine log maps are treated as linear: neighbours are close, so
    the tangent at their mean and at the identity differ negligibly.
    """

    def __init__(
        self,
        n_neighbors: int = 75,
        n_components: int = 9,
        feature_weights: ArrayLike | None = None,
        pose_only: bool = False,
    ) -> None:
        self.n_neighbors = n_neighbors
        self.n_components = n_components
        self.feature_weights = feature_weights
        self.pose_only = pose_only

    def fit(self, X: ArrayLike, Y: ArrayLike) -> LocalLinearPCA:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        Xa = _select(Xa, self.pose_only)
        k = min(self.n_neighbors, Xa.shape[0])
        self.index_ = NearestNeighbors(n_neighbors=k).fit(_scaled(Xa, self.feature_weights))
        self.Z_ = np.hstack([Xa, Ya])
        self.n_inputs_ = Xa.shape[1]
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        Xa = _select(Xa, self.pose_only)
        nx = self.n_inputs_
        idx = self.index_.kneighbors(_scaled(Xa, self.feature_weights), return_distance=False)
        out = np.empty((Xa.shape[0], self.Z_.shape[1] - nx))
        d = int(min(self.n_components, idx.shape[1] - 1))
        for s in range(0, Xa.shape[0], 256):
            Zn = self.Z_[idx[s : s + 256]]  # (n, k, D)
            mu = Zn.mean(axis=1)
            _, _, Vt = np.linalg.svd(Zn - mu[:, None], full_matrices=False)
            C = Vt[:, :d]  # (n, d, D)
            A = np.linalg.pinv(C[:, :, :nx], rcond=1e-6) @ C[:, :, nx:]  # (n, nx, ny)
            dx = Xa[s : s + 256] - mu[:, :nx]
            out[s : s + 256] = mu[:, nx:] + np.einsum("ni,niy->ny", dx, A)
        return out


# ------------------------------------------------------------------------- final model (8.3)


def _output_weight(spec: float | str | None, X: FloatArray, Y: FloatArray) -> float:
    """Factor on the output columns of a joint ``[x, y]`` PCA (1 = the dissertation's).

    With 159 input columns against a few dozen small output columns, the leading components
    of the joint vectors describe the input almost only, and the output read off them is close
    to its mean. ``"auto"`` scales the outputs so both blocks carry the same total variance.
    """
    if spec is None:
        return 1.0
    if spec == "auto":
        vx, vy = float(X.var(axis=0).sum()), float(Y.var(axis=0).sum())
        return float(np.sqrt(vx / vy)) if vy > 0 and vx > 0 else 1.0
    w = float(spec)
    if not (np.isfinite(w) and w > 0):
        raise ValueError(f"output_weight must be positive, 'auto' or None; got {spec!r}")
    return w


class FinalSpineModel(RegressorMixin, BaseEstimator):
    """The deformable-skeleton learner of 8.3: clusters, PCA per cluster, slime blending.

    Learning: (1) :class:`QuaternionKMeans` on the spine data (``cluster_on="output"``, as 8.3
    says; ``"joint"`` clusters ``[x, y]``), subdividing clusters beyond ``threshold``; (2) PCA
    of each cluster's joint vectors, the spine quaternions taken in the tangent space at the
    cluster's quaternion means (8.2.1's steps per cluster).

    Reconstruction of a frame ``x``: (2) Gaussian probabilities of ``x`` under each cluster's
    input distribution; (3) each cluster's spine from its PCA by least squares from the input
    part; (4) the cluster spines back to quaternions and blended: ratios and the other linear
    columns by the probabilities, rotations with :func:`motionlab.rotations.slime` about the
    most probable cluster's. Only the ``top`` most probable clusters are blended (the others
    carry negligible weight), which keeps one frame well under 0.1 ms.

    The input Gaussians are probabilistic PCA models (Tipping and Bishop): the cluster's input
    covariance restricted to its ``n_components`` leading directions plus an isotropic residual
    variance (at least ``reg`` times the average input variance). 8.2.3 reports full covariances
    going singular; this form is always invertible and costs ``O(d·F)`` per cluster.

    Options of 8.4.3 (both off by default):

    * ``temporal_alpha`` (alpha of eq. 8.4): the cluster query mixes the pose and the spine
      predicted at the previous frame, ``alpha·dist(b̃_t, b) + (1-alpha)·dist(ŝ_{t-1}, s)``;
      here as log probabilities, ``alpha·log p(x | cluster) - (1-alpha)·|ŝ_{t-1} - s_j|² /
      (2 var_s)`` with ``s_j`` the cluster's mean spine (ratio and log-map columns) and
      ``var_s`` the mean
      within-cluster spine variance. :meth:`predict` then treats its rows as one take in time
      order (frame ``t`` uses the prediction of ``t-1``).
    * ``binary_questions`` = λ: the 8.4.3 binary query metric; ``λ`` times the Hamming
      distance between the frame's :class:`BinaryPoseQuestions` answers and the cluster's
      majority answers is subtracted from the log probability.

    ``clip_weights`` = c (off by default) limits each cluster's PCA component weights to
    ``±c`` standard deviations of its training frames' weights before the spine is read off:
    a pose unlike any training pose (another subject's repertoire) then cannot drive a
    cluster's linear map far outside the spines that cluster has seen.

    Regularisation options for unseen subjects (off by default, so the defaults are the
    method as 8.3 writes it; :func:`default_learners` and the job's CV grid choose them):

    * ``ridge`` = r: step (3) finds each cluster's PCA weights by *regularised* least squares,
      ``min |C_xᵀ w - (x - m_x)|² + a Σ w_i² / λ_i`` with ``λ_i`` the component variances and
      ``a = r`` times the average input variance (:func:`_ridge_map`). It is still the 8.3
      step - the spine read off the cluster's PCA from the input part - with a Gaussian prior
      on the weights; the map is the conditional expectation ``Σ_yx (Σ_xx + a I)⁻¹`` of the
      cluster's rank-d covariance. Plain least squares lets a pose outside the training
      repertoire drive the weights along input directions of tiny variance (measured: the
      held-out breakdance subject at 128 cm² against 79 for nearest neighbour).
    * ``n_components=None`` keeps every component (``d = F + D``); with ``ridge`` the cluster
      map is then ridge regression within the cluster and the blend a mixture of ridge
      experts, gated by the Gaussian cluster probabilities.
    * ``min_cluster_size`` = m: clusters with fewer than ``m`` training frames (``m`` in
      (0, 1): that fraction of them) are merged into their nearest k-means centre before the
      PCA (a handful of frames cannot support a covariance; with one cluster left the model
      is a single PCA read-out).
    * ``standardize``: every input column to unit training variance before the weights (off;
      measured worse on unseen subjects: it enlarges nearly constant columns).

    :meth:`predict_one` is the single-frame path (precomputed matrices, no scikit-learn calls,
    only the ``top`` clusters' maps evaluated).
    """

    def __init__(
        self,
        n_clusters: int = 32,
        threshold: float | None = None,
        n_components: int | None = 9,
        reg: float = 0.02,
        top: int = 4,
        cluster_on: str = "output",
        quaternion_blocks: Sequence[int] = (),
        feature_weights: ArrayLike | None = None,
        temperature: float = 1.0,
        random_state: int = 0,
        output_weight: float | str | None = None,
        temporal_alpha: float | None = None,
        binary_questions: float | None = None,
        pose_only: bool = False,
        clip_weights: float | None = None,
        ridge: float | None = None,
        min_cluster_size: float | None = None,
        standardize: bool = False,
    ) -> None:
        self.n_clusters = n_clusters
        self.threshold = threshold
        self.n_components = n_components
        self.reg = reg
        self.top = top
        self.cluster_on = cluster_on
        self.quaternion_blocks = quaternion_blocks
        self.feature_weights = feature_weights
        self.temperature = temperature
        self.random_state = random_state
        self.output_weight = output_weight
        self.temporal_alpha = temporal_alpha
        self.binary_questions = binary_questions
        self.pose_only = pose_only
        self.clip_weights = clip_weights
        self.ridge = ridge
        self.min_cluster_size = min_cluster_size
        self.standardize = standardize

    def _column_weights(self, Xraw: FloatArray) -> FloatArray | None:
        """Square roots of the column weights applied to the inputs (None: unweighted)."""
        w = None if self.feature_weights is None else np.asarray(self.feature_weights, float)
        if w is not None and w.shape != (Xraw.shape[1],):
            raise ValueError(f"feature_weights must have shape ({Xraw.shape[1]},); got {w.shape}")
        if not self.standardize:
            return None if w is None else np.sqrt(w)
        # Every column to unit training variance (times its weight); constant columns stay.
        sd = Xraw.std(axis=0)
        inv = np.where(sd > 1e-9, 1.0 / np.maximum(sd, 1e-9), 1.0)
        return inv if w is None else inv * np.sqrt(w)

    def _merge_small(self, km: QuaternionKMeans, Z: FloatArray) -> NDArray[np.intp]:
        """k-means labels with clusters under ``min_cluster_size`` merged into their nearest."""
        labels = np.asarray(km.labels_).copy()
        spec = self.min_cluster_size
        if spec is None:
            return labels
        if isinstance(spec, float) and 0.0 < spec < 1.0:
            m = spec * labels.size  # a fraction of the training frames
        elif spec >= 1:
            m = float(spec)
        else:
            raise ValueError(f"min_cluster_size must be >= 1, in (0, 1) or None; got {spec}")
        counts = np.bincount(labels, minlength=km.n_clusters_)
        big = np.flatnonzero(counts >= m)
        if big.size == 0:
            big = np.array([int(np.argmax(counts))])
        small = np.isin(labels, big, invert=True)
        if small.any():
            L, _, Q, _ = km._split(Z[small])
            d = km._dist2(
                L, Q, km._lw, km._qw, km.linear_centers_[big], km.quaternion_centers_[big]
            )
            labels[small] = big[np.argmin(d, axis=1)]
        remap = np.full(km.n_clusters_, -1)
        remap[big] = np.arange(big.size)
        return remap[labels]

    def fit(self, X: ArrayLike, Y: ArrayLike) -> FinalSpineModel:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        Xraw = _select(Xa, self.pose_only)
        sw = self._column_weights(Xraw)
        self.input_scale_ = sw
        Xa = Xraw if sw is None else Xraw * sw
        nx, ny = Xa.shape[1], Ya.shape[1]
        blocks = tuple(self.quaternion_blocks)
        if self.cluster_on == "output":
            km = QuaternionKMeans(
                self.n_clusters, self.threshold, blocks, random_state=self.random_state
            ).fit(Ya)
        elif self.cluster_on == "joint":
            fw = None
            km = QuaternionKMeans(
                self.n_clusters, self.threshold, tuple(nx + b for b in blocks), fw,
                random_state=self.random_state,
            ).fit(np.hstack([Xa, Ya]))  # fmt: skip
        else:
            raise ValueError(f"cluster_on must be 'output' or 'joint'; got {self.cluster_on!r}")
        labels = self._merge_small(km, Ya if self.cluster_on == "output" else np.hstack([Xa, Ya]))
        k = int(labels.max()) + 1
        qcols = _block_columns(blocks)
        ridge = self.ridge
        if ridge is not None and not ridge >= 0:
            raise ValueError(f"ridge must be >= 0 or None; got {ridge}")
        ridge_abs = 0.0 if ridge is None else float(ridge) * float(Xa.var(axis=0).mean())
        floor = self.reg * Xa.var(axis=0).mean() + 1e-12
        d = nx + ny if self.n_components is None else int(self.n_components)
        if d < 1:
            raise ValueError(f"n_components must be >= 1 or None; got {self.n_components}")
        dx = min(d, nx)  # the input Gaussians have at most nx principal directions
        ow = _output_weight(self.output_weight, Xa, Ya)
        self.output_scale_ = ow
        self.quat_means_ = np.empty((k, len(blocks), 4))
        self.mu_ = np.empty((k, nx + ny))
        self.A_ = np.empty((k, nx, ny))
        self.basis_ = np.zeros((k, dx, nx))
        self.shrink_ = np.zeros((k, dx))
        clip = self.clip_weights
        if clip is not None and not clip > 0:
            raise ValueError(f"clip_weights must be positive or None; got {clip}")
        if clip is not None:
            self.weight_map_ = np.zeros((k, nx, d))
            self.weight_out_ = np.zeros((k, d, ny))
            self.weight_limit_ = np.zeros((k, d))
        self.sigma2_ = np.empty(k)
        self.log_norm_ = np.empty(k)
        for j in range(k):
            m = labels == j
            Xj, Yj = Xa[m], Ya[m].copy()
            q = _to_quats(Yj, blocks)
            M = _block_means(q)
            self.quat_means_[j] = M
            if blocks:
                Yj[:, qcols] = rot.log_at(M[None], q).reshape(Yj.shape[0], -1)
            Zj = np.hstack([Xj, Yj * ow])
            mu = Zj.mean(axis=0)
            _, sz, Vt = np.linalg.svd(Zj - mu, full_matrices=False)
            mu[nx:] /= ow
            self.mu_[j] = mu
            # n rows have at most n - 1 non-zero components once centred.
            dj = int(min(d, Vt.shape[0], max(Zj.shape[0] - 1, 1)))
            if ridge:
                lam_z = sz[:dj] ** 2 / max(Zj.shape[0], 1)
                self.A_[j] = _ridge_map(Vt[:dj], lam_z, nx, ridge_abs) / ow
            else:
                self.A_[j] = _lstsq_map(Vt[:dj], nx) / ow
            if clip is not None:
                Pj = np.linalg.pinv(Vt[:dj, :nx], rcond=1e-6)  # (nx, dj): weights from x
                wj = (Xj - mu[:nx]) @ Pj
                self.weight_map_[j, :, :dj] = Pj
                self.weight_out_[j, :dj] = Vt[:dj, nx:] / ow
                self.weight_limit_[j, :dj] = clip * wj.std(axis=0)
            # Probabilistic PCA of the cluster's inputs (see the class docstring).
            _, sx, Vx = np.linalg.svd(Xj - mu[:nx], full_matrices=False)
            lam = sx**2 / max(Xj.shape[0], 1)
            r = int(min(dx, lam.size))
            rest = lam[r:].sum() / max(nx - r, 1)
            s2 = max(rest, floor)
            self.sigma2_[j] = s2
            self.basis_[j, :r] = Vx[:r]
            self.shrink_[j, :r] = 1.0 / s2 - 1.0 / (lam[:r] + s2)
            logdet = np.log(lam[:r] + s2).sum() + (nx - r) * np.log(s2)
            self.log_norm_[j] = np.log(m.sum() / Xa.shape[0]) - 0.5 * logdet
        # Cluster spines for the temporal query (8.4, eq. 8.4), in the pose columns.
        pose = slice(0, min(ny, _pose_width(blocks, ny)))
        self.spine_centres_ = np.stack([Ya[labels == j, pose].mean(axis=0) for j in range(k)])
        res = Ya[:, pose] - self.spine_centres_[labels]
        self.spine_sigma2_ = float(np.mean(res * res)) + 1e-12
        if self.temporal_alpha is not None and not 0.0 <= self.temporal_alpha <= 1.0:
            raise ValueError(f"temporal_alpha must be in [0, 1]; got {self.temporal_alpha}")
        if self.binary_questions is not None and self.binary_questions < 0:
            raise ValueError(f"binary_questions must be >= 0; got {self.binary_questions}")
        if self.binary_questions:
            self.questions_ = BinaryPoseQuestions().fit(Xraw)
            ans = self.questions_.transform(Xraw)
            self.answers_ = np.stack([ans[labels == j].mean(axis=0) > 0.5 for j in range(k)])
        self.n_inputs_ = nx
        self.n_clusters_ = k
        self.__dict__.pop("_fast", None)
        return self

    # ---------------------------------------------------------------- shared precomputation

    def _precompute(self) -> dict[str, Any]:
        """Matrices of the reconstruction, computed once after :meth:`fit` (cached)."""
        fast = self.__dict__.get("_fast")
        if fast is not None:
            return fast
        nx = self.n_inputs_
        k, d = self.basis_.shape[:2]
        mu = np.ascontiguousarray(self.mu_[:, :nx])
        blocks = tuple(self.quaternion_blocks)
        w = getattr(self, "input_scale_", None)
        if w is None and self.feature_weights is not None and not hasattr(self, "input_scale_"):
            w = np.sqrt(np.asarray(self.feature_weights))  # a model fitted before input_scale_
        fast = {
            "sw": w,
            "mu": mu,
            "mu2": (mu * mu).sum(1),
            "B": np.ascontiguousarray(self.basis_.reshape(k * d, nx)),
            "bm": np.einsum("kdi,ki->kd", self.basis_, mu),
            "inv_s2": 1.0 / self.sigma2_,
            "A_flat": np.ascontiguousarray(self.A_.transpose(1, 0, 2).reshape(nx, -1)),
            "A": np.ascontiguousarray(self.A_),
            "AT": np.ascontiguousarray(self.A_.transpose(0, 2, 1)),
            "LM": (self.quat_means_ @ _E16).reshape(*self.quat_means_.shape[:2], 4, 4),
            "offset": self.mu_[:, nx:] - np.einsum("ki,kiy->ky", mu, self.A_),
            "cols": _block_columns(blocks) if blocks else np.zeros(0, dtype=np.intp),
            "mu_y": np.ascontiguousarray(self.mu_[:, nx:]),
            "k": k,
            "d": d,
        }
        if self.clip_weights is not None:
            W = self.weight_map_
            fast["P_flat"] = np.ascontiguousarray(W.transpose(1, 0, 2).reshape(nx, -1))
            fast["PT"] = np.ascontiguousarray(W.transpose(0, 2, 1))
            fast["w_off"] = np.einsum("ki,kid->kd", mu, W)
        self.__dict__["_fast"] = fast
        return fast

    def _binary_term(self, Xraw: FloatArray) -> FloatArray:
        """-λ times the Hamming distance of each frame's answers to each cluster's (N, k)."""
        ans = self.questions_.transform(Xraw)  # (N, Q)
        ham = ans @ (1.0 - self.answers_.T) + (1.0 - ans) @ self.answers_.T
        return -float(self.binary_questions or 0.0) * ham

    def _temporal_term(self, prev: FloatArray) -> FloatArray:
        """Eq. 8.4's spine part: -(1-alpha)·|ŝ_{t-1} - s_j|² / (2 var_s) (..., k)."""
        c = self.spine_centres_
        p = prev[..., : c.shape[1]]
        d2 = (p * p).sum(-1)[..., None] - 2.0 * p @ c.T + (c * c).sum(1)
        return -(1.0 - float(self.temporal_alpha or 0.0)) * 0.5 * d2 / self.spine_sigma2_

    def cluster_log_probabilities(self, X: ArrayLike) -> FloatArray:
        """Unnormalised log probabilities (N, k) of each frame under each cluster (8.3 step 2).

        With ``binary_questions`` the binary query term is included; the temporal term of
        eq. 8.4 needs the previous prediction and is added in :meth:`predict`.
        """
        Xraw, _ = _check_xy(X)
        Xraw = _select(Xraw, self.pose_only)
        f = self._precompute()
        Xa = Xraw if f["sw"] is None else Xraw * f["sw"]
        mu, k, d = f["mu"], f["k"], f["d"]
        # |x - μ|² and the projections by matrix products: no (N, k, F) temporaries.
        full = (Xa * Xa).sum(1)[:, None] - 2.0 * Xa @ mu.T + f["mu2"][None]
        proj = (Xa @ f["B"].T).reshape(-1, k, d) - f["bm"][None]
        m2 = full * f["inv_s2"] - np.einsum("nkd,kd->nk", proj * proj, self.shrink_)
        logp = self.log_norm_ - 0.5 * np.maximum(m2, 0.0) / self.temperature
        if self.temporal_alpha is not None:
            logp = self.temporal_alpha * logp
        if self.binary_questions:
            logp = logp + self._binary_term(Xraw)
        return logp

    def _blend(self, Xa: FloatArray, logp: FloatArray) -> FloatArray:
        """Steps 3-4 for rows ``Xa`` (already feature-scaled) given their log probabilities."""
        f = self._precompute()
        N = Xa.shape[0]
        m = int(min(self.top, self.n_clusters_))
        top = (
            np.argpartition(-logp, m - 1, axis=1)[:, :m]
            if m < logp.shape[1]
            else np.tile(np.arange(m), (N, 1))
        )
        lp = np.take_along_axis(logp, top, axis=1)
        order = np.argsort(-lp, axis=1)
        top, lp = np.take_along_axis(top, order, 1), np.take_along_axis(lp, order, 1)
        h = _softmax_rows(lp)  # (N, m), column 0 the most probable cluster
        k, ny = self.A_.shape[0], self.A_.shape[2]
        if self.clip_weights is not None:
            Wt = (Xa @ f["P_flat"]).reshape(N, k, -1)
            w = np.take_along_axis(Wt, top[:, :, None], axis=1) - f["w_off"][top]
            lim = self.weight_limit_[top]
            w = np.clip(w, -lim, lim)
            yt = f["mu_y"][top] + np.einsum("nmd,nmdy->nmy", w, self.weight_out_[top])
        elif N * k > 4 * N * m and N < 64:
            # Few rows: evaluate only the chosen clusters' maps.
            yt = np.einsum("ni,nmiy->nmy", Xa, f["A"][top]) + f["offset"][top]
        else:
            allc = (Xa @ f["A_flat"]).reshape(N, k, ny)
            yt = np.take_along_axis(allc, top[:, :, None], axis=1) + f["offset"][top]
        out = np.einsum("nm,nmy->ny", h, yt)
        blocks = tuple(self.quaternion_blocks)
        if blocks:
            cols = f["cols"]
            t = yt[:, :, cols].reshape(N, m, len(blocks), 3)
            q = rot.multiply(self.quat_means_[top], rot.exp(t))  # (N, m, B, 4)
            blend = rot.slime(np.moveaxis(h, 1, 0), q[:, 0], np.moveaxis(q, 1, 0))
            out[:, cols] = rot.log(rot.canonicalize(blend)).reshape(N, -1)
        return out

    def predict(self, X: ArrayLike) -> FloatArray:
        Xraw, _ = _check_xy(X)
        f = self._precompute()
        if self.temporal_alpha is None:
            logp = self.cluster_log_probabilities(Xraw)
            Xs = _select(Xraw, self.pose_only)
            Xa = Xs if f["sw"] is None else Xs * f["sw"]
            if Xa.shape[0] <= 1024:
                return self._blend(Xa, logp)
            # Chunks bound the (rows, clusters, outputs) temporaries.
            return np.vstack(
                [self._blend(Xa[a : a + 1024], logp[a : a + 1024])
                 for a in range(0, Xa.shape[0], 1024)]
            )  # fmt: skip
        # Eq. 8.4: frame t's cluster query uses the spine predicted at t-1 (rows in time order).
        out = np.empty((Xraw.shape[0], self.A_.shape[2]))
        prev: FloatArray | None = None
        for t in range(Xraw.shape[0]):
            out[t] = self.predict_one(Xraw[t], prev)
            prev = out[t]
        return out

    def predict_one(self, x: ArrayLike, prev: ArrayLike | None = None) -> FloatArray:
        """One frame ``x`` (F,) -> output vector (D,); ``prev`` is the previous frame's output
        for the temporal query (ignored unless ``temporal_alpha`` is set).

        The same numbers as :meth:`predict` on one row, with every matrix precomputed and only
        the ``top`` clusters' maps evaluated: a handful of small matrix-vector products.
        """
        f = self._precompute()
        xr = np.asarray(x, dtype=np.float64)
        if xr.ndim == 1 and self.pose_only and xr.shape[0] > POSE_WIDTH:
            xr = xr[:POSE_WIDTH]
        if xr.shape != (self.n_inputs_,):
            raise ValueError(f"x must have shape ({self.n_inputs_},); got {xr.shape}")
        xa = xr if f["sw"] is None else xr * f["sw"]
        full = xa @ xa - 2.0 * (f["mu"] @ xa) + f["mu2"]
        proj = (f["B"] @ xa).reshape(f["k"], f["d"]) - f["bm"]
        m2 = full * f["inv_s2"] - (proj * proj * self.shrink_).sum(1)
        logp = self.log_norm_ - 0.5 * np.maximum(m2, 0.0) / self.temperature
        if self.temporal_alpha is not None:
            logp = self.temporal_alpha * logp
            if prev is not None:
                logp = logp + self._temporal_term(np.asarray(prev, dtype=np.float64))
        if self.binary_questions:
            ans = self.questions_.transform(xr[None])[0]
            logp = logp - self.binary_questions * (ans != self.answers_).sum(1)
        m = int(min(self.top, self.n_clusters_))
        top = np.argpartition(-logp, m - 1)[:m] if m < logp.size else np.arange(m)
        top = top[np.argsort(-logp[top])]
        e = np.exp(logp[top] - logp[top[0]])
        # Clusters whose weight is below 1e-12 change the blend by less than that: skip them
        # (in high dimensions one cluster usually takes all the weight).
        keep = int(np.count_nonzero(e > 1e-12 * e.sum()))
        top, e = top[:keep], e[:keep]
        h = e / e.sum()
        AT = f["AT"]
        yt = np.empty((keep, AT.shape[1]))
        if self.clip_weights is not None:
            PT, wo, lim = f["PT"], f["w_off"], self.weight_limit_
            for i, j in enumerate(top):
                w = np.clip(PT[j] @ xa - wo[j], -lim[j], lim[j])
                np.dot(w, self.weight_out_[j], out=yt[i])
            yt += f["mu_y"][top]
        else:
            for i, j in enumerate(top):
                np.dot(AT[j], xa, out=yt[i])
            yt += f["offset"][top]
        out = h @ yt
        cols = f["cols"]
        if cols.size:
            t = yt[:, cols].reshape(keep, -1, 3)
            q = (f["LM"][top] @ _qexp(t)[..., None])[..., 0]  # M_j ∘ exp(t): (m, B, 4)
            if keep == 1:
                b = q[0]
            else:
                ref = q[0]
                # slime about the most probable cluster: ref ∘ exp(Σ h_i ln(ref* ∘ q_i)).
                nb = ref.shape[0]
                Lr = ((ref * _CONJ) @ _E16).reshape(nb, 4, 4)
                rel = (Lr @ q[..., None])[..., 0]
                rel *= np.copysign(1.0, rel[..., :1])
                tan = (h @ _qlog(rel).reshape(keep, -1)).reshape(nb, 3)
                b = ((ref @ _E16).reshape(nb, 4, 4) @ _qexp(tan)[..., None])[..., 0]
            b = b * np.copysign(1.0, b[..., :1])
            out[cols] = _qlog(b).reshape(-1)
        return out


_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def _left_matrices() -> FloatArray:
    """``E`` (4, 4, 4) with ``a ∘ b = (Σ_i a_i E_i) b`` for quaternions (w, x, y, z)."""
    E = np.zeros((4, 4, 4))
    for i in range(4):
        a = np.zeros(4)
        a[i] = 1.0
        for j in range(4):
            b = np.zeros(4)
            b[j] = 1.0
            E[i, :, j] = rot.multiply(a, b)
    return E


_E = _left_matrices()
_E16 = _E.reshape(4, 16)


def _qexp(v: FloatArray) -> FloatArray:
    """exp of (..., 3) log maps (half-angle vectors, as :func:`motionlab.rotations.exp`)."""
    # sin(n)/n is 1 to double precision for n <= 1e-150, so a tiny offset avoids 0/0.
    n = np.sqrt(np.einsum("...i,...i->...", v, v) + 1e-300)[..., None]
    return np.concatenate([np.cos(n), v * (np.sin(n) / n)], axis=-1)


def _qlog(q: FloatArray) -> FloatArray:
    """log of (..., 4) unit quaternions -> (..., 3) half-angle vectors."""
    v = q[..., 1:]
    n = np.sqrt(np.einsum("...i,...i->...", v, v) + 1e-300)[..., None]
    return v * (np.arctan2(n, q[..., :1]) / n)


def _pose_width(blocks: Sequence[int], ny: int) -> int:
    """Columns of the pose part (ratios and rotation log maps) of an output vector."""
    if blocks:
        return int(max(blocks) + 3)
    return ny


# ---------------------------------------------------------------- model selection and errors


def blocked_time_splits(
    n: int, n_splits: int = 5, gap: int = 120, groups: ArrayLike | None = None
) -> list[tuple[NDArray[np.intp], NDArray[np.intp]]]:
    """``n_splits`` contiguous test blocks, training on the rest minus ``gap`` frames each side.

    Usable as ``cv=`` in scikit-learn. Rows must be in time order (takes concatenated). At
    120 Hz a 1 s gap keeps the training set from containing the test frames' near copies.

    With ``groups`` (one label per row, e.g. the subject) each block is one group's rows and
    its training set is every *other* group's rows (minus ``gap`` rows around the block): the
    within-training counterpart of testing on unseen subjects. ``n_splits`` is then ignored.
    """
    if groups is not None:
        g = np.asarray(groups)
        if g.shape != (n,):
            raise ValueError(f"groups must have shape ({n},); got {g.shape}")
        labels = list(dict.fromkeys(g.tolist()))
        if len(labels) < 2:
            raise ValueError("groups need at least 2 distinct labels")
        idx = np.arange(n)
        out = []
        for lab in labels:
            test = np.flatnonzero(g == lab)
            a, b = int(test.min()), int(test.max()) + 1
            near = (idx >= a - gap) & (idx < b + gap)
            train = idx[(g != lab) & ~near] if gap else idx[g != lab]
            if train.size == 0:
                raise ValueError(f"gap {gap} leaves no training rows for group {lab!r}")
            out.append((train, test))
        return out
    if n_splits < 2 or n < n_splits:
        raise ValueError(f"need 2 <= n_splits <= n; got n_splits={n_splits}, n={n}")
    if gap < 0:
        raise ValueError(f"gap must be >= 0; got {gap}")
    edges = np.linspace(0, n, n_splits + 1).astype(int)
    idx = np.arange(n)
    out = []
    for a, b in itertools.pairwise(edges):
        train = idx[(idx < a - gap) | (idx >= b + gap)]
        if train.size == 0:
            raise ValueError(f"gap {gap} leaves no training rows for a test block of {b - a}")
        out.append((train, idx[a:b]))
    return out


def choose_by_cv(
    candidates: dict[str, Any],
    dataset: SpineDataset,
    gap: int = 30,
    n_splits: int = 3,
    score_rows: ArrayLike | None = None,
) -> tuple[str, dict[str, float]]:
    """The candidate with the least cross-validated spine error on ``dataset`` (cm²).

    Folds come from :func:`blocked_time_splits` with a time ``gap`` (rows): grouped by subject
    when the dataset holds two or more subjects (each fold validates on a subject its model
    has not seen), else ``n_splits`` contiguous blocks. Use it on the training subjects only.
    ``score_rows`` (a boolean mask, default all rows) limits the rows a fold is scored on, e.g.
    to leave out mirrored augmentation copies (:attr:`~.representation.SpineTake.mirrored`);
    they still train the other folds. Returns the chosen name and every candidate's mean fold
    error.
    """
    subjects = dataset.subjects
    if len(set(subjects.tolist())) >= 2:
        folds = blocked_time_splits(len(dataset.X), gap=gap, groups=subjects)
    else:
        folds = blocked_time_splits(len(dataset.X), n_splits, gap=gap)
    if score_rows is not None:
        keep = np.asarray(score_rows, dtype=bool)
        if keep.shape != (len(dataset.X),):
            raise ValueError(f"score_rows must have shape ({len(dataset.X)},); got {keep.shape}")
        folds = [(tr, te[keep[te]]) for tr, te in folds]
        folds = [(tr, te) for tr, te in folds if te.size]
        if not folds:
            raise ValueError("score_rows leaves no fold anything to score")
    scores: dict[str, float] = {}
    for name, est in candidates.items():
        errs = []
        for tr, te in folds:
            e = clone(est).fit(dataset.X[tr], dataset.Y[tr])
            sub = dataset.subset(te)
            errs.append(spine_position_mse(sub, e.predict(sub.X)))
        scores[name] = float(np.mean(errs))
    return min(scores, key=lambda k: scores[k]), scores


def representation_mse(Y_true: ArrayLike, Y_pred: ArrayLike, layout: OutputLayout) -> float:
    """MSE over the ratio and log-map columns (the pose part of the representation)."""
    a, b = np.asarray(Y_true), np.asarray(Y_pred)
    cols = slice(0, 4 * layout.n_segments)
    return float(np.mean((a[:, cols] - b[:, cols]) ** 2))


def spine_scorer(layout: OutputLayout) -> Callable[[Any, ArrayLike, ArrayLike], float]:
    """A scikit-learn scorer: minus :func:`representation_mse` (greater is better)."""

    def score(estimator: Any, X: ArrayLike, Y: ArrayLike) -> float:
        return -representation_mse(Y, estimator.predict(X), layout)

    return score


def spine_position_mse(dataset: SpineDataset, Y_pred: ArrayLike) -> float:
    """Mean squared control-point position error in cm² after decoding (pelvis excluded)."""
    P = dataset.decode(Y_pred)
    T = dataset.decode()
    return float(np.mean(np.sum((P[:, 1:] - T[:, 1:]) ** 2, axis=-1)) * 1e4)


def default_learners(layout: OutputLayout, n_train: int = 10_000) -> dict[str, Any]:
    """The learners compared in :func:`evaluate_learners`, with sensible defaults.

    All of them read the pose columns of the input only (``pose_only``; the default of ridge and
    the MLP): on unseen subjects the dynamics columns added error for every learner measured
    (nearest neighbour, the final method and the MLP most). The final method keeps the
    dissertation's structure (k-means on the spine, PCA per cluster, Gaussian probabilities,
    slime blending) with the per-cluster read-out regularised (``ridge``, all components kept):
    chosen by leave-one-subject-out CV on the CMU C3D subjects, where the plain least-squares
    read-out (``n_components=9, ridge=None``) extrapolated badly to unseen subjects.
    """
    qb = layout.quaternion_blocks
    w = posture_weights(dynamics=False) * POSE_WIDTH
    return {
        "mean": MeanPredictor(),
        "nearest neighbour": NearestNeighbour(1, w, pose_only=True),
        "global PCA (d=16)": GlobalPCARegressor(16, qb, pose_only=True),
        "ridge": SpineRidge(1.0),
        "MLP (log maps)": make_mlp(),
        "mixture of Gaussians (k=8)": MixtureOfGaussiansRegressor(8, pose_only=True),
        "local linear PCA (k=75, d=9)": LocalLinearPCA(75, 9, w, pose_only=True),
        "final 8.3 (k=4, all components, ridge 0.03)": FinalSpineModel(
            4, None, None, quaternion_blocks=qb, feature_weights=w, pose_only=True, ridge=0.03
        ),
    }


def evaluate_learners(
    train: SpineDataset,
    test: SpineDataset,
    learners: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Fit each learner on ``train`` and report its errors on ``train`` and ``test``.

    Returns one row per learner: ``train_mse_cm2`` / ``test_mse_cm2`` (mean squared
    control-point position error after decoding, cm²), ``test_rmse_mm``, ``test_rep_mse``
    (:func:`representation_mse`), ``fit_s`` and ``predict_ms_per_frame``.
    """
    learners = default_learners(train.layout) if learners is None else learners
    rows = []
    for name, est in learners.items():
        est = clone(est)
        t0 = time.perf_counter()
        est.fit(train.X, train.Y)
        fit_s = time.perf_counter() - t0
        Ytr = est.predict(train.X)
        t0 = time.perf_counter()
        Yte = est.predict(test.X)
        pred = (time.perf_counter() - t0) / max(test.X.shape[0], 1) * 1e3
        te = spine_position_mse(test, Yte)
        rows.append({
            "learner": name,
            "train_mse_cm2": spine_position_mse(train, Ytr),
            "test_mse_cm2": te,
            "test_rmse_mm": float(np.sqrt(te) * 10.0),
            "test_rep_mse": representation_mse(test.Y, Yte, test.layout),
            "fit_s": fit_s,
            "predict_ms_per_frame": pred,
        })  # fmt: skip
    return rows


#: The ``input`` column of :func:`dissertation_tables`: what each row's algorithm reads.
TABLE_INPUTS = {
    "pose": "pose",  # the 17 joint rotations and root velocity/acceleration (as the learners)
    "pose+dynamics": "pose + dynamics (8.1.2)",  # plus joint angular velocities/accelerations
}


def dissertation_tables(
    train: SpineDataset,
    test: SpineDataset,
    pca_components: Iterable[int] = (4, 8, 16, 32),
    kmeans_clusters: Iterable[int] = (8, 16, 32, 64),
    local: Iterable[tuple[int, int]] = ((25, 3), (50, 9), (75, 9), (75, 12)),
    final_clusters: Iterable[int] = (16, 32, 64),
    inputs: Iterable[str] = tuple(TABLE_INPUTS),
) -> dict[str, list[dict[str, Any]]]:
    """Tables in the manner of 8.1-8.4: train/test spine error per algorithm and parameter.

    "8.1/8.2 PCA" (components), "8.3 k-means" (clusters of the mixture of Gaussians), "8.4 local
    linear PCA" (neighbours, dimension), plus "8.3 final" (clusters of :class:`FinalSpineModel`
    with the dissertation's d = 9 least-squares read-out). Errors in cm²
    (:func:`spine_position_mse`).

    Every row is run once per ``inputs`` entry (the ``input`` column, :data:`TABLE_INPUTS`):
    ``"pose+dynamics"`` is 8.1.2's whole input vector, unscaled, as the dissertation stacks
    it; ``"pose"`` drops the joint angular velocities and accelerations, as every learner of
    the learner table does. With the dynamics columns (159 inputs, some with a spread of 10
    where the spine's is 0.04) the leading joint components describe the input almost only,
    so the spine read off them stays near its mean for any number of components; the pose
    rows show what each algorithm does once that is out of the way.
    """
    qb = train.layout.quaternion_blocks
    for name in inputs:
        if name not in TABLE_INPUTS:
            raise ValueError(f"inputs must be among {sorted(TABLE_INPUTS)}; got {name!r}")

    def run(est: Any) -> tuple[float, float]:
        est.fit(train.X, train.Y)
        return (
            spine_position_mse(train, est.predict(train.X)),
            spine_position_mse(test, est.predict(test.X)),
        )

    out: dict[str, list[dict[str, Any]]] = {
        "8.1/8.2 PCA": [],
        "8.3 k-means": [],
        "8.4 local linear PCA": [],
        "8.3 final": [],
    }
    for name in inputs:
        pose = name == "pose"
        label = TABLE_INPUTS[name]
        w = posture_weights(dynamics=not pose)
        for d in pca_components:
            tr, te = run(GlobalPCARegressor(d, qb, pose_only=pose))
            out["8.1/8.2 PCA"].append(
                {"input": label, "components": d, "mse_train_cm2": tr, "mse_test_cm2": te}
            )
        for k in kmeans_clusters:
            tr, te = run(MixtureOfGaussiansRegressor(k, pose_only=pose))
            out["8.3 k-means"].append(
                {"input": label, "clusters": k, "mse_train_cm2": tr, "mse_test_cm2": te}
            )
        for k, d in local:
            tr, te = run(LocalLinearPCA(k, d, w * (POSE_WIDTH if pose else 1), pose_only=pose))
            out["8.4 local linear PCA"].append(
                {"input": label, "neighbours": k, "dimension": d, "mse_train_cm2": tr,
                 "mse_test_cm2": te}
            )  # fmt: skip
        for k in final_clusters:
            est = FinalSpineModel(
                k, None, 9, quaternion_blocks=qb, pose_only=pose,
                feature_weights=w * POSE_WIDTH if pose else None,
            )  # fmt: skip
            tr, te = run(est)
            out["8.3 final"].append(
                {"input": label, "clusters": k, "mse_train_cm2": tr, "mse_test_cm2": te}
            )
    return out


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """Rows of equal keys as a Markdown table (floats to 4 significant digits)."""
    if not rows:
        return ""
    keys = list(rows[0])

    def fmt(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)
