"""Interpolation / extrapolation between low and high takes (dissertation 7.5)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations, synthetic
from motionlab.io import read_bvh
from motionlab.kinematics import Motion, Skeleton, motion_world_positions
from motionlab.laban.interpolation import (
    Alignment,
    align_takes,
    blend_durations,
    interpolate,
)
from tests.conftest import data_files

SYNTH_ARMS = [f"{s}{p}" for s in ("Left", "Right") for p in ("Shoulder", "Arm", "ForeArm", "Hand")]
BANDAI_ARMS = [f"{p}_{s}" for s in "LR" for p in ("Shoulder", "UpperArm", "LowerArm", "Hand")]


def mean_arm_speed(motion: Motion, arms: list[str]) -> float:
    idx = [motion.skeleton.index(n) for n in arms]
    w = rotations.angular_velocity(motion.rotations[:, idx], motion.frame_time)
    return float(np.linalg.norm(w, axis=-1).mean())


@pytest.fixture(scope="module")
def pair() -> tuple[Motion, Motion]:
    low = synthetic.phrase("wave", intensity=0.5, seconds=4.0, seed=1)
    high = synthetic.phrase("wave", intensity=1.5, seconds=3.0, seed=2)
    return low, high


def test_alpha_zero_and_one_reproduce_the_aligned_inputs(pair: tuple[Motion, Motion]) -> None:
    low, high = pair
    al = align_takes(low, high)
    m0, m1 = interpolate(low, high, [0.0, 1.0], timing="aligned", alignment=al)
    p = al.path
    assert m0.n_frames == m1.n_frames == al.n_steps
    assert rotations.distance(m0.rotations, low.rotations[p[:, 0]]).max() < 1e-6
    assert rotations.distance(m1.rotations, high.rotations[p[:, 1]]).max() < 1e-6
    assert_allclose(m0.translations, low.translations[p[:, 0]], atol=1e-9)
    assert_allclose(m1.translations, high.translations[p[:, 1]], atol=1e-9)


def test_low_timing_at_alpha_zero_reproduces_the_low_take_on_every_frame(
    pair: tuple[Motion, Motion],
) -> None:
    # Every warped frame matched to a low frame carries that low rotation, so even frames the
    # path repeats average back to themselves.
    low, high = pair
    (m0,) = interpolate(low, high, 0.0, timing="low")
    assert m0.n_frames == low.n_frames and m0.frame_time == low.frame_time
    assert rotations.distance(m0.rotations, low.rotations).max() < 1e-12
    assert_allclose(m0.translations, low.translations, atol=1e-9)


def test_high_timing_at_alpha_one_reproduces_the_high_take_on_every_frame(
    pair: tuple[Motion, Motion],
) -> None:
    low, high = pair
    (m1,) = interpolate(low, high, 1.0, timing="high")
    assert m1.n_frames == high.n_frames
    assert rotations.distance(m1.rotations, high.rotations).max() < 1e-12
    assert_allclose(m1.translations, high.translations, atol=1e-9)


def test_low_timing_at_alpha_one_gives_high_frames_exactly_where_the_path_is_one_to_one(
    pair: tuple[Motion, Motion],
) -> None:
    low, high = pair
    al = align_takes(low, high)
    (m1,) = interpolate(low, high, 1.0, timing="low", alignment=al)
    once = np.bincount(al.path[:, 0], minlength=low.n_frames) == 1
    assert 0 < once.sum() < low.n_frames  # both kinds of frames occur in this pair
    step_of = {int(i): h for h, i in enumerate(al.path[:, 0]) if once[i]}
    rows = np.array(sorted(step_of))
    matched = al.path[[step_of[r] for r in rows], 1]
    assert rotations.distance(m1.rotations[rows], high.rotations[matched]).max() < 1e-12
    # Elsewhere the frame is a tangent-space average of several high frames, not the first one.
    many = np.flatnonzero(~once)
    first = al.path[np.searchsorted(al.path[:, 0], many), 1]
    assert rotations.distance(m1.rotations[many], high.rotations[first]).max() > 1e-3


def test_blend_timing_gives_the_low_clock_at_zero_and_the_high_clock_at_one(
    pair: tuple[Motion, Motion],
) -> None:
    low, high = pair
    m0, m1 = interpolate(low, high, [0.0, 1.0], timing="blend")
    assert (m0.n_frames, m1.n_frames) == (low.n_frames, high.n_frames)
    assert rotations.distance(m0.rotations, low.rotations).max() < 1e-6
    assert rotations.distance(m1.rotations, high.rotations).max() < 1e-6


def test_blend_timing_interpolates_the_duration_between_the_takes(
    pair: tuple[Motion, Motion],
) -> None:
    low, high = pair  # 4 s and 3 s
    half, beyond = interpolate(low, high, [0.5, 2.0], timing="blend")
    assert high.n_frames < half.n_frames < low.n_frames
    assert beyond.n_frames < high.n_frames


def test_blend_durations_stay_positive_when_extrapolating() -> None:
    rng = np.random.default_rng(3)
    steps = rng.choice(3, size=400)
    moves = np.array([[1, 1], [1, 0], [0, 1]])[steps]
    path = np.vstack([[0, 0], np.cumsum(moves, axis=0)])
    for alpha in (-2.0, -0.5, 1.5, 2.0):
        d = blend_durations(path, 1 / 30, 1 / 30, alpha, 0.25)
        assert (d >= 0).all() and d.sum() > 0
    assert_allclose(blend_durations(path, 1 / 30, 1 / 30, 0.0, 0.25), moves[:, 0] / 30)


def test_alpha_one_half_is_the_geodesic_midpoint_of_the_aligned_frames(
    pair: tuple[Motion, Motion],
) -> None:
    low, high = pair
    al = align_takes(low, high)
    (mid,) = interpolate(low, high, 0.5, timing="aligned", alignment=al, feet="free")
    d_low = rotations.distance(mid.rotations, low.rotations[al.path[:, 0]])
    d_high = rotations.distance(mid.rotations, high.rotations[al.path[:, 1]])
    assert_allclose(d_low, d_high, atol=1e-9)


def test_extrapolated_root_starts_at_the_high_start_and_never_lurches_on_the_aligned_axis() -> None:
    """Inside [0, 1] on the aligned axis the root follows step 3 (the warped inputs' own
    displacements). Beyond, alpha = 2 starts where the high take starts, rises and falls twice
    the high take's excess and travels as far as step 3 says (twice the high take's travel
    less the low one's), but in even steps: step 3 stepped +-5.6 cm on alternate dwell steps
    of this pair at alpha -2. Continuous in alpha across 1 and 0."""
    low = synthetic.phrase("walk", intensity=0.5, seconds=3.0, seed=1)
    high = synthetic.phrase("walk", intensity=1.5, seconds=3.0, seed=2)
    al = align_takes(low, high)
    tl, th = low.translations[al.path[:, 0], 0], high.translations[al.path[:, 1], 0]
    (half,) = interpolate(low, high, 0.5, timing="aligned", alignment=al, feet="free")
    assert_allclose(half.translations[:, 0], 0.5 * (tl + th), atol=1e-9)
    for alpha in (2.0, -2.0):
        (m,) = interpolate(low, high, alpha, timing="aligned", alignment=al, feet="free")
        start = th[0] if alpha > 1 else tl[0]
        assert_allclose(m.translations[0, 0], start)
        height = start[1] + (1 - alpha) * (tl[:, 1] - tl[0, 1]) + alpha * (th[:, 1] - th[0, 1])
        assert_allclose(m.translations[:, 0, 1], height, atol=1e-9)
        travel = m.translations[-1, 0, 2] - m.translations[0, 0, 2]
        step3 = alpha * (th[-1, 2] - th[0, 2]) + (1 - alpha) * (tl[-1, 2] - tl[0, 2])
        assert abs(travel - step3) < 0.02 * (th[-1, 2] - th[0, 2]), (alpha, travel, step3)
        steps = np.diff(m.translations[:, 0, 2])
        jerk = np.abs(np.diff(steps)).max()  # cm per frame per frame; step 3: 11.2 at -2
        assert jerk < 1.0, (alpha, jerk)
    for edge, beyond in ((1.0, 1.001), (0.0, -0.001)):
        a, b = interpolate(low, high, [edge, beyond], timing="aligned", alignment=al, feet="free")
        assert np.abs(a.translations - b.translations).max() < 0.2  # cm, for 0.001 of alpha


def test_extrapolating_synthetic_low_and_high_to_alpha_two_moves_the_arms_faster(
    pair: tuple[Motion, Motion],
) -> None:
    low, high = pair
    for timing in ("high", "blend"):
        (m2,) = interpolate(low, high, 2.0, timing=timing)
        assert mean_arm_speed(m2, SYNTH_ARMS) > 1.2 * mean_arm_speed(high, SYNTH_ARMS)


def test_it_rejects_takes_on_different_skeletons(pair: tuple[Motion, Motion]) -> None:
    low, high = pair
    sk = high.skeleton
    names = ("Root", *sk.names[1:])
    other = Skeleton(names, sk.parents, sk.offsets, sk.channels, sk.end_sites, sk.end_site_parents)
    renamed = Motion(other, high.frame_time, high.rotations, high.translations)
    with pytest.raises(ValueError, match="share a skeleton"):
        interpolate(low, renamed, 0.5)


@pytest.mark.parametrize("alphas", [[2.5], [-2.1], [np.nan], []])
def test_it_rejects_alphas_outside_minus_two_to_two(
    pair: tuple[Motion, Motion], alphas: list[float]
) -> None:
    with pytest.raises(ValueError, match="alphas"):
        interpolate(*pair, alphas)


def test_it_rejects_an_unknown_timing_and_a_foreign_alignment(pair: tuple[Motion, Motion]) -> None:
    low, high = pair
    with pytest.raises(ValueError, match="timing"):
        interpolate(low, high, 0.5, timing="fast")  # type: ignore[arg-type]
    al = align_takes(high, low)
    with pytest.raises(ValueError, match="alignment"):
        interpolate(low, high, 0.5, alignment=al)


def test_alignment_summary_reports_lengths_and_cost(pair: tuple[Motion, Motion]) -> None:
    al = align_takes(*pair)
    s = al.summary()
    assert s["low_frames"] == 120 and s["high_frames"] == 90
    assert s["path_length"] == al.n_steps >= 120
    assert 0 < s["diagonal_fraction"] <= 1 and s["distance"] > 0


# ------------------------------------------------------------------------------ real data

RAISE = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_{}_*.bvh"


@pytest.mark.data
def test_alpha_two_on_exhausted_and_active_raise_up_both_hands_beats_the_active_arm_speed(
    motion_data_dir: Path,
) -> None:
    active, exhausted = data_files(RAISE.format("active")), data_files(RAISE.format("exhausted"))
    assert len(active) >= 3 and len(exhausted) >= 3, f"no raise-up takes under {motion_data_dir}"
    for a_path, e_path in list(zip(active, exhausted, strict=False))[:3]:
        high, low = read_bvh(a_path), read_bvh(e_path)
        m2_high, m2_blend = (interpolate(low, high, 2.0, timing=t)[0] for t in ("high", "blend"))
        reference = mean_arm_speed(high, BANDAI_ARMS)
        assert mean_arm_speed(m2_high, BANDAI_ARMS) > 1.3 * reference
        assert mean_arm_speed(m2_blend, BANDAI_ARMS) > 1.3 * reference


def ground_speed(m: Motion, joint: int) -> np.ndarray:
    """Per-frame ground-plane (x, z) speed of a joint's world position, per second."""
    x = motion_world_positions(m)[:, joint][:, [0, 2]]
    return np.linalg.norm(np.diff(x, axis=0), axis=1) / m.frame_time


