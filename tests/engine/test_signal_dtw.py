"""Specifications of motionlab.signal.dtw (dissertation 3.1, 7.3)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from motionlab import rotations
from motionlab.signal import dtw as sdtw


def random_quats(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    q = rng.normal(size=(*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def assert_valid_path(path: np.ndarray, n: int, m: int) -> None:
    assert path.ndim == 2 and path.shape[1] == 2
    assert tuple(path[0]) == (0, 0)
    assert tuple(path[-1]) == (n - 1, m - 1)
    steps = np.diff(path, axis=0)
    assert set(map(tuple, steps)) <= {(1, 1), (1, 0), (0, 1)}


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 30), m=st.integers(1, 30), seed=st.integers(0, 2**32 - 1))
def test_dtw_path_is_monotone_and_runs_corner_to_corner(n: int, m: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    dist, path = sdtw.dtw(rng.normal(size=(n, 2)), rng.normal(size=(m, 2)))
    assert_valid_path(path, n, m)
    assert dist >= 0


@pytest.mark.parametrize(("n", "m"), [(1, 1), (7, 5), (40, 60), (200, 200)])
def test_dtw_cost_equals_tslearn_on_the_same_cost_matrix(n: int, m: int) -> None:
    tslearn_metrics = pytest.importorskip("tslearn.metrics")
    rng = np.random.default_rng(n * 1000 + m)
    C = sdtw.cost_matrix(rng.normal(size=(n, 3)), rng.normal(size=(m, 3)))
    dist, path = sdtw.dtw_from_cost(C)
    ref_path, ref_dist = tslearn_metrics.dtw_path_from_metric(C, metric="precomputed")
    assert_allclose(dist, ref_dist, rtol=1e-12)
    assert_array_equal(path, np.asarray(ref_path))


def test_dtw_with_window_equals_tslearn_sakoe_chiba_for_equal_lengths() -> None:
    tslearn_metrics = pytest.importorskip("tslearn.metrics")
    rng = np.random.default_rng(3)
    C = sdtw.cost_matrix(rng.normal(size=(150, 2)), rng.normal(size=(150, 2)))
    dist, path = sdtw.dtw_from_cost(C, window=6)
    ref_path, ref_dist = tslearn_metrics.dtw_path_from_metric(
        C, metric="precomputed", sakoe_chiba_radius=6
    )
    assert_allclose(dist, ref_dist, rtol=1e-12)
    assert_array_equal(path, np.asarray(ref_path))


def test_sqrt_of_sqeuclidean_dtw_equals_tslearn_dtw_and_dtaidistance() -> None:
    # tslearn.dtw and dtaidistance report sqrt(sum of squared differences along the path).
    tslearn_metrics = pytest.importorskip("tslearn.metrics")
    dtaidistance = pytest.importorskip("dtaidistance")
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=60), rng.normal(size=45)
    dist, _ = sdtw.dtw(a, b, metric="sqeuclidean")
    assert_allclose(np.sqrt(dist), tslearn_metrics.dtw(a, b), rtol=1e-12)
    assert_allclose(np.sqrt(dist), dtaidistance.dtw.distance(a, b), rtol=1e-9)


def test_identity_alignment_is_the_diagonal_with_zero_cost() -> None:
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.normal(size=(80, 3)), axis=0)
    dist, path = sdtw.dtw(x, x)
    assert_array_equal(path, np.stack([np.arange(80)] * 2, axis=1))
    assert dist == 0.0
    q = random_quats(rng, (50, 6))
    gdist, gpath = sdtw.dtw(q, q, metric="geodesic")
    assert_array_equal(gpath, np.stack([np.arange(50)] * 2, axis=1))
    assert gdist < 1e-12


def test_window_is_respected() -> None:
    rng = np.random.default_rng(6)
    a, b = rng.normal(size=(100, 2)), rng.normal(size=(70, 2))
    radius = 4
    _, path = sdtw.dtw(a, b, window=radius)
    centre = path[:, 0] * (70 - 1) / (100 - 1)
    assert np.all(np.abs(path[:, 1] - centre) <= radius + 1e-9)
    free, _ = sdtw.dtw(a, b)
    banded, _ = sdtw.dtw(a, b, window=radius)
    assert banded >= free


def test_a_window_too_narrow_for_the_length_ratio_is_rejected() -> None:
    with pytest.raises(ValueError, match="window"):
        sdtw.dtw(np.zeros((100, 1)), np.zeros((10, 1)), window=0)


def test_dtw_recovers_a_known_time_warp() -> None:
    t = np.linspace(0, 1, 120)
    a = np.sin(2 * np.pi * 2 * t)
    b = np.sin(2 * np.pi * 2 * t**1.3)
    _, path = sdtw.dtw(a, b)
    # b at sample j equals a at time (t_j)^1.3; the path should follow that curve.
    expected_i = (t[path[:, 1]] ** 1.3) * 119
    assert np.median(np.abs(path[:, 0] - expected_i)) < 2.0


def test_geodesic_cost_is_the_sum_of_per_joint_rotation_distances() -> None:
    rng = np.random.default_rng(7)
    a, b = random_quats(rng, (9, 5)), random_quats(rng, (11, 5))
    b[3] = -a[2]  # same rotations, opposite sign: cost 0
    C = sdtw.geodesic_cost_matrix(a, b)
    expected = rotations.distance(a[:, None], b[None]).sum(axis=-1)
    assert_allclose(C, expected, atol=1e-10)
    assert C[2, 3] < 1e-12


def test_weighted_step_pattern_uses_the_7_3_weights() -> None:
    rng = np.random.default_rng(8)
    C = rng.random((30, 20))
    dist, path = sdtw.dtw_from_cost(C, step_pattern="weighted")
    steps = np.diff(path, axis=0)
    # w(h) = (Δt + Δu) / 2 with unit spacing: 1 diagonal, 1/2 horizontal or vertical, w(0) = 1.
    w = np.concatenate([[1.0], steps.sum(axis=1) / 2.0])
    assert_allclose(dist, np.sum(w * C[path[:, 0], path[:, 1]]))
    assert_allclose(w.sum(), 1.0 + (29 + 19) / 2.0)  # path-independent total weight
    # It is the optimum: no cheaper path under the same weights (brute-force DP check).
    D = np.full((31, 21), np.inf)
    D[0, 0] = 0.0
    for i in range(30):
        for j in range(20):
            if i == 0 and j == 0:
                D[1, 1] = C[0, 0]
                continue
            D[i + 1, j + 1] = min(
                D[i, j] + C[i, j], D[i, j + 1] + C[i, j] / 2, D[i + 1, j] + C[i, j] / 2
            )
    assert_allclose(dist, D[-1, -1])


def test_weighted_pattern_honours_sample_times() -> None:
    rng = np.random.default_rng(9)
    C = rng.random((12, 10))
    times_a = np.cumsum(rng.uniform(0.5, 1.5, 12))
    times_b = np.cumsum(rng.uniform(0.5, 1.5, 10))
    dist, path = sdtw.dtw_from_cost(C, step_pattern="weighted", times_a=times_a, times_b=times_b)
    assert_allclose(dist, sdtw.path_cost(C, path, "weighted", times_a, times_b))
    scaled, spath = sdtw.dtw_from_cost(
        C, step_pattern="weighted", times_a=2 * times_a, times_b=2 * times_b
    )
    assert_allclose(scaled, 2 * dist)  # weights are in time units
    assert_array_equal(spath, path)


def test_align_puts_both_series_on_the_common_warped_axis() -> None:
    rng = np.random.default_rng(10)
    a, b = rng.normal(size=(40, 3)), rng.normal(size=(25, 3))
    _, path = sdtw.dtw(a, b)
    wa, wb = sdtw.align(a, b, path)
    assert wa.shape == wb.shape == (len(path), 3)
    assert_array_equal(wa, a[path[:, 0]])
    onto_a = sdtw.warp_to_reference(b, path, side=1)
    assert onto_a.shape == a.shape


def test_warp_to_reference_of_the_identity_path_is_the_signal() -> None:
    x = np.arange(10.0).reshape(5, 2)
    path = np.stack([np.arange(5)] * 2, axis=1)
    assert_allclose(sdtw.warp_to_reference(x, path), x)


def test_dtw_rejects_bad_inputs_with_a_clear_message() -> None:
    with pytest.raises(ValueError, match="same size"):
        sdtw.dtw(np.zeros((5, 2)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="NaN"):
        sdtw.dtw(np.array([0.0, np.nan]), np.zeros(3))
    with pytest.raises(ValueError, match="quaternion take"):
        sdtw.dtw(np.zeros((5, 3)), np.zeros((5, 3)), metric="geodesic")
    with pytest.raises(ValueError, match="metric"):
        sdtw.dtw(np.zeros(3), np.zeros(3), metric="manhattan")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="step_pattern"):
        sdtw.dtw(np.zeros(3), np.zeros(3), step_pattern="asymmetric")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="start at"):
        sdtw.warp(np.zeros(3), np.array([[1, 1], [2, 2]]))


def test_threaded_geodesic_cost_matrix_is_identical() -> None:
    rng = np.random.default_rng(11)
    a, b = random_quats(rng, (70, 4)), random_quats(rng, (50, 4))
    assert_array_equal(sdtw.geodesic_cost_matrix(a, b, workers=3), sdtw.geodesic_cost_matrix(a, b))


def test_a_callable_metric_receives_the_whole_arrays() -> None:
    rng = np.random.default_rng(12)
    a, b = rng.normal(size=(20, 2)), rng.normal(size=(15, 2))

    def manhattan(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.abs(x[:, None] - y[None]).sum(axis=-1)

    dist, path = sdtw.dtw(a, b, metric=manhattan)
    assert_allclose(dist, sdtw.path_cost(manhattan(a, b), path))
    with pytest.raises(ValueError, match="must return shape"):
        sdtw.dtw(a, b, metric=lambda x, y: np.zeros(3))
