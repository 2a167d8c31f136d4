"""Foot contacts and two-bone leg IK (motionlab.contact), and planted feet in interpolation.

Synthetic takes come from motionlab.synthetic (SYNTHETIC); the real-data tests read the Bandai
Namco takes through MOTION_DATA_DIR and skip (or fail in CI) without them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from motionlab import contact, synthetic
from motionlab import rotations as rot
from motionlab.io import read_bvh
from motionlab.kinematics import Motion, forward_kinematics, motion_world_positions
from motionlab.laban.interpolation import align_takes, interpolate
from tests.conftest import data_files


def world(m: Motion) -> tuple[np.ndarray, np.ndarray]:
    return forward_kinematics(m.skeleton.parents, m.rotations, m.translations)


@pytest.fixture(scope="module")
def walk() -> Motion:
    return synthetic.phrase("walk", intensity=1.0, seconds=3.0, seed=4)


def test_it_finds_the_legs_of_the_synthetic_humanoid_and_the_standard_skeleton(walk) -> None:
    legs = contact.find_legs(walk.skeleton)
    names = [[walk.skeleton.names[j] for j in (g.hip, g.knee, g.ankle)] for g in legs]
    assert names == [["LeftUpLeg", "LeftLeg", "LeftFoot"], ["RightUpLeg", "RightLeg", "RightFoot"]]
    from motionlab.laban.features import to_standard

    std = to_standard(walk).skeleton
    assert [std.names[g.ankle] for g in contact.find_legs(std)] == ["LEFT_FOOT", "RIGHT_FOOT"]
    armless = synthetic.phrase("wave").skeleton
    assert contact.find_legs(armless)  # the wave figure has legs too
    from motionlab.kinematics import Skeleton

    stick = Skeleton(names=("a", "b"), parents=np.array([-1, 0]), offsets=np.zeros((2, 3)),
                     channels=(("Xrotation", "Yrotation", "Zrotation"),) * 2)  # fmt: skip
    assert contact.find_legs(stick) == []


def still(m: Motion, frames: int = 60, lift: float | np.ndarray = 0.0) -> Motion:
    """SYNTHETIC: ``m``'s first pose held for ``frames`` frames, the body raised by ``lift``
    (per frame, or one value)."""
    t = np.repeat(m.translations[:1], frames, 0)
    t[:, 0, 1] += lift
    return Motion(m.skeleton, m.frame_time, np.repeat(m.rotations[:1], frames, 0), t)


def test_a_still_figure_plants_both_feet_and_a_sliding_one_neither(walk) -> None:
    legs = contact.find_legs(walk.skeleton)
    assert contact.detect_contacts(still(walk), legs).all()
    # motionlab.synthetic's walk travels at a constant speed with swinging legs: its feet
    # skate (never below 60 cm/s), so nothing of it is planted.
    assert not contact.detect_contacts(walk, legs).any()


def test_runs_and_clean_close_short_gaps_and_drop_short_runs() -> None:
    m = np.array([1, 1, 0, 1, 1, 1, 0, 0, 0, 1, 0, 0, 1, 1, 1], dtype=bool)
    assert contact.runs(m) == [(0, 2), (3, 6), (9, 10), (12, 15)]
    assert contact.clean(m, 2).astype(int).tolist() == [1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 1]


def test_ik_puts_each_planted_ankle_on_its_goal_and_keeps_the_foot_orientation(walk) -> None:
    legs = contact.find_legs(walk.skeleton)
    pos, wrot = world(walk)
    ankles = [g.ankle for g in legs]
    rng = np.random.default_rng(0)
    hips = pos[:, [g.hip for g in legs]]
    goals = pos[:, ankles] + 0.1 * (hips - pos[:, ankles])  # a tenth nearer the hip: reachable
    goals += rng.normal(0, 2.0, goals.shape)  # cm
    planted = np.ones((walk.n_frames, 2), dtype=bool)
    out, report = contact.lock_feet(walk, legs, planted, goals, blend_frames=3)
    p2, w2 = world(out)
    assert_allclose(p2[:, ankles], goals, atol=1e-6)
    assert rot.distance(w2[:, ankles], wrot[:, ankles]).max() < 1e-6
    # Only the legs moved: the arms and the head are where they were.
    arms = [walk.skeleton.index(n) for n in ("LeftHand", "RightHand", "Head")]
    assert_allclose(p2[:, arms], pos[:, arms], atol=1e-9)
    assert report["frames"] == walk.n_frames and report["max_drop"] == 0.0
    # The bone lengths are what they were.
    for g in legs:
        for a, b in ((g.hip, g.knee), (g.knee, g.ankle)):
            assert_allclose(np.linalg.norm(p2[:, b] - p2[:, a], axis=-1),
                            np.linalg.norm(pos[:, b] - pos[:, a], axis=-1), atol=1e-9)  # fmt: skip


def test_a_goal_out_of_reach_lowers_the_body_and_is_reached(walk) -> None:
    legs = contact.find_legs(walk.skeleton)
    pos, _ = world(walk)
    goals = pos[:, [g.ankle for g in legs]].copy()
    goals[..., 1] -= 10.0  # 10 cm below where the feet are: the legs cannot stretch that far
    planted = np.zeros((walk.n_frames, 2), dtype=bool)
    planted[30:60] = True
    out, report = contact.lock_feet(walk, legs, planted, goals, blend_frames=4)
    p2, _ = world(out)
    reached = np.linalg.norm(p2[30:60, [g.ankle for g in legs]] - goals[30:60], axis=-1)
    assert reached.max() < 0.5, reached.max()  # within the 0.1 % reach margin and smoothing
    assert 5.0 < report["max_drop"] <= 0.25 * contact.leg_length(walk.skeleton, legs)
    # Far from the planted run nothing changed; where the body eases down around it, the
    # feet not planted stay where they were (no foot pops at the edge of a fade).
    assert_array_equal(out.rotations[:10], walk.rotations[:10])
    assert_array_equal(out.translations[:10], walk.translations[:10])
    assert report["max_residual"] < 0.5
    ankles = [g.ankle for g in legs]
    assert_allclose(p2[10:26, ankles], pos[10:26, ankles], atol=1e-6)


def test_goals_where_the_feet_already_are_leave_the_take_untouched(walk) -> None:
    legs = contact.find_legs(walk.skeleton)
    pos, _ = world(walk)
    planted = contact.detect_contacts(walk, legs, positions=pos)
    goals = pos[:, [g.ankle for g in legs]]
    out, report = contact.lock_feet(walk, legs, planted, goals)
    assert out is walk and report["frames"] == 0


def test_interpolation_plants_the_feet_only_beyond_what_the_inputs_give(walk) -> None:
    """SYNTHETIC: the low figure sags 3 cm over the take (as an exhausted one does), the high
    one stands still. Alpha 2 extrapolates the sag into a 3 cm rise, lifting the feet off the
    floor; planted, they stay at the high take's height (heights take alpha clamped to
    [0, 1]). Alpha 0 is the low take untouched."""
    low, high = still(walk, lift=-np.linspace(0.0, 3.0, 60)), still(walk)
    legs = contact.find_legs(low.skeleton)
    ankles = [g.ankle for g in legs]
    al = align_takes(low, high)
    for timing in ("low", "aligned", "blend"):
        free = interpolate(low, high, [0.0, 2.0], timing=timing, alignment=al, feet="free")
        report: list[dict] = []
        kept = interpolate(low, high, [0.0, 2.0], timing=timing, alignment=al,
                           feet_report=report)  # fmt: skip
        assert_array_equal(kept[0].rotations, free[0].rotations)
        assert_array_equal(kept[0].translations, free[0].translations)
        assert report[0]["frames"] == 0 and report[1]["frames"] > 30
        lifted = motion_world_positions(free[1])[-1, ankles, 1] - high_height(high, ankles)
        assert lifted.min() > 2.5, (timing, lifted)
        got = motion_world_positions(kept[1])[:, ankles, 1]
        assert_allclose(got, np.broadcast_to(high_height(high, ankles), got.shape), atol=0.05)
        assert 2.5 < report[1]["max_correction"] < 3.5
    with pytest.raises(ValueError, match="feet"):
        interpolate(low, high, 1.0, feet="glued")  # type: ignore[arg-type]


def high_height(m: Motion, ankles: list[int]) -> np.ndarray:
    return motion_world_positions(m)[0, ankles, 1]


# ------------------------------------------------------------------------------ real data

RAISE = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_{}_*.bvh"
WALK = "bandai-namco-motiondataset-1/data/dataset-1_walk_{}_001.bvh"


def planted_report(m: Motion, legs: list[contact.Leg], planted: np.ndarray, floor: float):
    """Per planted output frame: ankle height error against ``floor`` and ground speed."""
    a = motion_world_positions(m)[:, [g.ankle for g in legs]]
    v = np.linalg.norm(np.gradient(a[..., [0, 2]], m.frame_time, axis=0), axis=-1)
    return np.abs(a[..., 1] - floor)[planted], v[planted]


@pytest.mark.data
def test_extrapolated_raise_up_both_hands_keeps_its_feet_on_the_floor(
    motion_data_dir: Path,
) -> None:
    """Exhausted (low) vs active (high): alpha 2 lifted the standing figure's feet 12 cm off the
    floor and alpha -2 sank them 20 cm through it. Planted: within 0.5 cm of the inputs' own
    ankle height, not sliding."""
    lows, highs = data_files(RAISE.format("exhausted")), data_files(RAISE.format("active"))
    if not (lows and highs):
        pytest.fail(f"no raise-up takes under {motion_data_dir}")
    low, high = read_bvh(lows[0]), read_bvh(highs[0])
    legs = contact.find_legs(low.skeleton)
    floor = float(np.median(motion_world_positions(low)[:, [g.ankle for g in legs], 1]))
    al = align_takes(low, high)
    for timing in ("aligned", "high", "blend"):
        free = interpolate(low, high, [-2.0, 2.0], timing=timing, alignment=al, feet="free")
        kept = interpolate(low, high, [-2.0, 2.0], timing=timing, alignment=al)
        for f, k in zip(free, kept, strict=True):
            everywhere = np.ones((k.n_frames, 2), dtype=bool)
            err_free, _ = planted_report(f, legs, everywhere, floor)
            err, speed = planted_report(k, legs, everywhere, floor)
            # (Some extrapolated clocks open on frames where an input lifts a foot.)
            assert np.mean(err_free < 0.5) < 0.2, timing  # the defect this fixes
            assert np.mean(err < 0.5) > 0.8, (timing, np.mean(err < 0.5))
            assert np.median(speed) < 2.0, (timing, np.median(speed))


@pytest.mark.data
def test_an_extrapolated_walk_does_not_slide_its_planted_feet(motion_data_dir: Path) -> None:
    """dataset-1 walk, normal (low) vs active (high): on the output frames where both inputs
    plant a foot, the planted foot's ground speed at alpha -2 and 2 stays near the inputs' own
    (heel-to-toe roll), where the free slerp slid it."""
    paths = [data_files(WALK.format(s)) for s in ("normal", "active")]
    if not all(paths):
        pytest.fail(f"expected the Bandai Namco dataset-1 walks under {motion_data_dir}")
    low, high = (read_bvh(p[0]) for p in paths)
    legs = contact.find_legs(low.skeleton)
    own = []
    for m in (low, high):
        planted = contact.detect_contacts(m, legs)
        own.append(np.median(planted_report(m, legs, planted, 0.0)[1]))
    al = align_takes(low, high)
    for timing in ("aligned", "blend"):
        for alpha in (-2.0, 2.0):
            report: list[dict] = []
            (free,) = interpolate(low, high, alpha, timing=timing, alignment=al, feet="free")
            (kept,) = interpolate(low, high, alpha, timing=timing, alignment=al,
                                  feet_report=report)  # fmt: skip
            planted = contact.detect_contacts(kept, legs) | contact.detect_contacts(free, legs)
            _, v_free = planted_report(free, legs, planted, 0.0)
            _, v_kept = planted_report(kept, legs, planted, 0.0)
            assert np.median(v_kept) < 1.5 * max(own), (timing, alpha, np.median(v_kept), own)
            assert np.median(v_kept) < np.median(v_free), (timing, alpha)
            assert report[0]["frames"] > 0


RUN = "bandai-namco-motiondataset-1/data/dataset-1_run_{}_001.bvh"


@pytest.mark.data
def test_an_extrapolated_run_keeps_its_swing_feet_above_the_floor(motion_data_dir: Path) -> None:
    """dataset-1 run, tired (low) vs active (high): at alpha -2 and -1 the free slerp swung an
    ankle 25 and 16 cm under the inputs' lowest ankle (the floor); planted and swinging
    ankles now stay on or above it, and the inputs themselves come back untouched."""
    paths = [data_files(RUN.format(s)) for s in ("tired", "active")]
    if not all(paths):
        pytest.fail(f"expected the Bandai Namco dataset-1 runs under {motion_data_dir}")
    low, high = (read_bvh(p[0]) for p in paths)
    legs = contact.find_legs(low.skeleton)
    ankles = [g.ankle for g in legs]
    floor = min(float(motion_world_positions(m)[:, ankles, 1].min()) for m in (low, high))
    al = align_takes(low, high)
    for timing in ("aligned", "blend"):
        free = interpolate(low, high, [-2.0, -1.0], timing=timing, alignment=al, feet="free")
        report: list[dict] = []
        kept = interpolate(low, high, [-2.0, -1.0, 0.0], timing=timing, alignment=al,
                           feet_report=report)  # fmt: skip
        for f, k, r in zip(free, kept, report, strict=False):
            assert motion_world_positions(f)[:, ankles, 1].min() < floor - 10.0  # the defect
            assert motion_world_positions(k)[:, ankles, 1].min() > floor - 1e-6, timing
            assert r["max_lift"] > 10.0
        if timing == "blend":  # alpha 0 on the low take's own clock: nothing to plant or lift
            (zero,) = interpolate(low, high, [0.0], timing=timing, alignment=al, feet="free")
            assert_array_equal(kept[2].rotations, zero.rotations)
            assert report[2]["frames"] == 0


@pytest.mark.data
@pytest.mark.parametrize("movement", ["run", "dash"])
def test_extrapolated_toes_stay_on_or_above_the_inputs_lowest_toe(
    movement: str, motion_data_dir: Path
) -> None:
    """dataset-1 tired (low) vs active (high): the extrapolated feet pitched the toe joints
    3-4 cm under the inputs' lowest toe; the foot now turns about the ankle to keep the toe on
    it, and alpha 0 on the low clock is left as the plain slerp gives it."""
    paths = [data_files(f"bandai-namco-motiondataset-1/data/dataset-1_{movement}_{s}_001.bvh")
             for s in ("tired", "active")]  # fmt: skip
    if not all(paths):
        pytest.fail(f"expected the Bandai Namco dataset-1 {movement} takes under {motion_data_dir}")
    low, high = (read_bvh(p[0]) for p in paths)
    legs = contact.find_legs(low.skeleton)
    assert all(g.toe is not None for g in legs)
    floor = contact.toe_floor([world(low), world(high)], legs)
    assert floor is not None

    def lowest_toe(m: Motion) -> float:
        return float(contact.toe_positions(legs, *world(m))[..., 1].min())

    al = align_takes(low, high)
    alphas = [-2.0, -1.0, 2.0]
    free = interpolate(low, high, alphas, timing="blend", alignment=al, feet="free")
    report: list[dict] = []
    kept = interpolate(low, high, alphas, timing="blend", alignment=al, feet_report=report)
    assert min(lowest_toe(f) for f in free) < floor - 3.0  # the defect
    for k, r in zip(kept, report, strict=True):
        assert lowest_toe(k) > floor - 1e-6
        assert r["max_toe_lift"] >= 0.0
    assert max(r["max_toe_lift"] for r in report) > 1.0
    zero, zero_free = (interpolate(low, high, 0.0, timing="low", alignment=al, feet=f)[0]
                       for f in ("contact", "free"))  # fmt: skip
    assert_array_equal(zero.rotations, zero_free.rotations)  # alpha 0 is the low take


def test_lifting_a_toe_turns_only_the_foot_and_puts_the_toe_on_the_floor(walk) -> None:
    """SYNTHETIC: the synthetic figure's feet pitched 40 degrees toes-down. The toe comes up to
    the floor exactly; ankles, the rest of the body and every other local rotation stay."""
    legs = contact.find_legs(walk.skeleton)
    assert all(g.toe is not None for g in legs)
    m = Motion(walk.skeleton, walk.frame_time, walk.rotations[:30].copy(), walk.translations[:30])
    pos, wrot = world(m)
    floor = float(contact.toe_positions(legs, pos, wrot)[..., 1].min())
    pitched = m.rotations.copy()
    for g in legs:
        pitched[:, g.ankle] = rot.multiply(pitched[:, g.ankle],
                                           rot.from_axis_angle([1.0, 0.0, 0.0], 0.7))  # fmt: skip
    dipped = Motion(m.skeleton, m.frame_time, pitched, m.translations)
    p_dip, w_dip = world(dipped)
    toes = contact.toe_positions(legs, p_dip, w_dip)[..., 1]
    assert toes.min() < floor - 1e-3  # the pitch sent a toe under the floor
    out, lifted = contact.lift_toes(dipped, legs, floor)
    assert_allclose(lifted, floor - toes.min())
    p_out, w_out = world(out)
    after = contact.toe_positions(legs, p_out, w_out)[..., 1]
    assert after.min() > floor - 1e-9
    under = toes < floor
    assert_allclose(after[under], floor, atol=1e-9)  # lifted exactly onto it, no higher
    assert_allclose(after[~under], toes[~under], atol=1e-12)
    ankles = [g.ankle for g in legs]
    assert_allclose(p_out[:, ankles], p_dip[:, ankles], atol=1e-9)
    others = [j for j in range(m.skeleton.n_joints) if j not in ankles]
    assert_array_equal(out.rotations[:, others], dipped.rotations[:, others])
    same, nothing = contact.lift_toes(m, legs, floor)
    assert same is m and nothing == 0.0


def test_a_foot_pointing_straight_down_still_gets_its_toe_onto_the_floor(walk) -> None:
    """SYNTHETIC: both feet turned so the toe hangs exactly below the ankle (a pointed foot).
    The ankle-toe vertical plane is undefined there; the toe used to stay where it was (7.7
    cm under the floor) while the report claimed it was lifted. It now comes up onto the
    floor, in front of the shin as the rest foot points, and the report is what it moved."""
    legs = contact.find_legs(walk.skeleton)
    m = Motion(walk.skeleton, walk.frame_time, walk.rotations[:10].copy(), walk.translations[:10])
    pos, wrot = world(m)
    floor = float(contact.toe_positions(legs, pos, wrot)[..., 1].min())
    q = m.rotations.copy()
    down = np.broadcast_to([0.0, -1.0, 0.0], (10, 3))
    for g in legs:
        toe = np.broadcast_to(np.array(g.toe), (10, 3))
        p = int(m.skeleton.parents[g.ankle])
        q[:, g.ankle] = rot.multiply(rot.conjugate(wrot[:, p]), contact._arc(toe, down))
    pointed = Motion(m.skeleton, m.frame_time, q, m.translations)
    p_pt, w_pt = world(pointed)
    toes = contact.toe_positions(legs, p_pt, w_pt)
    ankles = p_pt[:, [g.ankle for g in legs]]
    assert_allclose((toes - ankles)[..., [0, 2]], 0.0, atol=1e-9)  # straight down
    under = toes[..., 1] < floor
    assert toes[..., 1].min() < floor - 5.0
    out, lifted = contact.lift_toes(pointed, legs, floor)
    p_out, w_out = world(out)
    after = contact.toe_positions(legs, p_out, w_out)
    assert_allclose(after[..., 1][under], floor, atol=1e-9)
    assert_allclose(after[~under], toes[~under], atol=1e-9)
    assert_allclose(lifted, float((after[..., 1] - toes[..., 1]).max()), atol=1e-9)
    assert_allclose(p_out[:, [g.ankle for g in legs]], ankles, atol=1e-9)
    # The toe comes up in front of the shin, as the foot points at rest under it.
    for k, g in enumerate(legs):
        p = int(m.skeleton.parents[g.ankle])
        rest = rot.rotate(w_pt[:, p], np.array(g.toe))[:, [0, 2]]
        moved = (after[:, k] - ankles[:, k])[:, [0, 2]]
        assert (np.sum(rest * moved, axis=-1)[under[:, k]] > 0).all()


def test_a_straight_leg_bends_its_knee_forwards_to_reach_a_goal_above(walk) -> None:
    """SYNTHETIC: knees at identity (the synthetic figure's legs hang straight), so no frame
    has a bend to take the hinge from: the hinge is the hip-to-hip axis. Goal 5 cm above the
    ankle: reached, with the knee ahead of the hip-ankle line (+Z is forward: the walk goes
    that way)."""
    sk = walk.skeleton
    legs = contact.find_legs(sk)
    r = walk.rotations[:20].copy()
    r[:, [g.knee for g in legs]] = rot.identity((20, 2))
    r[:, [g.hip for g in legs]] = rot.identity((20, 2))
    r[:, 0] = rot.identity(20)
    straight = Motion(sk, walk.frame_time, r, walk.translations[:20])
    pos, _ = world(straight)
    ankles = [g.ankle for g in legs]
    goals = pos[:, ankles] + np.array([0.0, 5.0, 0.0])
    out, report = contact.lock_feet(straight, legs, np.ones((20, 2), dtype=bool), goals)
    p2, _ = world(out)
    assert_allclose(p2[:, ankles], goals, atol=1e-6)
    for g in legs:
        assert (p2[:, g.knee, 2] - pos[:, g.knee, 2] > 1.0).all()
    assert report["max_residual"] < 1e-6


def test_a_leg_with_a_zero_length_shin_is_not_a_leg(walk) -> None:
    from motionlab.kinematics import Skeleton

    sk = walk.skeleton
    off = sk.offsets.copy()
    off[sk.index("LeftFoot")] = 0.0  # the ankle sits on the knee
    broken = Skeleton(names=sk.names, parents=sk.parents, offsets=off, channels=sk.channels,
                      end_sites=sk.end_sites, end_site_parents=sk.end_site_parents)  # fmt: skip
    assert contact.find_legs(broken) == []


# --------------------------------------------------------------- band edits on one root path


def test_plant_like_puts_edited_feet_back_on_the_reference_and_leaves_the_rest(walk) -> None:
    """SYNTHETIC: a standing figure (both feet planted) with one knee bent by an edit that
    keeps the root path: the planted feet belong where the figure plants them."""
    ref = still(walk, frames=90)
    legs = contact.find_legs(ref.skeleton)
    planted = contact.detect_contacts(ref, legs)
    assert planted.all()
    q = ref.rotations.copy()
    knee = legs[0].knee
    bend = np.radians(25) * np.sin(np.linspace(0, np.pi, ref.n_frames))
    q[:, knee] = rot.multiply(q[:, knee], rot.from_axis_angle(np.array([1.0, 0.0, 0.0]), bend))
    edited = Motion(ref.skeleton, ref.frame_time, q, ref.translations)
    out, report = contact.plant_like(edited, ref)
    goal = world(ref)[0][:, [g.ankle for g in legs]]
    got = world(out)[0][:, [g.ankle for g in legs]]
    before = world(edited)[0][:, [g.ankle for g in legs]]
    assert np.linalg.norm(before - goal, axis=-1)[:, 0].max() > 5.0  # the edit moved one
    assert_allclose(got[planted], goal[planted], atol=1e-6)
    assert report["frames"] > 0 and report["max_residual"] < 1e-6
    # Only the legs turn (the straight standing leg can lower the body a little, so both
    # legs may; an ankle turns back to keep its foot's world orientation); every other joint
    # keeps the edit's rotation exactly.
    moved = [j for g in legs for j in (g.hip, g.knee, g.ankle)]
    rest = [j for j in range(ref.skeleton.n_joints) if j not in moved]
    assert_array_equal(out.rotations[:, rest], edited.rotations[:, rest])
    # An unedited take comes back bit for bit.
    same, r0 = contact.plant_like(ref, ref)
    assert_array_equal(same.rotations, ref.rotations)
    assert r0["frames"] == 0
    with pytest.raises(ValueError, match="frames"):
        contact.plant_like(ref, still(walk, frames=50))


@pytest.mark.data
def test_band_gain_and_band_mix_keep_a_walk_s_planted_feet(motion_data_dir: Path) -> None:
    """dataset-1 walk normal (a) and active (b). Gained leg bands on a body that travels as
    before skated the planted feet (median 26-50 cm/s against the take's own 2.4); mixing b's
    leg bands onto a's root path did too (20-33 cm/s). With feet="contact" they stay at the
    take's own speed; gains of 1 and a mix of every band from a are returned bit for bit."""
    from motionlab.laban import style
    from motionlab.signal import bands as sbands

    paths = [data_files(WALK.format(s)) for s in ("normal", "active")]
    if not all(paths):
        pytest.fail(f"expected the Bandai Namco dataset-1 walks under {motion_data_dir}")
    a, b = (read_bvh(p[0]) for p in paths)
    legs = contact.find_legs(a.skeleton)
    planted = contact.detect_contacts(a, legs)
    own = np.median(planted_report(a, legs, planted, 0.0)[1])
    for gains in ([2.0, 2.0, 2.0], [1.0, 3.0, 3.0], [0.0, 0.0, 0.0]):
        free = style.band_gain(a, gains, feet="free")
        report: list[dict] = []
        kept = style.band_gain(a, gains, feet_report=report)  # contact is the default
        v_free = np.median(planted_report(free, legs, planted, 0.0)[1])
        v_kept = np.median(planted_report(kept, legs, planted, 0.0)[1])
        assert v_free > 5 * own, (gains, v_free, own)
        assert v_kept < 1.5 * own, (gains, v_kept, own)
        assert report[0]["frames"] > 0 and report[0]["max_residual"] < 1e-3
    same, report = style.band_gain(a, [1.0, 1.0, 1.0], feet="free"), []
    kept = style.band_gain(a, [1.0, 1.0, 1.0], feet_report=report)
    assert_array_equal(kept.rotations, same.rotations)  # planting changed nothing
    assert report[0]["frames"] == 0

    path = style.align(a, b)
    pa, pb = contact.detect_contacts(a, legs), contact.detect_contacts(b, legs)
    both = pa[path[:, 0]] & pb[path[:, 1]]
    n = sbands.band_count(path.shape[0]) + 1  # every band-pass band and the low-pass one
    for deltas in ([0.0, 0.0, 0.0], [0.0] * n):
        free = style.band_mix(a, b, deltas, path=path)  # free is the default
        kept = style.band_mix(a, b, deltas, path=path, feet="contact")
        v_free = np.median(planted_report(free, legs, both, 0.0)[1])
        v_kept = np.median(planted_report(kept, legs, both, 0.0)[1])
        assert v_free > 5 * own and v_kept < 1.5 * own, (deltas, v_free, v_kept, own)
    from_a = style.band_mix(a, b, [1.0] * n, path=path, feet="contact")
    assert_array_equal(from_a.rotations, style.band_mix(a, b, [1.0] * n, path=path).rotations)
    on_a = style.band_mix(a, b, [0.0, 0.0, 0.0], path=path, feet="contact", timing="a")
    assert on_a.n_frames == a.n_frames
    assert np.median(planted_report(on_a, legs, planted, 0.0)[1]) < 2 * own


@pytest.mark.data
def test_a_planted_foot_slows_onto_its_footprint_instead_of_stopping_dead(
    motion_data_dir: Path,
) -> None:
    """dataset-1 walk, band-equalised: with a constant fade-in the foot reached each footprint
    at the edited take's speed and stopped in one frame (4.5-7.7 cm/frame² at every footfall,
    against 0.9-3.8 for the free output). The fade continues the correction's rate, so the
    ankle's acceleration at a footfall stays near the free output's."""
    from motionlab.laban import style

    paths = data_files(WALK.format("normal"))
    if not paths:
        pytest.fail(f"expected the Bandai Namco dataset-1 walks under {motion_data_dir}")
    a = read_bvh(paths[0])
    legs = contact.find_legs(a.skeleton)
    planted = contact.detect_contacts(a, legs)
    ankles = [g.ankle for g in legs]

    def accel(m: Motion) -> np.ndarray:
        return np.linalg.norm(np.diff(motion_world_positions(m)[:, ankles], 2, axis=0), axis=-1)

    for gains in ([0.0, 0.0, 0.0], [1.0, 3.0, 3.0]):
        kept, free = accel(style.band_gain(a, gains)), accel(style.band_gain(a, gains, feet="free"))
        starts = [(k, s) for k in range(2) for s, _ in contact.runs(planted[:, k]) if s > 1]
        assert len(starts) >= 8
        for k, s in starts:
            assert kept[s - 1, k] <= 2 * free[s - 1, k] + 0.5, (gains, k, s, kept[s - 1, k])
