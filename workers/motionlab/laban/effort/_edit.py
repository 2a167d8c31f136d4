"""The Effort knobs: edit a take so that a model reads more (or less) of each factor.

A knob value ``v_f`` in ``[-2, 2]`` per factor asks the model's take-level value of factor
``f`` to move by ``v_f * 0.5 * reference_sd_[f]`` (0 = unchanged; ``|v| > 1`` extrapolates),
while every factor whose knob is 0 holds still.

The edit space (its parameters, :data:`PARAMETERS`)
    * ``amp_arms``, ``amp_legs``, ``amp_trunk`` - amplitude about the mean posture: a common log
      gain on every log-map band (7.3 pyramid, :func:`motionlab.laban.style.band_decompose`) of
      each group's joints; the rig's root joints are not scaled (their slow band is the body's
      heading and path, and any band of the pelvis swings both legs off their footprints).
    * ``tilt`` - the high bands: log gain ``tilt`` on ``L0`` and ``tilt / 2`` on ``L1``, every
      joint (jerk and detail, with little change of amplitude).
    * ``tempo``, ``contrast`` - a smooth time warp (:mod:`._warp`): an even speed-up and a
      rhythm that quickens the quick parts.
    * ``straighten`` - the Space edit (:mod:`._ik`): each arm's wrist path pulled towards its
      chords (``> 0``, Direct) or pushed away (``< 0``, Indirect), with two-bone arm IK.

    Limits: every band gain within ``[1/3, 3]``, warp rates within ``[0.5, 2]``. The edit
    changes local rotations and the root translation only (the time warp resamples it); bone
    offsets are never touched, so bone lengths are exact. Rotations are made continuous frame
    to frame (no hemisphere flips). With ``feet="contact"`` the feet the take plants are put back
    on its own footprints after the edit, last (:class:`motionlab.contact.FootLock`, the
    algorithm of :func:`motionlab.contact.lock_feet` prepared once per take): the frames the
    source plants (gaps under :data:`LOCK_GAP_SECONDS` closed) mapped through the time warp
    to the output frame nearest each, and the source's ankle positions resampled on the
    edit's clock.

    With a ``region`` other than the whole body only that region's joints are edited (amplitude,
    high bands and, for an arm, its path); a time warp cannot be local, so it is not used.

The solve
    Regularised, iterated least squares (Levenberg-Marquardt, :meth:`EffortEditor.solve`):
    residuals ``w_f (F_f(θ) - target_f) / reference_sd_f`` of all four factors, a held factor
    (knob 0) weighing :data:`HOLD_WEIGHT` times a turned one, plus ``λ |θ|²`` on the scaled
    parameters (:data:`REGULARISATION`: of the many edits that reach the targets, the
    smallest). Steps are damped by Marquardt's ``μ diag(JᵀJ)`` (floored, so that a parameter
    the factors barely feel cannot take a huge step on finite-difference noise), capped at
    :data:`MAX_STEP` scaled units, and taken only when the cost falls by a positive fraction
    of what the linear model promised (gain ratio; Nielsen's update of ``μ``). The first step
    takes each column of the Jacobian from the side of zero it steps to (forward and backward
    differences at ``θ = 0``, cached by :func:`prepare`); later ones use Broyden's rank-one
    update, recomputed by finite differences when a step gains poorly or fails
    (:data:`MAX_JACOBIANS`). It stops when every factor is within :data:`TOLERANCE` reference
    SDs of its target, or after ``max_iterations`` evaluated steps. Nothing depends on the
    order of earlier calls: the same take, model and knobs give the same edit, bit for bit.

The fast preview
    :meth:`EffortEditor.preview` solves the linearised problem at ``θ = 0`` with the cached
    Jacobian (one 4 x P solve), applies it and returns the motion and its world positions; no
    descriptor is evaluated. What does not depend on the knobs is computed once by
    :func:`prepare` (bands, speed profile, the source's footprints, the legs' rest length);
    an edit runs one forward-kinematics pass over the joints the arm IK and the foot lock read
    and one over the whole rig, whose positions the preview returns.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionlab import contact
from motionlab import rotations as rot
from motionlab.kinematics import Motion, forward_kinematics
from motionlab.laban.interpolation import check_feet
from motionlab.laban.style import band_decompose

from ._descriptors import EffortDescriptors, body_points, effort_descriptors, segment_centres
from ._ik import arm_ik, chord_offset
from ._model import DescriptorPrior, EffortRegressor
from ._regions import FACTORS, BodyMap, body_map, check_region
from ._warp import RATE_MAX, RATE_MIN, rate_profile, sample_times, speed_profile, spline_resample

__all__ = [
    "GAIN_MAX",
    "GAIN_MIN",
    "KNOB_RANGE",
    "PARAMETERS",
    "TOLERANCE",
    "EffortEditor",
    "PreviewResult",
    "edit_effort",
    "make_continuous",
    "prepare",
]

FloatArray = NDArray[np.float64]
EffortModel = DescriptorPrior | EffortRegressor

#: Knob values allowed per factor.
KNOB_RANGE = (-2.0, 2.0)
#: Band-gain limits.
GAIN_MIN, GAIN_MAX = 1.0 / 3.0, 3.0
#: A solve has converged when every factor is this many reference SDs from its target.
TOLERANCE = 0.05
#: Tikhonov weight on the scaled edit parameters: of the many edits that move the factors as
#: asked (seven parameters, four factors), the solve prefers the smallest.
REGULARISATION = 1e-2
#: Weight of a held factor's residual relative to a turned one's: undershooting a turned
#: factor is better than moving another.
HOLD_WEIGHT = 4.0
#: Levenberg-Marquardt iterations (one evaluation of an edit each) a solve may take.
#: Measured on the 51 unseen Bandai takes (``tests/engine/test_laban_effort_real.py``), 16
#: iterations and 2 refreshed Jacobians instead of 12 and 1 hold the other factors when Space
#: is turned in 0.59 of takes (0.55) and when Flow is turned in 0.84 (0.75), for 1.4x the time.
MAX_ITERATIONS = 16
#: Finite-difference Jacobians (one evaluation per parameter) a solve may recompute.
MAX_JACOBIANS = 2
#: Initial Marquardt damping (relative to diag(JᵀJ)).
MU_START = 0.1
#: Gaps shorter than this between two planted runs of a foot are locked too (seconds).
LOCK_GAP_SECONDS = 0.3
#: Floor of Marquardt's diagonal scaling, relative to its largest entry.
DAMPING_FLOOR = 0.02
#: Largest step of one parameter in one iteration, in its scaled unit.
MAX_STEP = 2.5
#: A step is taken when it gains at least this fraction of the promised cost decrease.
ACCEPT_GAIN = 1e-3
_LN3 = float(np.log(3.0))
_LN2 = float(np.log(2.0))
#: ``name -> (unit, lower, upper)`` in physical units; the solver works in units of ``unit``.
PARAMETERS: dict[str, tuple[float, float, float]] = {
    "amp_arms": (0.3, -_LN3, _LN3),
    "amp_legs": (0.3, -_LN3, _LN3),
    "amp_trunk": (0.3, -_LN3, _LN3),
    "tilt": (0.5, -_LN3, _LN3),
    "tempo": (0.2, -_LN2, _LN2),
    "contrast": (0.2, -_LN2 / 2, _LN2 / 2),
    "straighten": (0.25, -1.0, 1.0),
}
_GROUPS = {
    "arms": ("left_arm", "right_arm"),
    "legs": ("left_leg", "right_leg"),
    "trunk": ("torso", "head"),
}
_FD_STEP = 0.2


def make_continuous(q: FloatArray) -> FloatArray:
    """Quaternions (T, J, 4) with signs flipped so that successive frames have ``q_t · q_{t-1}
    >= 0`` (the same rotations, no hemisphere jumps)."""
    if q.shape[0] < 2:
        return q
    dots = np.einsum("tjk,tjk->tj", q[1:], q[:-1])
    flips = np.concatenate([np.ones((1, q.shape[1])), np.cumprod(np.where(dots < 0, -1.0, 1.0), 0)])
    return np.asarray(q * flips[..., None], dtype=np.float64)


def _check_knobs(knobs: Mapping[str, float] | None) -> FloatArray:
    k = dict(knobs or {})
    unknown = sorted(set(k) - set(FACTORS))
    if unknown:
        raise ValueError(f"unknown Effort factors {unknown}; knobs are {', '.join(FACTORS)}")
    out = np.zeros(len(FACTORS))
    for i, f in enumerate(FACTORS):
        v = float(k.get(f, 0.0))
        if not (np.isfinite(v) and KNOB_RANGE[0] <= v <= KNOB_RANGE[1]):
            raise ValueError(f"knob {f!r} must be a number in [-2, 2]; got {k.get(f)!r}")
        out[i] = v
    return out


@dataclass(frozen=True, eq=False)
class PreviewResult:
    """A linearised preview: the edited take, its world joint positions, the parameters used."""

    motion: Motion
    positions: FloatArray
    parameters: dict[str, float]
    predicted: dict[str, float]


@dataclass(frozen=True, eq=False)
class _Footprints:
    """Where the source take plants its feet, on one output clock."""

    planted: NDArray[np.bool_]
    goals: FloatArray


@dataclass(eq=False)
class _Applied:
    motion: Motion
    positions: FloatArray
    world_rotations: FloatArray
    gains: dict[str, list[float]]
    rate_range: tuple[float, float]
    frames: FloatArray | None
    feet: dict[str, float | int] = field(default_factory=dict)


class EffortEditor:
    """A take prepared for Effort editing with one model (:func:`prepare` builds it).

    Holds the band decomposition, the speed profile of the time warp, where the take plants
    its feet, the model's reading of the unedited take and the Jacobian at ``θ = 0``:
    everything that does not depend on the knobs.
    """

    def __init__(
        self,
        motion: Motion,
        model: EffortModel | None,
        *,
        region: str | None = None,
        feet: str = "contact",
    ) -> None:
        if not isinstance(motion, Motion):
            raise ValueError(f"motion must be a Motion; got {type(motion).__name__}")
        if model is not None and not isinstance(model, DescriptorPrior | EffortRegressor):
            raise ValueError(
                f"model must be a DescriptorPrior or EffortRegressor; got {type(model).__name__}"
            )
        if model is not None and not hasattr(model, "reference_sd_"):
            raise ValueError("the model is not fitted")
        check_feet(feet)
        self.region = "whole_body" if region is None else check_region(region)
        self.motion = motion
        self.model = model
        self.feet = feet
        self.bmap: BodyMap = body_map(motion.skeleton)
        sk = motion.skeleton
        self._varying = np.ptp(motion.translations, axis=0).max(axis=-1) > 0
        if self.region == "whole_body":
            self.names = list(PARAMETERS)
        else:
            self.names = ["amp_region", "tilt"] + (
                ["straighten"] if self.region.endswith("_arm") else []
            )
        self.units = np.array(
            [PARAMETERS["amp_arms" if n == "amp_region" else n][0] for n in self.names]
        )
        bounds = np.array(
            [PARAMETERS["amp_arms" if n == "amp_region" else n][1:] for n in self.names]
        )
        self.lower, self.upper = bounds[:, 0] / self.units, bounds[:, 1] / self.units
        # Joints each amplitude parameter scales.
        group_of = np.full(sk.n_joints, -1)
        if self.region == "whole_body":
            for g, regions in enumerate(_GROUPS.values()):
                for j, r in enumerate(self.bmap.joint_region):
                    if r in regions:
                        group_of[j] = g
            self._amp_index = [self.names.index(f"amp_{n}") for n in _GROUPS]
            self._edited = np.arange(sk.n_joints)
        else:
            self._edited = self.bmap.region_joints(self.region)
            group_of[self._edited] = 0
            self._amp_index = [self.names.index("amp_region")]
        self._group_of = group_of
        mb = band_decompose(motion)
        self._bands = np.stack(mb.pyramid.bands)  # (n + 1, T, J, 3)
        self._mean = mb.pyramid.mean
        n = self._bands.shape[0] - 1
        self._tilt_profile = np.zeros(n + 1)
        self._tilt_profile[: min(2, n)] = [1.0, 0.5][: min(2, n)]
        self._is_root = self._varying | (sk.parents < 0)
        # Arms for the Space edit.
        arms = []
        for side in ("LEFT", "RIGHT"):
            if self.region in ("whole_body", f"{side.lower()}_arm"):
                idx = self.bmap.joint_index
                arms.append((idx[f"{side}_HUMERUS"], idx[f"{side}_RADIUS"], idx[f"{side}_HAND"]))
        self._arms = arms
        self._pelvis = self.bmap.joint_index["PELVIS"]
        pos0, wrot0 = forward_kinematics(sk.parents, motion.rotations, motion.translations)
        x, mass = segment_centres(body_points(motion, self.bmap, pos0, wrot0), "whole_body")
        v = np.gradient(x - x[:, :1], motion.frame_time, axis=0)
        self._z = speed_profile(np.einsum("s,tsk,tsk->t", mass, v, v), motion.frame_time)
        # The source's footprints (computed once): where it plants each foot and its ankles
        # there; an edit's clock maps them through its time warp (:meth:`_footprints`).
        self.legs = contact.find_legs(sk) if feet == "contact" else []
        self._lock = contact.FootLock(sk, self.legs)
        self._planted = _close_gaps(
            contact.detect_contacts(motion, self.legs, positions=pos0),
            contact.frames_for(LOCK_GAP_SECONDS, motion.frame_time),
        )
        self._ankles = pos0[:, [g.ankle for g in self.legs]]
        self._floor = float(self._ankles[..., 1].min()) if self.legs else 0.0
        self._toe_floor = contact.toe_floor([(pos0, wrot0)], self.legs) if self.legs else None
        self._blend = contact.frames_for(contact.BLEND_SECONDS, motion.frame_time)
        self._fp_cache: dict[bytes, _Footprints] = {}
        # The joints the arm IK and the foot lock read (the chains, the pelvis, and every
        # ancestor of them): one forward-kinematics pass over these alone serves both (on a
        # 100-joint rig, fingers and face are most of the joints).
        needed = {self._pelvis, *(j for chain in arms for j in chain)}
        needed |= {j for g in self.legs for j in (g.hip, g.knee, g.ankle)}
        closure: set[int] = set()
        for j in needed:
            while j >= 0 and j not in closure:
                closure.add(j)
                j = int(sk.parents[j])
        self._sub = np.array(sorted(closure), dtype=np.intp)
        remap = {int(j): k for k, j in enumerate(self._sub)}
        self._sub_parents = np.array(
            [remap.get(int(sk.parents[j]), -1) for j in self._sub], dtype=np.int64
        )
        self._last: tuple[bytes, bool, _Applied] | None = None
        if model is None:  # an edit space only (synthetic_effort_takes uses it so)
            return
        self.sd = np.asarray(model.reference_sd_, dtype=np.float64)
        self._before_desc = self.descriptors(motion, pos0, wrot0)
        self.before = model.factor_values(self._before_desc)
        self._one_sided = self._one_sided_jacobians()
        self.jacobian0 = 0.5 * (self._one_sided[0] + self._one_sided[1])

    # ----------------------------------------------------------------------- the edit

    def _physical(self, theta: FloatArray) -> dict[str, float]:
        return {n: float(t * u) for n, t, u in zip(self.names, theta, self.units, strict=True)}

    def _log_gains(self, p: dict[str, float]) -> FloatArray:
        """Log gains (n + 1, J) per band and joint, within the gain limits."""
        nb = self._bands.shape[0]
        J = self.motion.n_joints
        G = np.zeros((nb, J))
        amps = np.array([p[self.names[i]] for i in self._amp_index])
        edited = self._group_of >= 0
        G[:, edited] = amps[self._group_of[edited]][None, :]
        G[:, edited] += p["tilt"] * self._tilt_profile[:, None]
        # Roots are not scaled at all: their slow band is the body's heading and path, and
        # any band of the pelvis swings both legs, so planted feet leave their footprints
        # and locking them back (bending straight knees, lowering the body) adds bursts of
        # acceleration in either direction of the edit.
        G[:, self._is_root] = 0.0
        return np.clip(G, np.log(GAIN_MIN), np.log(GAIN_MAX))

    def clock(self, parameters: Mapping[str, float]) -> FloatArray | None:
        """The source frame (fractional) of every output frame of the edit with physical
        ``parameters``, or ``None`` when the edit keeps the take's clock."""
        tempo, contrast = (
            float(parameters.get("tempo", 0.0)),
            float(parameters.get("contrast", 0.0)),
        )
        if abs(tempo) <= 1e-12 and abs(contrast) <= 1e-12:
            return None
        return sample_times(rate_profile(self._z, tempo, contrast), self.motion.frame_time)

    def _footprints(self, frames: FloatArray | None) -> _Footprints:
        """The source's planted feet and ankle positions on the output clock ``frames``: a
        source frame's plant holds at the output frame nearest to it (cached per clock)."""
        if frames is None:
            return _Footprints(self._planted, self._ankles)
        key = frames.tobytes()
        fp = self._fp_cache.get(key)
        if fp is None:
            T = self.motion.n_frames
            nearest = np.clip(np.rint(frames).astype(np.intp), 0, T - 1)
            fp = _Footprints(self._planted[nearest], spline_resample(self._ankles, frames))
            if len(self._fp_cache) >= 32:
                self._fp_cache.clear()
            self._fp_cache[key] = fp
        return fp

    def apply(self, theta: FloatArray, *, feet: bool = True) -> _Applied:
        """The edited take for scaled parameters ``theta`` (and what the edit did).

        One forward-kinematics pass serves the arm IK and the foot lock (an arm edit moves no
        leg) and one more gives the result's world positions; the last result is cached.
        """
        theta = np.clip(np.asarray(theta, dtype=np.float64), self.lower, self.upper)
        key = theta.tobytes()
        last = self._last  # one read: a prepared editor may serve previews on several threads
        if last is not None and last[0] == key and last[1] == feet:
            return last[2]
        m = self.motion
        sk = m.skeleton
        p = self._physical(theta)
        G = self._log_gains(p)
        e = self._edited
        frames = self.clock(p)
        rates = (1.0, 1.0)
        if frames is not None:
            # A warp is whole-body: every joint is edited; one spline for angles and travel.
            rate = rate_profile(self._z, p.get("tempo", 0.0), p.get("contrast", 0.0))
            rates = (float(rate.min()), float(rate.max()))
            v = np.einsum("kj,ktjc->tjc", np.exp(G), self._bands)
            varying = np.flatnonzero(self._varying)
            T, J = v.shape[:2]
            both = np.concatenate(
                [v.reshape(T, -1), m.translations[:, varying].reshape(T, -1)], axis=1
            )
            w = spline_resample(both, frames)
            M = frames.shape[0]
            q = rot.normalize(
                rot.multiply(self._mean[None], rot.exp(w[:, : J * 3].reshape(M, J, 3)))
            )
            t = np.broadcast_to(m.translations[0], (M, J, 3)).copy()
            if varying.size:
                t[:, varying] = w[:, J * 3 :].reshape(M, varying.size, 3)
        else:
            v = np.einsum("kj,ktjc->tjc", np.exp(G[:, e]), self._bands[:, :, e])
            q = m.rotations.copy()
            q[:, e] = rot.normalize(rot.multiply(self._mean[e][None], rot.exp(v)))
            t = m.translations
        beta = p.get("straighten", 0.0)
        bend_arms = bool(self._arms) and abs(beta) > 1e-12
        lock = feet and bool(self.legs)
        report: dict[str, float | int] = contact.no_correction()
        if bend_arms or lock:
            sub = self._sub
            pos_s, wrot_s = forward_kinematics(self._sub_parents, q[:, sub], t[:, sub])
            pos = np.zeros((q.shape[0], sk.n_joints, 3))
            wrot = np.zeros((q.shape[0], sk.n_joints, 4))
            pos[:, sub], wrot[:, sub] = pos_s, wrot_s
            if bend_arms:
                # The arms are separate chains off the torso: one forward kinematics serves both.
                for chain in self._arms:
                    wrist = pos[:, chain[2]]
                    offset = chord_offset(wrist - pos[:, self._pelvis], m.frame_time, beta)
                    q = arm_ik(q, sk.parents, pos, wrot, chain, wrist + offset)
            if lock:
                fp = self._footprints(frames)
                q, t, report = self._lock.lock(
                    q, t, pos, wrot, fp.planted, fp.goals, blend=self._blend,
                    floor=self._floor, toe_floor=self._toe_floor,
                )  # fmt: skip
        q = make_continuous(rot.normalize(q))
        pos, wrot = forward_kinematics(sk.parents, q, t)
        if lock:
            fp = self._footprints(frames)
            left = np.linalg.norm(pos[:, self._lock.ankles] - fp.goals, axis=-1)[fp.planted]
            report["max_residual"] = float(left.max()) if left.size else 0.0
        edited = Motion(sk, m.frame_time, q, t)
        groups = (
            {g: G[:, np.flatnonzero(self._group_of == k)[0]].tolist() for k, g in enumerate(_GROUPS)
             if (self._group_of == k).any()}
            if self.region == "whole_body"
            else {self.region: G[:, e[0]].tolist()}
        )  # fmt: skip
        gains = {g: [float(np.exp(x)) for x in lg] for g, lg in groups.items()}
        out = _Applied(edited, pos, wrot, gains, rates, frames, report)
        self._last = (key, feet, out)
        return out

    # -------------------------------------------------------------------- evaluation

    def apply_physical(self, parameters: Mapping[str, float], *, feet: bool = True) -> Motion:
        """The edited take for physical parameter values ``{name: value}`` (others 0)."""
        unknown = sorted(set(parameters) - set(self.names))
        if unknown:
            raise ValueError(f"unknown edit parameters {unknown}; known: {', '.join(self.names)}")
        theta = np.array([float(parameters.get(n, 0.0)) for n in self.names]) / self.units
        return self.apply(theta, feet=feet).motion

    def descriptors(
        self,
        motion: Motion,
        positions: FloatArray | None = None,
        world_rotations: FloatArray | None = None,
        *,
        bands: bool | None = None,
    ) -> EffortDescriptors:
        """The model's descriptors of ``motion`` (take-level; per-frame too if it needs them);
        ``positions``/``world_rotations`` its forward kinematics if already computed."""
        model = self.model
        assert model is not None
        pts = None
        if positions is not None:
            pts = body_points(motion, self.bmap, positions, world_rotations)
        b = model.needs_bands if bands is None else bands
        return effort_descriptors(
            motion, model.region, model.window, bands=b, frames=model.needs_bands,
            bmap=self.bmap, points=pts,
        )  # fmt: skip

    def factor_values(self, motion: Motion) -> FloatArray:
        """The model's take-level factor values (4,) of ``motion``."""
        model = self.model
        assert model is not None
        return model.factor_values(self.descriptors(motion))

    def evaluate(self, theta: FloatArray) -> FloatArray:
        """Factor values (4,) of the edit ``theta``."""
        model = self.model
        assert model is not None
        a = self.apply(theta, feet=self.feet == "contact")
        return model.factor_values(self.descriptors(a.motion, a.positions, a.world_rotations))

    def jacobian(
        self, theta: FloatArray, F: FloatArray | None = None, *, central: bool = False
    ) -> FloatArray:
        """Finite-difference Jacobian (4, P) of the factor values at ``theta`` (scaled units).

        Forward differences step away from zero (into the side of the edit the solve is on)
        and back from a bound; ``central`` differences (the Jacobian at 0 that
        :func:`prepare` caches) average both sides, since some edits act differently either
        way (straightening a path and bowing it out)."""
        F0 = self.evaluate(theta) if F is None else F
        Jm = np.empty((len(FACTORS), theta.shape[0]))
        for i in range(theta.shape[0]):
            t = theta.copy()
            if central:
                t[i] = theta[i] + _FD_STEP
                hi = self.evaluate(t)
                t[i] = theta[i] - _FD_STEP
                Jm[:, i] = (hi - self.evaluate(t)) / (2 * _FD_STEP)
                continue
            step = _FD_STEP if theta[i] >= 0 else -_FD_STEP
            if not self.lower[i] <= theta[i] + step <= self.upper[i]:
                step = -step
            t[i] += step
            Jm[:, i] = (self.evaluate(t) - F0) / step
        return Jm

    def _one_sided_jacobians(self) -> tuple[FloatArray, FloatArray]:
        """Forward and backward finite-difference Jacobians at ``θ = 0``. Several edits act
        differently either way from the take as it is (a warp or a foot lock of either sign
        adds acceleration; straightening a path and bowing it out are different edits), so
        the solve's first step takes each column from the side it steps to."""
        P = len(self.names)
        plus, minus = np.empty((len(FACTORS), P)), np.empty((len(FACTORS), P))
        for i in range(P):
            t = np.zeros(P)
            t[i] = _FD_STEP
            plus[:, i] = (self.evaluate(t) - self.before) / _FD_STEP
            t[i] = -_FD_STEP
            minus[:, i] = (self.before - self.evaluate(t)) / _FD_STEP
        return plus, minus

    def targets(self, knobs: Mapping[str, float] | None) -> FloatArray:
        """Target factor values (4,): ``before + knob * 0.5 * reference_sd_``."""
        return self.before + _check_knobs(knobs) * 0.5 * self.sd

    # ----------------------------------------------------------------------- preview

    def _weights(self, kv: FloatArray) -> FloatArray:
        """Residual weights: a held factor (knob 0) weighs :data:`HOLD_WEIGHT`."""
        return np.where(kv != 0, 1.0, HOLD_WEIGHT) / self.sd

    def linear_parameters(self, knobs: Mapping[str, float] | None) -> FloatArray:
        """The linearised solve at ``θ = 0`` (scaled parameters, clipped to the limits): the
        smallest edit (Tikhonov) that the Jacobian at 0 says moves each factor as asked."""
        kv = _check_knobs(knobs)
        w = self._weights(kv)
        delta = w * (self.targets(knobs) - self.before)
        Js = self.jacobian0 * w[:, None]
        A = Js.T @ Js + REGULARISATION * np.eye(Js.shape[1])
        return np.clip(np.linalg.solve(A, Js.T @ delta), self.lower, self.upper)

    def preview(self, knobs: Mapping[str, float] | None) -> PreviewResult:
        """The edit of the linearised solve, applied, with world positions (no evaluation)."""
        theta = self.linear_parameters(knobs)
        applied = self.apply(theta, feet=self.feet == "contact")
        predicted = self.before + self.jacobian0 @ theta
        return PreviewResult(
            applied.motion,
            applied.positions,
            self._physical(theta),
            {f: float(x) for f, x in zip(FACTORS, predicted, strict=True)},
        )

    # ------------------------------------------------------------------------- solve

    def solve(
        self,
        knobs: Mapping[str, float] | None,
        *,
        max_iterations: int = MAX_ITERATIONS,
        tolerance: float = TOLERANCE,
    ) -> tuple[Motion, dict[str, Any]]:
        """The edit that moves each factor to its target (module docstring) and its report.

        Levenberg-Marquardt with Marquardt's scaling and Nielsen's damping update on the
        weighted residuals plus the Tikhonov term; a step is taken only if the cost falls
        by a positive fraction of what the linear model promised (gain ratio); the Jacobian
        is Broyden-updated after each accepted step and recomputed by finite differences when
        a step with a Broyden Jacobian fails or gains poorly (at most
        :data:`MAX_JACOBIANS` times). Deterministic: the same take, model and knobs give the
        same edit, bit for bit.
        """
        kv = _check_knobs(knobs)
        target = self.targets(knobs)
        P = len(self.names)
        theta = np.zeros(P)
        if not kv.any():
            return self._result(theta, kv, target, 0, True)
        w = self._weights(kv)
        lam = REGULARISATION
        eye = np.eye(P)

        def residual(F: FloatArray) -> FloatArray:
            return np.asarray(w * (F - target), dtype=np.float64)

        def cost(r: FloatArray, t: FloatArray) -> float:
            return float(r @ r + lam * t @ t)

        def done(F: FloatArray) -> bool:
            return bool(np.max(np.abs(F - target) / self.sd) <= tolerance)

        F = self.before.copy()
        r = residual(F)
        c = cost(r, theta)
        Js = self.jacobian0 * w[:, None]
        fresh, refreshes = True, 0
        mu, nu = MU_START, 2.0
        iterations = 0
        plus, minus = self._one_sided
        at_zero = True

        def lm_step(Jw: FloatArray) -> FloatArray:
            H = Jw.T @ Jw + lam * eye
            g = Jw.T @ r + lam * theta
            # Marquardt's scaling, floored: a parameter the factors barely feel would
            # otherwise be damped by almost nothing and take a huge step on a sensitivity
            # that is mostly finite-difference noise.
            h = np.diag(H)
            D = np.diag(np.maximum(h, DAMPING_FLOOR * float(h.max())))
            return np.asarray(-np.linalg.solve(H + mu * D, g), dtype=np.float64)

        while iterations < max_iterations and not done(F):
            if at_zero:
                # Each column from the side of zero the step goes to, until they agree.
                step = lm_step(Js)
                for _ in range(4):
                    Js = np.where(step >= 0, plus, minus) * w[:, None]
                    new_step = lm_step(Js)
                    if np.array_equal(np.sign(new_step), np.sign(step)):
                        step = new_step
                        break
                    step = new_step
            else:
                step = lm_step(Js)
            big = np.max(np.abs(step))
            if big > MAX_STEP:  # a trust region in parameter units on top of the damping
                step *= MAX_STEP / big
            new = np.clip(theta + step, self.lower, self.upper)
            dt = new - theta
            if not np.any(np.abs(dt) > 1e-9):
                break
            promised = c - cost(r + Js @ dt, new)
            iterations += 1
            F_new = self.evaluate(new)
            r_new = residual(F_new)
            c_new = cost(r_new, new)
            rho = (c - c_new) / promised if promised > 0 else -1.0
            if rho > ACCEPT_GAIN:
                # Broyden's rank-one update with the step just taken.
                Js = Js + np.outer(r_new - r - Js @ dt, dt) / float(dt @ dt)
                theta, r, c, F = new, r_new, c_new, F_new
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                fresh = False
                at_zero = False
                stale = rho < 0.25
            else:
                mu *= nu
                nu *= 2.0
                stale = True
            if stale and not fresh and refreshes < MAX_JACOBIANS and not done(F):
                Js = self.jacobian(theta, F) * w[:, None]
                fresh, refreshes = True, refreshes + 1
        return self._result(theta, kv, target, iterations, done(F))

    def _result(
        self,
        theta: FloatArray,
        knobs: FloatArray,
        target: FloatArray,
        iterations: int,
        converged: bool,
    ) -> tuple[Motion, dict[str, Any]]:
        applied = self.apply(theta, feet=self.feet == "contact")
        out = applied.motion
        model = self.model
        assert model is not None
        after_d = self.descriptors(out, applied.positions, applied.world_rotations, bands=True)
        after = model.factor_values(after_d) if knobs.any() else self.before
        if not hasattr(self, "_before_report"):
            self._before_report = self.descriptors(self.motion, bands=True).take_dict()
        gains = [g for row in applied.gains.values() for g in row]
        report = {
            "predicted": {
                "before": _named(self.before),
                "after": _named(after),
                "target": _named(target),
            },
            "descriptors": {"before": dict(self._before_report), "after": after_d.take_dict()},
            "edit": {
                "parameters": self._physical(theta),
                "band_gains": applied.gains,
                "gain_range": [float(min(gains)), float(max(gains))],
                "rate_range": list(applied.rate_range),
                "duration": {"before": self.motion.duration, "after": out.duration},
                "n_frames": {"before": self.motion.n_frames, "after": out.n_frames},
                "region": self.region,
                "feet": self.feet,
                "feet_correction": applied.feet,
                "limits": {"gain": [GAIN_MIN, GAIN_MAX], "rate": [RATE_MIN, RATE_MAX]},
            },
            "knobs": _named(knobs),
            "knob_unit": _named(0.5 * self.sd),
            "residual": _named((after - target) / self.sd),
            "iterations": int(iterations),
            "converged": bool(converged),
            "model": model.kind,
        }
        return out, report


