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
from sklearn.linear_model import Ridge
from sklearn.neighbors import NearestNeighbors
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from motionlab import rotations as rot
from motionlab.kinematics import STANDARD_JOINTS

from .representation import OutputLayout, SpineDataset

__all__ = [
    "FinalSpineModel",
    "GlobalPCARegressor",
    "LocalLinearPCA",
    "MeanPredictor",
    "MixtureOfGaussiansRegressor",
    "NearestNeighbour",
    "QuaternionKMeans",
    "QuaternionPCA",
    "blocked_time_splits",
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
    """The output of the nearest training input(s) under the weighted posture metric (8.2.4)."""

    def __init__(self, n_neighbors: int = 1, feature_weights: ArrayLike | None = None) -> None:
        self.n_neighbors = n_neighbors
        self.feature_weights = feature_weights

    def fit(self, X: ArrayLike, Y: ArrayLike) -> NearestNeighbour:
        Xa, Ya = _check_xy(X, Y)
        self.index_ = NearestNeighbors(n_neighbors=self.n_neighbors).fit(
            _scaled(Xa, self.feature_weights)
        )
        self.Y_ = Ya
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        idx = self.index_.kneighbors(_scaled(Xa, self.feature_weights), return_distance=False)
        Y = np.asarray(self.Y_)
        return Y[idx].mean(axis=1)


def make_mlp(hidden: tuple[int, ...] = (128,), random_state: int = 0) -> TransformedTargetRegressor:
    """The learner the dissertation could not make work (8.1): a small neural network.

    8.1 blames the failure on representing quaternions for a network; here it sees log maps
    (the tangent space, where linear operations are valid) and standardised inputs/outputs.
    """
    net = MLPRegressor(
        hidden_layer_sizes=hidden, alpha=1e-2, early_stopping=True, max_iter=300,
        random_state=random_state,
    )  # fmt: skip
    return TransformedTargetRegressor(
        regressor=make_pipeline(StandardScaler(), net), transformer=StandardScaler()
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
        self, n_components: int = 8, quaternion_blocks: Sequence[int] = (), solve: str = "lstsq"
    ) -> None:
        self.n_components = n_components
        self.quaternion_blocks = quaternion_blocks
        self.solve = solve

    def fit(self, X: ArrayLike, Y: ArrayLike) -> GlobalPCARegressor:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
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
        random_state: int = 0,
    ) -> None:  # fmt: skip
        self.n_clusters = n_clusters
        self.reg = reg
        self.feature_weights = feature_weights
        self.random_state = random_state

    def fit(self, X: ArrayLike, Y: ArrayLike) -> MixtureOfGaussiansRegressor:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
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
        self, n_neighbors: int = 75, n_components: int = 9, feature_weights: ArrayLike | None = None
    ) -> None:
        self.n_neighbors = n_neighbors
        self.n_components = n_components
        self.feature_weights = feature_weights

    def fit(self, X: ArrayLike, Y: ArrayLike) -> LocalLinearPCA:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        k = min(self.n_neighbors, Xa.shape[0])
        self.index_ = NearestNeighbors(n_neighbors=k).fit(_scaled(Xa, self.feature_weights))
        self.Z_ = np.hstack([Xa, Ya])
        self.n_inputs_ = Xa.shape[1]
        return self

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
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
    """

    def __init__(
        self,
        n_clusters: int = 32,
        threshold: float | None = None,
        n_components: int = 9,
        reg: float = 0.02,
        top: int = 4,
        cluster_on: str = "output",
        quaternion_blocks: Sequence[int] = (),
        feature_weights: ArrayLike | None = None,
        temperature: float = 1.0,
        random_state: int = 0,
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

    def fit(self, X: ArrayLike, Y: ArrayLike) -> FinalSpineModel:
        Xa, Ya = _check_xy(X, Y)
        assert Ya is not None
        Xa = _scaled(Xa, self.feature_weights)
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
        labels = km.labels_
        k = km.n_clusters_
        qcols = _block_columns(blocks)
        floor = self.reg * Xa.var(axis=0).mean() + 1e-12
        d = self.n_components
        self.quat_means_ = np.empty((k, len(blocks), 4))
        self.mu_ = np.empty((k, nx + ny))
        self.A_ = np.empty((k, nx, ny))
        self.basis_ = np.zeros((k, d, nx))
        self.shrink_ = np.zeros((k, d))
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
            Zj = np.hstack([Xj, Yj])
            mu = Zj.mean(axis=0)
            self.mu_[j] = mu
            _, _, Vt = np.linalg.svd(Zj - mu, full_matrices=False)
            dj = int(min(d, max(Vt.shape[0] - 1, 1)))
            self.A_[j] = _lstsq_map(Vt[:dj], nx)
            # Probabilistic PCA of the cluster's inputs (see the class docstring).
            _, sx, Vx = np.linalg.svd(Xj - mu[:nx], full_matrices=False)
            lam = sx**2 / max(Xj.shape[0], 1)
            r = int(min(d, lam.size))
            rest = lam[r:].sum() / max(nx - r, 1)
            s2 = max(rest, floor)
            self.sigma2_[j] = s2
            self.basis_[j, :r] = Vx[:r]
            self.shrink_[j, :r] = 1.0 / s2 - 1.0 / (lam[:r] + s2)
            logdet = np.log(lam[:r] + s2).sum() + (nx - r) * np.log(s2)
            self.log_norm_[j] = np.log(m.sum() / Xa.shape[0]) - 0.5 * logdet
        self.n_inputs_ = nx
        self.n_clusters_ = k
        for cached in ("_A_flat", "_offset"):
            self.__dict__.pop(cached, None)
        return self

    def cluster_log_probabilities(self, X: ArrayLike) -> FloatArray:
        """Unnormalised log probabilities (N, k) of each frame under each cluster (8.3 step 2)."""
        Xa, _ = _check_xy(X)
        Xa = _scaled(Xa, self.feature_weights)
        nx = self.n_inputs_
        mu = self.mu_[:, :nx]
        # |x - μ|² and the projections by matrix products: no (N, k, F) temporaries.
        full = (Xa * Xa).sum(1)[:, None] - 2.0 * Xa @ mu.T + (mu * mu).sum(1)[None]
        k, d = self.basis_.shape[:2]
        B = self.basis_.reshape(k * d, nx)
        proj = (Xa @ B.T).reshape(-1, k, d) - np.einsum("kdi,ki->kd", self.basis_, mu)[None]
        m2 = full / self.sigma2_ - np.einsum("nkd,kd->nk", proj * proj, self.shrink_)
        return self.log_norm_ - 0.5 * np.maximum(m2, 0.0) / self.temperature

    def predict(self, X: ArrayLike) -> FloatArray:
        Xa, _ = _check_xy(X)
        N, nx = Xa.shape[0], self.n_inputs_
        logp = self.cluster_log_probabilities(Xa)
        Xa = _scaled(Xa, self.feature_weights)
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
        # Every cluster's reconstruction in one matrix product, then the top ones picked.
        k, ny = self.A_.shape[0], self.A_.shape[2]
        if not hasattr(self, "_A_flat"):
            self._A_flat = np.ascontiguousarray(self.A_.transpose(1, 0, 2).reshape(nx, k * ny))
            self._offset = self.mu_[:, nx:] - np.einsum("ki,kiy->ky", self.mu_[:, :nx], self.A_)
        allc = (Xa @ self._A_flat).reshape(N, k, ny)
        yt = np.take_along_axis(allc, top[:, :, None], axis=1) + self._offset[top]
        out = np.einsum("nm,nmy->ny", h, yt)
        blocks = tuple(self.quaternion_blocks)
        if blocks:
            cols = _block_columns(blocks)
            t = yt[:, :, cols].reshape(N, m, len(blocks), 3)
            q = rot.multiply(self.quat_means_[top], rot.exp(t))  # (N, m, B, 4)
            blend = rot.slime(np.moveaxis(h, 1, 0), q[:, 0], np.moveaxis(q, 1, 0))
            out[:, cols] = rot.log(rot.canonicalize(blend)).reshape(N, -1)
        return out


# ---------------------------------------------------------------- model selection and errors


def blocked_time_splits(
    n: int, n_splits: int = 5, gap: int = 120
) -> list[tuple[NDArray[np.intp], NDArray[np.intp]]]:
    """``n_splits`` contiguous test blocks, training on the rest minus ``gap`` frames each side.

    Usable as ``cv=`` in scikit-learn. Rows must be in time order (takes concatenated). At
    120 Hz a 1 s gap keeps the training set from containing the test frames' near copies.
    """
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
    """The learners compared in :func:`evaluate_learners`, with sensible defaults."""
    qb = layout.quaternion_blocks
    w = posture_weights()
    return {
        "mean": MeanPredictor(),
        "nearest neighbour": NearestNeighbour(1, w),
        "global PCA (d=16)": GlobalPCARegressor(16, qb),
        "ridge": Ridge(alpha=1.0),
        "MLP (log maps)": make_mlp(),
        "mixture of Gaussians (k=16)": MixtureOfGaussiansRegressor(16),
        "local linear PCA (k=75, d=9)": LocalLinearPCA(75, 9, w),
        "final 8.3 (k=32, d=9)": FinalSpineModel(32, None, 9, quaternion_blocks=qb),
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


def dissertation_tables(
    train: SpineDataset,
    test: SpineDataset,
    pca_components: Iterable[int] = (4, 8, 16, 32),
    kmeans_clusters: Iterable[int] = (8, 16, 32, 64),
    local: Iterable[tuple[int, int]] = ((25, 3), (50, 9), (75, 9), (75, 12)),
    final_clusters: Iterable[int] = (16, 32, 64),
) -> dict[str, list[dict[str, Any]]]:
    """Tables in the manner of 8.1-8.4: train/test spine error per algorithm and parameter.

    "8.1/8.2 PCA" (components), "8.3 k-means" (clusters of the mixture of Gaussians), "8.4 local
    linear PCA" (neighbours, dimension), plus "8.3 final" (clusters of :class:`FinalSpineModel`).
    Errors in cm² (:func:`spine_position_mse`).
    """
    qb = train.layout.quaternion_blocks
    w = posture_weights()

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
    for d in pca_components:
        tr, te = run(GlobalPCARegressor(d, qb))
        out["8.1/8.2 PCA"].append({"components": d, "mse_train_cm2": tr, "mse_test_cm2": te})
    for k in kmeans_clusters:
        tr, te = run(MixtureOfGaussiansRegressor(k))
        out["8.3 k-means"].append({"clusters": k, "mse_train_cm2": tr, "mse_test_cm2": te})
    for k, d in local:
        tr, te = run(LocalLinearPCA(k, d, w))
        out["8.4 local linear PCA"].append(
            {"neighbours": k, "dimension": d, "mse_train_cm2": tr, "mse_test_cm2": te}
        )
    for k in final_clusters:
        tr, te = run(FinalSpineModel(k, None, 9, quaternion_blocks=qb))
        out["8.3 final"].append({"clusters": k, "mse_train_cm2": tr, "mse_test_cm2": te})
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
