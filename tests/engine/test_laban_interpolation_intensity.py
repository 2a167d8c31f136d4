"""The interpolation family (7.5) and the intensity model (7.4) agree.

An ``interpolate`` job's family between a low and a high take (``timing="blend"``,
``feet="contact"``, its defaults) should read as more intense the larger alpha is: the
intensity classifier's ``high_fraction`` must not fall as alpha rises over -2 .. 2. The
synthetic test pins the cause of the old failure (extrapolating below the low take subtracted
the high take's extra motion and so *added* its mirror image); the real-data test is the
acceptance check on Bandai Namco raise-up-both-hands pairs held out of the classifier's
training.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab.io import read_bvh
from motionlab.kinematics import STANDARD_JOINTS, Motion, standard_skeleton
from motionlab.laban import features as lf
from motionlab.laban.intensity import NEUTRAL_REFERENCE_MODEL, IntensityClassifier
from motionlab.laban.interpolation import (
    Alignment,
    extrapolate_below_low,
    interpolate,
    interpolate_aligned,
)
from tests.conftest import data_files

ALPHAS = (-2.0, -1.0, 0.0, 0.5, 1.0, 1.5, 2.0)
#: Ties from counting frames: a take of 40-60 moving frames moves by 0.02 per frame.
TOLERANCE = 0.02
J = {name: i for i, name in enumerate(STANDARD_JOINTS)}


def _arm_take(swing: float, fps: float = 30.0, seconds: float = 3.0) -> Motion:
    """A standard figure raising the right arm over the take, its elbow oscillating at 2 Hz
    with amplitude ``swing`` (radians)."""
    T = int(seconds * fps)
    t = np.arange(T) / fps
    q = np.tile(rot.identity(), (T, 17, 1))
    q[:, J["RIGHT_HUMERUS"]] = rot.from_axis_angle([1.0, 0.0, 0.0], 1.5 * t / seconds)
    q[:, J["RIGHT_RADIUS"]] = rot.from_axis_angle(
        [0.0, 0.0, 1.0], 0.3 + swing * np.sin(2 * np.pi * 2.0 * t)
    )
    return Motion(standard_skeleton(), 1.0 / fps, q, np.zeros((T, 17, 3)))


def _elbow_speed(q: np.ndarray, fps: float = 30.0) -> float:
    w = rot.angular_velocity(q[:, J["RIGHT_RADIUS"]], 1.0 / fps)
    return float(np.linalg.norm(w, axis=-1).mean())


def test_extrapolating_below_the_low_take_adds_no_mirror_image_of_the_high_takes_extra_motion():
    """Low: a steady raise. High: the same raise with a swinging elbow. The plain slerp at
    alpha = -2 swings the elbow twice as hard as the high take does, the other way round; the
    rule of step 2 keeps the low take's still elbow (and the slow difference: none here)."""
    low, high = _arm_take(0.0), _arm_take(0.4)
    path = np.column_stack([np.arange(low.n_frames)] * 2)
    al = Alignment(low=low, high=high, path=path, distance=0.0)
    plain = rot.slerp(low.rotations, high.rotations, -2.0)
    assert _elbow_speed(plain) > 1.9 * _elbow_speed(high.rotations)
    q, _ = interpolate_aligned(al, -2.0)
    assert _elbow_speed(q) < 0.15 * _elbow_speed(high.rotations)  # the window's ends leave some
    # The humerus, which both takes move alike, still follows the low take.
    h = J["RIGHT_HUMERUS"]
    assert rot.distance(q[:, h], low.rotations[:, h]).max() < 1e-9