def test_on_an_output_clock_the_root_never_jumps_where_one_take_runs_on_alone() -> None:
    """A path whose high take dwells for 40 low frames (the low walk's extra steps): merging
    those frames onto one output frame used to move the root by their whole extrapolated
    travel at once. Speeds stay within (|1 - alpha| + |alpha|) times the takes'."""
    low = synthetic.phrase("walk", intensity=0.5, seconds=4.0, seed=1)
    high = synthetic.phrase("walk", intensity=1.5, seconds=2.0, seed=2)
    n, m = low.n_frames, high.n_frames
    run = [(i, 20) for i in range(20, 60)]  # high dwells on frame 20
    path = [(i, i) for i in range(20)] + run
    rest_low, rest_high = np.arange(60, n), np.linspace(21, m - 1, n - 60).round().astype(int)
    path += list(zip(rest_low.tolist(), rest_high.tolist(), strict=True))
    al = Alignment(low=low, high=high, path=np.array(path), distance=0.0)
    top = max(ground_speed(low, 0).max(), ground_speed(high, 0).max())
    for timing in ("low", "high", "blend"):
        for alpha in (-2.0, -1.0, 0.0, 0.5, 1.0, 1.5, 2.0):
            (out,) = interpolate(low, high, alpha, timing=timing, alignment=al)
            bound = (abs(1 - alpha) + abs(alpha)) * top
            assert ground_speed(out, 0).max() <= bound * 1.05 + 1e-9, (timing, alpha)
    # Exact where the clock is a take's own: alpha 0 on the low clock is the low take.
    (zero,) = interpolate(low, high, 0.0, timing="low", alignment=al)
    assert_allclose(zero.translations, low.translations, atol=1e-9)


