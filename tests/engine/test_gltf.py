"""Specification of the binary glTF 2.0 writer (motionlab.io.gltf), checked against the spec.

The file is read back with a reader of its own (tests/tools/glb.py), which poses the joints
from the nodes and animation channels alone, so every check compares the file with the
engine's forward kinematics, not the writer with itself.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import kinematics as kin
from motionlab import synthetic
from motionlab.io import gltf, read_bvh
from motionlab.kinematics import Motion, Skeleton
from tests.conftest import data_files
from tests.tools.glb import accessor, parse_glb, posed_joint_worlds

CM = 0.01

REAL_FILES = (
    data_files("bandai-namco-motiondataset-1/data/dataset-1_walk_normal_001.bvh")
    + data_files("cmu-mocap/bvh-cgspeed/walking_136_743.bvh")
    + data_files("cmu-mocap/bvh-iclone-ccrig/007_02.bvh")
)


def walk(seconds: float = 2.0, **kw) -> Motion:
    return synthetic.phrase("walk", seconds=seconds, **kw)


def exported(motion: Motion, scale: float = CM) -> tuple[dict, bytes]:
    return parse_glb(gltf.write_glb(motion, metres_per_unit=scale, name="walk"))


def fk_metres(motion: Motion, scale: float) -> np.ndarray:
    return kin.motion_world_positions(motion) * scale


# ------------------------------------------------------------------------------ container


def test_the_file_is_a_glb_header_then_a_json_chunk_then_a_bin_chunk() -> None:
    data = gltf.write_glb(walk(), metres_per_unit=CM)
    doc, blob = parse_glb(data)  # checks magic, version, lengths, chunk types and sizes
    assert doc["asset"]["version"] == "2.0"
    json_len = int.from_bytes(data[12:16], "little")
    assert data[20 + json_len - 1 : 20 + json_len] in (b" ", b"}")  # space padding
    assert doc["buffers"] == [{"byteLength": len(blob)}]
    assert "uri" not in doc["buffers"][0]  # the GLB-stored buffer


def test_every_buffer_view_starts_on_a_four_byte_boundary_and_fits_the_buffer() -> None:
    doc, blob = exported(walk())
    for view in doc["bufferViews"]:
        assert view["byteOffset"] % 4 == 0
        assert view["byteOffset"] + view["byteLength"] <= len(blob)
    assert len(blob) % 4 == 0


def test_every_accessor_declares_the_exact_min_and_max_of_its_data() -> None:
    doc, blob = exported(walk())
    for i, acc in enumerate(doc["accessors"]):
        values = accessor(doc, blob, i)
        assert acc["min"] == values.min(axis=0).tolist(), i
        assert acc["max"] == values.max(axis=0).tolist(), i
        view = doc["bufferViews"][acc["bufferView"]]
        assert view["byteLength"] == values.nbytes


# ------------------------------------------------------------------------------------- skin


def test_the_skin_has_a_joint_node_per_joint_with_the_rest_offsets_in_metres() -> None:
    m = walk()
    doc, _ = exported(m)
    skel = m.skeleton
    skin = doc["skins"][0]
    assert skin["joints"] == list(range(skel.n_joints))
    for j in range(skel.n_joints):
        node = doc["nodes"][j]
        assert node["name"] == skel.names[j]
        assert_allclose(node["translation"], skel.offsets[j] * CM, atol=1e-12)
        assert "rotation" not in node  # the BVH rest pose: no rotation
        assert sorted(node.get("children", [])) == sorted(skel.children(j))
    armature = doc["nodes"][skin["skeleton"]]
    assert armature["children"] == list(skel.roots)
    assert skin["skeleton"] in doc["scenes"][0]["nodes"]


def test_inverse_bind_matrices_times_the_bind_world_matrices_are_the_identity() -> None:
    m = walk()
    doc, blob = exported(m)
    ibm = accessor(doc, blob, doc["skins"][0]["inverseBindMatrices"]).astype(np.float64)
    ibm = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major storage
    bind = np.tile(np.eye(4), (m.n_joints, 1, 1))
    bind[:, :3, 3] = kin.rest_positions(m.skeleton) * CM
    assert_allclose(ibm @ bind, np.tile(np.eye(4), (m.n_joints, 1, 1)), atol=1e-7)


# -------------------------------------------------------------------------------- animation


def test_the_first_frame_poses_the_joints_where_forward_kinematics_puts_them() -> None:
    m = walk()
    doc, blob = exported(m)
    worlds = posed_joint_worlds(doc, blob)
    assert_allclose(worlds[0, :, :3, 3], fk_metres(m, CM)[0], atol=1e-6)
    assert_allclose(worlds[:, :, :3, 3], fk_metres(m, CM), atol=1e-5)


def test_a_single_frame_take_is_one_key_at_time_zero() -> None:
    m = walk()
    one = Motion(m.skeleton, m.frame_time, m.rotations[:1], m.translations[:1])
    doc, blob = exported(one)
    times = accessor(doc, blob, doc["animations"][0]["samplers"][0]["input"])
    assert times.tolist() == [[0.0]]
    assert_allclose(posed_joint_worlds(doc, blob)[0, :, :3, 3], fk_metres(one, CM)[0], atol=1e-6)


def test_keys_are_at_the_takes_frame_rate_one_per_frame() -> None:
    m = walk(fps=24.0, seconds=1.5)
    doc, blob = exported(m)
    anim = doc["animations"][0]
    times = accessor(doc, blob, anim["samplers"][0]["input"])[:, 0]
    assert times.shape == (m.n_frames,)
    assert_allclose(times, np.arange(m.n_frames) / 24.0, atol=1e-6)
    assert anim["extras"] == {"fps": 24.0, "frames": m.n_frames}
    assert all(s["input"] == anim["samplers"][0]["input"] for s in anim["samplers"])
    assert all(s["interpolation"] == "LINEAR" for s in anim["samplers"])


def test_every_joint_has_a_rotation_channel_and_only_the_root_a_translation() -> None:
    m = walk()
    doc, _ = exported(m)
    channels = doc["animations"][0]["channels"]
    rotated = sorted(c["target"]["node"] for c in channels if c["target"]["path"] == "rotation")
    moved = [c["target"]["node"] for c in channels if c["target"]["path"] == "translation"]
    assert rotated == list(range(m.n_joints))
    assert moved == [0]


def test_rotation_keys_are_unit_quaternions_that_never_flip_hemisphere() -> None:
    m = walk()
    flipped = m.rotations.copy()
    flipped[1::2] *= -1  # the same rotations, every other frame written as -q
    m2 = Motion(m.skeleton, m.frame_time, flipped, m.translations)
    doc, blob = exported(m2)
    anim = doc["animations"][0]
    for ch in anim["channels"]:
        if ch["target"]["path"] != "rotation":
            continue
        q = accessor(doc, blob, anim["samplers"][ch["sampler"]]["output"]).astype(np.float64)
        assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-6)
        assert np.all(np.einsum("tk,tk->t", q[1:], q[:-1]) >= 0)
    assert_allclose(posed_joint_worlds(doc, blob)[:, :, :3, 3], fk_metres(m, CM), atol=1e-5)


# ------------------------------------------------------------------------------------- body


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    s = np.clip(np.einsum("nk,nk->n", p - a, ab) / np.einsum("nk,nk->n", ab, ab), 0, 1)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=-1)


def test_the_body_is_rigidly_weighted_and_follows_its_bones_when_skinned() -> None:
    m = walk()
    doc, blob = exported(m)
    prim = doc["meshes"][0]["primitives"][0]
    attr = prim["attributes"]
    pos = accessor(doc, blob, attr["POSITION"]).astype(np.float64)
    joints = accessor(doc, blob, attr["JOINTS_0"])
    weights = accessor(doc, blob, attr["WEIGHTS_0"])
    assert_allclose(weights, np.tile([1.0, 0, 0, 0], (len(pos), 1)))
    assert np.all(joints[:, 1:] == 0)
    tris = accessor(doc, blob, prim["indices"]).reshape(-1, 3)
    assert tris.max() < len(pos)
    # Skinning a vertex at frame t: joint world @ inverse bind matrix @ bind position.
    ibm = accessor(doc, blob, doc["skins"][0]["inverseBindMatrices"]).astype(np.float64)
    ibm = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)
    worlds = posed_joint_worlds(doc, blob)
    fk = fk_metres(m, CM)
    rest = kin.rest_positions(m.skeleton) * CM
    owner = joints[:, 0].astype(int)
    for t in (0, m.n_frames // 2, m.n_frames - 1):
        skinning = worlds[t][owner] @ ibm[owner]
        posed = np.einsum("nij,nj->ni", skinning, np.c_[pos, np.ones(len(pos))])[:, :3]
        # Each vertex keeps its distance from its own joint: the limb moves rigidly with it.
        assert_allclose(
            np.linalg.norm(posed - fk[t][owner], axis=-1),
            np.linalg.norm(pos - rest[owner], axis=-1),
            atol=1e-5,
        )
    # Every joint that has a child bone carries some of the body, the thigh is round.
    thigh = m.skeleton.index("LeftUpLeg")
    knee = m.skeleton.index("LeftLeg")
    on_thigh = pos[owner == thigh]
    radius = _segment_distance(on_thigh, np.tile(rest[thigh], (len(on_thigh), 1)),
                               np.tile(rest[knee], (len(on_thigh), 1)))  # fmt: skip
    assert_allclose(radius, radius[0], rtol=1e-5)
    assert 0.02 < radius[0] < 0.1  # metres: a leg, not a hair or a barrel


def test_the_body_fits_inside_a_person_sized_box_for_a_metric_rig() -> None:
    body = gltf.body_mesh(synthetic.humanoid(), metres_per_unit=CM)
    lo, hi = body["positions"].min(axis=0), body["positions"].max(axis=0)
    height = hi[1] - lo[1]
    assert 1.6 < height < 2.1
    assert len(body["positions"]) == len(body["normals"]) == len(body["joints"])
    assert_allclose(np.linalg.norm(body["normals"], axis=-1), 1.0, atol=1e-9)


def test_a_rig_with_a_single_joint_still_gets_a_visible_body() -> None:
    skel = Skeleton(("root",), np.array([-1]), np.zeros((1, 3)), (("Xposition",),))
    body = gltf.body_mesh(skel)
    assert len(body["positions"]) > 0 and set(body["joints"]) == {0}


# ------------------------------------------------------------------------------ many takes


def test_several_takes_on_one_rig_are_separate_animations_of_one_skin() -> None:
    a, b = walk(seconds=1.0), synthetic.phrase("wave", seconds=2.0)
    doc, blob = parse_glb(gltf.write_glb([("walk", a), ("wave", b)], metres_per_unit=CM))
    assert [x["name"] for x in doc["animations"]] == ["walk", "wave"]
    assert len(doc["skins"]) == 1
    for k, m in enumerate((a, b)):
        worlds = posed_joint_worlds(doc, blob, animation=k)
        assert worlds.shape[0] == m.n_frames
        assert_allclose(worlds[:, :, :3, 3], fk_metres(m, CM), atol=1e-5)


def with_longer_bones(m: Motion, factor: float = 1.1) -> Motion:
    """The same motion on a rig whose bones are ``factor`` times longer."""
    sk = m.skeleton
    longer = Skeleton(sk.names, sk.parents, sk.offsets * factor, sk.channels,
                      sk.end_sites, sk.end_site_parents)  # fmt: skip
    return Motion(longer, m.frame_time, m.rotations, m.translations * factor)


def test_a_later_take_with_other_bone_lengths_animates_its_translations() -> None:
    a = walk(seconds=1.0)
    b = with_longer_bones(a)
    doc, blob = parse_glb(gltf.write_glb([("a", a), ("b", b)], metres_per_unit=CM))
    assert_allclose(posed_joint_worlds(doc, blob, 1)[:, :, :3, 3], fk_metres(b, CM), atol=1e-5)


def test_every_take_animates_every_joint_that_any_take_moves() -> None:
    """Take "b" moves no joint but the root, take "a" moves more: "b" still gets channels for
    them, so a player switching from "a" to "b" does not keep a's last translations."""
    a = walk(seconds=1.0)
    moved = with_longer_bones(a)
    doc, _ = parse_glb(gltf.write_glb([("b", a), ("a", moved)], metres_per_unit=CM))

    def translated(k: int) -> set[int]:
        anim = doc["animations"][k]
        return {
            c["target"]["node"] for c in anim["channels"] if c["target"]["path"] == "translation"
        }

    assert translated(1) - {0} and translated(0) == translated(1)


