"""Reads of the annotation data: visibility (blind panels), consensus and agreement.

Agreement is measured over frames as units, the usual reading for continuous annotation: each
annotator's value of a factor at a frame is the value of their annotation covering it (the
latest if several do), missing where none does. Krippendorff's alpha (interval metric, from the
``krippendorff`` package) handles the missing values; Fleiss' kappa (statsmodels) for the
categorical state/drive uses the frames every annotator labelled.

Alpha measures agreement relative to how much the units differ. Where every pairable unit
holds the same values (three experts each marking one span with one value, and a segment
inside it), there is nothing to compare and alpha is undefined (``None``; the formula would
give a meaningless value near or below 0). For that single-target case each factor also
reports ``rwg`` (James, Demaree and Wolf 1984): ``1 - s² / σ²``, the sample variance of the
annotators' mean values in the segment against the variance of ratings uniform on [-1, 1]
(``σ² = 1/3``): 1 when they agree exactly, 0 as if they answered at random, below 0 worse.

Alpha has a known paradox: when the ratings crowd one pole (three experts who all rate Space
"Direct", 0.5 to 1.0), the expected disagreement it corrects for is computed from those same
crowded ratings, so it is tiny, and alpha comes out near 0 or negative although the experts
agree. Each factor therefore also reports Gwet's AC2 (Gwet 2008, "Computing inter-rater
reliability and its variance in the presence of high agreement"; Handbook of Inter-Rater
Reliability, 4th ed. 2014, ch. 3 and 5), whose chance agreement shrinks as the ratings
concentrate instead of growing, so it stays high then. AC2 rates the values on the grid the
annotation form offers (:data:`EFFORT_SCALE`: [-1, 1] in steps of 0.05, 41 ordered categories;
other values go to the nearest point) with quadratic weights ``1 - ((a - b) / 2)²``: the same
squared distance as alpha's interval metric, so the two differ only in their chance model
(linear weights, ``1 - |a - b| / 2``, would charge every step of distance alike, where an
interval reading charges a far miss more than in proportion). With the handbook's notation,
over the units (frames) rated by anyone::

    r*_ik = Σ_l w_kl r_il
    p_a   = mean over units with r_i ≥ 2 of  Σ_k r_ik (r*_ik - 1) / (r_i (r_i - 1))
    π_k   = mean over units of r_ik / r_i
    p_e   = T_w / (q (q - 1)) · Σ_k π_k (1 - π_k),   T_w = Σ_kl w_kl
    AC2   = (p_a - p_e) / (1 - p_e)

The nominal state/drive gets AC1, the same formula with identity weights over the ten
states and drives (``ac1`` beside ``alpha_nominal``). Unlike alpha, AC2 is defined in the
single-target case too (one span per expert).

A frame is flagged as a disagreement where at least two annotators rate it and either they
name opposite poles (one at or below ``-POLE``, one at or above ``POLE``) or their sample
variance exceeds ``DISAGREEMENT_VARIANCE`` (a frame-level ``rwg`` below 0.5).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from django.db.models import Q, QuerySet

from common.roles import RESEARCHER, has_role
from motions.models import Take

from .models import FACTORS, EffortAnnotation, EffortSuggestion, Panel, StateDrive

UNIFORM_VARIANCE = 1.0 / 3.0  # variance of ratings uniform on [-1, 1]: rwg's null
DISAGREEMENT_VARIANCE = UNIFORM_VARIANCE / 2  # frame-level rwg below 0.5
POLE = 0.25  # a value at least this far from 0 names a pole
#: The ordered categories Gwet's AC2 rates Effort values on: the annotation form's grid
#: (its sliders step by 0.05 over [-1, 1]), module docstring.
EFFORT_SCALE = np.round(np.linspace(-1.0, 1.0, 41), 10)


def blind_take_ids() -> QuerySet[Any]:
    return Panel.objects.filter(is_open=True).values_list("takes", flat=True)


def visible_annotations(user: Any) -> QuerySet[EffortAnnotation]:
    """Researchers and admins see everything; others see only their own on blind takes."""
    qs = EffortAnnotation.objects.select_related("annotator", "take")
    if has_role(user, RESEARCHER):
        return qs
    return qs.filter(Q(annotator=user) | ~Q(take_id__in=blind_take_ids()))


def frame_matrix(
    annotations: list[EffortAnnotation], n_frames: int, field: str, step: int = 1
) -> tuple[list[str], np.ndarray]:
    """(annotators, units) values of ``field`` at frames 0, step, 2*step, ...; NaN missing."""
    frames = np.arange(0, n_frames, step)
    annotators = sorted({a.annotator.username for a in annotations})
    row = {name: i for i, name in enumerate(annotators)}
    categorical = field == "state_drive"
    data = np.full((len(annotators), frames.size), np.nan)
    codes = {c: i for i, c in enumerate(StateDrive.values)}
    for a in sorted(annotations, key=lambda x: (x.updated_at, x.pk)):
        value = getattr(a, field)
        if categorical:
            if not value:
                continue
            value = codes[value]
        covered = (frames >= a.start_frame) & (frames < a.end_frame)
        data[row[a.annotator.username], covered] = float(value)
    return annotators, data


def krippendorff_alpha(
    data: np.ndarray, level: Literal["nominal", "ordinal", "interval", "ratio"] = "interval"
) -> float | None:
    import krippendorff  # loaded on first use, like statsmodels below

    pairable = np.sum(~np.isnan(data), axis=0) >= 2
    if data.shape[0] < 2 or pairable.sum() < 2:
        return None
    values = data[:, pairable]
    if np.nanmax(values) == np.nanmin(values):
        return 1.0  # everyone gave one value everywhere: perfect, though alpha is 0/0
    patterns = np.unique(np.sort(np.nan_to_num(values, nan=np.inf), axis=0), axis=1)
    if patterns.shape[1] < 2:
        return None  # every unit holds the same values: nothing to compare (module docstring)
    return float(krippendorff.alpha(reliability_data=values, level_of_measurement=level))


def rwg(values: list[float]) -> float | None:
    """Single-target agreement of annotators' values in [-1, 1] (module docstring)."""
    if len(values) < 2:
        return None
    return float(1.0 - np.var(values, ddof=1) / UNIFORM_VARIANCE)


