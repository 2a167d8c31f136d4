"""Effort descriptors (motionlab.laban.effort._descriptors) against known answers."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab import synthetic
from motionlab.kinematics import Motion, Skeleton
from motionlab.laban.effort import (
    DESCRIPTORS,
    DETAIL_SIGMA,
    SPACE_WINDOW,
    body_map,
    descriptor_table,
    effort_descriptors,
    kinetic_energy,
)
from motionlab.laban.style import band_gain

FPS = 30.0


def still(T: int = 90) -> Motion:
    """The synthetic humanoid standing still (arms down), no jitter."""
    base = synthetic.phrase("reach", seconds=T / FPS, fps=FPS, seed=0)
    q = np.broadcast_to(base.rotations[:1], base.rotations.shape).copy()
    return Motion(base.skeleton, base.frame_time, q, base.translations.copy())


def translated(path: np.ndarray) -> Motion:
    """The still figure carried along a root path (T, 3)."""
    m = still(path.shape[0])
    t = m.translations.copy()
    t[:, 0] = m.translations[0, 0] + path
    return Motion(m.skeleton, m.frame_time, m.rotations, t)


def swing(omega: float, amplitude: float = 0.6, T: int = 180, joint: str = "RightArm") -> Motion:
    """The still figure swinging one joint about its local Z as ``amplitude sin(omega t)``."""
    m = still(T)
    t = np.arange(T) / FPS
    j = m.skeleton.index(joint)
    q = m.rotations.copy()
    wobble = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), amplitude * np.sin(omega * t))
    q[:, j] = rot.multiply(q[:, j], wobble)
    return Motion(m.skeleton, m.frame_time, q, m.translations)


def scaled(m: Motion, s: float) -> Motion:
    sk = m.skeleton
    sk2 = Skeleton(sk.names, sk.parents, sk.offsets * s, sk.channels, sk.end_sites * s,
                   sk.end_site_parents)  # fmt: skip
    return Motion(sk2, m.frame_time, m.rotations, m.translations * s)


def test_a_body_carried_at_constant_velocity_has_kinetic_energy_half_its_speed_squared():
    speed = 120.0  # cm/s along +Z
    T = 60
    path = np.zeros((T, 3))
    path[:, 2] = speed * np.arange(T) / FPS
    m = translated(path)
    H = body_map(m.skeleton).height
    assert_allclose(kinetic_energy(m), 0.5 * (speed / H) ** 2, rtol=1e-9)
    d = effort_descriptors(m, bands=False)
    assert_allclose(d.take_value("weight_kinetic"), 0.5 * (speed / H) ** 2, rtol=1e-9)
    # Every part moves the same way: perfectly aligned, perfectly direct.
    assert_allclose(d.take_value("space_alignment"), 1.0, atol=1e-9)
    assert_allclose(d.take_value("space_directness"), 1.0, atol=1e-9)


def test_the_stature_proxy_is_the_leg_and_trunk_chain_of_the_rest_pose():
    sk = synthetic.humanoid()
    # thigh 43 + shank 42 + Hips->Chest 25 + Chest->Head 31 + Head->end 12 (cm).
    legs = np.hypot(0.0, 43.0) + np.hypot(0.0, 42.0)
    assert_allclose(body_map(sk).height, legs + 25.0 + 31.0 + 12.0, rtol=1e-12)


def test_directness_of_a_circular_path_is_its_chord_over_its_arc_window_by_window():
    T, R, omega = 90, 50.0, 2.0
    t = np.arange(T) / FPS
    path = np.stack([R * np.cos(omega * t) - R, np.zeros(T), R * np.sin(omega * t)], axis=1)
    m = translated(path)
    n = round(SPACE_WINDOW * FPS)
    n = n if n % 2 else n - 1
    h = n // 2
    lo = np.clip(np.arange(T) - h, 0, T - 1)
    hi = np.clip(np.arange(T) + h, 0, T - 1)
    step = 2 * R * np.sin(omega / FPS / 2)
    chord = 2 * R * np.abs(np.sin(omega * (hi - lo) / FPS / 2))
    expected = chord.sum() / ((hi - lo) * step).sum()  # per hand; both hands share the path
    d = effort_descriptors(m, bands=False)
    assert_allclose(d.take_value("space_directness"), expected, rtol=1e-3)
    straight = np.zeros((T, 3))
    straight[:, 2] = R * omega * t
    assert (
        effort_descriptors(translated(straight), bands=False).take_value("space_directness")
        > d.take_value("space_directness") + 0.01
    )


def test_a_faster_swing_has_a_larger_time_descriptor_by_the_log_of_the_speed_up():
    slow, fast = swing(2.0), swing(4.0)
    # The swinging arm's own region: the still body's floors do not dilute it.
    ds, df = (effort_descriptors(m, "right_arm", bands=False) for m in (slow, fast))
    assert df.take_value("time_acceleration") > 3.0 * ds.take_value("time_acceleration")
    assert_allclose(df.take_value("time_rate") - ds.take_value("time_rate"), np.log(2), atol=0.06)
    assert_allclose(
        df.take_value("weight_energy") - ds.take_value("weight_energy"), 2 * np.log(2), atol=0.06
    )


def rocking(omega: float, amplitude: float, movements: int = 4) -> Motion:
    """The right arm swinging about its local Z as ``amplitude cos(omega t)``: ``movements``
    strokes from one turning point to the other, starting and ending at one."""
    T = round(movements * np.pi / omega * FPS) + 1
    m = still(T)
    t = np.arange(T) / FPS
    j = m.skeleton.index("RightArm")
    q = m.rotations.copy()
    wobble = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), amplitude * np.cos(omega * t))
    q[:, j] = rot.multiply(q[:, j], wobble)
    return Motion(m.skeleton, m.frame_time, q, m.translations)


def test_space_movement_of_a_swinging_arm_is_its_strokes_chord_over_arc_at_any_tempo():
    """Each stroke through 2a of a circle is one movement: chord 2 sin(a), arc 2a (per unit
    radius; the arc as the sampled path's steps)."""
    for omega, a in ((np.pi, 0.6), (np.pi, 1.2), (2 * np.pi, 1.2)):
        m = rocking(omega, a)
        theta = a * np.cos(omega * np.arange(m.n_frames) / FPS)
        arc = np.sum(2 * np.sin(np.abs(np.diff(theta)) / 2))
        expected = 4 * 2 * np.sin(a) / arc
        d = effort_descriptors(m, "right_arm", bands=False)
        assert_allclose(d.take_value("space_movement"), expected, rtol=0.01), (omega, a)
        # Per frame, every window sees whole strokes of the same arc.
        inner = d.column("space_movement")[15:-15]
        assert_allclose(inner, expected, rtol=0.03)
    slow, fast = (effort_descriptors(rocking(w, 1.2), "right_arm", bands=False)
                  for w in (np.pi, 2 * np.pi))  # fmt: skip
    # The same strokes twice as fast: space_movement holds, the 0.5 s window's does not.
    assert abs(fast.take_value("space_movement") - slow.take_value("space_movement")) < 0.01
    assert abs(fast.take_value("space_path") - slow.take_value("space_path")) > 0.1
    narrow = effort_descriptors(rocking(np.pi, 0.6), "right_arm", bands=False)
    assert narrow.take_value("space_movement") > slow.take_value("space_movement") + 0.1


def test_time_tempo_grows_by_the_log_of_a_speed_up_and_ignores_amplitude():
    slow, fast = (effort_descriptors(swing(w), "right_arm", bands=False) for w in (2.0, 4.0))
    assert_allclose(
        fast.take_value("time_tempo") - slow.take_value("time_tempo"), np.log(2), atol=0.06
    )
    small, large = (
        effort_descriptors(swing(3.0, a), "right_arm", bands=False) for a in (0.3, 0.45)
    )
    assert abs(large.take_value("time_tempo") - small.take_value("time_tempo")) < 0.02


def test_a_faster_rendition_of_a_jittery_phrase_reads_more_sudden_in_time_tempo():
    """The synthetic phrase's per-frame jitter grows with its intensity; the raw acceleration
    is mostly jitter, so time_rate reads the faster rendition as slower, time_tempo does not."""
    low, high = (effort_descriptors(synthetic.phrase("punch", intensity=i, seed=9), bands=False)
                 for i in (0.6, 1.4))  # fmt: skip
    assert high.take_value("time_tempo") > low.take_value("time_tempo") + 0.1
    assert high.take_value("time_rate") < low.take_value("time_rate")


def test_flow_detail_of_a_sinusoid_is_the_log_of_what_the_smoothing_removes_over_what_it_keeps():
    for omega in (3.0, 6.0):
        d = effort_descriptors(swing(omega, 0.6, T=300), "right_arm", bands=False)
        g = np.exp(-((omega * DETAIL_SIGMA) ** 2) / 2)
        assert_allclose(d.take_value("flow_detail"), np.log((1 - g) / g), atol=0.15), omega
    clean = swing(3.0, 0.6)
    t = np.arange(clean.n_frames) / FPS
    j = clean.skeleton.index("RightArm")
    q = clean.rotations.copy()
    tremble = rot.from_axis_angle(np.array([1.0, 0.0, 0.0]), 0.03 * np.sin(2 * np.pi * 6.0 * t))
    q[:, j] = rot.multiply(q[:, j], tremble)
    tremor = Motion(clean.skeleton, clean.frame_time, q, clean.translations)
    dc, dt = (effort_descriptors(m, "right_arm", bands=False) for m in (clean, tremor))
    assert dt.take_value("flow_detail") > dc.take_value("flow_detail") + 1.0


def test_a_pure_sinusoid_has_a_flow_ratio_of_zero_at_any_amplitude_and_tempo():
    for omega, amp in ((2.0, 0.3), (5.0, 0.9)):
        d = effort_descriptors(swing(omega, amp), "right_arm", bands=False)
        assert abs(d.take_value("flow_jerk_ratio")) < 0.06, (omega, amp)


def test_a_larger_swing_is_stronger_at_the_same_time_descriptor():
    small, large = (
        effort_descriptors(swing(3.0, a), "right_arm", bands=False) for a in (0.3, 0.45)
    )
    assert_allclose(
        large.take_value("weight_energy") - small.take_value("weight_energy"),
        2 * np.log(1.5),
        atol=0.02,
    )
    assert abs(large.take_value("time_rate") - small.take_value("time_rate")) < 0.02


def test_a_smoother_version_of_a_take_reads_as_freer():
    jerky = synthetic.phrase("punch", seed=4)
    smooth = band_gain(jerky, [1 / 3], feet="free")  # the highest band: frame-to-frame detail
    dj, ds = (effort_descriptors(m, bands=True) for m in (jerky, smooth))
    assert ds.take_value("flow_jerk") < 0.7 * dj.take_value("flow_jerk")
    assert ds.take_value("band_L0") < dj.take_value("band_L0") - 0.5  # log10: 1/9 of the energy


def test_a_tremor_on_a_smooth_swing_reads_as_bound_in_the_flow_ratio():
    clean = swing(3.0, 0.6)
    t = np.arange(clean.n_frames) / FPS
    j = clean.skeleton.index("RightArm")
    q = clean.rotations.copy()
    tremble = rot.from_axis_angle(np.array([1.0, 0.0, 0.0]), 0.03 * np.sin(2 * np.pi * 6.0 * t))
    q[:, j] = rot.multiply(q[:, j], tremble)
    tremor = Motion(clean.skeleton, clean.frame_time, q, clean.translations)
    dc, dt = (effort_descriptors(m, "right_arm", bands=False) for m in (clean, tremor))
    assert dt.take_value("flow_jerk_ratio") > dc.take_value("flow_jerk_ratio") + 0.2
    assert dt.take_value("flow_jerk") > dc.take_value("flow_jerk")


def test_descriptors_do_not_depend_on_the_length_unit():
    m = synthetic.phrase("wave", seed=2)
    cm, metres = effort_descriptors(m), effort_descriptors(scaled(m, 0.01))
    assert_allclose(metres.take, cm.take, rtol=1e-6, atol=1e-9)
    assert_allclose(metres.frames, cm.frames, rtol=1e-6, atol=1e-9)


def test_a_region_that_does_not_move_has_no_energy():
    m = swing(3.0, joint="RightArm")
    table = descriptor_table(m, ("right_arm", "left_arm", "whole_body"), bands=False)
    assert table["left_arm"].take_value("weight_kinetic") < 1e-12
    assert table["right_arm"].take_value("weight_kinetic") > 1e-3
    assert table["whole_body"].take_value("weight_kinetic") < table["right_arm"].take_value(
        "weight_kinetic"
    )


def test_two_arms_swinging_against_each_other_are_less_aligned_than_one():
    one = swing(3.0, joint="RightArm")
    T = one.n_frames
    j = one.skeleton.index("LeftArm")
    q = one.rotations.copy()
    t = np.arange(T) / FPS
    q[:, j] = rot.multiply(q[:, j], rot.from_axis_angle(np.array([0.0, 0.0, 1.0]),
                                                         0.6 * np.sin(3.0 * t)))  # fmt: skip
    both = Motion(one.skeleton, one.frame_time, q, one.translations)
    a1 = effort_descriptors(one, bands=False).take_value("space_alignment")
    a2 = effort_descriptors(both, bands=False).take_value("space_alignment")
    assert a2 < a1


def test_per_frame_columns_follow_the_documented_names_and_shapes():
    m = synthetic.phrase("reach", seconds=2.0)
    d = effort_descriptors(m)
    assert d.names == DESCRIPTORS
    assert d.frames.shape == (m.n_frames, len(DESCRIPTORS)) and d.take.shape == (len(DESCRIPTORS),)
    assert np.isfinite(d.frames).all() and np.isfinite(d.take).all()
    assert set(d.take_dict()) == set(DESCRIPTORS)
    light = effort_descriptors(m, bands=False, frames=False)
    assert light.frames.shape == (0, 12)


def test_bad_inputs_are_refused_with_a_clear_message():
    m = synthetic.phrase("reach", seconds=2.0)
    with pytest.raises(ValueError, match="region"):
        effort_descriptors(m, region="tail")
    with pytest.raises(ValueError, match="window"):
        effort_descriptors(m, window=0.0)
    with pytest.raises(ValueError, match="at least 4 frames"):
        effort_descriptors(Motion(m.skeleton, m.frame_time, m.rotations[:3], m.translations[:3]))
    with pytest.raises(ValueError, match="Motion"):
        effort_descriptors("take")  # type: ignore[arg-type]
    sk = Skeleton(("a", "b"), np.array([-1, 0]), np.zeros((2, 3)), (("Xrotation",), ("Xrotation",)))
    with pytest.raises(ValueError, match="humanoid rig"):
        body_map(sk)
    with pytest.raises(ValueError, match="no descriptor"):
        effort_descriptors(m).column("grace")
