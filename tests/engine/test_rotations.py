"""Specification of motionlab.rotations (dissertation 5.3, chapter 6).

Quaternions are w, x, y, z; scipy is x, y, z, w, converted with to/from_scipy_order.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation, Slerp

from motionlab import rotations as rot

TAIT_BRYAN = ["".join(p) for p in itertools.permutations("XYZ")]
PROPER_EULER = [a + b + a for a in "XYZ" for b in "XYZ" if a != b]
ALL_ORDERS = TAIT_BRYAN + PROPER_EULER


def random_quats(n: int, seed: int = 0) -> np.ndarray:
    return rot.normalize(np.random.default_rng(seed).normal(size=(n, 4)))


def same_rotation(p: np.ndarray, q: np.ndarray, atol: float = 1e-9) -> None:
    """Assert p and q are the same rotations (q and -q are one rotation)."""
    p, q = np.broadcast_arrays(p, q)
    assert_allclose(rot.align_hemisphere(p, q), q, atol=atol)


def scipy_rot(q: np.ndarray) -> Rotation:
    return Rotation.from_quat(rot.to_scipy_order(q))


def cluster(mean_q: np.ndarray, n: int, spread: float, seed: int) -> np.ndarray:
    tangent = np.random.default_rng(seed).normal(scale=spread, size=(n, 3))
    return rot.multiply(mean_q, rot.exp(tangent))


unit_quats = (
    st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(rot.normalize)
)
small_vectors = st.lists(st.floats(-1.5, 1.5, allow_nan=False), min_size=3, max_size=3).map(
    np.array
)


# ------------------------------------------------------------------------------- group laws


@given(unit_quats, unit_quats, unit_quats)
def test_multiplication_is_associative(p, q, r):
    assert_allclose(
        rot.multiply(rot.multiply(p, q), r), rot.multiply(p, rot.multiply(q, r)), atol=1e-12
    )


@given(unit_quats)
def test_identity_is_neutral_on_both_sides(q):
    assert_allclose(rot.multiply(rot.IDENTITY, q), q, atol=1e-15)
    assert_allclose(rot.multiply(q, rot.IDENTITY), q, atol=1e-15)


@given(unit_quats)
def test_conjugate_is_the_inverse_of_a_unit_quaternion(q):
    assert_allclose(rot.multiply(q, rot.conjugate(q)), rot.IDENTITY, atol=1e-12)
    assert_allclose(rot.multiply(rot.conjugate(q), q), rot.IDENTITY, atol=1e-12)
    assert_allclose(rot.inverse(2.0 * q), rot.conjugate(q) / 2.0, atol=1e-12)


@given(unit_quats, unit_quats)
def test_product_composes_like_matrices_applied_to_column_vectors(p, q):
    assert_allclose(
        rot.to_matrix(rot.multiply(p, q)), rot.to_matrix(p) @ rot.to_matrix(q), atol=1e-12
    )


def test_multiply_and_rotate_agree_with_scipy():
    p, q = random_quats(200, 1), random_quats(200, 2)
    v = np.random.default_rng(3).normal(size=(200, 3))
    expected = (scipy_rot(p) * scipy_rot(q)).as_quat()
    same_rotation(rot.multiply(p, q), rot.from_scipy_order(expected))
    assert_allclose(rot.rotate(p, v), scipy_rot(p).apply(v), atol=1e-12)


def test_rotate_broadcasts_one_rotation_over_many_vectors_and_keeps_lengths():
    q = random_quats(1, 4)[0]
    v = np.random.default_rng(5).normal(size=(7, 5, 3))
    out = rot.rotate(q, v)
    assert out.shape == (7, 5, 3)
    assert_allclose(np.linalg.norm(out, axis=-1), np.linalg.norm(v, axis=-1), rtol=1e-12)
    assert_allclose(out, v @ rot.to_matrix(q).T, atol=1e-12)


def test_rotate_is_q_v_q_conjugate():
    q = random_quats(50, 6)
    v = np.random.default_rng(7).normal(size=(50, 3))
    pure = np.concatenate([np.zeros((50, 1)), v], axis=1)
    sandwich = rot.multiply(rot.multiply(q, pure), rot.conjugate(q))
    assert_allclose(rot.rotate(q, v), sandwich[:, 1:], atol=1e-12)


# ------------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("func", "args"),
    [
        (rot.multiply, (np.zeros((2, 3)), np.zeros((2, 4)))),
        (rot.conjugate, (np.zeros(5),)),
        (rot.rotate, (rot.IDENTITY, np.zeros((2, 4)))),
        (rot.to_matrix, (np.zeros((3, 3)),)),
        (rot.from_matrix, (np.zeros((4, 4)),)),
        (rot.from_euler, (np.zeros(4), "XYZ")),
        (rot.log, (np.zeros(3),)),
        (rot.exp, (np.zeros(4),)),
        (rot.mean, (np.zeros((3, 3)),)),
    ],
)
def test_it_rejects_arrays_of_the_wrong_shape_naming_the_shape(func, args):
    with pytest.raises(ValueError, match=r"shape"):
        func(*args)


def test_it_refuses_to_normalize_a_zero_quaternion_instead_of_returning_nan():
    with pytest.raises(ValueError, match="zero"):
        rot.normalize([[1.0, 0, 0, 0], [0.0, 0, 0, 0]])


@pytest.mark.parametrize("order", ["XY", "XXY", "xyz", "ABC", "XYZX"])
def test_it_rejects_bad_euler_orders(order):
    with pytest.raises(ValueError, match="order"):
        rot.from_euler([0.1, 0.2, 0.3], order)


# ------------------------------------------------------------------------------ conversions


def test_bvh_channel_order_zxy_means_qz_times_qx_times_qy():
    a, b, c = 0.3, -0.7, 1.1
    q = rot.from_euler([a, b, c], "ZXY")
    qz = rot.from_axis_angle([0, 0, 1], a)
    qx = rot.from_axis_angle([1, 0, 0], b)
    qy = rot.from_axis_angle([0, 1, 0], c)
    assert_allclose(q, rot.multiply(rot.multiply(qz, qx), qy), atol=1e-15)
    Rz, Rx, Ry = (rot.to_matrix(x) for x in (qz, qx, qy))
    assert_allclose(rot.to_matrix(q), Rz @ Rx @ Ry, atol=1e-15)


@pytest.mark.parametrize("order", ALL_ORDERS)
def test_euler_conversions_agree_with_scipy_intrinsic_in_both_directions(order):
    q = random_quats(500, seed=hash(order) % 1000)
    angles = scipy_rot(q).as_euler(order)
    assert_allclose(rot.to_euler(q, order), angles, atol=1e-9)
    same_rotation(rot.from_euler(angles, order), q)
    assert_allclose(
        rot.to_euler(q, order, degrees=True), scipy_rot(q).as_euler(order, degrees=True), atol=1e-9
    )


@pytest.mark.parametrize("order", ALL_ORDERS)
def test_euler_round_trip_survives_gimbal_lock(order):
    middles = [0.0, np.pi] if order[0] == order[2] else [np.pi / 2, -np.pi / 2]
    for middle in middles:
        q = rot.from_euler([0.4, middle, -0.9], order)
        back = rot.from_euler(rot.to_euler(q, order), order)
        assert np.all(np.isfinite(back))
        assert rot.distance(q, back) < 1e-9


def test_matrices_agree_with_scipy_in_both_directions():
    q = random_quats(1000, 8)
    assert_allclose(rot.to_matrix(q), scipy_rot(q).as_matrix(), atol=1e-12)
    same_rotation(rot.from_matrix(scipy_rot(q).as_matrix()), q, atol=1e-12)


def test_from_matrix_is_exact_near_half_turns():
    axes = rot.normalize(np.random.default_rng(9).normal(size=(100, 4)))[:, 1:]
    q = rot.from_axis_angle(axes, np.pi - np.geomspace(1e-14, 1e-2, 100))
    same_rotation(rot.from_matrix(rot.to_matrix(q)), q, atol=1e-12)
    half = rot.from_axis_angle(axes, np.pi)
    same_rotation(rot.from_matrix(rot.to_matrix(half)), half, atol=1e-12)


def test_axis_angle_round_trips_and_matches_scipy_rotvec():
    q = rot.canonicalize(random_quats(300, 10))
    axis, angle = rot.to_axis_angle(q)
    assert np.all((angle >= 0) & (angle <= np.pi))
    assert_allclose(np.linalg.norm(axis, axis=-1), 1.0)
    assert_allclose(rot.from_axis_angle(axis, angle), q, atol=1e-12)
    assert_allclose(rot.to_rotvec(q), scipy_rot(q).as_rotvec(), atol=1e-12)
    same_rotation(rot.from_rotvec(scipy_rot(q).as_rotvec()), q)
    _, deg = rot.to_axis_angle(q, degrees=True)
    assert_allclose(deg, np.rad2deg(angle))


def test_axis_angle_of_the_identity_has_a_defined_axis():
    axis, angle = rot.to_axis_angle(rot.IDENTITY)
    assert_allclose(axis, [1.0, 0.0, 0.0])
    assert angle == 0.0


def test_scipy_order_conversion_round_trips():
    q = random_quats(4, 11)
    assert_allclose(rot.to_scipy_order(q)[:, 3], q[:, 0])
    assert_allclose(rot.from_scipy_order(rot.to_scipy_order(q)), q)


# --------------------------------------------------------------------------- exp / log maps


@given(small_vectors)
def test_exp_then_log_is_the_identity_inside_the_ball_of_radius_pi(v):
    assert_allclose(rot.log(rot.exp(v)), v, atol=1e-10)


@given(unit_quats)
def test_log_then_exp_is_the_identity_on_the_sphere(q):
    assert_allclose(rot.exp(rot.log(q)), q, atol=1e-12)


def test_log_returns_half_the_rotation_angle_times_the_axis():
    n = np.array([0.0, 0.6, 0.8])
    q = rot.from_axis_angle(n, 1.2)
    assert_allclose(rot.log(q), 0.6 * n, atol=1e-15)
    assert_allclose(rot.log(rot.IDENTITY), np.zeros(3))
    assert_allclose(rot.exp(np.zeros(3)), rot.IDENTITY)


def test_log_at_is_log_of_p_conjugate_q_on_the_short_side():
    p, q = random_quats(100, 12), random_quats(100, 13)
    q = rot.align_hemisphere(q, p)
    assert_allclose(rot.log_at(p, q), rot.log(rot.multiply(rot.conjugate(p), q)), atol=1e-12)
    assert_allclose(rot.log_at(p, -q), rot.log_at(p, q), atol=1e-12)
    assert np.all(np.linalg.norm(rot.log_at(p, q), axis=-1) <= np.pi / 2 + 1e-12)


def test_maps_are_finite_and_accurate_near_zero_and_pi():
    tiny = np.array([[1e-300, 0, 0], [1e-12, -1e-12, 0], [0, 0, 1e-6], [0, 0, 0]])
    assert np.all(np.isfinite(rot.exp(tiny)))
    assert_allclose(rot.log(rot.exp(tiny)), tiny, atol=1e-20, rtol=1e-10)
    near_pi = rot.from_axis_angle([[0, 1, 0]] * 3, [np.pi, np.pi - 1e-12, np.pi + 1e-12])
    assert np.all(np.isfinite(rot.log(near_pi)))
    assert_allclose(
        np.linalg.norm(rot.log(rot.canonicalize(near_pi)), axis=-1), np.pi / 2, atol=1e-11
    )
    assert_allclose(rot.distance(near_pi, rot.IDENTITY), np.pi, atol=1e-11)
    axis, angle = rot.to_axis_angle(near_pi)
    assert np.all(np.isfinite(axis)) and np.all(np.isfinite(angle))
    minus_one = np.array([-1.0, 0.0, 0.0, 0.0])
    assert_allclose(rot.exp(rot.log(minus_one)), minus_one, atol=1e-15)
    almost = rot.from_axis_angle([1, 0, 0], 1e-10)
    assert_allclose(rot.distance(almost, rot.IDENTITY), 1e-10, rtol=1e-6)
    assert np.all(np.isfinite(rot.slerp(rot.IDENTITY, almost, [0.0, 0.5, 2.0])))


# ------------------------------------------------------------------------------- distances


def test_distance_is_the_geodesic_angle_two_arccos_abs_dot():
    p, q = random_quats(500, 14), random_quats(500, 15)
    dot = np.abs(np.sum(p * q, axis=-1))
    assert_allclose(rot.distance(p, q), 2 * np.arccos(np.clip(dot, -1, 1)), atol=1e-7)
    assert_allclose(rot.distance(p, q), (scipy_rot(p).inv() * scipy_rot(q)).magnitude(), atol=1e-9)


@given(unit_quats, unit_quats, unit_quats)
def test_distance_is_a_sign_invariant_metric(p, q, r):
    assert rot.distance(p, p) < 1e-7
    assert_allclose(rot.distance(p, q), rot.distance(q, p), atol=1e-12)
    assert_allclose(rot.distance(p, -q), rot.distance(p, q), atol=1e-12)
    assert rot.distance(p, r) <= rot.distance(p, q) + rot.distance(q, r) + 1e-9


def test_chordal_distance_is_the_smaller_euclidean_gap_of_the_two_representatives():
    p, q = random_quats(100, 16), random_quats(100, 17)
    expected = np.minimum(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))
    assert_allclose(rot.chordal_distance(p, q), expected)
    # Chord of the half angle on the unit sphere: 2 sin(theta / 4).
    assert_allclose(rot.chordal_distance(p, q), 2 * np.sin(rot.distance(p, q) / 4), atol=1e-12)


def test_align_hemisphere_makes_dot_products_non_negative_without_changing_rotations():
    q, ref = random_quats(100, 18), random_quats(100, 19)
    aligned = rot.align_hemisphere(q, ref)
    assert np.all(np.sum(aligned * ref, axis=-1) >= 0)
    same_rotation(aligned, q)


# ---------------------------------------------------------------------------- interpolation


def test_slerp_returns_its_end_points_at_zero_and_one():
    q0, q1 = random_quats(50, 20), rot.align_hemisphere(random_quats(50, 21), random_quats(50, 20))
    assert_allclose(rot.slerp(q0, q1, 0.0), q0, atol=1e-12)
    assert_allclose(rot.slerp(q0, q1, 1.0), q1, atol=1e-12)


def test_slerp_moves_at_constant_angular_speed():
    q0, q1 = random_quats(2, 22)
    alphas = np.linspace(-2.0, 2.0, 41)
    path = rot.slerp(q0, q1, alphas)
    steps = rot.distance(path[1:], path[:-1])
    assert_allclose(steps, steps[0], atol=1e-10)
    assert_allclose(steps[0], 0.1 * rot.distance(q0, q1), atol=1e-10)


def test_slerp_extrapolates_beyond_the_endpoints():
    q0 = rot.IDENTITY
    q1 = rot.from_axis_angle([0, 0, 1], 0.4)
    assert_allclose(rot.slerp(q0, q1, 2.0), rot.from_axis_angle([0, 0, 1], 0.8), atol=1e-14)
    assert_allclose(rot.slerp(q0, q1, -2.0), rot.from_axis_angle([0, 0, 1], -0.8), atol=1e-14)
    assert_allclose(rot.slerp(q0, q1, 1.5), rot.from_axis_angle([0, 0, 1], 0.6), atol=1e-14)


def test_slerp_takes_the_short_arc_when_given_the_antipodal_representative():
    q0 = rot.IDENTITY
    q1 = rot.from_axis_angle([1, 0, 0], 0.5)
    same_rotation(rot.slerp(q0, -q1, 0.5), rot.from_axis_angle([1, 0, 0], 0.25))


def test_slerp_agrees_with_scipy_slerp():
    q0, q1 = random_quats(2, 23)
    alphas = np.linspace(0.0, 1.0, 11)
    expected = Slerp([0.0, 1.0], scipy_rot(np.stack([q0, q1])))(alphas).as_quat()
    same_rotation(rot.slerp(q0, q1, alphas), rot.from_scipy_order(expected))


def test_slime_with_two_quaternions_at_the_first_reference_is_slerp():
    q0, q1 = random_quats(2, 24)
    for alpha in (-2.0, -0.5, 0.0, 0.3, 1.0, 2.0):
        blended = rot.slime([1 - alpha, alpha], q0, np.stack([q0, q1]))
        same_rotation(blended, rot.slerp(q0, q1, alpha), atol=1e-12)


def test_slime_blends_per_joint_and_reproduces_a_single_fully_weighted_sample():
    quats = random_quats(3 * 5, 25).reshape(3, 5, 4)
    ref = rot.identity(5)
    out = rot.slime([0.0, 1.0, 0.0], ref, quats)
    assert out.shape == (5, 4)
    same_rotation(out, quats[1], atol=1e-12)
    with pytest.raises(ValueError, match="weights"):
        rot.slime([1.0, 0.0], ref, quats)


# ------------------------------------------------------------------------------- statistics


def test_mean_agrees_with_scipy_rotation_mean():
    q = cluster(random_quats(1, 26)[0], 2000, 0.5, 27)
    same_rotation(rot.mean(q), rot.from_scipy_order(scipy_rot(q).mean().as_quat()))
    w = np.random.default_rng(28).uniform(0.1, 2.0, size=len(q))
    expected = rot.from_scipy_order(scipy_rot(q).mean(weights=w).as_quat())
    same_rotation(rot.mean(q, weights=w), expected)


@pytest.mark.parametrize("method", ["eigen", "riemannian"])
def test_mean_is_invariant_to_sign_flips(method):
    q = cluster(random_quats(1, 29)[0], 300, 0.4, 30)
    flips = np.where(np.random.default_rng(31).random(300) < 0.5, -1.0, 1.0)[:, None]
    assert_allclose(rot.mean(q * flips, method=method), rot.mean(q, method=method), atol=1e-10)


@pytest.mark.parametrize("method", ["eigen", "riemannian"])
def test_mean_moves_with_a_common_rotation(method):
    q = cluster(random_quats(1, 32)[0], 300, 0.4, 33)
    g = random_quats(1, 34)[0]
    same_rotation(
        rot.mean(rot.multiply(g, q), method=method),
        rot.multiply(g, rot.mean(q, method=method)),
        atol=1e-9,
    )
    same_rotation(
        rot.mean(rot.multiply(q, g), method=method),
        rot.multiply(rot.mean(q, method=method), g),
        atol=1e-9,
    )


def test_mean_weights_act_like_repetition():
    q = random_quats(5, 35)
    w = np.array([1, 2, 3, 1, 2])
    same_rotation(rot.mean(q, weights=w.astype(float)), rot.mean(np.repeat(q, w, axis=0)))


def test_riemannian_mean_minimises_summed_squared_geodesic_distance():
    q = cluster(random_quats(1, 36)[0], 40, 0.6, 37)
    w = np.random.default_rng(38).uniform(0.5, 1.5, size=40)

    def cost(x: np.ndarray) -> float:
        return float(np.sum(w * rot.distance(rot.normalize(x), q) ** 2))

    start = rot.mean(q, weights=w, method="eigen")
    best = minimize(cost, start, method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-14})
    brute = rot.normalize(best.x)
    karcher = rot.mean(q, weights=w, method="riemannian")
    assert rot.distance(karcher, brute) < 1e-5
    assert cost(karcher) <= cost(brute) + 1e-10


def test_eigen_and_riemannian_means_coincide_for_tight_clusters():
    q = cluster(random_quats(1, 39)[0], 500, 0.01, 40)
    assert rot.distance(rot.mean(q), rot.mean(q, method="riemannian")) < 1e-6


def test_mean_of_one_quaternion_is_itself():
    q = random_quats(1, 41)
    same_rotation(rot.mean(q)[None], q)
    same_rotation(rot.mean(q, method="riemannian")[None], q)


def test_mean_rejects_unknown_methods_and_bad_weights():
    q = random_quats(3, 42)
    with pytest.raises(ValueError, match="method"):
        rot.mean(q, method="median")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="weights"):
        rot.mean(q, weights=[1.0, 2.0])
    with pytest.raises(ValueError, match="weights"):
        rot.mean(q, weights=[0.0, 0.0, 0.0])


def _synthetic_cluster(n: int, seed: int):
    m = random_quats(1, seed)[0]
    R_true = Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix()
    V_true = np.array([0.09, 0.04, 0.01])
    z = np.random.default_rng(seed + 1).normal(size=(n, 3)) * np.sqrt(V_true)
    return m, R_true, V_true, rot.multiply(m, rot.exp(z @ R_true.T))


def test_tangent_covariance_recovers_principal_axes_and_variances():
    m, R_true, V_true, q = _synthetic_cluster(200_000, 43)
    R, V = rot.tangent_covariance(q, m)
    assert_allclose(V, V_true, rtol=0.02)
    assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert_allclose(np.abs(R.T @ R_true), np.eye(3), atol=0.02)
    W = rot.log_at(m, q)
    assert_allclose(R @ np.diag(V) @ R.T, np.cov(W.T, bias=False, ddof=1), atol=1e-4)


def test_the_whitened_tangent_is_the_log_of_the_quaternion_conjugated_by_r():
    m, _, _, q = _synthetic_cluster(2000, 44)
    R, _ = rot.tangent_covariance(q, m)
    r = rot.from_matrix(R)
    tangent = rot.log_at(m, q) @ R
    mq = rot.multiply(rot.conjugate(m), rot.align_hemisphere(q, m))
    johnson = rot.log(rot.multiply(rot.multiply(rot.conjugate(r), mq), r))
    assert_allclose(johnson, tangent, atol=1e-12)


def test_mahalanobis_distance_scales_each_principal_axis_by_its_standard_deviation():
    m, _, _, q = _synthetic_cluster(5000, 45)
    R, V = rot.tangent_covariance(q, m)
    for k in range(3):
        probe = rot.multiply(m, rot.exp(0.05 * R[:, k]))
        assert rot.mahalanobis(probe, m, R, V) == pytest.approx(0.05 / np.sqrt(V[k]), rel=1e-10)
    assert rot.mahalanobis(m, m, R, V) == pytest.approx(0.0, abs=1e-12)
    assert rot.mahalanobis(q, m, R, V).shape == (5000,)


def test_gaussian_density_is_the_tangent_space_normal_density_cut_off_at_rho():
    from scipy.stats import multivariate_normal

    m, _, _, q = _synthetic_cluster(5000, 46)
    R, V = rot.tangent_covariance(q, m)
    d = rot.mahalanobis(q, m, R, V)
    rho = float(d.max())
    expected = multivariate_normal(np.zeros(3), R @ np.diag(V) @ R.T).pdf(rot.log_at(m, q))
    assert_allclose(rot.gaussian_density(q, m, R, V, rho), expected, rtol=1e-9)
    far = rot.multiply(m, rot.exp(1.01 * rho * np.sqrt(V[0]) * R[:, 0]))
    assert rot.gaussian_density(far, m, R, V, rho) == 0.0
    assert rot.gaussian_density(far, m, R, V) > 0.0
    with pytest.raises(ValueError, match="positive"):
        rot.gaussian_density(q, m, R, np.array([1.0, 1.0, 0.0]))


# ---------------------------------------------------------------------------- time derivatives


def test_angular_velocity_of_a_steady_spin_is_constant_and_in_radians_per_second():
    dt = 1 / 120
    axis = np.array([0.0, 0.6, 0.8])
    t = np.arange(50) * dt
    q = rot.multiply(rot.from_axis_angle(axis, 3.0 * t), random_quats(1, 47)[0])
    w = rot.angular_velocity(q, dt)
    assert w.shape == (49, 3)
    assert_allclose(w, np.tile(3.0 * axis, (49, 1)), atol=1e-10)


def test_angular_velocity_ignores_sign_flips_and_works_per_joint():
    dt = 0.01
    t = np.arange(20) * dt
    q = np.stack(
        [rot.from_axis_angle([1, 0, 0], 2.0 * t), rot.from_axis_angle([0, 0, 1], -1.0 * t)], axis=1
    )
    q[::2] *= -1.0
    w = rot.angular_velocity(q, dt)
    assert w.shape == (19, 2, 3)
    assert_allclose(w[:, 0], np.tile([2.0, 0, 0], (19, 1)), atol=1e-10)
    assert_allclose(w[:, 1], np.tile([0, 0, -1.0], (19, 1)), atol=1e-10)


def test_angular_acceleration_of_a_uniformly_accelerating_spin():
    dt = 0.01
    t = np.arange(30) * dt
    q = rot.from_axis_angle([0, 1, 0], 0.5 * 4.0 * t**2)
    a = rot.angular_acceleration(q, dt)
    assert a.shape == (28, 3)
    assert_allclose(a, np.tile([0, 4.0, 0], (28, 1)), atol=1e-8)


def test_time_derivatives_need_enough_frames_and_a_positive_step():
    q = random_quats(2, 48)
    with pytest.raises(ValueError, match="T >= 3"):
        rot.angular_acceleration(q, 0.1)
    with pytest.raises(ValueError, match="dt"):
        rot.angular_velocity(q, 0.0)


@settings(deadline=None)
@given(unit_quats, small_vectors)
def test_angular_velocity_integrates_back_to_the_next_frame(q0, v):
    dt = 0.02
    q1 = rot.multiply(rot.exp(v), q0)
    w = rot.angular_velocity(np.stack([q0, q1]), dt)[0]
    same_rotation(rot.multiply(rot.exp(0.5 * w * dt), q0), q1, atol=1e-10)
