"""SYNTHETIC takes with known Effort, for tests and the demo (label them synthetic everywhere).

:func:`synthetic_effort_takes` draws, for each take, four factor values uniformly in
``[-1, 1]`` (independently, so the factors are uncorrelated), renders a phrase of
:func:`motionlab.synthetic.phrase` (``phrases`` in turn, by default ``reach``, ``punch``,
``wave``; intensity 1, its own seed) and edits it with the knob editor's own edit space
(:class:`._edit.EffortEditor`, feet free) by this documented rule:

* Space ``s``: ``straighten = s`` (each arm's movements pulled towards their chords for
  ``s > 0``, bowed out for ``s < 0``);
* Weight ``w``: amplitude about the mean posture, log gain ``0.75 w ln 2`` on every joint
  (gains 0.59 to 1.68);
* Time ``t``: an even time warp, log rate ``t ln 2`` (rates 0.5 to 2);
* Flow ``f``: the high bands, log gain ``f ln 3`` on ``L0`` and half of it on ``L1`` (the
  phrase's frame-to-frame detail scaled by 1/3 to 3).

The per-frame targets are those four values on every frame, except the first and last
``margin`` frames, which are NaN (not annotated), as an annotator's span would leave them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionlab import synthetic
from motionlab.kinematics import Motion

from ._edit import EffortEditor
from ._regions import FACTORS

__all__ = ["SYNTHETIC_PHRASES", "synthetic_effort_takes"]

FloatArray = NDArray[np.float64]

#: The phrases the generator cycles through.
SYNTHETIC_PHRASES: tuple[str, ...] = ("reach", "punch", "wave")


def synthetic_effort_takes(
    n_takes: int = 24,
    *,
    seconds: float = 4.0,
    fps: float = 30.0,
    seed: int = 0,
    margin: int = 5,
    phrases: tuple[str, ...] = SYNTHETIC_PHRASES,
) -> tuple[list[Motion], list[FloatArray], list[str], list[dict[str, Any]]]:
    """SYNTHETIC takes with known Effort (module docstring).

    Returns ``(motions, targets, take_ids, params)``: ``targets[i]`` is ``(T_i, 4)`` (columns
    :data:`~._regions.FACTORS`, NaN on the margins), ``take_ids[i]`` a unique id and
    ``params[i]`` the phrase, seed and true factor values of take ``i``.
    """
    if not phrases or any(p not in synthetic.PHRASES for p in phrases):
        raise ValueError(f"phrases must be names from {synthetic.PHRASES}; got {phrases!r}")
    if int(n_takes) != n_takes or n_takes < 1:
        raise ValueError(f"n_takes must be a positive integer; got {n_takes!r}")
    rng = np.random.default_rng(seed)
    motions: list[Motion] = []
    targets: list[FloatArray] = []
    ids: list[str] = []
    params: list[dict[str, Any]] = []
    ln2, ln3 = float(np.log(2.0)), float(np.log(3.0))
    for i in range(int(n_takes)):
        s, w, t, f = rng.uniform(-1.0, 1.0, size=4)
        name = phrases[i % len(phrases)]
        rate = float(np.exp(t * ln2))
        base = synthetic.phrase(name, seconds=seconds * rate, fps=fps, seed=seed * 1000 + i)
        space = EffortEditor(base, None, feet="free")
        amp = 0.75 * w * ln2
        motion = space.apply_physical(
            {
                "amp_arms": amp,
                "amp_legs": amp,
                "amp_trunk": amp,
                "tilt": f * ln3,
                "tempo": float(np.log(rate)),
                "straighten": s,
            },
            feet=False,
        )
        y = np.tile(np.array([s, w, t, f]), (motion.n_frames, 1))
        y[:margin] = np.nan
        if margin:
            y[-margin:] = np.nan
        motions.append(motion)
        targets.append(y)
        ids.append(f"synthetic-{seed}-{i:03d}-{name}")
        params.append(
            {
                "phrase": name,
                "seed": seed * 1000 + i,
                **dict(zip(FACTORS, (s, w, t, f), strict=True)),
            }
        )
    return motions, targets, ids, params
