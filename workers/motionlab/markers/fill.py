"""Filling marker gaps (dissertation 5.1.2; the gap-fill tools of Vicon Nexus; Gløersen &
Federolf 2016).

Every method fills one gap of one marker (``positions[start:stop, m]``, all three coordinates)
from what the capture holds around it, and answers ``None`` when it cannot serve (no donor, no
data on both sides):

``linear``, ``spline``
    interpolation from the marker's own samples on both sides of the gap (a cubic spline
    through the valid samples of a window around the gap: 5.1.2's "spline matching the chosen
    endpoints");
``pattern``
    the most correlated marker (a *donor* visible through the gap) lends its motion; the
    target follows it at an offset that runs linearly from the offset before the gap to the
    offset after it, so the fill joins both ends;
``rigid``
    three or more markers of the target's segment, chosen by the stability of their distances
    to the target around the gap, define a moving rigid frame (least-squares rigid fit, SVD);
    the target rides in that frame, its local position blended from both ends of the gap;
``pca``
    principal component reconstruction from the whole marker set (Gløersen & Federolf 2016):
    principal components of the frames where the target and its 12 nearest neighbours are all
    visible (each frame moved onto the neighbours' reference pose, centroid and least-squares
    rotation removed, so a turn or spin is not mistaken for a shape change; or left in the
    capture's frame when that reconstructs the gap's ends better, as for a still body), the
    gap frames' visible coordinates solved for the component scores, the target's coordinates
    read off; the reconstruction's error at the two ends of the gap is removed linearly;
``auto``
    per gap, the method (of those that can serve) with the smallest error on artificially
    removed stretches of the same length of the same marker elsewhere in the take.

Edge gaps (before the first or after the last sample of a marker) and gaps longer than
``max_gap`` stay unfilled; :func:`fill_markers` says which and why.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import interpolate

from .gaps import Gap, find_gaps, missing_mask

__all__ = [
    "AUTO_CANDIDATES",
    "FILL_METHODS",
    "FillResult",
    "fill_gap",
    "fill_markers",
    "rigid_fit",
]

FloatArray = NDArray[np.float64]

#: The methods :func:`fill_markers` accepts.
FILL_METHODS = ("linear", "spline", "pattern", "rigid", "pca", "auto")
#: How many artificial gaps ``auto`` scores each candidate method on, per real gap.
AUTO_TRIALS = 5
#: What ``auto`` chooses from, in the order ties are broken.
AUTO_CANDIDATES = ("rigid", "pca", "pattern", "spline", "linear")


def _window(gap_len: int) -> int:
    """Frames on each side of a gap that a method looks at: the gap's length, 10 to 120."""
    return int(np.clip(gap_len, 10, 120))


def _context(valid: NDArray[np.bool_], start: int, stop: int) -> NDArray[np.intp]:
    """Valid frames in the windows before and after ``[start, stop)``."""
    w = _window(stop - start)
    lo, hi = max(start - w, 0), min(stop + w, valid.shape[0])
    idx = np.r_[lo:start, stop:hi]
    return idx[valid[idx]]


def _interp(
    P: FloatArray, valid: NDArray[np.bool_], m: int, start: int, stop: int, kind: str
) -> FloatArray | None:
    T = P.shape[0]
    if start == 0 or stop >= T or not (valid[start - 1, m] and valid[stop, m]):
        return None
    idx = _context(valid[:, m], start, stop)
    t = np.arange(start, stop, dtype=np.float64)
    if kind == "linear" or idx.size < 4:
        a, b = P[start - 1, m], P[stop, m]
        w = (t - (start - 1)) / (stop - (start - 1))
        return a + w[:, None] * (b - a)
    return np.asarray(interpolate.CubicSpline(idx.astype(np.float64), P[idx, m], axis=0)(t))


def _ends(valid: NDArray[np.bool_], m: int, start: int, stop: int) -> bool:
    return start > 0 and stop < valid.shape[0] and bool(valid[start - 1, m] and valid[stop, m])


def _donors(valid: NDArray[np.bool_], m: int, start: int, stop: int) -> NDArray[np.intp]:
    """Markers visible through the whole gap and at the frame on each side of it."""
    lo, hi = max(start - 1, 0), min(stop + 1, valid.shape[0])
    ok = np.asarray(valid[lo:hi].all(axis=0), dtype=bool)
    ok[m] = False
    return np.flatnonzero(ok)


def _linear_offset(before: FloatArray, after: FloatArray, start: int, stop: int) -> FloatArray:
    t = np.arange(start, stop, dtype=np.float64)
    w = (t - (start - 1)) / (stop - (start - 1))
    return before + w[:, None] * (after - before)


