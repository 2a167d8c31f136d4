"""The Effort knobs (motionlab.laban.effort._edit) on synthetic takes."""

from __future__ import annotations

import time

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import contact, synthetic
from motionlab.kinematics import forward_kinematics
from motionlab.laban.effort import DescriptorPrior, edit_effort, prepare
from motionlab.laban.effort._warp import resample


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
    m = synthetic.phrase("walk", seed=7)
    out, _ = edit_effort(m, prior, weight=1.0, feet="contact")
    legs = contact.find_legs(m.skeleton)
    frames = np.linspace(0, m.n_frames - 1, out.n_frames) if out.n_frames != m.n_frames else None
    ref = m if frames is None else resample(m, frames)
    planted = contact.detect_contacts(ref, legs)
    a = forward_kinematics(ref.skeleton.parents, ref.rotations, ref.translations)[0]
    b = forward_kinematics(out.skeleton.parents, out.rotations, out.translations)[0]
    if frames is None:
        for k, g in enumerate(legs):
            gap = np.linalg.norm(a[:, g.ankle] - b[:, g.ankle], axis=-1)[planted[:, k]]
            assert gap.max() <= 1.0  # cm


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