def agreement_weights(
    categories: np.ndarray, kind: Literal["quadratic", "linear", "identity"]
) -> np.ndarray:
    """Gwet's weights ``w_kl`` between ordered categories (values): 1 on the diagonal,
    ``1 - (d/D)²`` (quadratic) or ``1 - d/D`` (linear) for a distance ``d`` on a scale of
    range ``D``, or the identity matrix for nominal categories."""
    x = np.asarray(categories, dtype=float)
    if kind == "identity":
        return np.eye(x.size)
    distance = np.abs(x[:, None] - x[None, :]) / (x.max() - x.min())
    if kind == "quadratic":
        return 1.0 - distance**2
    if kind == "linear":
        return 1.0 - distance
    raise ValueError(f"unknown weights {kind!r}; one of quadratic, linear, identity")


def gwet_ac(
    data: np.ndarray,
    categories: np.ndarray,
    weights: Literal["quadratic", "linear", "identity"] = "identity",
) -> float | None:
    """Gwet's AC1 (``identity`` weights) or AC2 (``quadratic``/``linear``) of ``data``,
    (raters, units) with NaN missing, over ``categories`` (the scale's values; each rating
    counts for the nearest). None without a unit that two raters rate (module docstring)."""
    x = np.asarray(categories, dtype=float)
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[0] < 2 or x.size < 2:
        return None
    rated = np.isfinite(data)
    r_i = rated.sum(axis=0)
    units = np.flatnonzero(r_i >= 1)
    if not (r_i >= 2).any():
        return None
    raters, cols = np.nonzero(rated[:, units])
    nearest = np.abs(data[raters, units[cols], None] - x[None, :]).argmin(axis=1)
    counts = np.zeros((units.size, x.size))  # r_ik
    np.add.at(counts, (cols, nearest), 1.0)
    r = r_i[units].astype(float)
    w = agreement_weights(x, weights)
    weighted = counts @ w.T  # r*_ik
    many = r >= 2
    p_a = np.mean(
        np.sum(counts[many] * (weighted[many] - 1.0), axis=1) / (r[many] * (r[many] - 1.0))
    )
    pi = np.mean(counts / r[:, None], axis=0)
    p_e = w.sum() / (x.size * (x.size - 1)) * float(np.sum(pi * (1.0 - pi)))
    if p_e >= 1.0:
        return None
    return float((p_a - p_e) / (1.0 - p_e))