def _pattern(
    P: FloatArray, valid: NDArray[np.bool_], m: int, start: int, stop: int
) -> FloatArray | None:
    if not _ends(valid, m, start, stop):
        return None
    donors = _donors(valid, m, start, stop)
    idx = _context(valid[:, m], start, stop)
    if donors.size == 0 or idx.size < 4:
        return None
    both = idx[valid[idx][:, donors].all(axis=1)] if donors.size else idx
    if both.size < 4:
        return None
    # Correlation of the displacements about the window's mean, all three axes together.
    tgt = P[both, m] - P[both, m].mean(axis=0)
    best, best_r = -1, -np.inf
    for d in donors:
        don = P[both, d] - P[both, d].mean(axis=0)
        den = np.sqrt((tgt**2).sum() * (don**2).sum())
        r = float((tgt * don).sum() / den) if den > 0 else -np.inf
        if r > best_r:
            best, best_r = int(d), r
    if best < 0:
        return None
    off = _linear_offset(
        P[start - 1, m] - P[start - 1, best], P[stop, m] - P[stop, best], start, stop
    )
    return P[start:stop, best] + off


def rigid_fit(A: FloatArray, B: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least-squares rigid motion (rotation ``R``, translation ``t``) with ``B ≈ A @ R.T + t``.

    ``A`` and ``B`` are ``(..., K, 3)`` point sets (K >= 3, not collinear); the rotation is the
    SVD solution (Kabsch), reflection excluded. Batched over leading axes.
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    if A.shape != B.shape or A.shape[-1] != 3 or A.shape[-2] < 3:
        raise ValueError(
            f"A and B must be matching (..., K>=3, 3) arrays; got {A.shape}, {B.shape}"
        )
    ca, cb = A.mean(axis=-2, keepdims=True), B.mean(axis=-2, keepdims=True)
    H = np.swapaxes(A - ca, -1, -2) @ (B - cb)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, -1, -2) @ np.swapaxes(U, -1, -2)))
    D = np.zeros(H.shape)
    D[..., 0, 0] = 1.0
    D[..., 1, 1] = 1.0
    D[..., 2, 2] = d
    R = np.swapaxes(Vt, -1, -2) @ D @ np.swapaxes(U, -1, -2)
    t = cb[..., 0, :] - np.einsum("...ij,...j->...i", R, ca[..., 0, :])
    return R, t


def _stable_donors(
    P: FloatArray, valid: NDArray[np.bool_], m: int, start: int, stop: int, k: int
) -> NDArray[np.intp]:
    """The ``k`` donors whose distance to the target varies least around the gap (one segment)."""
    donors = _donors(valid, m, start, stop)
    idx = _context(valid[:, m], start, stop)
    if donors.size < 3 or idx.size < 4:
        return np.zeros(0, dtype=np.intp)
    idx = idx[valid[idx][:, donors].all(axis=1)]
    if idx.size < 4:
        return np.zeros(0, dtype=np.intp)
    dist = np.linalg.norm(P[idx][:, donors] - P[idx, m][:, None], axis=-1)  # (n, D)
    spread = dist.std(axis=0)
    rank = np.argsort(spread)
    order, spread = donors[rank], spread[rank]
    if order.size < 3:
        return np.zeros(0, dtype=np.intp)
    ref = P[idx[0]]
    # Two candidate sets: the most stable markers (one segment) and a well spread set of the
    # stable ones (the fill's error grows with the target's distance from the donors over
    # their own spread, the lever of a rotation error, which matters when all are still).
    # The one that predicts the target better around the gap, where it is visible, wins.
    stiff = [int(d) for d in order[:2]]
    for d in order[2:]:
        if len(stiff) >= k:
            break
        tri = ref[[*stiff[:2], int(d)]]
        area = np.linalg.norm(np.cross(tri[1] - tri[0], tri[2] - tri[0]))
        if area / max(float(np.linalg.norm(tri[1] - tri[0])) ** 2, 1e-12) > 0.05:
            stiff.append(int(d))
    mean_d = dist.mean(axis=0)[rank]
    stable = np.flatnonzero(spread <= 2.0 * spread[2] + 1e-3 * float(np.median(mean_d)))
    pool = order[stable[np.argsort(mean_d[stable])][:8]]
    wide = [int(pool[0])]
    while len(wide) < min(k, pool.size):
        centre = ref[wide].mean(axis=0)
        rest = [int(d) for d in pool if int(d) not in wide]
        wide.append(max(rest, key=lambda d: float(np.linalg.norm(ref[d] - centre))))
    best, best_err = np.zeros(0, dtype=np.intp), np.inf
    for cand in (stiff, wide):
        if len(cand) < 3:
            continue
        D = P[idx][:, cand]
        R, t = rigid_fit(np.broadcast_to(D[0], D.shape), D)
        x0 = R[0].T @ (P[idx[0], m] - t[0])
        err = float(np.linalg.norm(np.einsum("nij,j->ni", R, x0) + t - P[idx, m], axis=1).mean())
        if np.isfinite(err) and err < best_err:
            best, best_err = np.asarray(cand, dtype=np.intp), err
    return best


