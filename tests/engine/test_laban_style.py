"""Frequency-band style editing of takes (dissertation 7.3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations, synthetic
from motionlab.io import read_bvh
from motionlab.kinematics import Motion
from motionlab.laban import style
from motionlab.signal import bands as sbands
from motionlab.signal import dtw as sdtw
from tests.conftest import data_files


@pytest.fixture(scope="module")
def pair() -> tuple[Motion, Motion]:
    low = synthetic.phrase("punch", intensity=0.5, seconds=4.0, seed=1)
    high = synthetic.phrase("punch", intensity=1.5, seconds=3.5, seed=2)
    return low, high


def test_decomposition_has_the_rule_s_band_count_and_sums_back_to_the_log_map(
    pair: tuple[Motion, Motion],
) -> None:
    low, _ = pair
    mb = style.band_decompose(low, joints=["RightForeArm", "Chest"])
    assert mb.n_bands == sbands.band_count(low.n_frames) == 6
    assert mb.labels == ("L0", "L1", "L2", "L3", "L4", "L5", "G6")
    assert mb.joint_names == ("RightForeArm", "Chest")
    assert mb.pyramid.bands[0].shape == (low.n_frames, 2, 3)
    q = sbands.quaternion_reconstruct(mb.pyramid.bands, mb.pyramid.mean)
    assert rotations.distance(q, low.rotations[:, mb.joint_indices]).max() < 1e-12
    assert_allclose(sbands.reconstruct(mb.root_bands), low.translations[:, 0], atol=1e-9)


def test_gains_of_one_reproduce_the_take(pair: tuple[Motion, Motion]) -> None:
    _, high = pair
    n = style.band_decompose(high).n_bands
    for gains in ([1.0] * n, [1.0] * (n + 1), [1.0, 1.0]):
        out = style.band_gain(high, gains)
        assert rotations.distance(out.rotations, high.rotations).max() < 1e-12
        assert_allclose(out.translations, high.translations)


def test_gains_on_the_high_bands_change_only_the_selected_joints(
    pair: tuple[Motion, Motion],
) -> None:
    _, high = pair
    out = style.band_gain(high, [0.0, 0.0, 2.0], joints=["RightForeArm"])
    j = high.skeleton.index("RightForeArm")
    d = rotations.distance(out.rotations, high.rotations)
    assert d[:, j].max() > 1e-3
    np.testing.assert_array_equal(np.delete(out.rotations, j, 1), np.delete(high.rotations, j, 1))


def test_removing_the_highest_bands_smooths_the_take(pair: tuple[Motion, Motion]) -> None:
    # 7.3 / fig. 7.14: "Simply removing the high frequencies obviously dampened" the signal.
    _, high = pair
    out = style.band_gain(high, [0.0, 0.0])

    def jitter(m: Motion) -> float:
        return float(np.abs(rotations.angular_acceleration(m.rotations, m.frame_time)).mean())

    assert jitter(out) < 0.5 * jitter(high)


def test_band_mix_with_every_band_from_one_input_reproduces_that_aligned_input(
    pair: tuple[Motion, Motion],
) -> None:
    a, b = pair
    _, path = sdtw.dtw(a.rotations, b.rotations, metric="geodesic")
    n = sbands.band_count(path.shape[0])
    from_a = style.band_mix(a, b, np.ones(n + 1))
    from_b = style.band_mix(a, b, np.zeros(n + 1))
    assert from_a.n_frames == path.shape[0]
    assert rotations.distance(from_a.rotations, a.rotations[path[:, 0]]).max() < 1e-9
    assert rotations.distance(from_b.rotations, b.rotations[path[:, 1]]).max() < 1e-9
    assert_allclose(from_b.translations, a.translations[path[:, 0]])  # the root is a's


def test_band_mix_on_a_s_clock_with_all_bands_from_a_gives_a_back(
    pair: tuple[Motion, Motion],
) -> None:
    a, b = pair
    out = style.band_mix(a, b, [1.0], timing="a")
    assert out.n_frames == a.n_frames
    assert rotations.distance(out.rotations, a.rotations).max() < 1e-9


def test_band_mix_of_b_s_high_bands_onto_a_lies_between_the_inputs(
    pair: tuple[Motion, Motion],
) -> None:
    # The 7.3 experiment: high frequencies of the high take mapped onto the low take.
    a, b = pair
    _, path = sdtw.dtw(a.rotations, b.rotations, metric="geodesic")
    out = style.band_mix(a, b, [0.0, 0.0, 0.0])
    qa, qb = a.rotations[path[:, 0]], b.rotations[path[:, 1]]
    to_a = rotations.distance(out.rotations, qa).mean()
    assert 0 < to_a < rotations.distance(qa, qb).mean()


def test_band_mix_rejects_too_many_deltas(pair: tuple[Motion, Motion]) -> None:
    with pytest.raises(ValueError, match="deltas"):
        style.band_mix(*pair, np.ones(20))


def test_band_gain_rejects_too_many_gains(pair: tuple[Motion, Motion]) -> None:
    with pytest.raises(ValueError, match="gains"):
        style.band_gain(pair[0], np.ones(20))


def test_band_table_gives_per_band_curves_that_sum_to_the_signal(
    pair: tuple[Motion, Motion],
) -> None:
    _, high = pair
    table = style.band_table(high, ["RightForeArm"])
    v = table.values["RightForeArm"]
    assert v.shape == (len(table.band_labels), high.n_frames, 3)
    assert_allclose(v.sum(axis=0), table.signal["RightForeArm"], atol=1e-12)
    mag = style.band_table(high, ["RightForeArm"], magnitude=True)
    assert_allclose(mag.values["RightForeArm"], np.linalg.norm(v, axis=-1))
    d = mag.to_dict()
    assert d["bands"][0] == "L0" and len(d["values"]["RightForeArm"][0]) == high.n_frames
    assert len(d["time"]) == high.n_frames


def test_group_time_normalization_gives_1000_frame_means_per_group() -> None:
    takes = [
        synthetic.phrase("reach", intensity=i, seconds=s, seed=k)
        for k, (i, s) in enumerate([(0.5, 4.0), (0.5, 3.0), (1.5, 2.5), (1.5, 3.5)])
    ]
    out = style.group_time_normalize(
        takes, ["low", "low", "high", "high"], joints=["RightArm", "RightForeArm"]
    )
    assert out.labels == ("low", "high") and out.counts == {"low": 2, "high": 2}
    assert out.curves.shape == (4, 1000, 2, 3)
    assert out.mean.shape == out.std.shape == (2, 1000, 2, 3)
    assert_allclose(out.mean[0], out.curves[:2].mean(axis=0))
    # The high group swings its arm further about the pooled mean.
    amp = np.abs(out.mean[:, :, 1]).max(axis=(1, 2))
    assert amp[1] > amp[0]


def test_group_time_normalization_clips_to_the_movement() -> None:
    take = synthetic.phrase("reach", intensity=1.0, seconds=3.0, seed=0)
    still = np.repeat(take.rotations[:1], 30, axis=0)
    rot = np.concatenate([still, take.rotations, np.repeat(take.rotations[-1:], 30, axis=0)])
    trans = np.repeat(take.translations[:1], rot.shape[0], axis=0)
    padded = Motion(take.skeleton, take.frame_time, rot, trans)
    out = style.group_time_normalize([padded], ["g"], threshold=0.05)
    start, end = out.bounds[0]
    assert 25 <= start <= 31 and take.n_frames + 28 <= end <= take.n_frames + 31


def test_band_regression_recovers_a_known_equaliser() -> None:
    # Low takes made from high takes by known band gains: the fit must find the gains back.
    highs = [synthetic.phrase("wave", intensity=1.5, seconds=4.0, seed=s) for s in range(3)]
    gains = [0.3, 0.6, 0.9, 1.0, 1.0, 1.0, 1.0]
    joints = ["RightForeArm", "RightHand"]
    lows = [style.band_gain(h, gains, joints=joints) for h in highs]
    fit = style.band_regression(highs, lows, joints=joints, performers=["p", "p", "q"])
    assert fit.band_labels[-1] == "G6"
    assert_allclose(fit.coefficients[:, :3], np.array([gains[:3]] * 2), atol=0.05)
    assert (fit.residual_rms < 0.2 * fit.identity_rms).all()
    assert set(fit.per_performer) == {"p", "q"}
    spread = fit.performer_spread
    assert spread is not None and spread.shape == fit.coefficients.shape


def test_band_regression_needs_pairs() -> None:
    take = synthetic.phrase("wave", seed=0)
    with pytest.raises(ValueError, match="pairs"):
        style.band_regression([take, take], [take])


# ------------------------------------------------------------------------------ real data

RAISE = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_{}_*.bvh"
ARMS = ["UpperArm_R", "LowerArm_R", "UpperArm_L", "LowerArm_L"]


@pytest.mark.data
def test_real_band_regression_of_active_to_exhausted_fits_per_joint_with_residuals(
    motion_data_dir: Path,
) -> None:
    active, exhausted = data_files(RAISE.format("active")), data_files(RAISE.format("exhausted"))
    assert len(active) >= 4 and len(exhausted) >= 4, f"no raise-up takes under {motion_data_dir}"
    highs = [read_bvh(p) for p in active[:4]]
    lows = [read_bvh(p) for p in exhausted[:4]]
    fit = style.band_regression(highs, lows, joints=ARMS, performers=["a", "a", "b", "b"])
    assert fit.coefficients.shape == (4, len(fit.band_labels))
    assert np.isfinite(fit.coefficients).all()
    assert (fit.residual_rms <= fit.identity_rms + 1e-12).all()
    # 7.3: the mapping "was different for different joints".
    assert np.ptp(fit.coefficients, axis=0).max() > 0.05