def gwet_ac2(data: np.ndarray) -> float | None:
    """AC2 of Effort values in [-1, 1]: quadratic weights on :data:`EFFORT_SCALE`."""
    return gwet_ac(data, EFFORT_SCALE, "quadratic")


def gwet_ac1_states(data: np.ndarray) -> float | None:
    """AC1 of state/drive codes (indices into ``StateDrive.values``)."""
    return gwet_ac(data, np.arange(len(StateDrive.values), dtype=float), "identity")


def fleiss_kappa(data: np.ndarray) -> float | None:
    from statsmodels.stats.inter_rater import aggregate_raters  # heavy: first use only
    from statsmodels.stats.inter_rater import fleiss_kappa as fk

    complete = ~np.isnan(data).any(axis=0)
    if data.shape[0] < 2 or complete.sum() < 2:
        return None
    table, _ = aggregate_raters(data[:, complete].T.astype(int))
    if table.shape[1] < 2:
        return 1.0
    return float(fk(table, method="fleiss"))


def _spans(mask: np.ndarray, frames: np.ndarray, step: int) -> list[tuple[int, int]]:
    out = []
    start = None
    for i, flag in enumerate(mask):
        if flag and start is None:
            start = i
        if not flag and start is not None:
            out.append((int(frames[start]), int(frames[i - 1]) + step))
            start = None
    if start is not None:
        out.append((int(frames[start]), int(frames[-1]) + step))
    return out