def _rigid(
    P: FloatArray, valid: NDArray[np.bool_], m: int, start: int, stop: int
) -> FloatArray | None:
    if not _ends(valid, m, start, stop):
        return None
    donors = _stable_donors(P, valid, m, start, stop, k=4)
    if donors.size < 3:
        return None
    seg = P[start - 1 : stop + 1][:, donors]  # (L+2, K, 3)
    preds = []
    for side, ref in ((-1, start - 1), (1, stop)):
        # The target's place in the donors' frame, averaged over up to 10 frames on this side
        # of the gap (where all are visible), so marker noise at one frame is not frozen in.
        near = np.arange(ref, ref + side * 10, side)
        near = near[(near >= 0) & (near < P.shape[0])]
        near = near[valid[near][:, [*donors, m]].all(axis=1)]
        D_ref = P[ref, donors]
        Rn, tn = rigid_fit(np.broadcast_to(D_ref, (len(near), *D_ref.shape)), P[near][:, donors])
        x_ref = np.einsum("nji,nj->ni", Rn, P[near, m] - tn).mean(axis=0)
        R, t = rigid_fit(np.broadcast_to(D_ref, seg.shape), seg)
        preds.append(np.einsum("tij,j->ti", R, x_ref) + t)
    w = np.linspace(0.0, 1.0, seg.shape[0])[:, None]
    return ((1 - w) * preds[0] + w * preds[1])[1:-1]


def _pca(
    P: FloatArray, valid: NDArray[np.bool_], m: int, start: int, stop: int
) -> FloatArray | None:
    """PCA fill in the neighbours' own frame (turns and spins removed) or in the capture's
    frame, whichever reconstructs the target better at the two ends of the gap, where it is
    known (a still body gives the alignment nothing but noise to align on)."""
    best: FloatArray | None = None
    best_err = np.inf
    for align in (True, False):
        got = _pca_variant(P, valid, m, start, stop, align)
        if got is not None and got[1] < best_err:
            best, best_err = got[0], got[1]
    return best


def _pca_variant(
    P: FloatArray,
    valid: NDArray[np.bool_],
    m: int,
    start: int,
    stop: int,
    align: bool,
    neighbours: int = 12,
) -> tuple[FloatArray, float] | None:
    if not _ends(valid, m, start, stop):
        return None
    donors = _donors(valid, m, start, stop)
    if donors.size < 3:
        return None
    idx = _context(valid[:, m], start, stop)
    ref = idx[valid[idx][:, donors].all(axis=1)]
    if ref.size < 2:
        return None
    dist = np.linalg.norm(P[ref][:, donors] - P[ref, m][:, None], axis=-1).mean(axis=0)
    near = donors[np.argsort(dist)[:neighbours]]
    cols = np.r_[near, m]
    train = np.flatnonzero(valid[:, cols].all(axis=1))
    train = train[(train < start - 1) | (train > stop)]
    if train.size < 3 * len(cols) + 1:
        return None
    if train.size > 3000:  # evenly thinned: the components need the poses, not every frame
        train = train[np.linspace(0, train.size - 1, 3000).astype(int)]

    # Each frame is moved onto a reference pose of the neighbours (their centroid to the
    # origin, their least-squares rotation undone), so the components describe the body's
    # shape, not where it is or which way it faces (a turn or a spin is not linear).
    ref_pose = P[train[0], near] - P[train[0], near].mean(axis=0)

    def aligned(frames: NDArray[np.intp]) -> tuple[FloatArray, FloatArray, FloatArray]:
        X = P[frames][:, cols]  # (n, K+1, 3), the target last; the target may be NaN
        c = X[:, :-1].mean(axis=1, keepdims=True)
        if align:
            R, _ = rigid_fit(np.broadcast_to(ref_pose, X[:, :-1].shape), X[:, :-1] - c)
        else:
            R = np.broadcast_to(np.eye(3), (len(frames), 3, 3))
        local = np.einsum("nji,nkj->nki", R, X - c)  # R^T (x - c)
        return local, R, c[:, 0]

    def centred(frames: NDArray[np.intp]) -> FloatArray:
        return aligned(frames)[0].reshape(len(frames), -1)

    X = centred(train)
    mu, sd = X.mean(axis=0), X.std(axis=0) + 1e-9
    Z = (X - mu) / sd
    # The principal axes from the (small) covariance matrix rather than an SVD of all frames.
    evals, evecs = np.linalg.eigh(Z.T @ Z)
    evals, evecs = np.clip(evals[::-1], 0.0, None), evecs[:, ::-1]
    energy = np.cumsum(evals) / max(float(evals.sum()), 1e-300)
    n_obs = 3 * len(near)
    k = min(int(np.searchsorted(energy, 0.995)) + 1, n_obs - 1, int(evecs.shape[1]))
    V = evecs[:, :k]  # (3(K+1), k)
    frames = np.arange(start - 1, stop + 1)
    Zg = (centred(frames) - mu) / sd
    obs = slice(0, n_obs)
    scores, *_ = np.linalg.lstsq(V[obs], Zg[:, obs].T, rcond=None)
    rec = (V @ scores).T * sd + mu  # (L+2, 3(K+1))
    _, R_g, centre = aligned(frames)
    target = np.einsum("nij,nj->ni", R_g, rec[:, -3:]) + centre
    # Remove the reconstruction's error at the two known ends, linearly across the gap.
    e0, e1 = P[start - 1, m] - target[0], P[stop, m] - target[-1]
    err = float(np.linalg.norm(e0) + np.linalg.norm(e1))
    return target[1:-1] + _linear_offset(e0, e1, start, stop), err


