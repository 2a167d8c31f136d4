"""The deformable spine on a source BVH's own rig (pipeline.deformable_on_rig), on real rigs.

CMU cgspeed (Hips, LowerBack, Spine, Spine1, Neck, Neck1, Head) and Character Creator (whose
waist hangs from CC_Base_Hip beside CC_Base_Pelvis) BVH files from MOTION_DATA_DIR; the test
skips (or fails in CI) without them.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab.io import read_bvh, write_bvh
from motionlab.kinematics import Motion, forward_kinematics
from motionlab.spine import pipeline
from tests.conftest import data_files

pytestmark = pytest.mark.data

FILES = {
    "cmu": ("cmu-mocap/bvh-cgspeed/*.bvh", "Spine1", "Head", ("LeftUpLeg", "RightFoot")),
    "cc": ("cmu-mocap/bvh-iclone-ccrig/*.bvh", "CC_Base_Spine02", "CC_Base_Head",
           ("CC_Base_L_Thigh", "CC_Base_R_Foot")),
}  # fmt: skip


def _first_seconds(pattern: str, motion_data_dir) -> Motion:
    """The first 240 frames of the first file matching ``pattern``."""
    files = data_files(pattern)
    if not files:
        pytest.fail(f"no {pattern} under {motion_data_dir}")
    full = read_bvh(files[0])
    return Motion(full.skeleton, full.frame_time, full.rotations[:240], full.translations[:240])


@pytest.mark.parametrize("rig", sorted(FILES))
def test_the_spine_rides_a_real_rig_neutral_exactly_and_exaggerated_on_the_trunk_only(
    rig: str, motion_data_dir
) -> None:
    pattern, thorax, head, legs = FILES[rig]
    m = _first_seconds(pattern, motion_data_dir)
    data = pipeline.spine_data_from_bvh(m)
    p0, w0 = forward_kinematics(m.skeleton.parents, m.rotations, m.translations)
    neutral = pipeline.deformable_on_rig(data, m)
    p1, _ = forward_kinematics(neutral.skeleton.parents, neutral.rotations, neutral.translations)
    assert_allclose(p1, p0, atol=1e-9)  # its own spine at c = 1/2 is the take
    wide = pipeline.deformable_on_rig(data.with_knob(1.5, "stable"), m)
    p2, w2 = forward_kinematics(wide.skeleton.parents, wide.rotations, wide.translations)
    names = m.skeleton.names
    std = pipeline.deformable_motion(data.with_knob(1.5, "stable"))
    ps, _ = forward_kinematics(std.skeleton.parents, std.rotations, std.translations)
    for joint, std_joint in ((thorax, "THORAX"), (head, "HEAD")):
        assert_allclose(p2[:, names.index(joint)], ps[:, std.skeleton.index(std_joint)], atol=1e-9)
    assert np.abs(p2[:, names.index(thorax)] - p0[:, names.index(thorax)]).max() > 0.1
    for joint in legs:
        assert_allclose(p2[:, names.index(joint)], p0[:, names.index(joint)], atol=1e-9)
    assert rot.distance(w2, w0).max() < 1e-9
    back = read_bvh(write_bvh(wide))
    pb, _ = forward_kinematics(back.skeleton.parents, back.rotations, back.translations)
    assert back.skeleton.names == names
    assert_allclose(pb, p2, atol=1e-5)


@pytest.mark.parametrize("rig", sorted(FILES))
def test_limb_exaggeration_rides_a_real_rig_as_it_turns_the_standard_limbs(
    rig: str, motion_data_dir
) -> None:
    """With ``limbs`` each mapped limb joint of the rig takes the exaggerated standard limb's
    world rotation (the standard body takes its world rotations from the rig), the joints in
    between (twist bones, fingers) follow with their own local rotations, the trunk is the
    limb-free result, and the neutral knob still returns the take."""
    pattern, thorax, head, _ = FILES[rig]
    m = _first_seconds(pattern, motion_data_dir)
    data = pipeline.spine_data_from_bvh(m)
    names = m.skeleton.names
    p0, _ = forward_kinematics(m.skeleton.parents, m.rotations, m.translations)
    neutral = pipeline.deformable_on_rig(data.with_knob(0.5, "stable", limbs=True), m)
    pn, _ = forward_kinematics(neutral.skeleton.parents, neutral.rotations, neutral.translations)
    assert_allclose(pn, p0, atol=1e-6)

    wide = data.with_knob(1.5, "stable", limbs=True)
    plain = pipeline.deformable_on_rig(data.with_knob(1.5, "stable"), m)
    out = pipeline.deformable_on_rig(wide, m)
    p_plain, _ = forward_kinematics(plain.skeleton.parents, plain.rotations, plain.translations)
    p_out, w_out = forward_kinematics(out.skeleton.parents, out.rotations, out.translations)
    body = wide.body()
    _, w_body = forward_kinematics(body.skeleton.parents, body.rotations, body.translations)
    mapping = pipeline.detect_rig(m.skeleton)
    table = pipeline.RIG_MAPPINGS[mapping].joints
    limb_joints = [pipeline.STANDARD_JOINTS[j] for j in pipeline.LIMB_JOINTS]
    for std_name in limb_joints:
        k, j = names.index(table[std_name]), pipeline.STANDARD_JOINTS.index(std_name)
        assert rot.distance(w_out[:, k], w_body[:, j]).max() < 1e-6, std_name
    for joint in (thorax, head):  # the trunk is the limb-free deformation
        assert_allclose(p_out[:, names.index(joint)], p_plain[:, names.index(joint)], atol=1e-9)
    # The hands and feet, whose chains move with this take's spine, swing wider.
    moved = np.linalg.norm(p_out - p_plain, axis=-1).max(axis=0)
    size = pipeline.trunk_size(pipeline.to_standard(m))
    for end in ("LEFT_HAND", "RIGHT_HAND", "LEFT_FOOT", "RIGHT_FOOT"):
        assert moved[names.index(table[end])] > 0.2 * size, (end, moved[names.index(table[end])])
    back = read_bvh(write_bvh(out))
    pb, _ = forward_kinematics(back.skeleton.parents, back.rotations, back.translations)
    assert_allclose(pb, p_out, atol=1e-5)