def take_agreement(
    take: Take,
    user: Any,
    body_region: str = "whole_body",
    everyone: bool = False,
    panel: int | None = None,
) -> dict[str, Any]:
    """Consensus and agreement per segment and factor, with the disagreeing spans.

    ``everyone`` skips the blind-panel filter, for aggregate views that show no annotation.
    ``panel`` keeps only the annotations made under that panel: a closed panel's figures stay
    as they were whatever is annotated on the take later.
    """
    source = (
        EffortAnnotation.objects.select_related("annotator")
        if everyone
        else visible_annotations(user)
    )
    source = source.filter(take=take, body_region=body_region)
    if panel is not None:
        source = source.filter(panel_id=panel)
    annotations = list(source)
    step = max(1, take.frame_count // 2000)
    ranges = [("whole take", 0, take.frame_count)] + [
        (s.name, s.start_frame, s.end_frame) for s in take.segments.all()
    ]
    matrices = {f: frame_matrix(annotations, take.frame_count, f, step) for f in FACTORS}
    annotators = matrices["space"][0]
    state_matrix = frame_matrix(annotations, take.frame_count, "state_drive", step)[1]
    frames = np.arange(0, take.frame_count, step)
    segments = []
    for name, start, end in ranges:
        inside = (frames >= start) & (frames < end)
        entry: dict[str, Any] = {
            "name": name,
            "start_frame": start,
            "end_frame": end,
            "factors": {},
        }
        for factor in FACTORS:
            data = matrices[factor][1][:, inside]
            per_annotator = [float(np.nanmean(r)) for r in data if np.isfinite(r).any()]
            entry["factors"][factor] = {
                "mean": float(np.mean(per_annotator)) if per_annotator else None,
                "median": float(np.median(per_annotator)) if per_annotator else None,
                "annotators": len(per_annotator),
                "alpha": krippendorff_alpha(data) if data.size else None,
                "rwg": rwg(per_annotator),
                "ac2": gwet_ac2(data) if data.size else None,
            }
        states = state_matrix[:, inside]
        entry["state_drive"] = {
            "fleiss_kappa": fleiss_kappa(states),
            "alpha_nominal": krippendorff_alpha(states, "nominal"),
            "ac1": gwet_ac1_states(states) if states.size else None,
            "consensus": _mode(states),
        }
        segments.append(entry)
    disagreements = []
    for factor in FACTORS:
        data = matrices[factor][1]
        rated = np.sum(np.isfinite(data), axis=0) >= 2  # frames two or more annotators rate
        flagged = np.zeros(rated.shape, dtype=bool)
        if rated.any():
            both = data[:, rated]
            variance = np.nanvar(both, axis=0, ddof=1)
            poles = (np.nanmin(both, axis=0) <= -POLE) & (np.nanmax(both, axis=0) >= POLE)
            flagged[rated] = (variance > DISAGREEMENT_VARIANCE) | poles
        for s, e in _spans(flagged, frames, step):
            disagreements.append({"factor": factor, "start_frame": s, "end_frame": e})
    return {
        "take": take.pk,
        "body_region": body_region,
        "annotators": annotators,
        "frame_step": step,
        "panel": panel,
        "segments": segments,
        "disagreements": disagreements,
    }


def _mode(data: np.ndarray) -> str | None:
    values = data[np.isfinite(data)].astype(int)
    if values.size == 0:
        return None
    return StateDrive.values[int(np.bincount(values).argmax())]


def consensus_state_drive(take: Take) -> str | None:
    """The most frequent state/drive over a take's whole-body annotations (all annotators)."""
    annotations = list(
        EffortAnnotation.objects.filter(take=take)
        .exclude(state_drive="")
        .select_related("annotator")
    )
    if not annotations:
        return None
    _, data = frame_matrix(
        annotations, take.frame_count, "state_drive", max(1, take.frame_count // 2000)
    )
    return _mode(data)


# ---------------------------------------------------------------------------- Effort learning


def effort_annotations(
    takes: list[Take], *, panel: int | None = None, region: str = "whole_body"
) -> QuerySet[EffortAnnotation]:
    """The annotations an Effort model learns from: every stored one of ``region`` on the takes,
    or only those made under ``panel`` (a closed panel's, frozen)."""
    qs = EffortAnnotation.objects.filter(take__in=takes, body_region=region)
    if panel is not None:
        qs = qs.filter(panel_id=panel)
    return qs.select_related("annotator")


def effort_targets(
    take: Take, *, panel: int | None = None, region: str = "whole_body"
) -> np.ndarray:
    """``(frames, 4)``: per frame, each factor (:data:`FACTORS` order) averaged over the
    annotators who rated it (a panel's consensus when ``panel`` is given); NaN where nobody did.
    Each annotator's own overlapping spans resolve as in :func:`frame_matrix` (newest wins)."""
    annotations = list(effort_annotations([take], panel=panel, region=region))
    out = np.full((take.frame_count, len(FACTORS)), np.nan)
    for k, factor in enumerate(FACTORS):
        _, data = frame_matrix(annotations, take.frame_count, factor)
        rated = np.isfinite(data).any(axis=0)
        if rated.any():
            out[rated, k] = np.nanmean(data[:, rated], axis=0)
    return out


def annotated_frames(take: Take, annotations: list[EffortAnnotation]) -> int:
    """How many frames of ``take`` at least one of ``annotations`` covers."""
    covered = np.zeros(take.frame_count, dtype=bool)
    for a in annotations:
        covered[a.start_frame : min(a.end_frame, take.frame_count)] = True
    return int(covered.sum())


def effort_suggestions(
    take: Take, user: Any, region: str | None = None
) -> QuerySet[EffortSuggestion]:
    """A take's machine suggestions, newest first. While the take is in an open (blind)
    panel, an expert sees none from a model trained on that take: its reading would carry the
    other experts' annotations of it."""
    qs = EffortSuggestion.objects.filter(take=take)
    if region:
        qs = qs.filter(body_region=region)
    if not has_role(user, RESEARCHER) and take.pk in set(blind_take_ids()):
        learned_here = EffortSuggestion.objects.filter(
            take=take, model__params__kind="learned", model__training_takes=take
        )
        qs = qs.exclude(pk__in=learned_here.values("pk"))
    return qs
