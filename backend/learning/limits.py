"""The bounds one job may ask for: the one home of each, imported by job params and services.

Ranges that are the method's own (the alpha range of 7.5, the squash-and-stretch knob) live in
the engine and are re-exported here, so a bound is written once.
"""

from __future__ import annotations

from motionlab.laban.interpolation import ALPHA_RANGE
from motionlab.spine.pipeline import C_RANGE

__all__ = [
    "ALPHA_RANGE",
    "C_RANGE",
    "MAX_ALPHAS",
    "MAX_BAND_VALUES",
    "MAX_DTW_CELLS",
    "MAX_JOINTS",
]

#: Upper bounds on list parameters. A pyramid has at most 16 levels here (``levels``), so 17
#: per-band values; 16 alphas are a generous family (the survey design uses 9); 256 joints
#: cover every rig in the shared data (the largest, Character Creator's, has 100). Anything
#: longer is a typo or an attack (5,000 alphas made 5,000 takes and held the database for
#: minutes).
MAX_BAND_VALUES = 17
MAX_ALPHAS = 16
MAX_JOINTS = 256
#: DTW between two takes costs (frames of one) x (frames of the other) in time and memory; 16
#: million cells is one 4,000-frame pair, some 15 s of worker time (the survey budget too,
#: see surveys.services).
MAX_DTW_CELLS = 16_000_000
