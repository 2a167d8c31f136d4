"""Specifications of motionlab.signal.bands (dissertation 3.1, 7.3)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from motionlab import rotations
from motionlab.signal import bands


def band_count_by_definition(m: int) -> int:
    """The n with 2^n <= m < 2^(n+1), found by counting (the definition, not a formula)."""
    n = 0
    while 2 ** (n + 1) <= m:
        n += 1
    return n


def test_band_count_matches_the_rule_for_every_frame_count_up_to_5000() -> None:
    for m in range(2, 5001):
        n = bands.band_count(m)
        assert 2**n <= m < 2 ** (n + 1)
        assert n == band_count_by_definition(m)


@pytest.mark.parametrize("m", [2, 3, 4, 7, 8, 9, 100, 127, 128, 129, 1000, 2047, 4096, 5000])
def test_pyramid_has_the_rule_s_band_count_plus_the_low_pass_band(m: int) -> None:
    x = np.random.default_rng(m).normal(size=(m, 2))
    pyr = bands.laplacian_pyramid(x)
    assert len(pyr) == bands.band_count(m) + 1
    assert all(b.shape == x.shape for b in pyr)


def test_the_neutral_phrase_length_scale_gives_seven_bands() -> None:
    assert bands.band_count(200) == 7  # 7.3: "For the Neutral Phrase, 7 bands were derived"


@settings(max_examples=30, deadline=None)
@given(
    m=st.integers(1, 600),
    seed=st.integers(0, 2**32 - 1),
    boundary=st.sampled_from(["reflect", "edge"]),
)
def test_pyramid_reconstructs_random_data_exactly(m: int, seed: int, boundary: str) -> None:
    x = np.random.default_rng(seed).normal(scale=10.0, size=(m, 3, 2))
    pyr = bands.laplacian_pyramid(x, boundary=boundary)  # type: ignore[arg-type]
    assert_allclose(bands.reconstruct(pyr), x, atol=1e-9, rtol=0)


def test_kernel_is_the_b_spline_expanded_by_inserting_zeros() -> None:
    # An impulse far from the ends: G_{k+1} - G_k's kernel at level k has taps 2^k apart.
    m = 257
    x = np.zeros(m)
    x[128] = 1.0
    g = bands.lowpass_bands(x, levels=3)
    assert_allclose(g[1][126:131], bands.BSPLINE_KERNEL)
    level1 = np.convolve(g[1], [1, 0, 4, 0, 6, 0, 4, 0, 1], mode="same") / 16.0
    assert_allclose(g[2], level1, atol=1e-15)


def test_low_pass_bands_get_smoother_and_the_last_band_carries_the_mean() -> None:
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(size=512))
    pyr = bands.laplacian_pyramid(x)
    # Roughness (mean squared second difference) falls from the high to the low bands.
    rough = [np.mean(np.diff(b, 2) ** 2) for b in pyr]
    assert all(a > b for a, b in itertools.pairwise(rough))
    assert abs(np.mean(pyr[0])) < 0.1 * np.std(pyr[0]) + 1e-12


def test_gains_of_one_reproduce_the_signal() -> None:
    x = np.random.default_rng(2).normal(size=(300, 4))
    pyr = bands.laplacian_pyramid(x)
    assert_allclose(bands.apply_gains(pyr, np.ones(len(pyr))), x, atol=1e-9)
    assert_allclose(bands.apply_gains(pyr, np.ones(len(pyr) - 1)), x, atol=1e-9)


def test_zero_gain_on_the_highest_bands_removes_high_frequencies() -> None:
    t = np.arange(1024) / 120.0
    slow, fast = np.sin(2 * np.pi * 0.5 * t), 0.3 * np.sin(2 * np.pi * 25 * t)
    pyr = bands.laplacian_pyramid(slow + fast)
    gains = np.ones(len(pyr))
    gains[:2] = 0.0
    out = bands.apply_gains(pyr, gains)
    assert np.abs(out - slow)[100:-100].max() < 0.05


def test_mixing_with_deltas_that_select_one_signal_reproduces_it() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(200, 3)), rng.normal(size=(200, 3))
    pa, pb = bands.laplacian_pyramid(a), bands.laplacian_pyramid(b)
    n = len(pa) - 1
    assert_allclose(bands.mix_bands(pa, pb, np.ones(n + 1)), a, atol=1e-9)
    assert_allclose(bands.mix_bands(pa, pb, np.ones(n)), a, atol=1e-9)
    assert_allclose(bands.mix_bands(pa, pb, np.zeros(n + 1)), b, atol=1e-9)


def test_mixing_follows_the_7_3_formula_literally() -> None:
    rng = np.random.default_rng(4)
    low, high = rng.normal(size=(128, 2)), rng.normal(size=(128, 2))
    pl, ph = bands.laplacian_pyramid(low), bands.laplacian_pyramid(high)
    fb = len(pl) - 1
    delta = np.array([0, 0, 1, 1, 1, 1, 1], dtype=float)  # high's top 2 bands onto low
    assert len(delta) == fb
    expected = pl[fb] + sum(delta[k] * pl[k] + (1 - delta[k]) * ph[k] for k in range(fb))
    assert_allclose(bands.mix_bands(pl, ph, delta), expected)


def test_mixing_rejects_pyramids_of_unaligned_signals() -> None:
    pa = bands.laplacian_pyramid(np.zeros(64))
    pb = bands.laplacian_pyramid(np.zeros(100))
    with pytest.raises(ValueError, match="aligned"):
        bands.mix_bands(pa, pb, np.ones(len(pa)))
    with pytest.raises(ValueError, match="deltas"):
        bands.mix_bands(pa, pa, np.ones(3))


def smooth_quaternion_take(rng: np.random.Generator, m: int = 240, J: int = 5) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, m)
    axes = rng.normal(size=(J, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angle = 0.8 * np.sin(t[:, None] + rng.uniform(0, 6, J)) + rng.normal(scale=0.01, size=(m, J))
    base = rng.normal(size=(J, 4))
    base /= np.linalg.norm(base, axis=1, keepdims=True)
    return rotations.multiply(base[None], rotations.from_axis_angle(axes[None], angle))


def test_quaternion_pyramid_round_trips() -> None:
    rng = np.random.default_rng(5)
    q = smooth_quaternion_take(rng)
    q[::7] *= -1  # sign flips in the data must not matter
    pyr = bands.quaternion_pyramid(q)
    assert len(pyr.bands) == bands.band_count(240) + 1
    assert pyr.bands[0].shape == (240, 5, 3) and pyr.mean.shape == (5, 4)
    back = bands.quaternion_reconstruct(*pyr)
    assert_allclose(rotations.distance(back, q), 0.0, atol=1e-9)
    single = bands.quaternion_pyramid(q[:, 2])
    assert_allclose(
        rotations.distance(bands.quaternion_reconstruct(*single), q[:, 2]), 0, atol=1e-9
    )


def test_quaternion_bands_of_two_takes_about_a_shared_mean_can_be_mixed() -> None:
    rng = np.random.default_rng(6)
    qa, qb = smooth_quaternion_take(rng), smooth_quaternion_take(rng)
    pa = bands.quaternion_pyramid(qa)
    pb = bands.quaternion_pyramid(qb, mean=pa.mean)
    all_b = bands.mix_bands(pa.bands, pb.bands, np.zeros(len(pa.bands)))
    assert_allclose(
        rotations.distance(bands.quaternion_reconstruct([all_b], pa.mean), qb), 0, atol=1e-9
    )


@pytest.mark.parametrize("fps", [30.0, 120.0])
def test_band_edges_are_the_half_power_points_of_the_cascaded_kernels(fps: float) -> None:
    """Oracle: scipy.signal.freqz of the cascade built as one FIR filter (kernel taps spread
    by 2^i at level i, convolved)."""
    from scipy.signal import freqz

    edges = bands.band_edges(4, fps)
    assert len(edges) == 5 and edges[0][1] == fps / 2 and edges[-1][0] == 0.0
    h = np.array([1.0])
    for i in range(4):
        k = np.zeros(4 * 2**i + 1)
        k[:: 2**i] = bands.BSPLINE_KERNEL
        h = np.convolve(h, k)
        f, H = freqz(h, worN=100_001, fs=fps)
        half = f[np.argmax(np.abs(H) ** 2 <= 0.5)]
        assert_allclose(edges[i][0], half, rtol=1e-3)  # lower edge of L_i = H_{i+1}'s
        assert_allclose(edges[i + 1][1], half, rtol=1e-3)
    # about one octave each, and contiguous
    for (lo, hi), (_, hi2) in itertools.pairwise(edges):
        assert lo == hi2 and 1.7 < hi / lo < 4.5
    with pytest.raises(ValueError, match="fps"):
        bands.band_edges(3, 0.0)
