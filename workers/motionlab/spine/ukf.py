"""Temporal filtering of the predicted spine (dissertation 8.3, reconstruction step 5).

The learner predicts every frame independently, so its spine jitters ("spines jump in and
out", 8.2.3). 8.3 smooths it with an **unscented Kalman filter** because the rotations make the
model nonlinear, taking the reconstructed ratios, rotations and velocities as the measurement.

:func:`filter_spine` is that filter, causal (frame ``t`` uses frames ``<= t`` only). Each spine
segment is an independent 8-dimensional track (the segments' rotations are all relative to their
parent, so no cross terms are needed) with the state::

    l (ratio), v = dl/dt, q (incremental rotation R_i), ω (angular velocity, parent frame)

and the constant-velocity process ``l' = l + v dt``, ``q' = exp(ω dt / 2) ∘ q`` (the inverse of
:func:`motionlab.rotations.angular_velocity`). The covariance lives in the tangent space about
the running estimate (an error-state UKF): sigma points are ``q = exp(δ) ∘ q̂``, the predicted
mean rotation is the weighted tangent mean about the first propagated sigma point, and
residuals are ``ln(q ∘ q̂*)``. The gain is 8.3's ``K = P_xz P_zz⁻¹``; the measurement function is
the identity on the manifold, so the sigma points are redrawn from ``P⁻`` for the update, which
makes ``P_zz = P⁻ + R`` exact.

Why this and not :class:`filterpy.kalman.UnscentedKalmanFilter`: filterpy handles one state
vector per call, in Python, with a 48-dimensional state here (6 segments x 8) and quaternion
means/residuals only through callbacks; the block structure above runs all segments in one
vectorised step (a few thousand frames per second) and keeps unit quaternions exact.

:func:`smooth_spine` is the off-line alternative: a zero-phase Butterworth low-pass of the
ratios and of the rotations' log maps (the rotations are deviations from the base, far from the
log map's cut locus), using :func:`motionlab.signal.cleaning.lowpass`.

:func:`jitter` is the smoothness metric: the mean squared second difference of the control
points, in mm² per frame².
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motionlab import rotations as rot
from motionlab.signal.cleaning import lowpass

from .representation import SpineRepresentation

__all__ = ["filter_spine", "jitter", "smooth_spine"]

FloatArray = NDArray[np.float64]

_N = 8  # error-state size per segment: dl, dv, dθ (3), dω (3)


def _boxplus(l, v, q, w, d):  # type: ignore[no-untyped-def]
    """State ⊞ error ``d`` (..., 8)."""
    return (
        l + d[..., 0],
        v + d[..., 1],
        rot.multiply(rot.exp(d[..., 2:5]), q),
        w + d[..., 5:8],
    )


def _process(l, v, q, w, dt):  # type: ignore[no-untyped-def]
    return l + v * dt, v, rot.multiply(rot.exp(w * (0.5 * dt)), q), w


def _process_noise(q_len: float, q_rot: float, dt: float) -> FloatArray:
    """Discrete white-acceleration noise for (l, v) and (θ/2, ω) (8 x 8)."""
    Q = np.zeros((_N, _N))
    for (i, j), q, c in (((0, 1), q_len, 1.0), ((2, 5), q_rot, 0.5), ((3, 6), q_rot, 0.5),
                         ((4, 7), q_rot, 0.5)):  # fmt: skip
        Q[i, i] = q * dt**3 / 3 * c * c
        Q[i, j] = Q[j, i] = q * dt**2 / 2 * c
        Q[j, j] = q * dt
    return Q


def _sigma(P: FloatArray, lam: float) -> FloatArray:
    """Sigma offsets (S, 2n+1, n) from covariances (S, n, n)."""
    S = P.shape[0]
    Lc = np.linalg.cholesky((_N + lam) * P + 1e-15 * np.eye(_N))
    cols = np.swapaxes(Lc, 1, 2)  # rows are the columns of the factor
    return np.concatenate([np.zeros((S, 1, _N)), cols, -cols], axis=1)


def filter_spine(
    rep: SpineRepresentation,
    process_noise: tuple[float, float] = (1.0, 20.0),
    measurement_noise: tuple[float, float, float, float] = (1e-4, 1.0, 4e-4, 4.0),
    alpha: float = 1.0,
    beta: float = 2.0,
    kappa: float = 0.0,
) -> SpineRepresentation:
    """Causal unscented Kalman filter over time of a predicted spine (8.3 step 5).

    ``process_noise = (q_l, q_ω)``: white-acceleration spectral densities of the ratios (1/s³)
    and of the angular velocity (rad²/s³); larger follows the measurements more closely.
    ``measurement_noise = (r_l, r_v, r_θ, r_ω)``: variances of the measured ratio, ratio
    velocity (1/s)², rotation (log-map half-angle, rad²) and angular velocity ((rad/s)²).
    ``alpha``, ``beta``, ``kappa`` are the usual unscented-transform parameters. The output's
    ratios and rotations are the filtered estimates; its dynamics are re-derived from them
    (:meth:`SpineRepresentation.from_parts`).
    """
    if not isinstance(rep, SpineRepresentation):
        raise ValueError(f"rep must be a SpineRepresentation; got {type(rep).__name__}")
    if len(process_noise) != 2 or len(measurement_noise) != 4:
        raise ValueError("process_noise must have 2 entries and measurement_noise 4")
    if min(*process_noise, *measurement_noise) <= 0:
        raise ValueError("noise parameters must be positive")
    T, S, dt = rep.n_frames, rep.n_segments, rep.frame_time
    lam = alpha**2 * (_N + kappa) - _N
    Wm = np.full(2 * _N + 1, 0.5 / (_N + lam))
    Wc = Wm.copy()
    Wm[0] = lam / (_N + lam)
    Wc[0] = Wm[0] + 1 - alpha**2 + beta
    Q = _process_noise(*process_noise, dt)
    r = measurement_noise
    R = np.diag([r[0], r[1], r[2], r[2], r[2], r[3], r[3], r[3]])

    l, v = rep.lengths[0].copy(), rep.length_velocity[0].copy()
    q, w = rot.normalize(rep.rotations[0]), rep.angular_velocity[0].copy()
    P = np.broadcast_to(R, (S, _N, _N)).copy()
    out_l = np.empty((T, S))
    out_q = np.empty((T, S, 4))
    out_l[0], out_q[0] = l, q
    for t in range(1, T):
        # Predict: propagate sigma points through the process.
        d = _sigma(P, lam)
        pl, pv, pq, pw = _boxplus(l[:, None], v[:, None], q[:, None], w[:, None], d)
        sl, sv, sq, sw = _process(pl, pv, pq, pw, dt)
        ml, mv, mw = (np.einsum("k,sk...->s...", Wm, a) for a in (sl, sv, sw))
        q0 = sq[:, 0]
        dq = rot.log(rot.canonicalize(rot.multiply(sq, rot.conjugate(q0)[:, None])))
        mq = rot.multiply(rot.exp(np.einsum("k,skc->sc", Wm, dq)), q0)
        e = np.concatenate(
            [
                (sl - ml[:, None])[..., None],
                (sv - mv[:, None])[..., None],
                rot.log(rot.canonicalize(rot.multiply(sq, rot.conjugate(mq)[:, None]))),
                sw - mw[:, None],
            ],
            axis=-1,
        )
        Pm = np.einsum("k,ski,skj->sij", Wc, e, e) + Q
        # Update: identity measurement on the manifold, so P_zz = P⁻ + R and P_xz = P⁻.
        zq = rot.normalize(rep.rotations[t])
        nu = np.concatenate(
            [
                (rep.lengths[t] - ml)[:, None],
                (rep.length_velocity[t] - mv)[:, None],
                rot.log(rot.canonicalize(rot.multiply(zq, rot.conjugate(mq)))),
                rep.angular_velocity[t] - mw,
            ],
            axis=-1,
        )
        Pzz = Pm + R
        K = np.linalg.solve(Pzz, Pm).swapaxes(1, 2)  # Pm Pzz⁻¹ (both symmetric)
        l, v, q, w = _boxplus(ml, mv, mq, mw, np.einsum("sij,sj->si", K, nu))
        P = Pm - K @ Pzz @ K.swapaxes(1, 2)
        P = 0.5 * (P + P.swapaxes(1, 2))
        out_l[t], out_q[t] = l, q
    return SpineRepresentation.from_parts(out_l, out_q, dt)


def smooth_spine(rep: SpineRepresentation, cutoff_hz: float = 6.0) -> SpineRepresentation:
    """Off-line zero-phase smoother: low-pass the ratios and the rotations' log maps."""
    if not isinstance(rep, SpineRepresentation):
        raise ValueError(f"rep must be a SpineRepresentation; got {type(rep).__name__}")
    fs = 1.0 / rep.frame_time
    if rep.n_frames < 30:
        return rep
    L = lowpass(rep.lengths, cutoff_hz, fs)
    logs = lowpass(rot.log(rot.canonicalize(rep.rotations)), cutoff_hz, fs)
    return SpineRepresentation.from_parts(L, rot.exp(logs), rep.frame_time)


def jitter(points: ArrayLike, root_rotations: ArrayLike | None = None) -> float:
    """Mean squared second difference of control points (T, K, 3) in metres -> mm²/frame².

    With ``root_rotations`` (T, 4) the points (pelvis at the origin) are first turned into the
    pelvis frame, so only the spine's own shape counts and not the body's rotation it hangs
    from - which a spine filter neither causes nor should remove (a fast-turning pelvis
    dominates the world-frame figure).
    """
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 3 or P.shape[-1] != 3 or P.shape[0] < 3:
        raise ValueError(f"points must have shape (T >= 3, K, 3); got {P.shape}")
    if root_rotations is not None:
        Q = np.asarray(root_rotations, dtype=np.float64)
        if Q.shape != (P.shape[0], 4):
            raise ValueError(f"root_rotations must have shape ({P.shape[0]}, 4); got {Q.shape}")
        P = rot.rotate(rot.conjugate(rot.normalize(Q))[:, None], P - P[:, :1])
    d2 = P[2:] - 2 * P[1:-1] + P[:-2]
    return float(np.mean(np.sum(d2 * d2, axis=-1)) * 1e6)
