"""The 7.4.2 LLE plot spreads every class: frames of a class far from the others must not
collapse onto one point (``motionlab.laban.intensity.lle_embedding``). Data: seeded random
clouds made here (synthetic)."""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import connected_components
from sklearn.neighbors import kneighbors_graph

from motionlab.laban.intensity import lle_embedding


def _two_far_classes(n: int = 150, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 3, size=(2 * n, 1))
    # A curved 1-D manifold per class in 6-D, the classes 40 standard deviations apart.
    X = np.hstack([np.cos(t), np.sin(t), t, t**2, rng.normal(0, 0.05, (2 * n, 2))])
    X[n:] += 40.0
    return X, np.array(["high"] * n + ["low"] * n)


def test_classes_far_apart_each_keep_a_spread_in_the_embedding():
    X, labels = _two_far_classes()
    Z = (X - X.mean(0)) / X.std(0)
    # The case that collapsed: the 12-neighbour graph falls into one part per class.
    parts, _ = connected_components(kneighbors_graph(Z, 12), directed=False)
    assert parts == 2
    Y, sub, _ = lle_embedding(X, labels)
    assert Y.shape == (300, 2) and np.all(np.isfinite(Y))
    for c in ("high", "low"):
        spread = Y[sub == c].std(axis=0)
        assert np.all(spread > 0.5), (c, spread)  # unit spread per part, never ~1e-12
    # Side by side along component 1, apart.
    hi, lo = Y[sub == "high", 0], Y[sub == "low", 0]
    assert hi.max() < lo.min() or lo.max() < hi.min()


def test_one_connected_cloud_is_embedded_as_one_and_stays_deterministic():
    rng = np.random.default_rng(0)
    t = rng.uniform(0, 3, size=(200, 1))
    X = np.hstack([np.cos(t), np.sin(t), t, rng.normal(0, 0.05, (200, 2))])
    labels = np.where(t[:, 0] > 1.5, "high", "low")
    Y, sub, _ = lle_embedding(X, labels)
    Y2, _, _ = lle_embedding(X, labels)
    np.testing.assert_allclose(Y, Y2)
    for c in ("high", "low"):
        assert np.all(Y[sub == c].std(axis=0) > 1e-3)


def test_too_few_neighbours_for_a_local_fit_fall_back_to_principal_axes():
    """With no more neighbours than components LLE has no local fit; each part still
    spreads (its principal axes) instead of failing or collapsing."""
    X, labels = _two_far_classes(n=60)
    Y, sub, _ = lle_embedding(X, labels, n_neighbors=2, n_components=2)
    assert np.all(np.isfinite(Y)) and Y.shape == (120, 2)
    for c in ("high", "low"):
        assert np.all(Y[sub == c].std(axis=0) > 0.5)
