"""Raw optical markers to usable motion (dissertation 5.1.2): gap reports and gap filling.

One topic per module: :mod:`~motionlab.markers.gaps` finds and reports the gaps of a capture,
:mod:`~motionlab.markers.fill` fills them (linear, spline, pattern, rigid body, PCA, and the
per-gap cross-validated choice ``auto``) and :mod:`~motionlab.markers.clean` runs the whole
clean-up (fill, then a zero-phase filter whose cut-off comes from Winter's residual analysis).
"""

from __future__ import annotations

from .gaps import Gap, find_gaps, gap_report

__all__ = ["Gap", "find_gaps", "gap_report"]