@pytest.mark.data
def test_extrapolated_bandai_walks_travel_without_jumps(motion_data_dir: Path) -> None:
    """dataset-1 walk normal vs active (the travel is in Hips under a fixed joint_Root): the
    largest ground speed of any result stays within 1.5x the faster take's at alpha -2..2
    (a 2 m jump in one frame before)."""
    paths = [data_files(f"bandai-namco-motiondataset-1/data/dataset-1_walk_{s}_001.bvh")
             for s in ("normal", "active")]  # fmt: skip
    if not all(paths):
        pytest.fail(f"expected the Bandai Namco dataset-1 walks under {motion_data_dir}")
    low, high = (read_bvh(p[0]) for p in paths)
    al = align_takes(low, high)
    hips = low.skeleton.index("Hips")
    top = max(ground_speed(low, hips).max(), ground_speed(high, hips).max())
    for timing in ("low", "high", "blend"):
        for alpha in (-2.0, -1.5, 1.5, 2.0):
            (out,) = interpolate(low, high, alpha, timing=timing, alignment=al)
            assert ground_speed(out, hips).max() < 1.5 * top, (timing, alpha)


@pytest.mark.data
def test_an_extrapolated_standing_take_stays_where_it_stands_on_the_blend_clock(
    motion_data_dir: Path,
) -> None:
    """Bandai Namco raise-up-both-hands, exhausted (low) vs active (high): the figure stands
    and sways a few cm. At alpha -2 the blend clock stretches the take 2.2 times, and
    charging the swaying hips' velocity for all that time walked the figure off: 141, 75 and
    62 cm on pairs 1, 3 and 10, where the pose-wise extrapolation on the aligned axis
    (step 3) reaches 28, 35 and 33 cm. Now the hips stay within reach of step 3."""
    pattern = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_{}_{:03d}.bvh"
    for pair in (1, 3, 10):
        paths = [data_files(pattern.format(s, pair)) for s in ("exhausted", "active")]
        if not all(paths):
            pytest.fail(f"expected the raise-up-both-hands takes under {motion_data_dir}")
        low, high = (read_bvh(p[0]) for p in paths)
        hips = low.skeleton.index("Hips")
        al = align_takes(low, high)

        def wander(m: Motion, hips: int = hips) -> float:
            x = motion_world_positions(m)[:, hips][:, [0, 2]]
            return float(np.linalg.norm(x - x[0], axis=1).max())

        for alpha in (-2.0, -1.0, 2.0):
            (blend,) = interpolate(low, high, alpha, timing="blend", alignment=al, feet="free")
            (posewise,) = interpolate(low, high, alpha, timing="aligned", alignment=al,
                                      feet="free")  # fmt: skip
            assert wander(blend) < 1.25 * wander(posewise) + 2.0, (pair, alpha)
