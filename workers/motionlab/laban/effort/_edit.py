"""The Effort knobs: edit a take so that a model reads more (or less) of each factor.

A knob value ``v_f`` in ``[-2, 2]`` per factor asks the model's take-level value of factor
``f`` to move by ``v_f * 0.5 * reference_sd_[f]`` (0 = unchanged; ``|v| > 1`` extrapolates),
while every factor whose knob is 0 holds still.

The edit space (its parameters, :data:`PARAMETERS`)
    * ``amp_arms``, ``amp_legs``, ``amp_trunk`` - amplitude about the mean posture: a common log
      gain on every log-map band (7.3 pyramid, :func:`motionlab.laban.style.band_decompose`) of
      each group's joints; the rig's root joints keep their slow band, so the body keeps its
      heading and path.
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
    on its own footprints after the edit (:func:`motionlab.contact.plant_like`, the reference
    resampled on the edit's clock).

    With a ``region`` other than the whole body only that region's joints are edited (amplitude,
    high bands and, for an arm, its path); a time warp cannot be local, so it is not used.

The solve
    Regularised, iterated least squares (Levenberg-Marquardt): residuals ``(F(θ) - target) /
    reference_sd`` of all four factors plus ``λ |θ|²`` on the scaled parameters; the Jacobian is
    by finite differences at ``θ = 0`` (cached by :func:`prepare`), updated by Broyden's rank-one
    rule after each accepted step and recomputed when a step fails. It stops when every factor
    is within :data:`TOLERANCE` reference SDs of its target.

The fast preview
    :meth:`EffortEditor.preview` solves the linearised problem at ``θ = 0`` with the cached
    Jacobian (one 4 x P solve), applies it and returns the motion and its world positions; no
    descriptor is evaluated.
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

from ._descriptors import SPACE_WINDOW, EffortDescriptors, effort_descriptors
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
#: Tikhonov weight on the scaled edit parameters.
REGULARISATION = 1e-3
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
    planted: NDArray[np.bool_]
    goals: FloatArray
    floor: float
    toe_floor: float | None
    blend: int


@dataclass(eq=False)
class _Applied:
    motion: Motion
    gains: dict[str, list[float]]
    rate_range: tuple[float, float]
    feet: dict[str, float | int] = field(default_factory=dict)


class EffortEditor:
    """A take prepared for Effort editing with one model (:func:`prepare` builds it).

    Holds the band decomposition, the speed profile of the time warp, the planted feet, the
    model's reading of the unedited take and the Jacobian at ``θ = 0``.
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
        self._v0 = self._bands.sum(axis=0)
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
        self._half = max(round(SPACE_WINDOW / motion.frame_time / 2), 1)
        self._pelvis = self.bmap.joint_index["PELVIS"]
        pos0 = forward_kinematics(sk.parents, motion.rotations, motion.translations)[0]
        from ._descriptors import body_points, segment_centres

        x, mass = segment_centres(body_points(motion, self.bmap, pos0), "whole_body")
        v = np.gradient(x - x[:, :1], motion.frame_time, axis=0)
        self._z = speed_profile(np.einsum("s,tsk,tsk->t", mass, v, v), motion.frame_time)
        self.legs = contact.find_legs(sk) if feet == "contact" else []
        self._ref_cache: dict[tuple[float, float], _Footprints] = {}
        if model is None:  # an edit space only (synthetic_effort_takes uses it so)
            return
        self.sd = np.asarray(model.reference_sd_, dtype=np.float64)
        self.before = self.factor_values(motion)
        self.jacobian0 = self.jacobian(np.zeros(len(self.names)), self.before)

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
        G[-1, self._is_root] = 0.0  # roots keep their slow band: heading and path
        G[:, edited] += p["tilt"] * self._tilt_profile[:, None]
        return np.clip(G, np.log(GAIN_MIN), np.log(GAIN_MAX))

    def _reference(self, tempo: float, contrast: float, frames: FloatArray | None) -> _Footprints:
        """The unedited take on the edit's clock, and where it plants its feet (cached)."""
        key = (round(tempo, 12), round(contrast, 12))
        ref = self._ref_cache.get(key)
        if ref is None:
            m = self.motion if frames is None else self._warped(self._v0, frames)
            sk = m.skeleton
            world = forward_kinematics(sk.parents, m.rotations, m.translations)
            legs = self.legs
            planted = contact.detect_contacts(m, legs, positions=world[0])
            goals = world[0][:, [g.ankle for g in legs]]
            ref = _Footprints(
                planted=planted,
                goals=goals,
                floor=float(goals[..., 1].min()),
                toe_floor=contact.toe_floor([world], legs),
                blend=contact.frames_for(contact.BLEND_SECONDS, m.frame_time),
            )
            if len(self._ref_cache) > 64:
                self._ref_cache.clear()
            self._ref_cache[key] = ref
        return ref

    def _warped(self, v: FloatArray, frames: FloatArray) -> Motion:
        """The take whose log-map signals (T, J, 3) about the joint means are ``v``, on the
        clock ``frames`` (cubic spline, :mod:`._warp`); travelling translations likewise."""
        m = self.motion
        vw = spline_resample(v, frames)
        q = rot.normalize(rot.multiply(self._mean[None], rot.exp(vw)))
        t = np.broadcast_to(m.translations[0], (frames.shape[0], *m.translations.shape[1:])).copy()
        if self._varying.any():
            t[:, self._varying] = spline_resample(m.translations[:, self._varying], frames)
        return Motion(m.skeleton, m.frame_time, q, t)

    def apply(self, theta: FloatArray, *, feet: bool = True) -> _Applied:
        """The edited take for scaled parameters ``theta`` (and what the edit did)."""
        m = self.motion
        sk = m.skeleton
        p = self._physical(np.clip(theta, self.lower, self.upper))
        G = self._log_gains(p)
        v = np.einsum("kj,ktjc->tjc", np.exp(G), self._bands)
        tempo, contrast = p.get("tempo", 0.0), p.get("contrast", 0.0)
        rates = (1.0, 1.0)
        frames = None
        e = self._edited
        if abs(tempo) > 1e-12 or abs(contrast) > 1e-12:
            rate = rate_profile(self._z, tempo, contrast)
            frames = sample_times(rate, m.frame_time)
            rates = (float(rate.min()), float(rate.max()))
            edited = self._warped(v, frames)  # a warp is whole-body: every joint is edited
        else:
            q = m.rotations.copy()
            q[:, e] = rot.normalize(rot.multiply(self._mean[e][None], rot.exp(v[:, e])))
            edited = Motion(sk, m.frame_time, q, m.translations)
        beta = p.get("straighten", 0.0)
        if self._arms and abs(beta) > 1e-12:
            pos, wrot = forward_kinematics(sk.parents, edited.rotations, edited.translations)
            q = edited.rotations
            # The arms are separate chains off the torso: one forward kinematics serves both.
            for chain in self._arms:
                wrist = pos[:, chain[2]]
                offset = chord_offset(wrist - pos[:, self._pelvis], m.frame_time, beta)
                q = arm_ik(q, sk.parents, pos, wrot, chain, wrist + offset)
            edited = Motion(sk, m.frame_time, rot.normalize(q), edited.translations)
        report: dict[str, float | int] = contact.no_correction()
        if feet and self.legs:
            # What contact.plant_like does, with the reference's footprints cached per clock.
            fp = self._reference(tempo, contrast, frames)
            edited, report = contact.lock_feet(
                edited, self.legs, fp.planted, fp.goals, blend_frames=fp.blend,
                floor=fp.floor, toe_floor=fp.toe_floor,
            )  # fmt: skip
        edited = Motion(sk, m.frame_time, make_continuous(edited.rotations), edited.translations)
        groups = (
            {g: G[:, np.flatnonzero(self._group_of == k)[0]].tolist() for k, g in enumerate(_GROUPS)
             if (self._group_of == k).any()}
            if self.region == "whole_body"
            else {self.region: G[:, e[0]].tolist()}
        )  # fmt: skip
        gains = {g: [float(np.exp(x)) for x in lg] for g, lg in groups.items()}
        return _Applied(edited, gains, rates, report)

    # -------------------------------------------------------------------- evaluation

    def apply_physical(self, parameters: Mapping[str, float], *, feet: bool = True) -> Motion:
        """The edited take for physical parameter values ``{name: value}`` (others 0)."""
        unknown = sorted(set(parameters) - set(self.names))
        if unknown:
            raise ValueError(f"unknown edit parameters {unknown}; known: {', '.join(self.names)}")
        theta = np.array([float(parameters.get(n, 0.0)) for n in self.names]) / self.units
        return self.apply(theta, feet=feet).motion

    def descriptors(self, motion: Motion) -> EffortDescriptors:
        """The model's descriptors of ``motion`` (take-level; per-frame too if it needs them)."""
        model = self.model
        assert model is not None
        return effort_descriptors(
            motion, model.region, model.window, bands=model.needs_bands,
            frames=model.needs_bands, bmap=self.bmap,
        )  # fmt: skip

    def factor_values(self, motion: Motion) -> FloatArray:
        """The model's take-level factor values (4,) of ``motion``."""
        model = self.model
        assert model is not None
        return model.factor_values(self.descriptors(motion))

    def evaluate(self, theta: FloatArray) -> FloatArray:
        """Factor values (4,) of the edit ``theta``."""
        return self.factor_values(self.apply(theta, feet=self.feet == "contact").motion)

    def jacobian(self, theta: FloatArray, F: FloatArray | None = None) -> FloatArray:
        """Finite-difference Jacobian (4, P) of the factor values at ``theta`` (scaled units)."""
        F0 = self.evaluate(theta) if F is None else F
        Jm = np.empty((len(FACTORS), theta.shape[0]))
        for i in range(theta.shape[0]):
            t = theta.copy()
            step = _FD_STEP if t[i] + _FD_STEP <= self.upper[i] else -_FD_STEP
            t[i] += step
            Jm[:, i] = (self.evaluate(t) - F0) / step
        return Jm

    def targets(self, knobs: Mapping[str, float] | None) -> FloatArray:
        """Target factor values (4,): ``before + knob * 0.5 * reference_sd_``."""
        return self.before + _check_knobs(knobs) * 0.5 * self.sd

    # ----------------------------------------------------------------------- preview

    def linear_parameters(self, knobs: Mapping[str, float] | None) -> FloatArray:
        """The linearised solve at ``θ = 0`` (scaled parameters, clipped to the limits)."""
        delta = (self.targets(knobs) - self.before) / self.sd
        Js = self.jacobian0 / self.sd[:, None]
        A = Js.T @ Js + REGULARISATION * np.eye(Js.shape[1])
        return np.clip(np.linalg.solve(A, Js.T @ delta), self.lower, self.upper)

    def preview(self, knobs: Mapping[str, float] | None) -> PreviewResult:
        """The edit of the linearised solve, applied, with world positions (no evaluation)."""
        theta = self.linear_parameters(knobs)
        out = self.apply(theta, feet=self.feet == "contact").motion
        sk = out.skeleton
        pos = forward_kinematics(sk.parents, out.rotations, out.translations)[0]
        predicted = self.before + self.jacobian0 @ theta
        return PreviewResult(
            out,
            pos,
            self._physical(theta),
            {f: float(x) for f, x in zip(FACTORS, predicted, strict=True)},
        )

    # ------------------------------------------------------------------------- solve

    def solve(
        self,
        knobs: Mapping[str, float] | None,
        *,
        max_iterations: int = 12,
        tolerance: float = TOLERANCE,
    ) -> tuple[Motion, dict[str, Any]]:
        """The edit that moves each factor to its target (module docstring) and its report."""
        kv = _check_knobs(knobs)
        target = self.targets(knobs)
        P = len(self.names)
        theta = np.zeros(P)
        if not kv.any():
            return self._result(theta, kv, target, 0, True)
        F = self.before.copy()
        Js = self.jacobian0 * (np.where(kv != 0, 1.0, 2.0) / self.sd)[:, None]

        def cost(r: FloatArray, t: FloatArray) -> float:
            return float(r @ r + REGULARISATION * t @ t)

        # Held factors weigh double: undershooting a turned factor is better than moving another.
        weights = np.where(kv != 0, 1.0, 2.0)
        r = weights * (F - target) / self.sd
        c = cost(r, theta)
        mu = 1e-3
        iterations = 0
        fresh = True
        while iterations < max_iterations and np.max(np.abs(r / weights)) > tolerance:
            iterations += 1
            A = Js.T @ Js + (REGULARISATION + mu) * np.eye(P)
            step = -np.linalg.solve(A, Js.T @ r + REGULARISATION * theta)
            new = np.clip(theta + step, self.lower, self.upper)
            dt = new - theta
            if not np.any(np.abs(dt) > 1e-9):
                break
            F_new = self.evaluate(new)
            r_new = weights * (F_new - target) / self.sd
            c_new = cost(r_new, new)
            if c_new < c:
                # Broyden's rank-one update with the step just taken.
                Js = Js + np.outer(r_new - r - Js @ dt, dt) / float(dt @ dt)
                theta, r, c, F = new, r_new, c_new, F_new
                mu = max(mu / 3.0, 1e-6)
                fresh = False
            else:
                mu *= 4.0
                if not fresh:
                    Js = self.jacobian(theta, F) * (weights / self.sd)[:, None]
                    fresh = True
        converged = bool(np.max(np.abs(r / weights)) <= tolerance)
        return self._result(theta, kv, target, iterations, converged)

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
        after = self.factor_values(out) if knobs.any() else self.before
        model = self.model
        assert model is not None
        before_d = effort_descriptors(self.motion, model.region, model.window, frames=False)
        after_d = effort_descriptors(out, model.region, model.window, frames=False)
        gains = [g for row in applied.gains.values() for g in row]
        report = {
            "predicted": {
                "before": _named(self.before),
                "after": _named(after),
                "target": _named(target),
            },
            "descriptors": {"before": before_d.take_dict(), "after": after_d.take_dict()},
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
    max_iterations: int = 12,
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
