"""Frequency bands of motion signals: the Laplacian pyramid of Bruderlin and Williams (3.1, 7.3).

3.1 describes the multiresolution filtering of Bruderlin and Williams: instead of subsampling the
signal by 2 at every level, the *kernel* is expanded by 2, so every band keeps the signal's
length ``m``. With ``G_0`` the motion signal and ``w_k`` the expanded kernels::

    G_{k+1} = w_{k+1} * G_k                  (3.3, low-pass bands)
    L_k     = G_k - G_{k+1}                  (3.4, band-pass bands)
    G_0     = G_n + Σ_{k=0}^{n-1} L_k        (3.5, reconstruction)

The number of band-pass bands ``n`` follows from the number of frames: ``2^n <= m < 2^{n+1}``
(the dissertation prints ``2^n <= m <= 2^{n+1}``, which is ambiguous at powers of two; the strict
upper bound makes ``n = floor(log2 m)`` unique). The Neutral Phrase, at 120 Hz, gave 7 bands (7.3).

The kernel is Bruderlin and Williams' 5-tap B-spline ``[1, 4, 6, 4, 1] / 16``; for level ``k``
(producing ``G_{k+1}``) ``2^k - 1`` zeros are inserted between its taps, i.e. the taps sit at
offsets ``0, ±2^k, ±2^{k+1}``. The dissertation does not say how the ends of the signal are
treated; the default here reflects the signal about its end frames (``boundary="reflect"``, no
repeated end sample), and ``boundary="edge"`` repeats the end values instead. Either way
reconstruction is exact, because the band-pass bands are defined as differences (3.4) and the
sum (3.5) telescopes.

A pyramid here is a list ``[L_0, L_1, ..., L_{n-1}, G_n]``: band-pass bands from the highest
frequencies (``L_0``, frame-to-frame detail) to the lowest, followed by the final low-pass band
``G_n`` (the slowly varying "DC" trend). Every entry has the input's shape.

Band mixing (7.3) combines the bands of two *aligned* takes (align them with
:func:`motionlab.signal.dtw.align` first) - see :func:`mix_bands`. Quaternion joints are
decomposed in the log-map tangent space at each joint's mean rotation (5.3.4, 6.2.1), see
:func:`quaternion_pyramid`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import rotations

__all__ = [
    "BSPLINE_KERNEL",
    "QuaternionPyramid",
    "apply_gains",
    "band_count",
    "band_edges",
    "laplacian_pyramid",
    "lowpass_bands",
    "mix_bands",
    "quaternion_pyramid",
    "quaternion_reconstruct",
    "reconstruct",
]

FloatArray = NDArray[np.float64]
Boundary = Literal["reflect", "edge"]

#: Bruderlin and Williams' B-spline smoothing kernel, ``[1, 4, 6, 4, 1] / 16``.
BSPLINE_KERNEL: FloatArray = np.array([1.0, 4.0, 6.0, 4.0, 1.0]) / 16.0
BSPLINE_KERNEL.setflags(write=False)


def band_count(m: int) -> int:
    """Number of band-pass bands ``n`` for ``m`` frames: ``2^n <= m < 2^{n+1}`` (3.1, 7.3).

    ``n = floor(log2 m)``, computed exactly with integer arithmetic; ``m = 1`` gives 0 (the
    signal is its own low-pass band).
    """
    if int(m) != m or m < 1:
        raise ValueError(f"m must be a positive integer frame count; got {m!r}")
    return int(m).bit_length() - 1


def band_edges(n_bands: int, fps: float) -> list[tuple[float, float]]:
    """Half-power edges in Hz of each entry ``[L_0, ..., L_{n-1}, G_n]`` of a pyramid.

    The level-``i`` kernel's frequency response is ``cos^4(pi f 2^i / fps)`` (taps
    ``6, 4, 1`` / 16 at offsets ``0, 2^i, 2^{i+1}``), so ``G_k`` is the input filtered by the
    product ``H_k`` of the first ``k`` of them. ``L_k = G_k - G_{k+1}`` passes what ``H_k``
    keeps and ``H_{k+1}`` removes: from the half-power frequency of ``H_{k+1}`` (where its
    power falls to one half) up to that of ``H_k`` (the Nyquist frequency for ``L_0``);
    ``G_n`` keeps everything below ``H_n``'s. Each band is about one octave. At 30 fps:
    ``L_0`` 3.9-15 Hz, ``L_1`` 1.7-3.9 Hz, ...
    """
    if int(n_bands) != n_bands or n_bands < 0:
        raise ValueError(f"n_bands must be a non-negative integer; got {n_bands!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number; got {fps!r}")
    f = np.linspace(0.0, fps / 2.0, 200_001)
    response = np.ones_like(f)
    cut = [fps / 2.0]  # cut[k]: half-power frequency of H_k
    for i in range(int(n_bands)):
        response = response * np.cos(np.pi * f * 2.0**i / fps) ** 4
        cut.append(float(f[np.argmax(response**2 <= 0.5)]))
    return [(cut[k + 1], cut[k]) for k in range(int(n_bands))] + [(0.0, cut[-1])]


def _as_signal(x: ArrayLike, name: str = "x") -> FloatArray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (m, ...) with m >= 1 frames; got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or infinite values; clean it first")
    return arr


def _smooth(g: FloatArray, level: int, boundary: Boundary) -> FloatArray:
    """``w_{level+1} * g`` along axis 0: B-spline taps at offsets ``0, ±2^level, ±2^{level+1}``."""
    step = 1 << level
    pad = 2 * step
    m = g.shape[0]
    widths = [(pad, pad)] + [(0, 0)] * (g.ndim - 1)
    padded = np.pad(g, widths, mode=boundary)  # numpy reflects repeatedly if pad > m - 1
    out = BSPLINE_KERNEL[2] * g
    for tap, weight in ((1, BSPLINE_KERNEL[1]), (2, BSPLINE_KERNEL[0])):
        off = tap * step
        out = out + weight * (padded[pad - off : pad - off + m] + padded[pad + off : pad + off + m])
    return out


def lowpass_bands(
    x: ArrayLike, levels: int | None = None, boundary: Boundary = "reflect"
) -> list[FloatArray]:
    """The low-pass sequence ``[G_0, G_1, ..., G_n]`` of (3.3), ``G_0`` being ``x`` itself.

    ``levels`` defaults to :func:`band_count` of the frame count; it may be smaller (coarser
    bands are then merged into ``G_levels``).
    """
    g = _as_signal(x)
    if boundary not in ("reflect", "edge"):
        raise ValueError(f"boundary must be 'reflect' or 'edge'; got {boundary!r}")
    n_max = band_count(g.shape[0])
    n = n_max if levels is None else levels
    if int(n) != n or not 0 <= n <= n_max:
        raise ValueError(
            f"levels must be an integer in [0, {n_max}] for {g.shape[0]} frames; got {levels!r}"
        )
    if g.shape[0] == 1 and n > 0:  # pragma: no cover - band_count(1) == 0
        raise ValueError("a single frame has no bands")
    out = [g]
    for k in range(int(n)):
        out.append(_smooth(out[-1], k, boundary))
    return out


def laplacian_pyramid(
    x: ArrayLike, levels: int | None = None, boundary: Boundary = "reflect"
) -> list[FloatArray]:
    """Laplacian pyramid ``[L_0, ..., L_{n-1}, G_n]`` of ``x`` along axis 0 (3.1, eqs. 3.3-3.4).

    Parameters
    ----------
    x : (m, ...) array
        Signals with frames on axis 0: joint angles ``(m, D)``, log-map vectors ``(m, J, 3)``,
        marker positions ``(m, M, 3)``, ... Each trailing coordinate is filtered independently.
    levels : int, optional
        Number of band-pass bands; default ``n = band_count(m)`` (``2^n <= m < 2^{n+1}``).
    boundary : {"reflect", "edge"}
        How the expanded kernels see past the ends (module docstring).

    Returns
    -------
    list of ``n + 1`` arrays shaped like ``x``
        ``L_0`` (highest frequencies) ... ``L_{n-1}`` (lowest band-pass), then ``G_n``.
        :func:`reconstruct` sums them back to ``x``.
    """
    g = lowpass_bands(x, levels, boundary)
    return [g[k] - g[k + 1] for k in range(len(g) - 1)] + [g[-1]]


def _as_pyramid(bands: Sequence[ArrayLike], name: str = "bands") -> list[FloatArray]:
    out = [np.asarray(b, dtype=np.float64) for b in bands]
    if len(out) < 1:
        raise ValueError(f"{name} must hold at least the low-pass band; got an empty list")
    shape = out[0].shape
    for k, b in enumerate(out):
        if b.shape != shape:
            raise ValueError(f"{name}[{k}] has shape {b.shape}; expected {shape} like {name}[0]")
    return out


def reconstruct(bands: Sequence[ArrayLike]) -> FloatArray:
    """``G_0 = G_n + Σ L_k`` (3.5): the signal from a pyramid ``[L_0, ..., L_{n-1}, G_n]``."""
    b = _as_pyramid(bands)
    out = b[-1].copy()
    for band in b[:-1]:
        out += band
    return out


def _per_band(values: ArrayLike, n_bands: int, name: str, fill_last: float | None) -> list:
    """Split ``values`` (length n + 1, or n when ``fill_last`` is given) into per-band factors."""
    v = np.asarray(values, dtype=np.float64)
    if (
        v.ndim == 0
        or v.shape[0] not in (n_bands, n_bands - 1)
        or (v.shape[0] == n_bands - 1 and fill_last is None)
    ):
        expected = f"{n_bands}" if fill_last is None else f"{n_bands} or {n_bands - 1}"
        raise ValueError(
            f"{name} must have length {expected} (one per band, high to low, then the low-pass "
            f"band); got shape {v.shape}"
        )
    items = list(v)
    if len(items) == n_bands - 1:
        items.append(np.asarray(fill_last))
    return items


def apply_gains(bands: Sequence[ArrayLike], gains: ArrayLike) -> FloatArray:
    """Equalise: ``G_n' + Σ g_k L_k``, the signal with every band scaled by its gain (3.1, 7.3).

    Bruderlin and Williams' frequency-band editing: amplify (``g > 1``) or damp (``g < 1``)
    selected bands and reconstruct. ``gains`` has one entry per band in pyramid order
    ``[g_0 (L_0, highest), ..., g_{n-1}, g_n (G_n)]``; with ``n`` entries the low-pass band keeps
    gain 1. Entries may be arrays broadcasting against a band's shape (per-channel gains).
    All gains 1 give back the original signal. Returns the reconstructed signal.
    """
    b = _as_pyramid(bands)
    g = _per_band(gains, len(b), "gains", fill_last=1.0)
    try:
        return reconstruct([gk * bk for gk, bk in zip(g, b, strict=True)])
    except ValueError as exc:  # a gain whose shape does not broadcast to the bands
        raise ValueError(f"gains do not broadcast against band shape {b[0].shape}: {exc}") from exc


def mix_bands(
    bands_a: Sequence[ArrayLike], bands_b: Sequence[ArrayLike], deltas: ArrayLike
) -> FloatArray:
    """Band mixing of two aligned takes (7.3): ``G_0 = G_fb + Σ_k δ_k L_k^a + (1 - δ_k) L_k^b``.

    The dissertation's formula, with ``a`` in the role of its *low*-intensity take and ``b`` of
    the *high*-intensity take::

        G_0 = G_fb + Σ_{k=0}^{fb-1} δ L_k^low + (1 - δ) L_k^high

    "where δ = 1 if we are including the low intensity signal at frequency band k and zero
    otherwise". Symbols: ``fb`` is the band count, ``L_k`` the band-pass bands (``k = 0`` the
    highest frequencies), ``G_fb`` the final low-pass band, ``G_0`` the mixed signal.

    Parameters
    ----------
    bands_a, bands_b : pyramids ``[L_0, ..., L_{fb-1}, G_fb]`` of equal length and shapes
        From :func:`laplacian_pyramid` of two takes already aligned to the same frames.
    deltas : array of length ``fb`` or ``fb + 1``
        ``δ_k`` per band-pass band, high to low. The dissertation's δ is 0 or 1; fractional
        values blend linearly (an extension), and entries may broadcast per channel. The
        formula does not say whose ``G_fb`` is used: with ``fb`` entries it is ``a``'s (high
        frequencies of ``b`` mapped onto ``a``'s underlying motion, the 7.3 experiment); an
        extra last entry ``δ_fb`` mixes the low-pass bands the same way.

    Returns
    -------
    The mixed signal ``G_0``. All deltas 1 (length ``fb + 1``, or ``fb``) reproduce ``a``;
    all deltas 0 with length ``fb + 1`` reproduce ``b``.
    """
    a = _as_pyramid(bands_a, "bands_a")
    b = _as_pyramid(bands_b, "bands_b")
    if len(a) != len(b) or a[0].shape != b[0].shape:
        raise ValueError(
            f"bands_a and bands_b must be pyramids of aligned signals with the same band count "
            f"and shape; got {len(a)} x {a[0].shape} and {len(b)} x {b[0].shape}"
        )
    d = _per_band(deltas, len(a), "deltas", fill_last=1.0)
    try:
        return reconstruct([dk * ak + (1.0 - dk) * bk for dk, ak, bk in zip(d, a, b, strict=True)])
    except ValueError as exc:
        raise ValueError(f"deltas do not broadcast against band shape {a[0].shape}: {exc}") from exc


class QuaternionPyramid(NamedTuple):
    """Bands of a quaternion take in the log-map tangent space at each joint's mean."""

    #: ``[L_0, ..., L_{n-1}, G_n]``, each ``(m, J, 3)`` log-map vectors (``θ/2 · axis``).
    bands: list[FloatArray]
    #: ``(J, 4)`` mean rotation of each joint, the tangent point of the log map.
    mean: FloatArray


