"""Specification of gap filling (motionlab.markers.fill) and cleaning (motionlab.markers.clean)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab import synthetic
from motionlab.kinematics import forward_kinematics
from motionlab.markers.clean import clean_markers, filter_markers, residual_cutoff
from motionlab.markers.fill import fill_gap, fill_markers, rigid_fit


def cluster_capture(
    seconds: float = 6.0, fps: float = 60.0, seed: int = 0
) -> tuple[np.ndarray, list[str]]:
    """Markers glued to a synthetic walk: four per joint at fixed offsets in the joint frame
    (rigid clusters), in millimetres. The ground truth of the gap tests here."""
    motion = synthetic.phrase("walk", seconds=seconds, fps=fps, seed=seed)
    pos, grot = forward_kinematics(motion.skeleton.parents, motion.rotations, motion.translations)
    rng = np.random.default_rng(seed)
    out, labels = [], []
    for j, name in enumerate(motion.skeleton.names):
        for k in range(4):
            local = rng.normal(scale=5.0, size=3)  # cm, like the rig
            out.append(pos[:, j] + rot.rotate(grot[:, j], np.broadcast_to(local, pos[:, j].shape)))
            labels.append(f"{name}_{k}")
    return np.stack(out, axis=1) * 10.0, labels  # cm to mm


def smooth_capture(seconds: float = 8.0, fps: float = 120.0, markers: int = 12) -> np.ndarray:
    """Band-limited trajectories (sums of sinusoids of 0.2 to 4 Hz, tens of cm), in mm: a
    clean signal to add known noise to."""
    rng = np.random.default_rng(4)
    t = np.arange(int(seconds * fps)) / fps
    P = np.zeros((t.size, markers, 3))
    for m in range(markers):
        for a in range(3):
            for _ in range(3):
                f, amp, ph = rng.uniform(0.2, 4.0), rng.uniform(20, 200), rng.uniform(0, 2 * np.pi)
                P[:, m, a] += amp * np.sin(2 * np.pi * f * t + ph)
    return P + rng.uniform(-1000, 1000, size=(1, markers, 3))


def test_the_rigid_fit_recovers_a_known_rotation_and_translation():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(5, 3))
    q = rot.normalize(rng.normal(size=4))
    R = rot.to_matrix(q)
    B = A @ R.T + np.array([1.0, -2.0, 0.5])
    R_fit, t_fit = rigid_fit(A, B)
    assert_allclose(R_fit, R, atol=1e-10)
    assert_allclose(t_fit, [1.0, -2.0, 0.5], atol=1e-10)


@pytest.mark.parametrize("method", ["linear", "spline", "pattern", "rigid", "pca"])
def test_every_method_joins_both_ends_of_the_gap(method):
    P, _ = cluster_capture()
    s, e = 100, 130
    truth = P[s:e, 7].copy()
    P[s:e, 7] = np.nan
    out = fill_gap(P, 7, s, e, method)
    assert out is not None and out.shape == (30, 3)
    # The first and last filled frames lie next to the known neighbours (no jump).
    step = np.linalg.norm(np.diff(P[s - 3 : s, 7], axis=0), axis=1).max()
    assert np.linalg.norm(out[0] - P[s - 1, 7]) < 3 * step + 1.0
    assert np.linalg.norm(out[-1] - P[e, 7]) < 3 * step + 1.0
    assert np.isfinite(out).all() and np.abs(out - truth).max() < 500


def test_rigid_and_pca_beat_the_spline_on_long_gaps_of_rigid_clusters():
    P, labels = cluster_capture()
    rng = np.random.default_rng(7)
    errs: dict[str, list[float]] = {m: [] for m in ("spline", "rigid", "pca")}
    for m in rng.choice(len(labels), size=12, replace=False):
        s = int(rng.integers(40, P.shape[0] - 100))
        e = s + 60  # 1.0 s at 60 fps
        truth = P[s:e, m].copy()
        Q = P.copy()
        Q[s:e, m] = np.nan
        for method in errs:
            out = fill_gap(Q, int(m), s, e, method)
            assert out is not None
            errs[method].append(float(((out - truth) ** 2).sum(axis=1).mean()))
    rms = {k: np.sqrt(np.mean(v)) for k, v in errs.items()}
    assert rms["rigid"] <= 0.5 * rms["spline"], rms
    assert rms["pca"] <= 0.5 * rms["spline"], rms
    assert rms["rigid"] < 5.0, rms  # rigid clusters: a few mm at most (mm units)


def test_fill_markers_reports_each_gap_and_what_it_left_unfilled():
    P, labels = cluster_capture()
    P[50:70, 4] = np.nan  # filled
    P[200:330, 9] = np.nan  # 130 frames, over max_gap
    P[:5, 11] = np.nan  # edge
    res = fill_markers(P, labels, 60.0, "auto", max_gap=60)
    assert [(g["marker"], g["start"], g["length"]) for g in res.filled] == [(labels[4], 50, 20)]
    assert res.filled[0]["method"] in ("rigid", "pca", "pattern", "spline", "linear")
    assert set(res.filled[0]["cv_rms"]) >= {"rigid", "pca", "spline"}
    reasons = {g["marker"]: g["reason"] for g in res.unfilled}
    assert "max_gap" in reasons[labels[9]] and "end" in reasons[labels[11]]
    assert np.isnan(res.positions[200:330, 9]).all() and np.isfinite(res.positions[50:70, 4]).all()
    assert np.isnan(P[50:70, 4]).all()  # the input is not changed


def test_auto_is_never_much_worse_than_the_best_single_method():
    P, labels = cluster_capture(seed=2)
    rng = np.random.default_rng(11)
    totals: dict[str, float] = {
        m: 0.0 for m in ("linear", "spline", "pattern", "rigid", "pca", "auto")
    }
    for m in rng.choice(len(labels), size=8, replace=False):
        s = int(rng.integers(40, P.shape[0] - 100))
        Q = P.copy()
        Q[s : s + 30, m] = np.nan
        for method in totals:
            res = fill_markers(Q, labels, 60.0, method, markers=[labels[m]])
            totals[method] += float(((res.positions[s : s + 30, m] - P[s : s + 30, m]) ** 2).sum())
    best = min(v for k, v in totals.items() if k != "auto")
    assert totals["auto"] <= 1.1 * best, totals


def test_fill_markers_rejects_unknown_markers_and_methods():
    P, labels = cluster_capture(seconds=2.0)
    with pytest.raises(ValueError, match="no markers"):
        fill_markers(P, labels, 60.0, markers=["NOPE"])
    with pytest.raises(ValueError, match="fill must be one of"):
        fill_markers(P, labels, 60.0, method="magic")


def test_the_residual_cutoff_lowers_the_error_of_noisy_markers_by_half():
    P = smooth_capture()
    rng = np.random.default_rng(5)
    noisy = P + rng.normal(scale=2.0, size=P.shape)
    out, info = filter_markers(noisy, 120.0)
    assert info["cutoff_source"] == "residual analysis" and 3.0 < info["cutoff_hz"] < 30.0
    before = np.sqrt(np.mean((noisy - P) ** 2))
    after = np.sqrt(np.mean((out - P) ** 2))
    assert after <= 0.5 * before, (before, after, info)
    # Zero phase: the vertical peaks of every marker stay within one frame.
    for m in range(0, P.shape[1], 5):
        clean_peak, filt_peak = int(np.argmax(P[:, m, 1])), int(np.argmax(out[:, m, 1]))
        assert abs(clean_peak - filt_peak) <= 1


def test_the_noise_estimate_is_near_the_added_noise():
    P = smooth_capture()
    noisy = P + np.random.default_rng(1).normal(scale=2.0, size=P.shape)
    assert residual_cutoff(noisy, 120.0)["noise_rms"] == pytest.approx(2.0, rel=0.25)


def test_a_given_cutoff_is_used_and_said_so_and_nyquist_is_refused():
    P, labels = cluster_capture(seconds=3.0)
    res = clean_markers(P, labels, 60.0, filter_type="butterworth", cutoff_hz=6.0)
    assert res.filter == {
        "type": "butterworth",
        "order": 4,
        "cutoff_source": "given",
        "cutoff_hz": 6.0,
    }
    with pytest.raises(ValueError, match="Nyquist"):
        filter_markers(P, 60.0, cutoff_hz=30.0)
    k, info = filter_markers(P, 60.0, "kalman")
    assert info["type"] == "kalman" and np.isfinite(k).all()
    none, info = filter_markers(P, 60.0, "none")
    assert info == {"type": "none"} and np.array_equal(none, P)
