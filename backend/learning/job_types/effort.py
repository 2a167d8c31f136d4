"""Job family ``effort``: learn Space, Weight, Time and Flow from expert annotations, read them
off any take, and turn them as knobs (dissertation 7.1, 7.5).

Handlers: ``workers/jobs/effort.py``; engine: ``motionlab.laban.effort``. Models are
``TrainedModel`` rows of algorithm ``effort`` (``learning.effort``): a job names one by id or
as ``"prior"``; without one it uses the newest learned model of the region, else the
descriptor prior (created on the database's takes the first time it is needed).
"""

from __future__ import annotations

from typing import Any

from drf_spectacular.utils import extend_schema_field
from rest_framework import serializers

from common.fields import IdField
from laban.models import FACTORS, BodyRegion, Panel
from laban.selectors import annotated_frames, effort_annotations
from motionlab.laban.effort import KNOB_RANGE, MIN_ANNOTATED_FRAMES, MIN_TAKES
from motionlab.laban.interpolation import FEET_MODES
from motions.models import Take

from .. import effort
from ..models import TrainedModel
from .fields import SkeletonTake, take_list

ALGORITHMS = ("ridge", "prior")
#: At most this many takes train one model (each is read whole).
MAX_TRAIN_TAKES = 500
#: At most this many knob values make one family of edits.
MAX_FAMILY = 16


def _check_readable(take: Take) -> Take:
    problem = effort.body_error(take)
    if problem:
        raise serializers.ValidationError(problem)
    return take


@extend_schema_field({"oneOf": [{"type": "integer"}, {"type": "string", "enum": ["prior"]}]})
class EffortModelRef(serializers.Field):
    """An Effort model: a ``TrainedModel`` id of algorithm ``effort``, or ``"prior"``."""

    default_error_messages = {
        "invalid": "expected an effort model id or 'prior'",
        "does_not_exist": "model {value} does not exist or is not an effort model",
    }

    def to_internal_value(self, data: Any) -> Any:
        if data == "prior":
            return "prior"
        if isinstance(data, bool) or not isinstance(data, int | str):
            self.fail("invalid")
        try:
            pk = int(data)
        except (TypeError, ValueError):
            self.fail("invalid")
        row = TrainedModel.objects.filter(pk=pk, algorithm=effort.ALGORITHM).first()
        if row is None:
            self.fail("does_not_exist", value=data)
        return row

    def to_representation(self, value: Any) -> Any:
        return value if isinstance(value, str) else value.pk


class EffortTrainParams(serializers.Serializer):
    """Learn Space, Weight, Time and Flow from expert annotations (7.1): per-frame targets,
    grouped cross-validation by take, the descriptor prior's scores on the same folds."""

    title = "Train an Effort model"
    takes = take_list(help_text="annotated takes (algorithm prior: the reference takes)")
    panel = IdField(
        queryset=Panel.objects.all(),
        required=False,
        help_text="learn from that closed panel's annotations (its consensus per frame); "
        "default: every stored annotation, averaged per frame across annotators",
    )
    region = serializers.ChoiceField(
        choices=BodyRegion.values, default=BodyRegion.WHOLE_BODY, help_text="body region"
    )
    algorithm = serializers.ChoiceField(
        choices=ALGORITHMS,
        default="ridge",
        help_text="ridge: learned from the annotations; prior: the literature's descriptors "
        "scaled on the takes, no annotations needed",
    )

    def validate_takes(self, takes: list[Take]) -> list[Take]:
        if len({t.pk for t in takes}) != len(takes):
            raise serializers.ValidationError("a take is listed twice")
        if len(takes) > MAX_TRAIN_TAKES:
            raise serializers.ValidationError(f"at most {MAX_TRAIN_TAKES} takes")
        for take in takes:
            problem = effort.body_error(take)
            if problem:
                raise serializers.ValidationError(problem)
        return takes

    def validate_panel(self, panel: Panel) -> Panel:
        if panel.is_open:
            raise serializers.ValidationError(
                f"panel {panel.pk} is still open: its annotations are a consensus only once it "
                "is closed"
            )
        return panel

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        takes, panel = attrs["takes"], attrs.get("panel")
        if attrs["algorithm"] == "prior":
            if len(takes) < 2:
                raise serializers.ValidationError(
                    {"takes": "the prior is scaled on 2 takes at least"}
                )
            if panel is not None:
                raise serializers.ValidationError({"panel": "the prior learns no annotations"})
            return attrs
        if panel is not None:
            outside = sorted({t.pk for t in takes} - set(panel.takes.values_list("pk", flat=True)))
            if outside:
                raise serializers.ValidationError(
                    {"takes": f"takes {outside} are not in panel {panel.pk}"}
                )
        _check_annotations(takes, panel.pk if panel else None, attrs["region"])
        return attrs