_METHODS: dict[str, Callable[[FloatArray, NDArray[np.bool_], int, int, int], FloatArray | None]] = {
    "linear": lambda P, v, m, s, e: _interp(P, v, m, s, e, "linear"),
    "spline": lambda P, v, m, s, e: _interp(P, v, m, s, e, "spline"),
    "pattern": _pattern,
    "rigid": _rigid,
    "pca": _pca,
}


def fill_gap(
    positions: FloatArray, marker: int, start: int, stop: int, method: str, seed: int = 0
) -> FloatArray | None:
    """The fill ``(stop - start, 3)`` of one gap (frames ``[start, stop)`` of ``marker``), or
    None when ``method`` cannot serve; ``auto``'s artificial gaps are drawn with ``seed``."""
    if method not in FILL_METHODS:
        raise ValueError(f"method must be one of {', '.join(FILL_METHODS)}; got {method!r}")
    P = np.asarray(positions, dtype=np.float64)
    valid = ~missing_mask(P)
    if method == "auto":
        rng = np.random.default_rng(seed)
        out, _, _ = _auto(P, valid, marker, start, stop, rng, AUTO_TRIALS)
    else:
        out = _METHODS[method](P, valid, marker, start, stop)
    return None if out is None or not np.isfinite(out).all() else out


def _trial_starts(
    valid: NDArray[np.bool_],
    m: int,
    length: int,
    avoid: tuple[int, int],
    n: int,
    rng: np.random.Generator,
) -> list[int]:
    """Up to ``n`` starts of artificial gaps of ``length`` frames where marker ``m`` (and a
    frame either side) is visible, away from the real gap ``avoid``."""
    T = valid.shape[0]
    ok = valid[:, m].astype(np.int64)
    need = length + 2
    if need > T:
        return []
    run = np.convolve(ok, np.ones(need, dtype=np.int64), mode="valid") == need  # start-1 .. stop
    cand = np.flatnonzero(run) + 1
    s0, s1 = avoid
    cand = cand[(cand + length + 1 <= s0 - 1) | (cand - 1 >= s1 + 1)]
    if cand.size == 0:
        return []
    # One start in each of n equal parts of the candidates: stretches spread over the take
    # (different phases of the movement), not n overlapping copies of one stretch.
    parts = np.array_split(cand, min(n, cand.size))
    return [int(rng.choice(part)) for part in parts if part.size]