def test_takes_on_different_rigs_cannot_share_a_file() -> None:
    a = walk(seconds=1.0)
    skel = a.skeleton
    renamed = Skeleton(("Pelvis", *skel.names[1:]), skel.parents, skel.offsets, skel.channels)
    b = Motion(renamed, a.frame_time, a.rotations, a.translations)
    with pytest.raises(gltf.RigMismatch, match="different rig"):
        gltf.write_glb([("a", a), ("b", b)])


@pytest.mark.parametrize(
    "bad, message",
    [
        ([], "at least one take"),
        ([("x", "not a motion")], "must be a Motion"),
    ],
)
def test_it_refuses_what_is_no_take(bad, message) -> None:
    with pytest.raises(ValueError, match=message):
        gltf.write_glb(bad)


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan")])
def test_it_refuses_a_scale_that_is_not_a_positive_number(scale) -> None:
    with pytest.raises(ValueError, match="metres_per_unit"):
        gltf.write_glb(walk(seconds=0.5), metres_per_unit=scale)


# ------------------------------------------------------------------------------------ units


def test_known_units_convert_to_metres_and_unknown_ones_are_fitted_to_a_person() -> None:
    m = walk(seconds=0.5)
    assert gltf.metres_per_unit(m, "cm") == (0.01, False)
    assert gltf.metres_per_unit(m, "mm") == (0.001, False)
    scale, fitted = gltf.metres_per_unit(m, "unknown")
    assert fitted
    y = kin.motion_world_positions(m, include_end_sites=True)[..., 1] * scale
    assert np.percentile(np.ptp(y, axis=1), 95) == pytest.approx(gltf.FITTED_HEIGHT_M)


