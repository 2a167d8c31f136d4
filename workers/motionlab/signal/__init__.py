"""Signal processing for motion data (dissertation 3.1, 5.1.1-5.1.2, 7.3).

* :mod:`.cleaning` - gap filling, Kalman/RTS smoothing, moving average, zero-phase low-pass.
* :mod:`.dtw` - dynamic time warping (Euclidean or quaternion geodesic cost, 7.3 weights) and
  helpers that put two takes on a common time axis.
* :mod:`.bands` - Bruderlin-Williams Laplacian pyramid, equaliser gains, 7.3 band mixing, and
  the quaternion version in log-map space.
* :mod:`.timenorm` - movement bounds and Fourier time normalisation (7.3).

Time is always axis 0. The most used functions are re-exported here, except the function
``dtw.dtw``: re-exporting it would shadow the submodule ``motionlab.signal.dtw`` (so that
``from motionlab.signal import dtw`` gives the module). Call ``dtw.dtw(a, b)``.
"""

from motionlab.signal.bands import (
    QuaternionPyramid,
    apply_gains,
    band_count,
    laplacian_pyramid,
    mix_bands,
    quaternion_pyramid,
    quaternion_reconstruct,
    reconstruct,
)
from motionlab.signal.cleaning import fill_gaps, kalman_smooth, lowpass, moving_average
from motionlab.signal.dtw import (
    align,
    cost_matrix,
    dtw_from_cost,
    geodesic_cost_matrix,
    path_cost,
    warp,
    warp_to_reference,
)
from motionlab.signal.timenorm import angular_speed, movement_bounds, time_normalize

__all__ = [
    "QuaternionPyramid",
    "align",
    "angular_speed",
    "apply_gains",
    "band_count",
    "cost_matrix",
    "dtw_from_cost",
    "fill_gaps",
    "geodesic_cost_matrix",
    "kalman_smooth",
    "laplacian_pyramid",
    "lowpass",
    "mix_bands",
    "movement_bounds",
    "moving_average",
    "path_cost",
    "quaternion_pyramid",
    "quaternion_reconstruct",
    "reconstruct",
    "time_normalize",
    "warp",
    "warp_to_reference",
]
