"""Spine training data and the 8.1.2 representation (dissertation 8.1.1-8.1.2)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab.io import read_bvh, read_c3d
from motionlab.kinematics import forward_kinematics
from motionlab.spine.markersets import (
    CMU_41,
    DART_53,
    MARKER_SETS,
    PLUG_IN_GAIT,
    detect_marker_set,
    fit_rigid_skeleton,
    frame_from_vectors,
    spine_chain,
)
from motionlab.spine.representation import (
    OutputLayout,
    SpineRepresentation,
    decode,
    encode,
    fit_base,
    make_dataset,
    rigid_features,
    take_from_bvh,
    take_from_markers,
)
from tests.conftest import data_files


def _random_chain(rng: np.random.Generator, T: int = 40) -> tuple[np.ndarray, np.ndarray, tuple]:
    """Synthetic tree of 6 points (labelled synthetic): a bending, stretching trunk."""
    parents = (-1, 0, 1, 2, 0, 4)
    rest = np.array([[0, 0, 0], [0, 0.2, -0.05], [0, 0.4, -0.05], [0, 0.6, 0], [0, 0.2, 0.1],
                     [0, 0.4, 0.1]], dtype=float)  # fmt: skip
    t = np.linspace(0, 2 * np.pi, T)[:, None, None]
    P = rest[None] * (1 + 0.1 * np.sin(t)) + 0.02 * rng.standard_normal((T, 6, 3))
    P[:, 0] = rng.standard_normal((T, 3)) * 0.1
    Q = rot.normalize(rng.standard_normal((T, 4)) * 0.1 + [1, 0, 0, 0])
    return P + P[:, :1] * 0, Q, parents


def test_encode_decode_round_trip_is_exact_on_a_synthetic_tree() -> None:
    rng = np.random.default_rng(0)
    P, Q, parents = _random_chain(rng)
    base = fit_base(P, Q, parents)
    rep = encode(P, Q, base, 1 / 120)
    assert rep.lengths.shape == (40, 5) and rep.rotations.shape == (40, 5, 4)
    assert_allclose(decode(rep, base, P[:, 0], Q), P, atol=1e-12)


def test_the_base_frame_has_unit_ratios_and_identity_rotations() -> None:
    rng = np.random.default_rng(1)
    P, Q, parents = _random_chain(rng)
    base = fit_base(P, Q, parents, frame=7)
    rep = encode(P, Q, base, 1 / 120)
    assert_allclose(rep.lengths[7], 1.0, atol=1e-12)
    assert_allclose(np.abs(rep.rotations[7, :, 0]), 1.0, atol=1e-12)


def test_dynamics_satisfy_the_kinematic_update_exactly() -> None:
    # l(t) = l(t-1) + v(t-1) dt + a(t-1) dt^2 / 2 with the central-difference definitions (8.3).
    rng = np.random.default_rng(2)
    dt = 1 / 120
    rep = SpineRepresentation.from_parts(
        1 + 0.05 * rng.standard_normal((30, 3)), rot.identity((30, 3)), dt
    )
    l, v, a = rep.lengths, rep.length_velocity, rep.length_acceleration
    assert_allclose(l[1:], l[:-1] + v[:-1] * dt + 0.5 * a[:-1] * dt * dt, atol=1e-12)


def test_output_vectors_round_trip() -> None:
    rng = np.random.default_rng(3)
    P, Q, parents = _random_chain(rng)
    base = fit_base(P, Q, parents)
    rep = encode(P, Q, base, 1 / 120)
    Y = rep.output_vectors()
    assert Y.shape == (40, OutputLayout(5).n_features)
    back = SpineRepresentation.from_output_vectors(Y, 5, 1 / 120)
    assert_allclose(back.lengths, rep.lengths)
    assert_allclose(rot.distance(back.rotations, rep.rotations), 0, atol=1e-7)
    assert_allclose(back.angular_velocity, rep.angular_velocity, atol=1e-12)


def test_bad_shapes_raise_value_errors_naming_the_shape() -> None:
    rng = np.random.default_rng(4)
    P, Q, parents = _random_chain(rng)
    base = fit_base(P, Q, parents)
    with pytest.raises(ValueError, match=r"\(T, 6, 3\)"):
        encode(P[:, :4], Q, base, 1 / 120)
    with pytest.raises(ValueError, match="root_rotations"):
        encode(P, Q[:5], base, 1 / 120)
    with pytest.raises(ValueError, match="lengths"):
        decode((np.ones((3, 2)), rot.identity((3, 2))), base, np.zeros((3, 3)), rot.identity(3))


def test_frames_from_vectors_are_right_handed_rotations() -> None:
    q = frame_from_vectors(np.array([1.0, 0.1, 0]), np.array([0, 0, 1.0]), "x", "z")
    M = rot.to_matrix(q)
    assert_allclose(M @ M.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(M) == pytest.approx(1.0)


def test_marker_sets_are_declared_for_cmu_plug_in_gait_and_dart() -> None:
    assert {CMU_41.name, PLUG_IN_GAIT.name, DART_53.name} <= set(MARKER_SETS)
    for ms in (CMU_41, PLUG_IN_GAIT, DART_53):
        assert ms.chain_names[0] == "pelvis" and {"T10", "C7", "STRN", "CLAV"} <= set(
            ms.chain_names
        )


C3D = data_files("cmu-mocap/c3d/01_01.c3d") + data_files("pycgm-plugingait-samples/Movement*.c3d")


@pytest.mark.parametrize("path", C3D, ids=lambda p: p.name)
def test_a_real_capture_gives_a_rigid_skeleton_and_an_exact_spine_round_trip(
    motion_data_dir, path
) -> None:
    markers = read_c3d(path)
    ms = detect_marker_set(markers.labels)
    motion = fit_rigid_skeleton(markers, ms)
    assert motion.n_joints == 17 and motion.n_frames == markers.n_frames
    pos, _ = forward_kinematics(motion.skeleton.parents, motion.rotations, motion.translations)
    chain = spine_chain(markers, ms)
    # The rigid head sits within a few centimetres of the head-marker centre.
    assert np.median(np.linalg.norm(pos[:, 2] - chain[:, 3], axis=1)) < 0.05
    take = take_from_markers(markers, ms)
    assert take.X.shape == (markers.n_frames, 159)
    back = decode(take.rep, take.base, np.zeros((take.n_frames, 3)), take.root_rotations)
    assert_allclose(back, take.points, atol=1e-9)
    # Raw skin markers deform: the trunk segments change length by more than 2 %.
    assert np.ptp(take.rep.lengths, axis=0).max() > 0.02
    ds = make_dataset([take], step=10)
    assert_allclose(ds.decode(), take.points[::10], atol=1e-9)


@pytest.mark.parametrize("path", data_files("cmu-mocap/bvh-*/*.bvh")[:2], ids=lambda p: p.name)
def test_a_bvh_rig_with_a_spine_gives_a_chain_with_unit_ratios(motion_data_dir, path) -> None:
    take = take_from_bvh(read_bvh(path))
    assert_allclose(take.rep.lengths, 1.0, atol=1e-9)
    X, _, _ = rigid_features(read_bvh(path))
    assert X.shape[1] == 159


@pytest.mark.parametrize("path", data_files("cmu-mocap/c3d/01_01.c3d"), ids=lambda p: p.name)
def test_mirrored_captures_reflect_the_trunk_and_keep_the_back_marker_on_its_side(
    motion_data_dir, path
) -> None:
    from motionlab.spine.markersets import mirror_markers

    markers = read_c3d(path)
    ms = detect_marker_set(markers.labels)
    mirrored = mirror_markers(markers, ms)
    # Mirroring twice gives the capture back, the single-sided back marker included.
    twice = mirror_markers(mirrored, ms)
    ok = np.isfinite(markers.positions)
    assert_allclose(twice.positions[ok], markers.positions[ok], atol=1e-6)
    i, j = markers.labels.index("LSHO"), markers.labels.index("RSHO")
    assert_allclose(mirrored.positions[:, i, 1:], markers.positions[:, j, 1:], equal_nan=True)
    orig = take_from_markers(markers, ms)
    mirr = take_from_markers(markers, ms, mirror=True)
    assert mirr.mirrored and not orig.mirrored
    # In the root-normalised frame (facing +Z, left +X) the midline points are reflected.
    mid = [ms.chain_names.index(n) for n in ("T10", "C7", "STRN", "CLAV")]
    flip = np.array([-1.0, 1.0, 1.0])
    err = np.linalg.norm(mirr.points[:, mid] - orig.points[:, mid] * flip, axis=-1)
    assert err.max() < 1e-9
    # The right back marker stays right of the spine (-X) in both.
    back = ms.chain_names.index("RBAC")
    for t in (orig, mirr):
        assert np.median(t.points[:, back, 0] - t.points[:, mid[0], 0]) < 0
