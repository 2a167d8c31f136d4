"""The Effort knobs (motionlab.laban.effort._edit) on synthetic takes."""

from __future__ import annotations

import time

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import contact, synthetic
from motionlab import rotations as rot
from motionlab.kinematics import forward_kinematics
from motionlab.laban.effort import DescriptorPrior, edit_effort, prepare, synthetic_effort_takes


@pytest.fixture(scope="module")
def prior():
    ref = [synthetic.phrase(n, intensity=i, seed=s) for n in ("reach", "punch", "walk")
           for i, s in ((0.6, 1), (1.0, 2), (1.4, 3))]  # fmt: skip
    return DescriptorPrior().fit(ref)


def bone_lengths(m):
    pos = forward_kinematics(m.skeleton.parents, m.rotations, m.translations)[0]
    kids = [j for j in range(m.n_joints) if m.skeleton.parents[j] > 0]
    return np.linalg.norm(pos[:, kids] - pos[:, m.skeleton.parents[kids]], axis=-1)


def test_zero_knobs_give_back_the_take(prior):
    m = synthetic.phrase("punch", seed=5)
    out, report = edit_effort(m, prior)
    assert report["converged"] and report["iterations"] == 0
    assert out.n_frames == m.n_frames
    dots = np.abs(np.einsum("tjk,tjk->tj", out.rotations, m.rotations))
    assert dots.min() > 1 - 1e-9


def test_a_sudden_knob_reads_more_sudden_keeps_bones_and_rotations_continuous(prior):
    m = synthetic.phrase("walk", seed=6)
    out, report = edit_effort(m, prior, time=1.0)
    assert report["predicted"]["after"]["time"] > report["predicted"]["before"]["time"]
    lo, hi = report["edit"]["rate_range"]
    assert 0.5 <= lo <= hi <= 2.0
    assert all(1 / 3 - 1e-12 <= g <= 3 + 1e-12 for row in report["edit"]["band_gains"].values()
               for g in row)  # fmt: skip
    assert np.abs(bone_lengths(out) - bone_lengths(m)[:1]).max() < 1e-9
    assert np.isfinite(out.rotations).all()
    assert (np.einsum("tjk,tjk->tj", out.rotations[1:], out.rotations[:-1]) >= 0).all()


def test_contact_mode_keeps_planted_feet_on_the_take_s_footprints(prior):
    """On the frames the source plants (mapped through the edit's time warp), each edited
    ankle stays within 1 cm of the source's ankle there, for edits with and without a warp."""
    m = synthetic.phrase("reach", seed=7)  # standing: both feet planted (the walk glides)
    legs = contact.find_legs(m.skeleton)
    src = forward_kinematics(m.skeleton.parents, m.rotations, m.translations)[0]
    planted = contact.detect_contacts(m, legs, positions=src)
    assert planted.any(axis=0).all()
    editor = prepare(m, prior, feet="contact")
    for params in ({"amp_legs": 1.0}, {"amp_legs": -1.0, "tempo": 0.4, "contrast": 0.2}):
        out = editor.apply_physical(params)
        frames = editor.clock(params)
        frames = np.arange(m.n_frames, dtype=float) if frames is None else frames
        assert frames.shape == (out.n_frames,)
        near = np.clip(np.rint(frames).astype(int), 0, m.n_frames - 1)
        b = forward_kinematics(out.skeleton.parents, out.rotations, out.translations)[0]
        for k, g in enumerate(legs):
            foot = np.stack([np.interp(frames, np.arange(m.n_frames), src[:, g.ankle, c])
                             for c in range(3)], axis=-1)  # fmt: skip
            on = planted[near, k]
            gap = np.linalg.norm(b[on, g.ankle] - foot[on], axis=-1)
            assert gap.max() <= 1.0, (params, g.side, gap.max())  # cm
    # Without the lock the same leg edit does move the planted feet (the test can fail).
    free = prepare(m, prior, feet="free").apply_physical({"amp_legs": 1.0})
    c = forward_kinematics(free.skeleton.parents, free.rotations, free.translations)[0]
    g = legs[0]
    assert (
        np.linalg.norm(c[planted[:, 0], g.ankle] - src[planted[:, 0], g.ankle], axis=-1).max()
        > 1e-3
    )