def _auto(
    P: FloatArray,
    valid: NDArray[np.bool_],
    m: int,
    start: int,
    stop: int,
    rng: np.random.Generator,
    trials: int,
) -> tuple[FloatArray | None, str | None, dict[str, float]]:
    length = stop - start
    errors: dict[str, float] = {}
    fills: dict[str, FloatArray] = {}
    for method in AUTO_CANDIDATES:
        out = _METHODS[method](P, valid, m, start, stop)
        if out is not None and np.isfinite(out).all():
            fills[method] = out
    if not fills:
        return None, None, errors
    if len(fills) == 1:
        only = next(iter(fills))
        return fills[only], only, errors
    starts = _trial_starts(valid, m, length, (start, stop), trials, rng)
    sq: dict[str, list[float]] = {k: [] for k in fills}
    for s in starts:
        e = s + length
        truth = P[s:e, m].copy()
        v2 = valid.copy()
        v2[s:e, m] = False
        P2 = P.copy()
        P2[s:e, m] = np.nan
        for method in fills:
            out = _METHODS[method](P2, v2, m, s, e)
            if out is not None and np.isfinite(out).all():
                sq[method].append(float(((out - truth) ** 2).sum(axis=1).mean()))
            else:
                sq[method].append(np.inf)
    for method, vals in sq.items():
        if vals:
            errors[method] = float(np.sqrt(np.mean(vals)))
    if not errors or not np.isfinite(min(errors.values())):
        # Nothing to cross-validate on: the first that serves, in AUTO_CANDIDATES order.
        first = next(m_ for m_ in AUTO_CANDIDATES if m_ in fills)
        return fills[first], first, errors
    best = min(errors, key=lambda k: (errors[k], AUTO_CANDIDATES.index(k)))
    return fills[best], best, errors


@dataclass
class FillResult:
    """What :func:`fill_markers` did: the filled positions and, per gap, how."""

    positions: FloatArray
    filled: list[dict[str, Any]] = field(default_factory=list)
    unfilled: list[dict[str, Any]] = field(default_factory=list)


def fill_markers(
    positions: FloatArray,
    labels: tuple[str, ...] | list[str],
    rate: float,
    method: str = "auto",
    max_gap: int | None = None,
    markers: list[str] | None = None,
    trials: int | None = None,
    seed: int = 0,
) -> FillResult:
    """Fill every interior gap of the chosen ``markers`` (all by default) by ``method``.

    Gaps are filled one at a time on the original data (a fill never donates to another
    fill). ``max_gap`` is the longest gap, in frames, that is filled. The result lists, per
    gap, ``{"marker", "start", "length", "method"}`` (and for ``auto`` the cross-validated
    RMS error of each candidate, ``"cv_rms"``, in the capture's units) under ``filled``, and
    ``{"marker", "start", "length", "reason"}`` under ``unfilled``.
    """
    P = np.asarray(positions, dtype=np.float64)
    if P.ndim != 3 or P.shape[-1] != 3:
        raise ValueError(f"positions must have shape (T, M, 3); got {P.shape}")
    if len(labels) != P.shape[1]:
        raise ValueError(f"{len(labels)} labels for {P.shape[1]} markers")
    if method not in FILL_METHODS:
        raise ValueError(f"fill must be one of {', '.join(FILL_METHODS)}; got {method!r}")
    if max_gap is not None and max_gap < 1:
        raise ValueError(f"max_gap must be at least one frame; got {max_gap}")
    index = {lab: i for i, lab in enumerate(labels)}
    unknown = [x for x in markers or [] if x not in index]
    if unknown:
        raise ValueError(f"the take has no markers {unknown}")
    chosen = {index[x] for x in markers} if markers else set(range(P.shape[1]))
    valid = ~missing_mask(P)
    P = np.where(valid[..., None], P, np.nan)
    out = P.copy()
    rng = np.random.default_rng(seed)
    result = FillResult(positions=out)
    gaps: list[Gap] = [g for g in find_gaps(P) if g.marker in chosen]
    for g in gaps:
        entry: dict[str, Any] = {"marker": labels[g.marker], "start": g.start, "length": g.length}
        if g.edge:
            result.unfilled.append(
                {**entry, "reason": "at an end of the take (nothing after or before it)"}
            )
            continue
        if max_gap is not None and g.length > max_gap:
            result.unfilled.append(
                {**entry, "reason": f"longer than max_gap ({max_gap} frames, {max_gap / rate:g} s)"}
            )
            continue
        if method == "auto":
            n = AUTO_TRIALS if trials is None else trials
            fill, used, errors = _auto(P, valid, g.marker, g.start, g.stop, rng, n)
        else:
            fill = _METHODS[method](P, valid, g.marker, g.start, g.stop)
            used, errors = method, {}
            if fill is not None and not np.isfinite(fill).all():
                fill = None
        if fill is None:
            result.unfilled.append(
                {**entry, "reason": f"no {method} fill: no donor markers visible through the gap"}
            )
            continue
        out[g.start : g.stop, g.marker] = fill
        done = {**entry, "method": used}
        if errors:
            done["cv_rms"] = {
                k: (round(v, 6) if np.isfinite(v) else None) for k, v in errors.items()
            }
        result.filled.append(done)
    return result
