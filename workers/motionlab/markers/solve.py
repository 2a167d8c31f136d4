"""Markers to a rigid skeleton by weighted least squares (inverse kinematics; 5.2, 8.1.1).

:func:`solve_skeleton` turns a marker capture into a take on the 17-joint standard rig:

1. **Subject fit.** :func:`motionlab.spine.markersets.fit_rigid_skeleton` places the joint
   centres from the declared marker groups and takes each bone's length as its median over the
   take, so the segment lengths are the subject's, measured from the capture.
2. **Marker model.** Each marker of the set is attached to the segment in whose frame it moves
   least (the smallest variance of its local position over the take), at its median local
   position: the rigid body model the solve fits, as an OpenSim model carries its markers.
3. **Weighted least squares.** Frame by frame the pelvis pose is the weighted rigid fit (SVD)
   of its markers; then, parents first, every segment's rotation minimises the weighted squared
   distances between its model markers and the captured ones (with the joint held where the
   parent's bone puts it), plus the measured child joint centres as virtual markers and a weak
   pull towards the marker-frame orientation, so a segment with one marker is still defined.
   Missing samples weigh nothing.

The residual of every marker at every frame (the distance between the model's marker and the
captured one, in mm) is returned with the solved motion.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionlab import rotations as rot
from motionlab.io.c3d import MarkerData
from motionlab.kinematics import (
    STANDARD_JOINTS,
    STANDARD_PARENTS,
    Motion,
    Skeleton,
    forward_kinematics,
)
from motionlab.spine.markersets import (
    MARKER_SETS,
    MarkerSet,
    detect_marker_set,
    fit_rigid_skeleton,
    to_y_up,
)

__all__ = [
    "SolveResult",
    "relabel",
    "resolve_markerset",
    "scale_motion",
    "solve_skeleton",
    "weighted_rotation",
]

FloatArray = NDArray[np.float64]

#: Weight of the measured child joint centres (virtual markers) and of the pull towards the
#: marker-frame orientation (virtual axes 10 cm long), relative to a marker's weight of 1.
CHILD_WEIGHT = 1.0
FRAME_WEIGHT = 0.05
_AXIS_LENGTH = 0.1


def weighted_rotation(a: FloatArray, b: FloatArray, w: FloatArray) -> FloatArray:
    """Rotations ``R`` ``(T, 3, 3)`` minimising ``sum_i w_i |R a_i - b_i|²`` per frame.

    ``a``, ``b`` are ``(T, K, 3)`` vectors, ``w`` ``(T, K)`` non-negative weights (the weighted
    orthogonal Procrustes problem, solved by SVD with the reflection excluded).
    """
    H = np.einsum("tk,tki,tkj->tij", w, a, b)
    U, _, Vt = np.linalg.svd(H)
    V = np.swapaxes(Vt, -1, -2)
    d = np.sign(np.linalg.det(V @ np.swapaxes(U, -1, -2)))
    d[d == 0] = 1.0
    D = np.broadcast_to(np.eye(3), H.shape).copy()
    D[:, 2, 2] = d
    return V @ D @ np.swapaxes(U, -1, -2)


@dataclass(frozen=True)
class SolveResult:
    """The solved take and how well it fits its markers."""

    motion: Motion
    labels: tuple[str, ...]
    segments: tuple[str, ...]
    residual_mm: FloatArray  # (T, M), NaN where the marker is missing

    def summary(self) -> dict[str, object]:
        r = self.residual_mm
        ok = np.isfinite(r)
        per = [
            {
                "marker": lab,
                "segment": seg,
                "median_mm": float(np.nanmedian(r[:, i])) if ok[:, i].any() else None,
                "p95_mm": float(np.nanpercentile(r[:, i], 95)) if ok[:, i].any() else None,
            }
            for i, (lab, seg) in enumerate(zip(self.labels, self.segments, strict=True))
        ]
        return {
            "median_mm": float(np.median(r[ok])) if ok.any() else None,
            "p95_mm": float(np.percentile(r[ok], 95)) if ok.any() else None,
            "max_mm": float(r[ok].max()) if ok.any() else None,
            "markers": per,
        }


def resolve_markerset(
    spec: Any, labels: tuple[str, ...] | list[str]
) -> tuple[MarkerSet, dict[str, str]]:
    """The marker set a solve uses and the renaming of the capture's labels it needs.

    ``spec`` is ``None`` (the known set the labels fit, :func:`detect_marker_set`), a known
    set's name (``"cmu-41"``, ``"plug-in-gait"``, ``"dart-53"``) or a posted mapping
    ``{"base": name, "labels": {set label: capture label}}`` for a capture that names the
    set's markers its own way. Returns ``(markerset, {capture label: set label})``; a
    ValueError names the markers the capture lacks.
    """
    have = set(labels)
    rename: dict[str, str] = {}
    if spec is None:
        return detect_marker_set(list(labels)), rename
    if isinstance(spec, str):
        base = spec
    elif isinstance(spec, dict):
        unknown = sorted(set(spec) - {"base", "labels"})
        if unknown:
            raise ValueError(f"a marker set mapping has keys base and labels; got {unknown}")
        base = str(spec.get("base"))
        mapping = spec.get("labels") or {}
        if not isinstance(mapping, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in mapping.items()
        ):
            raise ValueError("labels must map marker-set labels to the capture's labels (strings)")
        targets = list(mapping.values())
        if len(set(targets)) != len(targets):
            raise ValueError("two marker-set labels are mapped to the same capture label")
        rename = {v: k for k, v in mapping.items()}
    else:
        raise ValueError('markerset must be a marker set\'s name or {"base", "labels"}')
    if base not in MARKER_SETS:
        raise ValueError(f"unknown marker set {base!r}; known: {', '.join(MARKER_SETS)}")
    ms = MARKER_SETS[base]
    absent = sorted(v for v in rename if v not in have)
    if absent:
        raise ValueError(f"the mapping names capture labels the take lacks: {absent}")
    renamed = {rename.get(lab, lab) for lab in labels}
    missing = sorted(ms.markers - renamed)
    if missing:
        raise ValueError(f"the take lacks markers {missing} of marker set {ms.name!r}")
    return ms, rename


def relabel(markers: MarkerData, rename: dict[str, str]) -> MarkerData:
    """The capture with its labels renamed (``{capture label: set label}``)."""
    if not rename:
        return markers
    labels = tuple(rename.get(lab, lab) for lab in markers.labels)
    return replace(markers, labels=labels, raw_labels=labels)


def scale_motion(motion: Motion, factor: float) -> Motion:
    """The motion with every length multiplied by ``factor`` (metres to cm: 100)."""
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"scale must be a positive number; got {factor!r}")
    sk = motion.skeleton
    skeleton = Skeleton(
        names=sk.names,
        parents=sk.parents,
        offsets=np.asarray(sk.offsets) * factor,
        channels=sk.channels,
        end_sites=np.asarray(sk.end_sites) * factor,
        end_site_parents=sk.end_site_parents,
    )
    return Motion(
        skeleton=skeleton,
        frame_time=motion.frame_time,
        rotations=motion.rotations,
        translations=np.asarray(motion.translations) * factor,
    )


def _candidates(
    markerset: MarkerSet, labels: tuple[str, ...], parents: NDArray[np.int64]
) -> NDArray[np.bool_]:
    """``(J, M)``: the segments a marker may ride on. A marker that places a joint centre rides
    on that joint's segment or its parent's; one that orients a joint's frame, on that segment;
    a marker the set uses for neither (the trunk's deformable markers) on the thorax or pelvis."""
    J, index = len(STANDARD_JOINTS), {n: i for i, n in enumerate(labels)}
    ok = np.zeros((J, len(labels)), dtype=bool)
    for j, name in enumerate(STANDARD_JOINTS):
        for m in markerset.centres.get(name, ()):
            if m in index:
                ok[j, index[m]] = True
                if parents[j] >= 0:
                    ok[parents[j], index[m]] = True
        spec = markerset.frames[name]
        for group in (*spec.primary, *spec.secondary):
            for m in group:
                if m in index:
                    ok[j, index[m]] = True
    trunk = np.array([STANDARD_JOINTS.index("PELVIS"), STANDARD_JOINTS.index("THORAX")])
    free = ~ok.any(axis=0)
    ok[np.ix_(trunk, np.flatnonzero(free))] = True
    return ok


def solve_skeleton(
    markers: MarkerData,
    markerset: MarkerSet,
    weights: dict[str, float] | None = None,
    iterations: int = 6,
) -> SolveResult:
    """Fit the standard rig to a marker capture by weighted least squares (module docstring).

    ``weights`` gives per-marker weights (default 1; 0 ignores a marker). The sequential
    solve is refined by ``iterations`` damped Gauss-Newton (Levenberg-Marquardt) steps on all
    joint rotations and the root position at once, so a parent's rotation also answers to its
    children's markers (the thorax to the head's). The motion is Y-up, in metres, at the
    capture's rate.
    """
    missing = sorted(markerset.markers - set(markers.labels))
    if missing:
        raise ValueError(f"the capture lacks markers {missing} of marker set {markerset.name!r}")
    init = fit_rigid_skeleton(markers, markerset)
    parents = np.asarray(STANDARD_PARENTS)
    P0, G0 = forward_kinematics(parents, init.rotations, init.translations)
    labels = tuple(sorted(markerset.markers))
    raw = np.stack([markers.marker(n) for n in labels], axis=1)
    X = to_y_up(raw, markerset.up_axis, markers.units)  # (T, M, 3), NaN where missing
    seen = np.asarray(np.isfinite(X).all(axis=-1), dtype=bool)
    w = np.array([float((weights or {}).get(n, 1.0)) for n in labels])
    if (w < 0).any() or not np.isfinite(w).all():
        raise ValueError("marker weights must be finite and non-negative")
    T, M = seen.shape
    J = len(STANDARD_JOINTS)

    # The marker model: each marker on the segment where its local position varies least.
    conj = rot.conjugate(G0)
    local = np.empty((J, T, M, 3))
    for j in range(J):
        local[j] = rot.rotate(conj[:, j, None], X - P0[:, j, None])
    with np.errstate(invalid="ignore"):
        spread = np.nanvar(local, axis=1).sum(axis=-1)  # (J, M)
    allowed = _candidates(markerset, labels, parents)
    segment = np.argmin(np.where(np.isfinite(spread) & allowed, spread, np.inf), axis=0)
    model = np.stack([np.nanmedian(local[segment[i], :, i], axis=0) for i in range(M)])

    offsets = init.skeleton.offsets
    children: list[list[int]] = [[] for _ in range(J)]
    for j in range(1, J):
        children[parents[j]].append(j)
    G = np.empty((T, J, 3, 3))
    P = np.empty((T, J, 3))
    R0 = rot.to_matrix(G0)
    eye = np.eye(3) * _AXIS_LENGTH
    for j in range(J):
        mine = np.flatnonzero(segment == j)
        wt = np.where(seen[:, mine], w[mine], 0.0)  # (T, k)
        if j == 0:
            A = np.broadcast_to(model[mine], (T, len(mine), 3))
            B = np.where(seen[:, mine, None], X[:, mine], 0.0)
            R = R0[:, 0].copy()
            P[:, 0] = P0[:, 0]
            ok = (wt > 0).sum(axis=1) >= 3
            if ok.any():
                sw = wt[ok][..., None]
                ca = (sw * A[ok]).sum(1) / sw.sum(1)
                cb = (sw * B[ok]).sum(1) / sw.sum(1)
                R[ok] = weighted_rotation(A[ok] - ca[:, None], B[ok] - cb[:, None], wt[ok])
                P[ok, 0] = cb - np.einsum("tij,tj->ti", R[ok], ca)
            G[:, 0] = R
            continue
        p = parents[j]
        P[:, j] = P[:, p] + np.einsum("tij,j->ti", G[:, p], offsets[j])
        a_parts = [np.broadcast_to(model[mine], (T, len(mine), 3))]
        b_parts = [np.where(seen[:, mine, None], X[:, mine] - P[:, j, None], 0.0)]
        w_parts = [wt]
        for c in children[j]:
            a_parts.append(np.broadcast_to(offsets[c], (T, 1, 3)))
            b_parts.append((P0[:, c] - P[:, j])[:, None])
            w_parts.append(np.full((T, 1), CHILD_WEIGHT))
        a_parts.append(np.broadcast_to(eye, (T, 3, 3)))
        b_parts.append(np.swapaxes(R0[:, j] @ eye, -1, -2))
        w_parts.append(np.full((T, 3), FRAME_WEIGHT))
        G[:, j] = weighted_rotation(
            np.concatenate(a_parts, axis=1),
            np.concatenate(b_parts, axis=1),
            np.concatenate(w_parts, axis=1),
        )

    G, P = _refine(
        G, P[:, 0], offsets, parents, segment, model, X, np.where(seen, w, 0.0), iterations
    )
    Gq = rot.normalize(rot.from_matrix(G))
    local_q = np.empty_like(Gq)
    local_q[:, 0] = Gq[:, 0]
    for j in range(1, J):
        local_q[:, j] = rot.multiply(rot.conjugate(Gq[:, parents[j]]), Gq[:, j])
    translations = init.translations.copy()
    translations[:, 0] = P[:, 0]
    motion = Motion(
        skeleton=init.skeleton,
        frame_time=init.frame_time,
        rotations=rot.normalize(local_q),
        translations=translations,
    )
    fitted = P[:, segment] + np.einsum("tmij,mj->tmi", G[:, segment], model)
    residual = np.linalg.norm(fitted - X, axis=-1) * 1000.0
    residual[~seen] = np.nan
    names = tuple(STANDARD_JOINTS[s] for s in segment)
    return SolveResult(motion=motion, labels=labels, segments=names, residual_mm=residual)


def _skew(v: FloatArray) -> FloatArray:
    out = np.zeros((*v.shape, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _expmap(phi: FloatArray) -> FloatArray:
    """Rotation matrices of rotation vectors ``(..., 3)`` (Rodrigues)."""
    theta = np.linalg.norm(phi, axis=-1)[..., None, None]
    K = _skew(phi)
    small = theta < 1e-9
    t = np.where(small, 1.0, theta)
    a = np.where(small, 1.0, np.sin(t) / t)
    b = np.where(small, 0.5, (1.0 - np.cos(t)) / t**2)
    return np.eye(3) + a * K + b * (K @ K)


def _fk(
    L: FloatArray, root: FloatArray, offsets: FloatArray, parents: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray]:
    T, J = L.shape[:2]
    G = np.empty_like(L)
    P = np.empty((T, J, 3))
    G[:, 0], P[:, 0] = L[:, 0], root
    for j in range(1, J):
        p = parents[j]
        G[:, j] = G[:, p] @ L[:, j]
        P[:, j] = P[:, p] + G[:, p] @ offsets[j]
    return G, P


def _refine(
    G: FloatArray,
    root: FloatArray,
    offsets: FloatArray,
    parents: NDArray[np.int64],
    segment: NDArray[np.intp],
    model: FloatArray,
    X: FloatArray,
    w: FloatArray,
    iterations: int,
    chunk: int = 400,
) -> tuple[FloatArray, FloatArray]:
    """Levenberg-Marquardt on local rotations (right-multiplied increments) and the root
    position, minimising ``sum_i w_i |marker_i(model) - X_i|²`` per frame."""
    T, J = G.shape[:2]
    M = len(segment)
    L = G.copy()
    for j in range(1, J):
        L[:, j] = np.swapaxes(G[:, parents[j]], -1, -2) @ G[:, j]
    # anc[i, k]: joint k moves marker i (k is the marker's segment or one of its ancestors).
    anc = np.zeros((M, J), dtype=bool)
    for i, s in enumerate(segment):
        k = int(s)
        while k >= 0:
            anc[i, k] = True
            k = int(parents[k]) if k else -1
    Xz = np.where(np.isfinite(X), X, 0.0)
    root = root.copy()
    n = 3 * J + 3
    for start in range(0, T, chunk):
        sl = slice(start, min(start + chunk, T))
        Lc, rc, Xc, wc = L[sl], root[sl], Xz[sl], w[sl]
        lam = 1e-3
        Gc, Pc = _fk(Lc, rc, offsets, parents)

        def cost(
            Gk: FloatArray, Pk: FloatArray, X_: FloatArray = Xc, w_: FloatArray = wc
        ) -> FloatArray:
            xh = Pk[:, segment] + np.einsum("tmij,mj->tmi", Gk[:, segment], model)
            return np.asarray((w_ * ((xh - X_) ** 2).sum(-1)).sum(-1))

        current = cost(Gc, Pc)
        for _ in range(iterations):
            xh = Pc[:, segment] + np.einsum("tmij,mj->tmi", Gc[:, segment], model)  # (t, M, 3)
            r = xh - Xc
            Jac = np.zeros((xh.shape[0], M, 3, n))
            for k in range(J):
                rows = np.flatnonzero(anc[:, k])
                if rows.size == 0:
                    continue
                v = xh[:, rows] - Pc[:, k, None]  # (t, r, 3)
                Jac[:, rows, :, 3 * k : 3 * k + 3] = -_skew(v) @ Gc[:, k, None]
            Jac[:, :, :, 3 * J :] = np.eye(3)
            Jf = Jac.reshape(xh.shape[0], 3 * M, n)
            wf = np.repeat(wc, 3, axis=1)  # (t, 3M)
            JtW = np.swapaxes(Jf, 1, 2) * wf[:, None, :]
            A = JtW @ Jf
            g = np.einsum("tnk,tk->tn", JtW, r.reshape(xh.shape[0], -1))
            diag = np.einsum("tii->ti", A)
            A = A + (lam * diag + 1e-8)[:, :, None] * np.eye(n)
            delta = -np.linalg.solve(A, g[..., None])[..., 0]
            phi = delta[:, : 3 * J].reshape(-1, J, 3)
            Ln = Lc @ _expmap(phi)
            rn = rc + delta[:, 3 * J :]
            Gn, Pn = _fk(Ln, rn, offsets, parents)
            new = cost(Gn, Pn)
            better = new < current  # per frame: keep a step only where it helps
            Lc = np.where(better[:, None, None, None], Ln, Lc)
            rc = np.where(better[:, None], rn, rc)
            current = np.where(better, new, current)
            Gc, Pc = _fk(Lc, rc, offsets, parents)
        L[sl], root[sl] = Lc, rc
    return _fk(L, root, offsets, parents)
