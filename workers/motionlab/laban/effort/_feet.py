"""Planted feet for the knob editor: :func:`motionlab.contact.lock_feet`, prepared once per take.

The knob editor locks the feet of every candidate edit it evaluates (thousands per solve), so
what :func:`~motionlab.contact.lock_feet` recomputes on every call is computed here once per
take: the legs, their rest length (``leg_length`` runs a forward-kinematics pass of the rest
pose each time), the joint that lowers the body. The caller passes the edit's forward
kinematics, which the Space edit's arm IK has already computed (an arm edit moves no leg), and
the locked legs' world transforms are updated in place from the IK's own rotations, so the toe
pass needs no forward kinematics of its own. The algorithm is ``lock_feet``'s, step for step
and with the same helpers: each planted ankle is moved onto its goal by two-bone IK,
corrections eased in and out over ``blend`` frames around each planted run, the body lowered
(at most ``contact.MAX_DROP`` leg lengths) where a goal is out of reach, no ankle under
``floor``, and then no toe under ``toe_floor`` (``contact.lift_toes``). One difference: a
straight leg counts as reaching as far as it is, so that a correction of a micrometre neither
lowers the body nor bends a straight knee (:meth:`FootLock.lock`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from motionlab import contact
from motionlab import rotations as rot
from motionlab.contact import _ahead, _arc, _position_root, _spread, _straight_hinge
from motionlab.kinematics import Skeleton

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

__all__ = ["FootLock"]

_UP = 1


class FootLock:
    """Foot locking for one rig (module docstring)."""

    def __init__(self, skeleton: Skeleton, legs: list[contact.Leg]) -> None:
        self.skeleton = skeleton
        self.legs = legs
        self.scale = contact.leg_length(skeleton, legs) if legs else 0.0
        self.root = _position_root(skeleton, legs) if legs else None
        self.ankles = [g.ankle for g in legs]

    def lock(
        self,
        rotations: FloatArray,
        translations: FloatArray,
        pos: FloatArray,
        wrot: FloatArray,
        planted: BoolArray,
        goals: FloatArray,
        *,
        blend: int,
        floor: float | None,
        toe_floor: float | None,
    ) -> tuple[FloatArray, FloatArray, dict[str, float | int]]:
        """Local rotations and translations with the planted feet on ``goals`` (T, L, 3).

        ``pos``/``wrot`` are the forward kinematics of the legs of ``rotations`` (the inputs
        are not modified). The report is ``lock_feet``'s without ``max_residual`` (the caller
        measures it on its own final forward kinematics).
        """
        report = contact.no_correction()
        legs = self.legs
        T = rotations.shape[0]
        if not legs or T == 0:
            return rotations, translations, report
        sk = self.skeleton
        scale = self.scale
        tol = 1e-9 * max(scale, 1e-9)
        ankle = pos[:, self.ankles]
        delta = np.stack(
            [_spread(ankle[:, k], goals[:, k], planted[:, k], blend) for k in range(len(legs))],
            axis=1,
        )
        if floor is not None:
            lift = np.maximum(floor - (ankle[..., _UP] + delta[..., _UP]), 0.0)
            delta[..., _UP] += lift
            report["max_lift"] = float(lift.max())
        active = np.linalg.norm(delta, axis=-1) > tol
        rotations = rotations.copy()
        translations = translations.copy()
        pos = pos.copy()
        wrot = wrot.copy()
        if active.any():
            goal = ankle + delta
            need = np.zeros((T, len(legs)))
            for k, g in enumerate(legs):
                full = np.linalg.norm(pos[:, g.knee] - pos[:, g.hip], axis=-1) + np.linalg.norm(
                    pos[:, g.ankle] - pos[:, g.knee], axis=-1
                )
                # A leg that is straighter than lock_feet's 0.999 reach already reaches as
                # far as it is (lock_feet lowers the body of a straight-legged stance for a
                # correction of a micrometre: 0.1% of a leg, every frame, bent knees).
                now = np.linalg.norm(pos[:, g.ankle] - pos[:, g.hip], axis=-1)
                reach = np.maximum(0.999 * full, np.minimum(now, full * (1 - 1e-9)))
                d = goal[:, k] - pos[:, g.hip]
                horizontal2 = np.sum(d * d, axis=-1) - d[:, _UP] ** 2
                s = np.sqrt(np.maximum(reach**2 - horizontal2, 0.0))
                below = active[:, k] & (horizontal2 < reach**2)
                need[:, k] = np.where(below, np.maximum(-s - d[:, _UP], 0.0), 0.0)
            drop = np.minimum(need.max(axis=1), contact.MAX_DROP * scale)
            root = self.root
            if root is not None and drop.max() > tol:
                sigma = max(blend / 2.0, 0.5)
                drop = gaussian_filter1d(maximum_filter1d(drop, 2 * int(3 * sigma) + 1), sigma)
                up = np.zeros(3)
                up[_UP] = 1.0
                move = -drop[:, None] * up
                p = int(sk.parents[root])
                if p >= 0:
                    move = rot.rotate(rot.conjugate(wrot[:, p]), move)
                translations[:, root] += move
                pos[..., _UP] -= drop[:, None]
                report["max_drop"] = float(drop.max())
                active |= (drop > tol)[:, None]
            parents = sk.parents
            for k, g in enumerate(legs):
                f = active[:, k]
                if not f.any():
                    continue
                a, b, c, t = pos[f, g.hip], pos[f, g.knee], pos[f, g.ankle], goal[f, k]
                u, v = a - b, c - b
                l1, l2 = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
                hinge = np.cross(u, v)
                ok = np.linalg.norm(hinge, axis=-1) > 1e-6 * l1 * l2
                if not ok.all():
                    hinge = np.where(ok[:, None], hinge, _straight_hinge(pos, wrot, legs, k, f))
                cos_now = np.sum(u * v, axis=-1) / (l1 * l2)
                # Out-of-reach goals stop just short of a straight leg, as in lock_feet; but a
                # leg already straighter than that may stay as straight as it is (lock_feet
                # bends a straight knee by 1.6 degrees on the first frame a tiny correction
                # touches, a jump that reads as a burst of acceleration and jerk).
                now = np.linalg.norm(c - a, axis=-1)
                reach = np.maximum((l1 + l2) * 0.9999, np.minimum(now, (l1 + l2) * (1 - 1e-9)))
                dist = np.clip(np.linalg.norm(t - a, axis=-1), np.abs(l1 - l2) * 1.0001, reach)
                cos_goal = (l1**2 + l2**2 - dist**2) / (2 * l1 * l2)
                bend = rot.from_axis_angle(
                    hinge, np.arccos(np.clip(cos_goal, -1, 1)) - np.arccos(np.clip(cos_now, -1, 1))
                )
                c_bent = b + rot.rotate(bend, v)
                swing = _arc(c_bent - a, t - a)
                both = rot.multiply(swing, bend)
                hip_new = rot.multiply(swing, wrot[f, g.hip])
                knee_new = rot.multiply(both, wrot[f, g.knee])
                ph = int(parents[g.hip])
                pk, pa = int(parents[g.knee]), int(parents[g.ankle])
                hip_parent = wrot[f, ph] if ph >= 0 else rot.identity(int(f.sum()))
                knee_parent = hip_new if pk == g.hip else rot.multiply(swing, wrot[f, pk])
                ankle_parent = knee_new if pa == g.knee else rot.multiply(both, wrot[f, pa])
                for j, parent_new, new in (
                    (g.hip, hip_parent, hip_new),
                    (g.knee, knee_parent, knee_new),
                    (g.ankle, ankle_parent, wrot[f, g.ankle]),
                ):
                    rotations[f, j] = rot.normalize(rot.multiply(rot.conjugate(parent_new), new))
                # The legs' new world transforms, for the toe pass (the foot keeps its world
                # orientation; the knee and the ankle move with the swing and the bend).
                wrot[f, g.hip], wrot[f, g.knee] = hip_new, knee_new
                if pa != g.knee:
                    wrot[f, pa] = ankle_parent
                pos[f, g.knee] = a + rot.rotate(swing, b - a)
                pos[f, g.ankle] = a + rot.rotate(swing, c_bent - a)
            report["frames"] = int(active.any(axis=1).sum())
            report["max_correction"] = float(np.linalg.norm(delta, axis=-1).max())
        if toe_floor is not None:
            lifted = self._lift_toes(rotations, pos, wrot, toe_floor)
            report["max_toe_lift"] = lifted
        return rotations, translations, report

    def _lift_toes(
        self, rotations: FloatArray, pos: FloatArray, wrot: FloatArray, floor: float
    ) -> float:
        """:func:`motionlab.contact.lift_toes` on ``rotations`` in place; the largest lift."""
        legs = self.legs
        sk = self.skeleton
        if not any(g.toe is not None for g in legs):
            return 0.0
        toes = contact.toe_positions(legs, pos, wrot)
        scale = max(self.scale, 1e-9)
        low = np.nan_to_num(floor - toes[..., _UP], nan=0.0)
        lifted = 0.0
        for k, g in enumerate(legs):
            f = low[:, k] > 1e-9 * scale
            if g.toe is None or not f.any():
                continue
            a = pos[f, g.ankle]
            v = toes[f, k] - a
            length = np.linalg.norm(v, axis=-1)
            rise = np.clip(floor - a[:, _UP], -length, length)
            p = int(sk.parents[g.ankle])
            parent = wrot[f, p] if p >= 0 else rot.identity(int(f.sum()))
            ahead = _ahead(v, parent, np.array(g.toe), 1e-12 * scale)
            target = ahead * np.sqrt(np.maximum(length**2 - rise**2, 0.0))[:, None]
            target[:, _UP] = rise
            new = rot.multiply(_arc(v, target), wrot[f, g.ankle])
            rotations[f, g.ankle] = rot.normalize(rot.multiply(rot.conjugate(parent), new))
            lifted = max(lifted, float((rise - v[:, _UP]).max()))
        return lifted
