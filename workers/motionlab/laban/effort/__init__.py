"""Laban Effort: descriptors, models and knobs (dissertation 7.1-7.5; issue 18's engine).

Conventions (``backend/laban/models.py``): each factor a signed value in ``[-1, 1]``; Space +1
Direct / -1 Indirect, Weight +1 Strong / -1 Light, Time +1 Sudden / -1 Sustained, Flow +1 Bound /
-1 Free; arrays of factors are ordered as :data:`FACTORS`.

One topic per private module, re-exported here:

* ``_regions`` - body regions, Winter's segment table, where a rig keeps the standard joints.
* ``_descriptors`` - the computable descriptors of Larboulette and Gibet (2015), their
  decorrelated joint-space forms, and 7.3 band energies, per frame and per take.
* ``_model`` - the descriptor prior, the learned ridge model, grouped cross-validation and
  training from per-frame annotations.
* ``_warp``, ``_ik`` - the time warp and the wrist-path (Space) edit.
* ``_edit`` - the knobs: a regularised Levenberg-Marquardt solve over the edit space, and the
  linearised preview.
* ``_synthetic`` - SYNTHETIC takes with known Effort.
"""

from ._descriptors import (
    BAND_DESCRIPTORS,
    DECORRELATED_DESCRIPTORS,
    DEFAULT_WINDOW,
    DESCRIPTOR_SIGNS,
    DESCRIPTORS,
    DETAIL_SIGMA,
    FACTOR_DESCRIPTORS,
    LITERATURE_DESCRIPTORS,
    RAW_FACTOR_DESCRIPTORS,
    SPACE_WINDOW,
    EffortDescriptors,
    body_points,
    descriptor_table,
    effort_descriptors,
    kinetic_energy,
)
from ._edit import (
    GAIN_MAX,
    GAIN_MIN,
    KNOB_RANGE,
    PARAMETERS,
    TOLERANCE,
    EffortEditor,
    PreviewResult,
    edit_effort,
    make_continuous,
    prepare,
)
from ._model import (
    MIN_ANNOTATED_FRAMES,
    MIN_TAKES,
    DescriptorPrior,
    EffortRegressor,
    EffortTraining,
    cross_validate_effort,
    effort_features,
    model_from_dict,
    train_effort_model,
)
from ._regions import FACTORS, POLES, REGIONS, SEGMENTS, BodyMap, body_map, check_region
from ._synthetic import SYNTHETIC_PHRASES, synthetic_effort_takes
from ._warp import RATE_MAX, RATE_MIN

__all__ = [
    "BAND_DESCRIPTORS",
    "DECORRELATED_DESCRIPTORS",
    "DEFAULT_WINDOW",
    "DESCRIPTORS",
    "DESCRIPTOR_SIGNS",
    "DETAIL_SIGMA",
    "FACTORS",
    "FACTOR_DESCRIPTORS",
    "GAIN_MAX",
    "GAIN_MIN",
    "KNOB_RANGE",
    "LITERATURE_DESCRIPTORS",
    "MIN_ANNOTATED_FRAMES",
    "MIN_TAKES",
    "PARAMETERS",
    "POLES",
    "RATE_MAX",
    "RATE_MIN",
    "RAW_FACTOR_DESCRIPTORS",
    "REGIONS",
    "SEGMENTS",
    "SPACE_WINDOW",
    "SYNTHETIC_PHRASES",
    "TOLERANCE",
    "BodyMap",
    "DescriptorPrior",
    "EffortDescriptors",
    "EffortEditor",
    "EffortRegressor",
    "EffortTraining",
    "PreviewResult",
    "body_map",
    "body_points",
    "check_region",
    "cross_validate_effort",
    "descriptor_table",
    "edit_effort",
    "effort_descriptors",
    "effort_features",
    "kinetic_energy",
    "make_continuous",
    "model_from_dict",
    "prepare",
    "synthetic_effort_takes",
    "train_effort_model",
]