def _close_gaps(planted: NDArray[np.bool_], frames: int) -> NDArray[np.bool_]:
    """Each leg's planted mask (T, L) with gaps shorter than ``frames`` between two planted
    runs filled: a standing foot whose detected contact flickers (its speed crossing the
    threshold on capture noise) is locked throughout, instead of being pulled onto its
    footprint and let go again every few frames, which an edit of any sign would turn into
    bursts of acceleration (Time) and jerk (Flow) in the legs."""
    out = planted.copy()
    for k in range(out.shape[1]):
        for s, e in contact.runs(~out[:, k]):
            if s > 0 and e < out.shape[0] and e - s < frames:
                out[s:e, k] = True
    return out


def _named(values: FloatArray) -> dict[str, float]:
    return {f: float(v) for f, v in zip(FACTORS, values, strict=True)}


def prepare(
    motion: Motion, model: EffortModel, *, region: str | None = None, feet: str = "contact"
) -> EffortEditor:
    """An :class:`EffortEditor` for ``motion``: decomposition and Jacobian at zero, cached, so
    that :meth:`~EffortEditor.preview` is one small solve, an apply and forward kinematics."""
    return EffortEditor(motion, model, region=region, feet=feet)


def edit_effort(
    motion: Motion,
    model: EffortModel,
    *,
    space: float = 0.0,
    weight: float = 0.0,
    time: float = 0.0,
    flow: float = 0.0,
    region: str | None = None,
    feet: str = "contact",
    max_iterations: int = MAX_ITERATIONS,
) -> tuple[Motion, dict[str, Any]]:
    """Turn the Effort knobs of a take (module docstring).

    Parameters
    ----------
    motion : Motion
        The take (any rig :func:`~._regions.body_map` knows).
    model : DescriptorPrior or EffortRegressor
        The fitted model whose reading the knobs move.
    space, weight, time, flow : float in [-2, 2]
        Knob values; 1 asks for +0.5 reference SD of that factor's take-level value.
    region : str, optional
        Edit only this region's joints (default the whole body).
    feet : {"contact", "free"}
        Keep planted feet on their footprints (default) or leave them free.
    max_iterations : int
        Levenberg-Marquardt iterations at most.

    Returns
    -------
    (Motion, dict)
        The edited take and the report ``{"predicted": {"before", "after", "target"},
        "descriptors": {"before", "after"}, "edit": {...}, "knobs", "knob_unit", "residual",
        "iterations", "converged", "model"}``.
    """
    editor = prepare(motion, model, region=region, feet=feet)
    return editor.solve(
        {"space": space, "weight": weight, "time": time, "flow": flow},
        max_iterations=max_iterations,
    )