def test_extrapolate_below_low_is_slerp_without_smoothing_and_the_low_take_at_zero():
    rng = np.random.default_rng(4)
    ql = rot.normalize(rng.normal(size=(30, 5, 4)))
    qh = rot.normalize(ql + 0.3 * rng.normal(size=(30, 5, 4)))
    for alpha in (-2.0, -0.5):
        assert_allclose(extrapolate_below_low(ql, qh, alpha, 0), rot.slerp(ql, qh, alpha),
                        atol=1e-12)  # fmt: skip
    assert rot.distance(extrapolate_below_low(ql, qh, 0.0, 15), ql).max() < 1e-9
    # Continuous in alpha across 0, where the slerp side begins.
    low, high = _arm_take(0.0), _arm_take(0.4)
    al = Alignment(low, high, np.column_stack([np.arange(low.n_frames)] * 2), 0.0)
    below, above = (interpolate_aligned(al, a)[0] for a in (-1e-6, 1e-6))
    assert rot.distance(below, above).max() < 1e-5
    with pytest.raises(ValueError, match="alpha"):
        extrapolate_below_low(ql, qh, 0.5, 3)


# --------------------------------------------------------------------------- real takes

RAISE = "bandai-namco-motiondataset-2/data/dataset-2_raise-up-both-hands_{}_{:03d}.bvh"
#: Pairs (exhausted = low, active = high) held out of training; the model learns the rest.
HELD_OUT = (1, 4, 7, 10)


def _load(style: str, k: int) -> Motion:
    paths = data_files(RAISE.format(style, k))
    if not paths:
        pytest.fail(f"expected the Bandai Namco raise-up-both-hands takes ({style} {k:03d})")
    return read_bvh(paths[0])


@pytest.fixture(scope="module")
def raise_up(motion_data_dir: Path) -> dict:
    normal = [lf.to_standard(_load("normal", k)) for k in range(1, 11)]
    motions, labels = [], []
    for k in range(1, 11):
        if k in HELD_OUT:
            continue
        for style, label in (("active", "high"), ("exhausted", "low")):
            motions.append(lf.to_standard(_load(style, k)))
            labels.append(label)
    neutral = IntensityClassifier(**NEUTRAL_REFERENCE_MODEL)
    neutral.fit(motions, labels, [normal] * len(motions))
    absolute = IntensityClassifier().fit(motions, labels)
    return {"normal": normal, "neutral": neutral, "absolute": absolute}


@pytest.mark.data
def test_the_intensity_model_reads_the_interpolation_family_as_rising_with_alpha(raise_up):
    """Measured (neutral-reference model trained on the other six pairs, high_fraction at
    alpha -2 .. 2): every held-out pair 0.00 at -2, -1 and 0, 0.16-0.24 at 0.5 and 1.00 from
    1 on. Before the smoothed extrapolation below the low take (interpolation step 2) pair 4
    read 0.34 0.29 0.00, pair 7 0.06 0.25 0.00 and pair 10 0.21 0.18 0.00 at -2, -1, 0. The
    older absolute model (printed, not asserted) now reads 0.00 at -2, -1 and 0 here too
    (before: pair 4 0.25 0.17 0.00)."""
    neutral, absolute, normal = raise_up["neutral"], raise_up["absolute"], raise_up["normal"]
    print("\nhigh_fraction over alpha", " ".join(f"{a:5.1f}" for a in ALPHAS))
    failures = []
    for k in HELD_OUT:
        low, high = _load("exhausted", k), _load("active", k)
        family = interpolate(low, high, list(ALPHAS), timing="blend", feet="contact")
        rows = {
            "neutral": [neutral.classify_take(m, normal)["high_fraction"] for m in family],
            "absolute": [absolute.classify_take(m)["high_fraction"] for m in family],
        }
        for name, hf in rows.items():
            print(f"pair {k:03d} {name:8s}      " + " ".join(f"{v:5.2f}" for v in hf))
        hf = rows["neutral"]
        for (a0, f0), (a1, f1) in itertools.pairwise(zip(ALPHAS, hf, strict=True)):
            if f1 < f0 - TOLERANCE:
                failures.append(f"pair {k}: {f0:.2f} at alpha {a0} > {f1:.2f} at alpha {a1}")
        assert hf[ALPHAS.index(1.0)] > hf[ALPHAS.index(0.0)], f"pair {k}: high not above low"
    assert not failures, failures