def test_a_region_edit_leaves_the_other_joints_alone(prior):
    m = synthetic.phrase("reach", seed=8)
    editor = prepare(m, prior, region="right_arm", feet="free")
    out, _ = editor.solve({"weight": 1.0})
    arm = set(editor.bmap.region_joints("right_arm").tolist())
    others = [j for j in range(m.n_joints) if j not in arm]
    assert_allclose(out.rotations[:, others], m.rotations[:, others], atol=1e-12)


def test_knobs_out_of_range_or_unknown_are_refused(prior):
    editor = prepare(synthetic.phrase("reach", seconds=2.0), prior)
    with pytest.raises(ValueError, match=r"\[-2, 2\]"):
        editor.solve({"time": 2.5})
    with pytest.raises(ValueError, match="unknown Effort factors"):
        editor.solve({"grace": 1.0})
    with pytest.raises(ValueError, match="feet"):
        prepare(synthetic.phrase("reach", seconds=2.0), prior, feet="glued")


def test_the_preview_of_a_1000_frame_take_takes_well_under_150_ms(prior):
    m = synthetic.phrase("walk", seconds=1000 / 30, seed=9)
    editor = prepare(m, prior)
    times = []
    for k in (-1.0, -0.5, 0.5, 1.0, 1.5, -1.5, 0.25):
        t0 = time.perf_counter()
        result = editor.preview({"time": k, "weight": -k / 2})
        times.append(time.perf_counter() - t0)
        assert result.positions.shape[1:] == (m.n_joints, 3)
    print("preview median ms", 1000 * float(np.median(times)))
    assert np.median(times) < 0.150


@pytest.fixture(scope="module")
def synthetic_editor():
    motions, _, _, _ = synthetic_effort_takes(8, seconds=3.0, seed=3)
    model = DescriptorPrior().fit(motions)
    return motions[0], model, prepare(motions[0], model)


def test_the_solve_moves_a_turned_factor_on_a_synthetic_take_and_holds_the_others(
    synthetic_editor,
):
    """The first Levenberg-Marquardt step used to be huge and every trial was rejected: the
    solve returned the take unchanged (parameters all 0)."""
    _, _, editor = synthetic_editor
    for factor in ("space", "weight"):
        _, report = editor.solve({factor: 1.0})
        p = report["predicted"]
        unit = report["knob_unit"]
        moved = {f: (p["after"][f] - p["before"][f]) / unit[f] for f in p["after"]}
        # In knob units (1 asked). Measured 0.22 (space) and 0.29 (weight): on the jittery
        # synthetic humanoid every edit that moves a factor also moves Time and Flow, which
        # the solve holds, so it undershoots; it used to return the take unchanged.
        assert moved[factor] >= 0.15, moved
        assert all(abs(moved[f]) <= moved[factor] / 3 for f in moved if f != factor), moved
        assert any(abs(v) > 1e-3 for v in report["edit"]["parameters"].values())


def test_the_solve_is_deterministic(synthetic_editor):
    motion, model, editor = synthetic_editor
    a, ra = editor.solve({"space": 0.5, "flow": -1.0})
    b, rb = prepare(motion, model).solve({"space": 0.5, "flow": -1.0})
    assert ra["edit"]["parameters"] == rb["edit"]["parameters"]
    assert ra["predicted"] == rb["predicted"]
    assert np.array_equal(a.rotations, b.rotations)


