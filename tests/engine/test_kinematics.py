"""Specification of motionlab.kinematics: skeletons, motions, chains (dissertation 5.2, 8.1.2)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from motionlab import kinematics as kin
from motionlab import rotations as rot
from motionlab.kinematics import Motion, Skeleton
from tests.conftest import data_files

ROT3 = ("Zrotation", "Xrotation", "Yrotation")
POS_ROT = ("Xposition", "Yposition", "Zposition", *ROT3)


def arm_skeleton() -> Skeleton:
    """shoulder -> elbow -> wrist, bones of length 2 and 1 along +X, one End Site."""
    return Skeleton(
        names=("shoulder", "elbow", "wrist"),
        parents=np.array([-1, 0, 1]),
        offsets=np.array([[0.0, 0, 0], [2.0, 0, 0], [1.0, 0, 0]]),
        channels=(POS_ROT, ROT3, ROT3),
        end_sites=np.array([[0.5, 0, 0]]),
        end_site_parents=np.array([2]),
    )


def still_motion(skeleton: Skeleton, rotations: np.ndarray, root_pos=(0.0, 0.0, 0.0)) -> Motion:
    T = rotations.shape[0]
    trans = np.broadcast_to(skeleton.offsets, (T, skeleton.n_joints, 3)).copy()
    trans[:, 0] = root_pos
    return Motion(skeleton, 1 / 30, rotations, trans)


def random_motion(T: int = 40, seed: int = 0) -> Motion:
    rng = np.random.default_rng(seed)
    J = 17
    sk = kin.standard_skeleton(rng.normal(size=(J, 3)), rng.normal(size=(5, 3)))
    rots = rot.exp(rng.normal(scale=0.4, size=(T, J, 3)))
    trans = np.broadcast_to(sk.offsets, (T, J, 3)).copy()
    trans[:, 0] = rng.normal(scale=100, size=(T, 3))
    return Motion(sk, 1 / 60, rots, trans)


# --------------------------------------------------------------------------------- Skeleton


def test_skeleton_exposes_roots_children_and_name_lookup():
    sk = arm_skeleton()
    assert sk.n_joints == 3
    assert sk.roots == (0,)
    assert sk.children(0) == (1,)
    assert sk.children(2) == ()
    assert sk.index("wrist") == 2
    with pytest.raises(ValueError, match="no joint named"):
        sk.index("knee")


def test_skeleton_arrays_are_read_only_so_skeletons_can_be_shared():
    sk = arm_skeleton()
    with pytest.raises(ValueError):
        sk.offsets[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"names": ("a", "a", "b")}, "unique"),
        ({"parents": np.array([-1, 2, 1])}, "topological"),
        ({"parents": np.array([-1, 0])}, "shape"),
        ({"offsets": np.zeros((3, 2))}, "shape"),
        ({"channels": (POS_ROT, ROT3)}, "one entry per joint"),
        ({"channels": (POS_ROT, ("Wrotation",), ROT3)}, "invalid channels"),
        ({"end_site_parents": np.array([7])}, "valid joint"),
    ],
)
def test_skeleton_rejects_inconsistent_definitions(kwargs, message):
    base = {
        "names": ("shoulder", "elbow", "wrist"),
        "parents": np.array([-1, 0, 1]),
        "offsets": np.zeros((3, 3)),
        "channels": (POS_ROT, ROT3, ROT3),
        "end_sites": np.zeros((1, 3)),
        "end_site_parents": np.array([2]),
    }
    with pytest.raises(ValueError, match=message):
        Skeleton(**{**base, **kwargs})


# ----------------------------------------------------------------------------------- Motion


def test_motion_reports_frames_joints_and_rate():
    m = still_motion(arm_skeleton(), rot.identity((10, 3)))
    assert (m.n_frames, m.n_joints) == (10, 3)
    assert m.fps == pytest.approx(30.0)
    assert m.duration == pytest.approx(10 / 30)


@pytest.mark.parametrize(
    ("rotations", "translations", "frame_time", "message"),
    [
        (np.zeros((4, 3, 3)), np.zeros((4, 3, 3)), 0.1, "rotations must have shape"),
        (rot.identity((4, 3)), np.zeros((5, 3, 3)), 0.1, "translations must have shape"),
        (rot.identity((4, 3)), np.zeros((4, 3, 3)), 0.0, "frame_time"),
        (2 * rot.identity((4, 3)), np.zeros((4, 3, 3)), 0.1, "unit"),
        (rot.identity((4, 3)), np.full((4, 3, 3), np.nan), 0.1, "finite"),
    ],
)
def test_motion_rejects_bad_arrays(rotations, translations, frame_time, message):
    with pytest.raises(ValueError, match=message):
        Motion(arm_skeleton(), frame_time, rotations, translations)


# ------------------------------------------------------------------------ forward kinematics


def test_fk_of_the_rest_pose_stacks_the_offsets():
    m = still_motion(arm_skeleton(), rot.identity((1, 3)), root_pos=(1.0, 2.0, 3.0))
    pos = kin.motion_world_positions(m, include_end_sites=True)
    assert_allclose(pos[0], [[1, 2, 3], [3, 2, 3], [4, 2, 3], [4.5, 2, 3]])


def test_fk_bends_the_chain_with_each_parent_rotation():
    # Shoulder turns 90 degrees about Z (upper arm now along +Y); elbow turns another 90 about Z
    # (forearm along -X); the wrist's own rotation moves only the End Site.
    qz90 = rot.from_axis_angle([0, 0, 1], np.pi / 2)
    qx90 = rot.from_axis_angle([1, 0, 0], np.pi / 2)
    rots = np.stack([qz90, qz90, qx90])[None]
    m = still_motion(arm_skeleton(), rots)
    pos, wrot = kin.forward_kinematics(m.skeleton.parents, m.rotations, m.translations)
    assert_allclose(pos[0], [[0, 0, 0], [0, 2, 0], [-1, 2, 0]], atol=1e-15)
    assert_allclose(wrot[0, 2], rot.multiply(rot.multiply(qz90, qz90), qx90), atol=1e-15)
    ends = kin.motion_world_positions(m, include_end_sites=True)[0, 3]
    assert_allclose(ends, [-1.5, 2, 0], atol=1e-15)


def test_fk_places_every_root_at_its_translation():
    sk = Skeleton(
        names=("a", "a_child", "b"),
        parents=np.array([-1, 0, -1]),
        offsets=np.array([[0.0, 0, 0], [0, 1, 0], [5, 0, 0]]),
        channels=(POS_ROT, ROT3, POS_ROT),
    )
    rots = rot.identity((2, 3))
    rots[1, 0] = rot.from_axis_angle([1, 0, 0], np.pi)
    trans = np.array([[[0, 0, 0], [0, 1, 0], [5, 0, 0]], [[1, 1, 1], [0, 1, 0], [7, 7, 7]]], float)
    pos, _ = kin.forward_kinematics(sk.parents, rots, trans)
    assert_allclose(pos[1], [[1, 1, 1], [1, 0, 1], [7, 7, 7]], atol=1e-15)


def test_fk_broadcasts_a_single_pose_and_matches_a_per_joint_reference():
    m = random_motion(T=5000, seed=1)
    pos, wrot = kin.forward_kinematics(m.skeleton.parents, m.rotations, m.translations)
    G = kin.local_to_global(m.skeleton.parents, m.rotations)
    assert_allclose(wrot, G, atol=1e-14)
    ref = np.empty_like(pos)
    for j, p in enumerate(m.skeleton.parents):
        ref[:, j] = (
            m.translations[:, j] if p < 0 else ref[:, p] + rot.rotate(G[:, p], m.translations[:, j])
        )
    assert_allclose(pos, ref, atol=1e-10)
    one_pos, one_rot = kin.forward_kinematics(m.skeleton.parents, m.rotations[7], m.translations[7])
    assert one_pos.shape == (17, 3) and one_rot.shape == (17, 4)
    assert_allclose(one_pos, pos[7], atol=1e-12)


def test_fk_rejects_arrays_that_do_not_match_the_parents():
    with pytest.raises(ValueError, match="shape"):
        kin.forward_kinematics([-1, 0], rot.identity((4, 3)), np.zeros((4, 2, 3)))
    with pytest.raises(ValueError, match="topological"):
        kin.forward_kinematics([1, -1], rot.identity((4, 2)), np.zeros((4, 2, 3)))


def test_local_and_global_rotations_convert_both_ways():
    m = random_motion(seed=2)
    G = kin.local_to_global(m.skeleton.parents, m.rotations)
    assert_allclose(kin.global_to_local(m.skeleton.parents, G), m.rotations, atol=1e-12)
    # 5.2: a foot's world rotation is the product down its chain.
    chain = [0, 14, 15, 16]
    expected = m.rotations[:, chain[0]]
    for j in chain[1:]:
        expected = rot.multiply(expected, m.rotations[:, j])
    assert_allclose(G[:, 16], expected, atol=1e-12)


def test_fk_keeps_bone_lengths_constant_the_rigid_body_assumption():
    m = random_motion(seed=3)
    pos = kin.motion_world_positions(m)
    p = m.skeleton.parents
    lengths = np.linalg.norm(pos[:, 1:] - pos[:, p[1:]], axis=-1)
    assert_allclose(
        lengths, np.broadcast_to(np.linalg.norm(m.skeleton.offsets[1:], axis=-1), lengths.shape)
    )


# ---------------------------------------------------------------- real BVH files (third party)


def _raw_bvh(path: Path):
    """An independent, minimal BVH reading: hierarchy + raw channel values."""
    names, parents, offsets, channels = [], [], [], []
    stack: list[int] = []
    pending = -1
    lines = path.read_text().splitlines()
    i = 0
    while not lines[i].strip().startswith("MOTION"):
        tok = lines[i].split()
        if tok and tok[0] in ("ROOT", "JOINT"):
            names.append(tok[1])
            parents.append(stack[-1] if stack else -1)
            pending = len(names) - 1
            channels.append([])
        elif tok and tok[0] == "End":
            pending = -2
        elif tok and tok[0] == "{":
            stack.append(pending)
        elif tok and tok[0] == "}":
            stack.pop()
        elif tok and tok[0] == "OFFSET" and pending >= 0 and len(offsets) < len(names):
            offsets.append([float(x) for x in tok[1:4]])
        elif tok and tok[0] == "CHANNELS":
            channels[pending] = tok[2:]
        i += 1
    values = np.array([[float(x) for x in ln.split()] for ln in lines[i + 3 :] if ln.strip()])
    return names, parents, np.array(offsets), channels, values


def _scipy_fk(path: Path, n_frames: int) -> np.ndarray:
    names, parents, offsets, channels, values = _raw_bvh(path)
    values = values[:n_frames]
    T = values.shape[0]
    col = 0
    world_R, world_p = [], []
    for j in range(len(names)):
        local_t = np.broadcast_to(offsets[j], (T, 3)).copy()
        R = np.broadcast_to(np.eye(3), (T, 3, 3))
        rot_axes, rot_cols = "", []
        for c in channels[j]:
            if c.endswith("position"):
                local_t[:, "XYZ".index(c[0])] = values[:, col]
            else:
                rot_axes += c[0]
                rot_cols.append(col)
            col += 1
        if rot_axes:
            R = Rotation.from_euler(rot_axes, values[:, rot_cols], degrees=True).as_matrix()
        p = parents[j]
        if p < 0:
            world_R.append(R)
            world_p.append(local_t)
        else:
            world_R.append(world_R[p] @ R)
            world_p.append(world_p[p] + np.einsum("tij,tj->ti", world_R[p], local_t))
    return np.stack(world_p, axis=1)


REAL_FILES = (
    data_files("cmu-mocap/bvh-cgspeed/*.bvh")[:2]
    + data_files("cmu-mocap/bvh-iclone-ccrig/*.bvh")[:2]
    + data_files("bandai-namco-motiondataset-1/data/*.bvh")[:2]
)
REAL_PARAMS = REAL_FILES or [None]  # None: the fixture below skips (or fails under CI)
RIG_OF = {"bvh-cgspeed": "cmu", "bvh-iclone-ccrig": "character-creator", "data": "bandai-namco"}


def _ids(p):
    return "absent" if p is None else p.name


@pytest.mark.data
@pytest.mark.parametrize("path", REAL_PARAMS, ids=_ids)
def test_fk_of_real_bvh_files_matches_scipy_composed_along_the_chain(path, motion_data_dir):
    from motionlab.io import read_bvh

    m = read_bvh(path)
    n = min(m.n_frames, 300)
    expected = _scipy_fk(path, n)
    got = kin.motion_world_positions(m)[:n]
    bone = np.linalg.norm(m.skeleton.offsets, axis=-1).max()
    assert_allclose(got, expected, atol=1e-6 * bone)


@pytest.mark.data
@pytest.mark.parametrize("path", REAL_PARAMS, ids=_ids)
def test_real_rigs_are_detected_and_reduced_to_the_17_joint_skeleton(path, motion_data_dir):
    from motionlab.io import read_bvh

    m = read_bvh(path)
    rig = kin.detect_rig(m.skeleton)
    assert rig == RIG_OF[path.parent.name]
    mapping = kin.RIG_MAPPINGS[rig]
    std = kin.reduce_to_standard(m)
    assert std.skeleton.names == kin.STANDARD_JOINTS
    assert std.n_frames == m.n_frames and std.frame_time == m.frame_time
    src = [m.skeleton.index(mapping.joints[n]) for n in kin.STANDARD_JOINTS]
    src_pos, src_rot = kin.forward_kinematics(m.skeleton.parents, m.rotations, m.translations)
    std_pos, std_rot = kin.forward_kinematics(std.skeleton.parents, std.rotations, std.translations)
    # World rotations are carried over exactly; the pelvis is where the source pelvis is.
    same = rot.distance(std_rot, src_rot[:, src])
    assert same.max() < 1e-9
    scale = np.linalg.norm(m.skeleton.offsets, axis=-1).max()
    assert_allclose(std_pos[:, 0], src_pos[:, src[0]], atol=1e-9 * scale)
    # Limbs have no skipped joints between humerus and hand or femur and foot, so their shape
    # is reproduced exactly; only the folded spine and neck are approximated.
    for top, bottom in [(4, 6), (8, 10), (11, 13), (14, 16)]:
        assert_allclose(
            std_pos[:, bottom] - std_pos[:, top],
            src_pos[:, src[bottom]] - src_pos[:, src[top]],
            atol=1e-6 * scale,
        )
    # The standard rest pose is the source rest pose at the mapped joints.
    rest = kin.rest_positions(m.skeleton)[src]
    assert_allclose(
        kin.rest_positions(std.skeleton),
        rest - rest[0] + std.skeleton.offsets[0],
        atol=1e-9 * scale,
    )


# ------------------------------------------------------------------------ standard skeleton


def test_the_standard_skeleton_has_17_joints_and_5_chains_from_the_pelvis():
    sk = kin.standard_skeleton()
    assert sk.n_joints == 17
    assert sk.roots == (0,)
    assert len(kin.STANDARD_CHAINS) == 5
    for chain in kin.STANDARD_CHAINS:
        assert chain[0] == "PELVIS"
        assert chain[-1] in kin.STANDARD_ENDS
        joints = [sk.index(n) for n in chain[:-1]]
        for parent, child in itertools.pairwise(joints):
            assert sk.parents[child] == parent
        end = kin.STANDARD_ENDS.index(chain[-1])
        assert kin.STANDARD_END_PARENTS[end] == joints[-1]
    covered = {n for c in kin.STANDARD_CHAINS for n in c[:-1]}
    assert covered == set(kin.STANDARD_JOINTS)


def test_unknown_rigs_are_not_detected():
    assert kin.detect_rig(arm_skeleton()) is None
    assert kin.detect_rig(kin.standard_skeleton()) == "standard"


def _toy_rig_with_a_skipped_spine_joint() -> tuple[Motion, kin.RigMapping]:
    """A 19-joint rig: the standard joints plus an extra spine and a finger, names prefixed."""
    std = kin.standard_skeleton(np.random.default_rng(4).normal(size=(17, 3)))
    names = ["src_" + n for n in kin.STANDARD_JOINTS]
    parents = list(kin.STANDARD_PARENTS)
    offsets = list(std.offsets)
    # insert "src_SPINE" between PELVIS and THORAX: appended, then THORAX re-parented to it.
    names.append("src_SPINE")
    parents.append(0)
    offsets.append(0.5 * std.offsets[1])
    order = [0, 17, *range(1, 17)]  # keep topological order
    new_index = {old: new for new, old in enumerate(order)}
    names = [names[o] for o in order]
    offs = [offsets[o] for o in order]
    offs[new_index[1]] = 0.5 * std.offsets[1]
    par = []
    for o in order:
        p = parents[o]
        if o == 1:
            p = 17
        par.append(-1 if p < 0 else new_index[p])
    channels = tuple(POS_ROT if p < 0 else ROT3 for p in par)
    sk = Skeleton(tuple(names), np.array(par), np.array(offs), channels)
    T = 12
    rng = np.random.default_rng(5)
    rots = rot.exp(rng.normal(scale=0.3, size=(T, 18, 3)))
    rots[:, new_index[17]] = rot.IDENTITY  # the skipped joint does not bend
    trans = np.broadcast_to(sk.offsets, (T, 18, 3)).copy()
    trans[:, 0] = rng.normal(size=(T, 3))
    mapping = kin.RigMapping(
        name="toy",
        joints={n: "src_" + n for n in kin.STANDARD_JOINTS},
        ends={
            e: "src_" + kin.STANDARD_JOINTS[p]
            for e, p in zip(kin.STANDARD_ENDS, kin.STANDARD_END_PARENTS, strict=True)
        },
    )
    return Motion(sk, 0.01, rots, trans), mapping


def test_reducing_a_rig_whose_skipped_joints_stay_straight_reproduces_its_positions():
    m, mapping = _toy_rig_with_a_skipped_spine_joint()
    std = kin.reduce_to_standard(m, mapping)
    src = [m.skeleton.index(mapping.joints[n]) for n in kin.STANDARD_JOINTS]
    assert_allclose(
        kin.motion_world_positions(std), kin.motion_world_positions(m)[:, src], atol=1e-12
    )
    with pytest.raises(ValueError, match="unknown rig"):
        kin.reduce_to_standard(m)


def test_a_rig_mapping_must_name_every_standard_joint():
    with pytest.raises(ValueError, match="lacks standard joints"):
        kin.RigMapping(name="bad", joints={"PELVIS": "Hips"}, ends={})


# ------------------------------------------------------------------- root normalisation 8.1.2


def _facing_motion(seed: int) -> Motion:
    return random_motion(T=30, seed=seed)


def test_normalize_root_centres_the_body_and_turns_it_to_face_plus_z():
    m = _facing_motion(6)
    norm, removed = kin.normalize_root(m)
    assert isinstance(norm, Motion)
    pos = kin.motion_world_positions(norm)
    assert_allclose(pos[:, 0], 0.0, atol=1e-9)
    across = pos[:, 11] - pos[:, 14]
    assert_allclose(across[:, 2], 0.0, atol=1e-9)
    assert np.all(across[:, 0] > 0)
    assert removed.translation.shape == (30, 3) and removed.yaw.shape == (30,)
    assert_allclose(removed.translation, kin.motion_world_positions(m)[:, 0])
    # Only the root changes: every local rotation below it is untouched.
    assert_allclose(norm.rotations[:, 1:], m.rotations[:, 1:])


def test_normalize_then_denormalize_root_gives_back_the_motion_exactly():
    m = _facing_motion(7)
    norm, removed = kin.normalize_root(m)
    back = kin.denormalize_root(norm, removed)
    assert isinstance(back, Motion)
    assert_allclose(back.rotations, m.rotations, atol=1e-12)
    assert_allclose(back.translations, m.translations, atol=1e-9)
    assert_allclose(kin.motion_world_positions(back), kin.motion_world_positions(m), atol=1e-9)


def test_normalize_root_works_on_bare_positions_and_round_trips():
    pos = kin.motion_world_positions(_facing_motion(8))
    norm, removed = kin.normalize_root(pos, across=(11, 14), center=0)
    assert_allclose(
        norm, kin.motion_world_positions(kin.normalize_root(_facing_motion(8))[0]), atol=1e-9
    )
    assert_allclose(kin.denormalize_root(norm, removed), pos, atol=1e-9)
    with pytest.raises(ValueError, match="needs a Motion"):
        kin.normalize_root(pos)


def test_normalized_data_is_invariant_to_where_the_take_was_recorded_and_its_heading():
    m = _facing_motion(9)
    turn = rot.from_axis_angle([0, 1, 0], 1.234)
    moved_t = m.translations.copy()
    moved_r = m.rotations.copy()
    moved_t[:, 0] = rot.rotate(turn, m.translations[:, 0]) + np.array([10.0, 0.0, -4.0])
    moved_r[:, 0] = rot.multiply(turn, m.rotations[:, 0])
    moved = Motion(m.skeleton, m.frame_time, moved_r, moved_t)
    a, ra = kin.normalize_root(m)
    b, rb = kin.normalize_root(moved)
    assert_allclose(kin.motion_world_positions(a), kin.motion_world_positions(b), atol=1e-9)
    assert_allclose(np.angle(np.exp(1j * (rb.yaw - ra.yaw))), 1.234, atol=1e-12)


def test_denormalize_root_rejects_a_transform_of_another_length():
    m = _facing_motion(10)
    _, removed = kin.normalize_root(m)
    short = kin.RootTransform(removed.translation[:5], removed.yaw[:5])
    with pytest.raises(ValueError, match="frames"):
        kin.denormalize_root(m, short)


def _scaled(m: Motion, s: float) -> Motion:
    sk = m.skeleton
    scaled = Skeleton(names=sk.names, parents=sk.parents, offsets=sk.offsets * s,
                      channels=sk.channels, end_sites=sk.end_sites * s,
                      end_site_parents=sk.end_site_parents)  # fmt: skip
    return Motion(scaled, m.frame_time, m.rotations, m.translations * s)


def test_the_length_unit_of_a_body_is_told_by_its_height() -> None:
    """SYNTHETIC: motionlab.synthetic's figure stands about 1.7 m tall in cm."""
    from motionlab import synthetic

    m = synthetic.phrase("walk", seconds=1.0)
    assert kin.infer_length_unit(m) == "cm"
    assert kin.infer_length_unit(_scaled(m, 0.01)) == "m"
    assert kin.infer_length_unit(_scaled(m, 10.0)) == "mm"
    assert kin.infer_length_unit(_scaled(m, 0.16)) is None  # 27 units: no metric unit
    assert kin.infer_length_unit(_scaled(m, 3.0)) is None  # a 5 m "person"
    # ASF/AMC takes may be in inches (CMU's); a BVH of that size names no unit.
    inches = _scaled(m, 1 / 2.54)
    assert kin.infer_length_unit(inches) is None
    assert kin.infer_length_unit(inches, ranges=kin.AMC_HEIGHT_RANGES) == "in"
    assert kin.infer_length_unit(m, ranges=kin.AMC_HEIGHT_RANGES) == "cm"


@pytest.mark.data
def test_the_shared_bvh_files_get_the_unit_their_datasets_document(motion_data_dir) -> None:
    """Bandai Namco and the Character Creator CMU conversions are in cm; cgspeed's CMU
    conversions use a non-metric scale (about 27 units tall): no unit claimed."""
    from motionlab.io import read_bvh

    cases = {
        "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_active_*.bvh": "cm",
        "cmu-mocap/bvh-iclone-ccrig/*.bvh": "cm",
        "cmu-mocap/bvh-cgspeed/*.bvh": None,
    }
    for pattern, unit in cases.items():
        files = data_files(pattern)
        assert files, pattern
        assert {kin.infer_length_unit(read_bvh(f)) for f in files[:3]} == {unit}, pattern