def quaternion_pyramid(
    quats: ArrayLike,
    levels: int | None = None,
    boundary: Boundary = "reflect",
    mean_method: Literal["eigen", "riemannian"] = "eigen",
    mean: ArrayLike | None = None,
) -> QuaternionPyramid:
    """Laplacian pyramid of a quaternion take ``(m, J, 4)`` in log-map space (5.3.4, 7.3).

    7.3 decomposes "kinematic chains of angles represented in the exponential or log map
    format". Quaternions are not a vector space, so each joint's rotations are mapped to the
    tangent space at that joint's mean rotation ``μ_j`` (6.2.1, :func:`rotations.mean`):
    ``v_t = ln(μ_j* ∘ q_t)`` (:func:`rotations.log_at`, short hemisphere), a 3-vector that
    behaves linearly for the moderate excursions of a joint around its mean. ``v`` is then
    decomposed by :func:`laplacian_pyramid`. ``(m, 4)`` is taken as a single joint.

    ``mean`` ((J, 4), optional) fixes the tangent points instead of computing them, so that two
    takes decomposed about the same rotations can be mixed band by band (:func:`mix_bands`).
    """
    q = np.asarray(quats, dtype=np.float64)
    single = q.ndim == 2 and q.shape[-1] == 4
    if single:
        q = q[:, None, :]
    if q.ndim != 3 or q.shape[-1] != 4 or q.shape[0] < 1:
        raise ValueError(f"quats must have shape (m, J, 4) or (m, 4); got {np.shape(quats)}")
    if not np.isfinite(q).all():
        raise ValueError("quats contains NaN or infinite values")
    q = rotations.normalize(q)
    if mean is None:
        mu = np.stack([rotations.mean(q[:, j], method=mean_method) for j in range(q.shape[1])])
    else:
        mu = (
            np.asarray(mean, dtype=np.float64).reshape(-1, 4)
            if single
            else np.asarray(mean, dtype=np.float64)
        )
        if mu.shape != (q.shape[1], 4):
            raise ValueError(f"mean must have shape ({q.shape[1]}, 4); got {np.shape(mean)}")
        mu = rotations.normalize(mu)
    v = rotations.log_at(mu[None], q)
    bands = laplacian_pyramid(v, levels, boundary)
    if single:
        return QuaternionPyramid([band[:, 0] for band in bands], mu[0])
    return QuaternionPyramid(bands, mu)