def _check_annotations(takes: list[Take], panel: int | None, region: str) -> None:
    """400 unless the takes hold enough annotated frames, each factor varies, and no take is
    without annotations (it would teach nothing)."""
    rows = list(effort_annotations(takes, panel=panel, region=region))
    by_take: dict[int, list[Any]] = {}
    for a in rows:
        by_take.setdefault(a.take_id, []).append(a)
    bare = [t.pk for t in takes if t.pk not in by_take]
    where = f" under panel {panel}" if panel is not None else ""
    if bare:
        raise serializers.ValidationError(
            {"takes": f"takes {bare} have no {region} annotations{where}: annotate them or "
             "leave them out"}
        )  # fmt: skip
    if len(by_take) < MIN_TAKES:
        raise serializers.ValidationError(
            {"takes": f"grouped cross-validation needs {MIN_TAKES} annotated takes at least; "
             f"got {len(by_take)}"}
        )  # fmt: skip
    frames = sum(annotated_frames(t, by_take[t.pk]) for t in takes)
    if frames < MIN_ANNOTATED_FRAMES:
        raise serializers.ValidationError(
            {"takes": f"the annotations cover {frames} frames; at least {MIN_ANNOTATED_FRAMES} "
             "are needed"}
        )  # fmt: skip
    for factor in FACTORS:
        if len({round(getattr(a, factor), 6) for a in rows}) < 2:
            raise serializers.ValidationError(
                {"takes": f"{factor} never varies in these annotations (every span has "
                 f"{getattr(rows[0], factor):g}): a model cannot learn it"}
            )  # fmt: skip


class EffortPredictParams(serializers.Serializer):
    """Read a take's Space, Weight, Time and Flow per frame with an Effort model, stored as a
    machine suggestion (never an expert annotation) for the annotation page."""

    title = "Predict Effort"
    take = SkeletonTake(help_text="the take")
    model = EffortModelRef(
        required=False, help_text="an effort model id or 'prior' (default: the newest learned)"
    )
    region = serializers.ChoiceField(
        choices=BodyRegion.values, default=BodyRegion.WHOLE_BODY, help_text="body region"
    )

    def validate_take(self, take: Take) -> Take:
        return _check_readable(take)


def knob(factor: str, pole_low: str, pole_high: str) -> serializers.FloatField:
    lo, hi = KNOB_RANGE
    return serializers.FloatField(
        default=0.0,
        min_value=lo,
        max_value=hi,
        help_text=f"{factor} knob in [{lo:g}, {hi:g}]: + towards {pole_high}, - towards "
        f"{pole_low}; 0 unchanged, 1 moves the factor by half a reference SD, |v| > 1 "
        "extrapolates",
    )


class EffortEditParams(serializers.Serializer):
    """Turn the Effort knobs of a take (7.1): a learned edit that moves the asked factors and
    holds the others, bone lengths exact, planted feet planted."""

    title = "Turn the Effort knobs"
    take = SkeletonTake(help_text="the take to edit")
    model = EffortModelRef(
        required=False, help_text="an effort model id or 'prior' (default: the newest learned)"
    )
    space = knob("space", "Indirect", "Direct")
    weight = knob("weight", "Light", "Strong")
    time = knob("time", "Sustained", "Sudden")
    flow = knob("flow", "Free", "Bound")
    region = serializers.ChoiceField(
        choices=BodyRegion.values, required=False, help_text="edit this region only (default: all)"
    )
    feet = serializers.ChoiceField(
        choices=FEET_MODES, default="contact", help_text="contact: planted feet stay planted"
    )
    family = serializers.DictField(
        required=False,
        help_text='a family of edits for a survey: {"factor": "time", "values": [-1, 1, 2]} '
        "makes one take per value of that knob (the other knobs as given)",
    )

    def validate_take(self, take: Take) -> Take:
        return _check_readable(take)

    def validate_family(self, value: dict[str, Any]) -> dict[str, Any]:
        unknown = sorted(set(value) - {"factor", "values"})
        if unknown:
            raise serializers.ValidationError(f"unknown keys {unknown}; give factor and values")
        if value.get("factor") not in FACTORS:
            raise serializers.ValidationError(f"factor must be one of {', '.join(FACTORS)}")
        values = value.get("values")
        lo, hi = KNOB_RANGE
        if (
            not isinstance(values, list)
            or not values
            or len(values) > MAX_FAMILY
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in values)
            or any(not lo <= v <= hi for v in values)
        ):
            raise serializers.ValidationError(
                f"values: 1 to {MAX_FAMILY} numbers within [{lo:g}, {hi:g}]"
            )
        if len(set(values)) != len(values) or 0 in values:
            raise serializers.ValidationError("values: each once, and not 0 (the take itself)")
        return {"factor": value["factor"], "values": [float(v) for v in values]}


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "effort_train": EffortTrainParams,
    "effort_predict": EffortPredictParams,
    "effort_edit": EffortEditParams,
}
