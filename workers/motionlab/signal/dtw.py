"""Dynamic time warping of takes (dissertation 3.1 and 7.3).

3.1 (after Bruderlin and Williams): DTW finds "the optimal sample correspondence between two
signals" by dynamic programming over a cost between their frames; B's frames may map to several
frames of A (substitution, deletion, insertion). 7.3 uses it to align a high- and a low-intensity
performance of the Neutral Phrase before their frequency bands are mixed, and defines the path
and the weighted distance::

    i(0) = 0, i(p) = n, i(h+1) ∈ {i(h), i(h) + 1}   (likewise j(h) for the second series)
    D(a, b) = Σ_h w(h) d(a_{i(h)}, b_{j(h)})
    w(h)    = ½ (t_{i(h)} - t_{i(h-1)} + u_{j(h)} - u_{j(h-1)})

with ``t`` and ``u`` the sample times of ``a`` and ``b``. Here the path uses 0-based frame
indices, so it starts at ``(0, 0)`` and ends at ``(n - 1, m - 1)``; every step is one of
``(1, 1)``, ``(1, 0)``, ``(0, 1)``.

Two step patterns are offered (``step_pattern``):

* ``"symmetric"`` - every path cell weighs 1: ``D = Σ_h d(a_i, b_j)``, the usual DTW (tslearn's
  ``dtw_path_from_metric``; tslearn's ``dtw`` and dtaidistance's ``distance`` report
  ``sqrt(Σ (a_i - b_j)²)``, i.e. ``sqrt`` of this with ``metric="sqeuclidean"``).
* ``"weighted"`` - the 7.3 weights. With uniform sampling a diagonal step weighs ``dt`` and a
  horizontal or vertical step ``dt / 2``, so stretching time is not free. The total weight of
  any path telescopes to ``w(0) + ½ (t_n - t_0 + u_m - u_0)``, the same for every path, so
  ``D / Σ w`` is a path-independent normalised (mean) cost. ``w(0)``, which the formula leaves
  undefined (there is no ``h = -1``), is taken as a diagonal step of the first sample spacings.

The accumulation runs row by row; within a row the horizontal dependency is a min-plus prefix
scan, solved exactly with a cumulative sum and ``np.minimum.accumulate``, so each row is a
handful of vectorised numpy calls (about 0.05-0.1 s for 2,000 x 2,000 frames, the same order
as tslearn's numba loop, which offers only the symmetric pattern and needs a JIT compilation on
first use). The geodesic cost matrix, not the accumulation, dominates the total (see
``tests/bench/bench_signal.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.distance import cdist

from motionlab import rotations

__all__ = [
    "align",
    "cost_matrix",
    "dtw",
    "dtw_from_cost",
    "geodesic_cost_matrix",
    "path_cost",
    "sakoe_chiba_band",
    "warp",
    "warp_to_reference",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
Metric = Literal["euclidean", "sqeuclidean", "geodesic"] | Callable[..., ArrayLike]
StepPattern = Literal["symmetric", "weighted"]

# Rows of ``a`` processed together in the geodesic cost matrix: large enough to amortise the
# Python overhead, small enough that the (J, rows, m) block stays near the CPU caches.
_GEODESIC_BLOCK_ROWS = 16
# |p . q| above this is recomputed through atan2: arccos near 1 loses half its digits.
_NEAR_ONE = 1.0 - 1e-8


# ------------------------------------------------------------------------------- cost matrices


def _as_frames(x: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (n, ...) with n >= 1 frames; got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or infinite values; clean the take first")
    return arr


def _as_quat_take(x: ArrayLike, name: str) -> FloatArray:
    arr = _as_frames(x, name)
    if arr.ndim == 2 and arr.shape[1] == 4:
        arr = arr[:, None, :]
    if arr.ndim != 3 or arr.shape[2] != 4:
        raise ValueError(f"{name} must be a quaternion take (n, J, 4) or (n, 4); got {arr.shape}")
    return np.asarray(rotations.normalize(arr))


def geodesic_cost_matrix(a: ArrayLike, b: ArrayLike, workers: int = 1) -> FloatArray:
    """Frame-to-frame cost ``C[i, j] = Σ_k dist(a[i, k], b[j, k])`` of two quaternion takes.

    ``dist`` is the geodesic rotation angle ``2 arccos|p · q|`` of :func:`rotations.distance`
    (6.1.1), in radians, summed (not squared) over the ``J`` joints; ``a`` is ``(n, J, 4)``,
    ``b`` is ``(m, J, 4)`` (``(n, 4)`` means one joint), and the result is ``(n, m)``. The dot
    products come from batched matrix products over blocks of rows, and entries with
    ``|p · q|`` within 1e-8 of 1 are recomputed with ``atan2`` as :func:`rotations.distance` does,
    so nearly equal frames get accurate small costs (identical frames cost ~1e-15, not ~1e-7).

    ``workers > 1`` computes row blocks in that many threads (numpy releases the GIL in these
    kernels); the result is identical. The default stays single-threaded so that Celery workers
    sharing a machine do not oversubscribe it.
    """
    A = _as_quat_take(a, "a")
    B = _as_quat_take(b, "b")
    if A.shape[1] != B.shape[1]:
        raise ValueError(f"a and b must have the same joint count; got {A.shape} and {B.shape}")
    n, m = A.shape[0], B.shape[0]
    Bt = np.ascontiguousarray(B.transpose(1, 2, 0))  # (J, 4, m)
    if int(workers) != workers or workers < 1:
        raise ValueError(f"workers must be a positive integer; got {workers!r}")
    out = np.empty((n, m))

    def block(start: int) -> None:
        rows = slice(start, min(start + _GEODESIC_BLOCK_ROWS, n))
        d = np.matmul(A[rows].transpose(1, 0, 2), Bt)  # (J, rows, m)
        np.abs(d, out=d)
        near = d > _NEAR_ONE
        np.minimum(d, 1.0, out=d)
        np.arccos(d, out=d)
        if near.any():
            k, ii, jj = np.nonzero(near)
            d[k, ii, jj] = 0.5 * rotations.distance(A[rows][ii, k], B[jj, k])
        d.sum(axis=0, out=out[rows])

    starts = range(0, n, _GEODESIC_BLOCK_ROWS)
    if workers == 1:
        for start in starts:
            block(start)
    else:
        with ThreadPoolExecutor(max_workers=int(workers)) as pool:
            list(pool.map(block, starts))
    out *= 2.0
    return out


def cost_matrix(
    a: ArrayLike, b: ArrayLike, metric: Metric = "euclidean", workers: int = 1
) -> FloatArray:
    """Pairwise frame cost ``C[i, j] = d(a_i, b_j)``, shape ``(n, m)``.

    ``metric``:

    * ``"euclidean"`` - ``|a_i - b_j|`` of frames flattened to vectors (``a`` is ``(n, ...)``);
    * ``"sqeuclidean"`` - ``|a_i - b_j|²`` (the convention of tslearn's and dtaidistance's DTW);
    * ``"geodesic"`` - quaternion takes ``(n, J, 4)``: :func:`geodesic_cost_matrix` (``workers``
      threads);
    * a callable ``f(a, b) -> (n, m)`` evaluated once on the whole arrays (vectorised, not per
      pair), e.g. ``lambda a, b: my_cost(a[:, None], b[None])``.
    """
    if callable(metric):
        A, B = _as_frames(a, "a"), _as_frames(b, "b")
        C = np.asarray(metric(A, B), dtype=np.float64)
        if C.shape != (A.shape[0], B.shape[0]):
            raise ValueError(
                f"metric must return shape ({A.shape[0]}, {B.shape[0]}); got {C.shape}"
            )
        return C
    if metric == "geodesic":
        return geodesic_cost_matrix(a, b, workers)
    if metric not in ("euclidean", "sqeuclidean"):
        raise ValueError(
            f"metric must be 'euclidean', 'sqeuclidean', 'geodesic' or a callable; got {metric!r}"
        )
    A, B = _as_frames(a, "a"), _as_frames(b, "b")
    A2, B2 = A.reshape(A.shape[0], -1), B.reshape(B.shape[0], -1)
    if A2.shape[1] != B2.shape[1]:
        raise ValueError(f"a and b frames must have the same size; got {A.shape} and {B.shape}")
    return np.asarray(cdist(A2, B2, metric=metric), dtype=np.float64)


# ----------------------------------------------------------------------------------- windows


def sakoe_chiba_band(n: int, m: int, radius: int | None) -> tuple[IntArray, IntArray]:
    """Per-row allowed column range ``lo[i] <= j <= hi[i]`` of a Sakoe-Chiba window.

    The band follows the straight line from ``(0, 0)`` to ``(n - 1, m - 1)``:
    ``|j - i (m - 1) / (n - 1)| <= radius`` frames. For equal lengths that is the classic
    ``|i - j| <= radius`` (what tslearn's ``sakoe_chiba_radius`` does too; for unequal lengths
    tslearn widens the band on one side instead of tilting it). ``radius=None`` allows every
    cell.
    """
    if n < 1 or m < 1:
        raise ValueError(f"lengths must be >= 1; got n={n}, m={m}")
    if radius is None:
        return np.zeros(n, dtype=np.intp), np.full(n, m - 1, dtype=np.intp)
    if radius < 0 or not np.isfinite(radius):
        raise ValueError(f"window must be a non-negative radius in frames or None; got {radius}")
    slope = (m - 1) / (n - 1) if n > 1 else 0.0
    centre = np.arange(n) * slope
    # The small epsilon keeps cells exactly on the band edge despite rounding of the slope.
    lo = np.clip(np.ceil(centre - radius - 1e-9), 0, m - 1).astype(np.intp)
    hi = np.clip(np.floor(centre + radius + 1e-9), 0, m - 1).astype(np.intp)
    hi[-1] = m - 1
    return lo, hi


# ----------------------------------------------------------------------------- accumulation


def _step_weights(
    n: int,
    m: int,
    step_pattern: StepPattern,
    times_a: ArrayLike | None,
    times_b: ArrayLike | None,
) -> tuple[float, FloatArray, FloatArray]:
    """``w(0)`` and the half sample spacings ``Δt_i / 2`` (length n) and ``Δu_j / 2`` (length m).

    Diagonal weight into (i, j) is ``ha[i] + hb[j]``, vertical ``ha[i]``, horizontal ``hb[j]``.
    """
    if step_pattern == "symmetric":
        if times_a is not None or times_b is not None:
            raise ValueError("times_a / times_b only apply to step_pattern='weighted'")
        return 1.0, np.ones(n), np.ones(m)
    if step_pattern != "weighted":
        raise ValueError(f"step_pattern must be 'symmetric' or 'weighted'; got {step_pattern!r}")

    def spacing(times: ArrayLike | None, length: int, name: str) -> FloatArray:
        if times is None:
            return np.ones(length)
        tt = np.asarray(times, dtype=np.float64)
        if tt.shape != (length,):
            raise ValueError(f"{name} must have shape ({length},); got {tt.shape}")
        d = np.diff(tt)
        if length > 1 and not (d > 0).all():
            raise ValueError(f"{name} must be strictly increasing")
        # The first sample has no predecessor: reuse the first spacing (w(0), module notes).
        return np.concatenate([[d[0] if length > 1 else 1.0], d])

    da, db = spacing(times_a, n, "times_a"), spacing(times_b, m, "times_b")
    return 0.5 * (da[0] + db[0]), 0.5 * da, 0.5 * db


def _accumulate(
    C: FloatArray,
    lo: IntArray,
    hi: IntArray,
    w0: float,
    ha: FloatArray,
    hb: FloatArray,
    symmetric: bool,
) -> FloatArray:
    n, m = C.shape
    D = np.full((n, m), np.inf)
    for i in range(n):
        a, b = int(lo[i]), int(hi[i]) + 1
        c = C[i, a:b]
        if i == 0:
            t = np.full(b - a, np.inf)
            if a == 0:
                t[0] = w0 * c[0]
        else:
            up = D[i - 1, a:b]
            diag = np.empty(b - a)
            diag[0] = D[i - 1, a - 1] if a > 0 else np.inf
            diag[1:] = D[i - 1, a : b - 1]
            if symmetric:
                t = np.minimum(diag, up) + c
            else:
                t = np.minimum(diag + (ha[i] + hb[a:b]) * c, up + ha[i] * c)
        # D[j] = min(t[j], D[j-1] + e[j])  =>  D = E + cummin(t - E),  E = cumsum(e).
        e = c if symmetric else hb[a:b] * c
        E = np.cumsum(e)
        D[i, a:b] = E + np.minimum.accumulate(t - E)
    return D


def _backtrack(
    D: FloatArray, C: FloatArray, ha: FloatArray, hb: FloatArray, symmetric: bool
) -> IntArray:
    n, m = D.shape
    i, j = n - 1, m - 1
    path = [(i, j)]
    inf = np.inf
    while i > 0 or j > 0:
        if i == 0:
            j -= 1
        elif j == 0:
            i -= 1
        else:
            c = C[i, j]
            if symmetric:
                cand = (D[i - 1, j - 1], D[i - 1, j], D[i, j - 1])
            else:
                cand = (
                    D[i - 1, j - 1] + (ha[i] + hb[j]) * c,
                    D[i - 1, j] + ha[i] * c,
                    D[i, j - 1] + hb[j] * c,
                )
            # Ties prefer the diagonal, then (i-1, j), as tslearn does.
            k = 0
            best = cand[0]
            if cand[1] < best:
                k, best = 1, cand[1]
            if cand[2] < best:
                k = 2
            if best == inf and cand[2] == inf:  # pragma: no cover - guarded by feasibility
                raise RuntimeError("DTW backtracking left the window")
            if k == 0:
                i, j = i - 1, j - 1
            elif k == 1:
                i -= 1
            else:
                j -= 1
        path.append((i, j))
    return np.asarray(path[::-1], dtype=np.intp)


def _validate_path(path: ArrayLike, n: int | None = None, m: int | None = None) -> IntArray:
    p = np.asarray(path)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 1:
        raise ValueError(f"path must have shape (p, 2) of (i, j) pairs; got {p.shape}")
    if not np.issubdtype(p.dtype, np.integer) and not np.array_equal(p, np.round(p)):
        raise ValueError("path must contain integer frame indices")
    p = p.astype(np.intp)
    steps = np.diff(p, axis=0)
    if ((steps < 0) | (steps > 1)).any() or (steps.sum(axis=1) == 0).any():
        raise ValueError("path steps must be (1, 1), (1, 0) or (0, 1)")
    if tuple(p[0]) != (0, 0):
        raise ValueError(f"path must start at (0, 0); starts at {tuple(p[0])}")
    if n is not None and m is not None and tuple(p[-1]) != (n - 1, m - 1):
        raise ValueError(f"path must end at ({n - 1}, {m - 1}); ends at {tuple(p[-1])}")
    return p


def path_cost(
    cost: ArrayLike,
    path: ArrayLike,
    step_pattern: StepPattern = "symmetric",
    times_a: ArrayLike | None = None,
    times_b: ArrayLike | None = None,
) -> float:
    """``D = Σ_h w(h) C[i(h), j(h)]`` of a given path under a step pattern (7.3)."""
    C = np.asarray(cost, dtype=np.float64)
    if C.ndim != 2:
        raise ValueError(f"cost must have shape (n, m); got {C.shape}")
    n, m = C.shape
    p = _validate_path(path, n, m)
    w0, ha, hb = _step_weights(n, m, step_pattern, times_a, times_b)
    vals = C[p[:, 0], p[:, 1]]
    if step_pattern == "symmetric":
        return float(vals.sum())
    steps = np.diff(p, axis=0)
    w = np.concatenate([[w0], steps[:, 0] * ha[p[1:, 0]] + steps[:, 1] * hb[p[1:, 1]]])
    return float(w @ vals)


def dtw_from_cost(
    cost: ArrayLike,
    window: int | None = None,
    step_pattern: StepPattern = "symmetric",
    times_a: ArrayLike | None = None,
    times_b: ArrayLike | None = None,
) -> tuple[float, IntArray]:
    """DTW on a precomputed ``(n, m)`` cost matrix; returns ``(distance, path)``.

    ``window`` is a Sakoe-Chiba radius in frames (:func:`sakoe_chiba_band`) or ``None``;
    ``step_pattern`` and ``times_a`` / ``times_b`` (sample times for the 7.3 weights, default
    frame indices) are described in the module docstring. ``path`` is an ``(p, 2)`` integer
    array of ``(i, j)`` pairs from ``(0, 0)`` to ``(n - 1, m - 1)``; ``distance`` is
    :func:`path_cost` of that path. Raises ``ValueError`` if the window admits no path.
    """
    C = np.asarray(cost, dtype=np.float64)
    if C.ndim != 2 or C.shape[0] < 1 or C.shape[1] < 1:
        raise ValueError(f"cost must have shape (n, m) with n, m >= 1; got {C.shape}")
    n, m = C.shape
    lo, hi = sakoe_chiba_band(n, m, window)
    if (lo > hi).any() or (lo[1:] > hi[:-1] + 1).any():
        raise ValueError(
            f"window radius {window} admits no warping path between {n} and {m} frames; widen it"
        )
    if not np.isfinite(C).all():
        # Only costs inside the band are used, so only they must be finite.
        for i in range(n):
            if not np.isfinite(C[i, lo[i] : hi[i] + 1]).all():
                raise ValueError(f"cost row {i} has NaN or infinite entries inside the window")
    w0, ha, hb = _step_weights(n, m, step_pattern, times_a, times_b)
    symmetric = step_pattern == "symmetric"
    D = _accumulate(C, lo, hi, w0, ha, hb, symmetric)
    if not np.isfinite(D[-1, -1]):
        raise ValueError(
            f"window radius {window} admits no warping path between {n} and {m} frames; widen it"
        )
    path = _backtrack(D, C, ha, hb, symmetric)
    return path_cost(C, path, step_pattern, times_a, times_b), path


def dtw(
    a: ArrayLike,
    b: ArrayLike,
    metric: Metric = "euclidean",
    window: int | None = None,
    step_pattern: StepPattern = "symmetric",
    times_a: ArrayLike | None = None,
    times_b: ArrayLike | None = None,
    workers: int = 1,
) -> tuple[float, IntArray]:
    """Dynamic time warping of two takes (3.1, 7.3); returns ``(distance, path)``.

    Parameters
    ----------
    a, b : arrays ``(n, ...)`` and ``(m, ...)``
        Frames on axis 0: vectors ``(n, D)`` (or ``(n,)``) for the Euclidean metrics, or
        quaternion takes ``(n, J, 4)`` for ``metric="geodesic"``.
    metric : "euclidean", "sqeuclidean", "geodesic" or callable
        Per-frame cost, see :func:`cost_matrix`. ``"geodesic"`` sums the per-joint geodesic
        angles ``2 arccos|p · q|`` (radians, unsquared) over joints.
    window : int or None
        Sakoe-Chiba radius in frames around the diagonal (:func:`sakoe_chiba_band`).
    step_pattern : "symmetric" or "weighted"
        Unit weights, or the 7.3 weights ``w(h)`` (module docstring).
    times_a, times_b : arrays, optional
        Sample times for the weighted pattern; default is frame indices (uniform spacing).
    workers : int
        Threads for the geodesic cost matrix (:func:`geodesic_cost_matrix`).

    Returns
    -------
    distance : float
        ``Σ_h w(h) d(a_{i(h)}, b_{j(h)})`` along the optimal path.
    path : (p, 2) int array
        Monotone ``(i, j)`` pairs from ``(0, 0)`` to ``(n - 1, m - 1)``.
    """
    C = cost_matrix(a, b, metric, workers)
    return dtw_from_cost(C, window, step_pattern, times_a, times_b)


# ------------------------------------------------------------------------------------ warping


def warp(x: ArrayLike, path: ArrayLike, side: Literal[0, 1] = 0) -> FloatArray:
    """Resample ``x`` onto the common warped time axis of ``path``: ``x[path[:, side]]``.

    ``side=0`` if ``x`` is the first series of the DTW (``a``), ``1`` for the second. The result
    has one frame per path step (``len(path)`` frames); frames are repeated where the other
    series dwells, which is the "substitution, deletion and insertion" of 3.1. Any trailing
    shape is carried along, e.g. ``(n, J, 4)`` quaternions or ``(n, J, 3)`` log-map vectors.
    """
    if side not in (0, 1):
        raise ValueError(f"side must be 0 (first series) or 1 (second series); got {side!r}")
    arr = np.asarray(x)
    if arr.ndim == 0:
        raise ValueError("x must have shape (n, ...); got a scalar")
    p = _validate_path(path)
    if p[-1, side] != arr.shape[0] - 1:
        raise ValueError(
            f"path side {side} ends at frame {p[-1, side]} but x has {arr.shape[0]} frames"
        )
    return np.asarray(arr[p[:, side]])


def align(a: ArrayLike, b: ArrayLike, path: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Both series on the common warped axis: ``(warp(a, path, 0), warp(b, path, 1))``.

    The two results have equal length (``len(path)``) and corresponding frames, ready for
    frequency-band mixing (:func:`motionlab.signal.bands.mix_bands`, 7.3).
    """
    return warp(a, path, 0), warp(b, path, 1)