def quaternion_reconstruct(bands: Sequence[ArrayLike], mean: ArrayLike) -> FloatArray:
    """Back from log-map bands to quaternions: ``q_t = μ ∘ exp(Σ bands)`` (3.5, 5.3.4).

    Pass the result of :func:`quaternion_pyramid` as ``quaternion_reconstruct(*pyramid)``.
    Since :func:`reconstruct` of a one-element list is that element, an edited log-map signal
    goes back the same way: ``quaternion_reconstruct([apply_gains(p.bands, g)], p.mean)`` or
    ``quaternion_reconstruct([mix_bands(pa.bands, pb.bands, d)], pa.mean)`` (mixing two takes
    needs a common tangent point, e.g. ``pb = quaternion_pyramid(b, mean=pa.mean)``). Returns unit
    quaternions shaped ``(m, J, 4)`` (or ``(m, 4)`` for a single joint), in the mean's hemisphere.
    """
    v = reconstruct(bands)
    mu = np.asarray(mean, dtype=np.float64)
    if v.shape[-1] != 3 or mu.shape[-1] != 4 or mu.shape[:-1] != v.shape[1:-1]:
        raise ValueError(
            f"bands must be (m, J, 3) log-map vectors and mean (J, 4); got {v.shape} and {mu.shape}"
        )
    return np.asarray(rotations.multiply(mu[None], rotations.exp(v)))