# -------------------------------------------------------------------------------- real takes


@pytest.mark.data
@pytest.mark.parametrize("path", REAL_FILES or [None], ids=lambda p: getattr(p, "name", "absent"))
def test_real_takes_export_with_their_forward_kinematics(path: Path | None, motion_data_dir):
    if path is None:
        pytest.fail(f"the Bandai and CMU takes are missing from {motion_data_dir}")
    m = read_bvh(path)
    scale, _ = gltf.metres_per_unit(m, kin.infer_length_unit(m))
    doc, blob = parse_glb(gltf.write_glb(m, metres_per_unit=scale, name=path.stem))
    worlds = posed_joint_worlds(doc, blob)
    fk = fk_metres(m, scale)
    assert worlds.shape[:2] == (m.n_frames, m.n_joints)
    assert_allclose(worlds[0, :, :3, 3], fk[0], atol=1e-6)
    assert np.abs(worlds[:, :, :3, 3] - fk).max() < 1e-5
    assert doc["animations"][0]["extras"]["fps"] == pytest.approx(m.fps)


@pytest.mark.data
def test_a_bandai_walk_moves_its_hips_under_a_fixed_root_and_no_limb_spans_them(
    motion_data_dir,
):
    paths = data_files("bandai-namco-motiondataset-1/data/dataset-1_walk_normal_001.bvh")
    if not paths:
        pytest.fail("the Bandai walk is missing")
    m = read_bvh(paths[0])
    doc, blob = parse_glb(gltf.write_glb(m, metres_per_unit=CM))
    hips, root = m.skeleton.index("Hips"), m.skeleton.index("joint_Root")
    moved = {c["target"]["node"] for c in doc["animations"][0]["channels"]
             if c["target"]["path"] == "translation"}  # fmt: skip
    assert moved == {root, hips}
    owners = accessor(doc, blob, doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"])
    assert root not in set(owners[:, 0].tolist())  # the floor root carries no limb to the hips