def test_the_time_warp_keeps_the_take_s_last_frame(prior):
    """A faster clock used to drop the source's last frame as soon as the rate rose above 1:
    a step in every take-level descriptor for an edit of 1e-7."""
    m = synthetic.phrase("punch", seed=4)
    editor = prepare(m, prior, feet="free")
    for tempo in (1e-7, 0.3, -0.3):
        frames = editor.clock({"tempo": tempo})
        assert frames[0] == 0.0 and frames[-1] == m.n_frames - 1
    tiny = editor.apply_physical({"tempo": 1e-7}, feet=False)
    assert tiny.n_frames == m.n_frames
    assert_allclose(editor.factor_values(tiny), editor.before, atol=1e-4)


def test_the_editors_foot_lock_is_lock_feet_except_that_a_straight_leg_stays_straight():
    """SYNTHETIC walk: contact.FootLock (what the editor locks every candidate with) gives
    lock_feet's result where the legs are bent; where a leg is straight and its goal a
    micrometre further out, lock_feet lowers the body and bends the knee, FootLock leaves
    both as they are."""
    walk = synthetic.phrase("walk", seconds=2.0, seed=3)
    sk = walk.skeleton
    legs = contact.find_legs(sk)
    ankles = [g.ankle for g in legs]
    # Knees held bent by 45 degrees: every goal below is well within reach.
    bent_q = walk.rotations.copy()
    bend = rot.from_axis_angle(np.array([1.0, 0.0, 0.0]), np.radians(45.0))
    for g in legs:
        bent_q[:, g.knee] = bend
    from motionlab.kinematics import Motion

    bent = Motion(sk, walk.frame_time, bent_q, walk.translations)
    pos, wrot = forward_kinematics(sk.parents, bent.rotations, bent.translations)
    planted = np.zeros((walk.n_frames, len(legs)), dtype=bool)
    planted[10:25, 0] = planted[35:50, 1] = True
    goals = pos[:, ankles] + np.array([1.0, 0.0, 0.5])  # each planted foot put 1.1 cm away
    lock = contact.FootLock(sk, legs)
    q, t, report = lock.lock(bent.rotations, bent.translations, pos, wrot, planted, goals,
                             blend=3, floor=None, toe_floor=None)  # fmt: skip
    ref, ref_report = contact.lock_feet(bent, legs, planted, goals, blend_frames=3)
    assert ref_report["max_drop"] == 0.0 and report["frames"] == ref_report["frames"] > 0
    assert_allclose(q, ref.rotations, atol=1e-12)
    assert_allclose(t, ref.translations, atol=1e-12)
    reached = forward_kinematics(sk.parents, q, t)[0][:, ankles]
    assert np.linalg.norm(reached - goals, axis=-1)[planted].max() < 1e-6
    # Straight legs (hips and knees at identity), planted, goals 1 micrometre to the side.
    r = walk.rotations.copy()
    r[:, [g.hip for g in legs] + [g.knee for g in legs]] = np.array([1.0, 0.0, 0.0, 0.0])
    straight_pos, straight_wrot = forward_kinematics(sk.parents, r, walk.translations)
    down = straight_pos[:, ankles] + np.array([1e-4, 0.0, 0.0])
    always = np.ones((walk.n_frames, len(legs)), dtype=bool)
    q2, _, rep2 = lock.lock(r, walk.translations, straight_pos, straight_wrot, always, down,
                             blend=3, floor=None, toe_floor=None)  # fmt: skip
    knees = [g.knee for g in legs]
    straight = Motion(sk, walk.frame_time, r, walk.translations)
    ref2, rep3 = contact.lock_feet(straight, legs, always, down, blend_frames=3)

    def knee_bend(q):
        return 2 * np.arccos(np.clip(np.abs(q[:, knees, 0]), 0.0, 1.0)).max()

    # For a micrometre's correction lock_feet lowers the straight-legged stance by 0.85 mm and
    # bends its knees by 5 degrees; FootLock moves neither by a hundredth of that.
    assert rep3["max_drop"] > 0.05 and knee_bend(ref2.rotations) > 0.01
    assert rep2["max_drop"] < 0.01 * rep3["max_drop"]
    assert knee_bend(q2) < 0.01 * knee_bend(ref2.rotations)
