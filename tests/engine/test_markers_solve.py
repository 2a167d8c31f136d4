"""Specification of the skeleton solve's pieces (motionlab.markers.solve) that need no capture;
the solve itself is measured on the shared CMU captures (tests/jobs/test_markers_solve.py)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from motionlab import rotations as rot
from motionlab import synthetic
from motionlab.markers.solve import resolve_markerset, scale_motion, weighted_rotation
from motionlab.spine.markersets import CMU_41, PLUG_IN_GAIT


def test_weighted_rotation_recovers_a_rotation_and_ignores_zero_weights():
    rng = np.random.default_rng(0)
    R = rot.to_matrix(rot.normalize(rng.normal(size=(5, 4))))
    a = rng.normal(size=(5, 6, 3))
    b = np.einsum("tij,tkj->tki", R, a)
    b[:, 5] += 10.0  # an outlier that weighs nothing
    w = np.ones((5, 6))
    w[:, 5] = 0.0
    assert_allclose(weighted_rotation(a, b, w), R, atol=1e-10)


def test_a_markerset_is_resolved_by_name_mapping_or_detection():
    labels = sorted(CMU_41.markers)
    assert resolve_markerset(None, labels) == (CMU_41, {})
    assert resolve_markerset("cmu-41", labels)[0] is CMU_41
    renamed = [f"X_{lab}" for lab in labels]
    ms, rename = resolve_markerset(
        {"base": "cmu-41", "labels": {lab: f"X_{lab}" for lab in labels}}, renamed
    )
    assert ms is CMU_41 and rename["X_C7"] == "C7"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("plug-in-gait", "lacks markers"),
        ("nope", "unknown marker set"),
        ({"base": "cmu-41", "labels": {"C7": "absent"}}, "the take lacks: \\['absent'\\]"),
        ({"base": "cmu-41", "labels": {"C7": "A", "T10": "A"}}, "same capture label"),
        ({"base": "cmu-41", "extra": 1}, "keys base and labels"),
        (41, "name or"),
    ],
)
def test_a_markerset_the_take_cannot_fill_is_refused_with_the_reason(spec, message):
    with pytest.raises(ValueError, match=message):
        resolve_markerset(spec, [*sorted(CMU_41.markers), "A"])
    assert PLUG_IN_GAIT.markers - CMU_41.markers  # the sets differ (the first case's premise)


def test_scaling_a_motion_scales_every_length_and_keeps_the_rotations():
    m = synthetic.phrase("walk", seconds=0.5)
    s = scale_motion(m, 100.0)
    assert_allclose(s.skeleton.offsets, m.skeleton.offsets * 100.0)
    assert_allclose(s.translations, m.translations * 100.0)
    assert_allclose(s.rotations, m.rotations)
    with pytest.raises(ValueError, match="positive"):
        scale_motion(m, 0.0)