def warp_to_reference(x: ArrayLike, path: ArrayLike, side: Literal[0, 1] = 1) -> FloatArray:
    """Resample series ``side`` onto the *other* series' own frames (the reference timeline).

    For every frame ``r`` of the reference, the output is the mean of the frames of ``x``
    matched to ``r`` by the path, so the result has the reference's length and timing. Use it
    to carry, say, a low-intensity take onto the high-intensity take's timeline. The mean is a
    plain average, suitable for positions, angles and log-map vectors, not raw quaternions.
    """
    if side not in (0, 1):
        raise ValueError(f"side must be 0 or 1; got {side!r}")
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0:
        raise ValueError("x must have shape (n, ...); got a scalar")
    p = _validate_path(path)
    if p[-1, side] != arr.shape[0] - 1:
        raise ValueError(
            f"path side {side} ends at frame {p[-1, side]} but x has {arr.shape[0]} frames"
        )
    ref = p[:, 1 - side]
    n_ref = int(ref[-1]) + 1
    flat = arr.reshape(arr.shape[0], -1)[p[:, side]]
    sums = np.zeros((n_ref, flat.shape[1]))
    np.add.at(sums, ref, flat)
    counts = np.bincount(ref, minlength=n_ref).astype(np.float64)
    return (sums / counts[:, None]).reshape((n_ref, *arr.shape[1:]))
