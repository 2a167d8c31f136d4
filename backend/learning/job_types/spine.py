"""Job family ``spine``: learn, reconstruct and exaggerate the deformable spine (chapter 8).

Handlers: ``workers/jobs/spine.py``; engine: ``motionlab.spine`` (``pipeline``).
"""

from __future__ import annotations

import math
from typing import Any

from rest_framework import serializers

from motionlab.spine.pipeline import FILTERS, VARIANTS, algorithms, learner_param_defaults
from motions.capabilities import spine_chain_of
from motions.models import Take

from ..limits import C_RANGE
from .fields import AnyTake, ModelRef


def _check_c(value: float) -> float:
    if not math.isfinite(value):
        raise serializers.ValidationError("c must be a finite number")
    if not C_RANGE[0] <= value <= C_RANGE[1]:
        raise serializers.ValidationError(
            f"c must lie within [{C_RANGE[0]:g}, {C_RANGE[1]:g}] (0.5 is neutral)"
        )
    return value


class SpineTrainParams(serializers.Serializer):
    """Learn a deformable spine from rigid skeletons (8.2-8.3): all learners, blocked CV, tables."""

    title = "Train a deformable spine"
    takes = serializers.ListField(
        child=AnyTake(requires=("captured_spine",)), allow_empty=False,
        help_text="training takes with a deformable spine (C3D trunk markers or CMU/CC BVH)",
    )  # fmt: skip
    test_takes = serializers.ListField(
        child=AnyTake(requires=("captured_spine",)), allow_empty=False,
        help_text="held-out takes (ideally other subjects) for test_mse",
    )  # fmt: skip
    algorithm = serializers.ChoiceField(
        choices=(), required=False,
        help_text="learner to use (default: the best by blocked cross-validation)",
    )  # fmt: skip
    params = serializers.DictField(
        required=False, help_text='hyper-parameters of the algorithm (e.g. {"alpha": 10})'
    )
    step = serializers.IntegerField(
        default=4, min_value=1, max_value=120, help_text="keep every step-th frame for learning"
    )
    tables = serializers.BooleanField(default=True, help_text="compute the 8.1-8.4 tables")
    mirror = serializers.BooleanField(
        default=False,
        help_text="also train on the left/right mirrored copy of every training capture "
        "(C3D takes only; data augmentation, never tested on)",
    )

    def get_fields(self) -> dict[str, serializers.Field]:
        fields = super().get_fields()
        fields["algorithm"].choices = algorithms()  # type: ignore[attr-defined]
        return fields

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        train, test = attrs["takes"], attrs["test_takes"]
        if len({t.pk for t in train}) != len(train) or len({t.pk for t in test}) != len(test):
            raise serializers.ValidationError("a take is listed twice")
        overlap = sorted({t.pk for t in train} & {t.pk for t in test})
        if overlap:
            raise serializers.ValidationError(
                {"test_takes": f"takes {overlap} are also training takes"}
            )
        if attrs.get("mirror"):
            bvh = [t.pk for t in train if t.kind != Take.Kind.MARKERS]
            if bvh:
                raise serializers.ValidationError(
                    {"mirror": f"mirrored copies are made from C3D captures only; takes {bvh} "
                     "are BVH takes"}
                )  # fmt: skip
        chains = {}
        for field in ("takes", "test_takes"):
            for t in attrs[field]:
                try:
                    chains[t.pk] = spine_chain_of(t)
                except ValueError as exc:
                    raise serializers.ValidationError({field: str(exc)}) from exc
        if len(set(chains.values())) > 1:
            raise serializers.ValidationError(
                "all takes need the same spine chain (one marker set or one rig family); got "
                + "; ".join(f"take {k}: {'/'.join(v)}" for k, v in chains.items())
            )
        params = attrs.get("params") or {}
        if params:
            algo = attrs.get("algorithm")
            if not algo:
                raise serializers.ValidationError({"params": "params need an algorithm"})
            defaults = learner_param_defaults(algo)
            unknown = sorted(set(params) - set(defaults))
            if unknown:
                raise serializers.ValidationError({"params": f"{algo} has no parameters {unknown}"})
            bad = [k for k, v in params.items() if not isinstance(v, int | float | str | bool)]
            if bad or any(isinstance(v, float) and v != v for v in params.values()):
                raise serializers.ValidationError({"params": f"values must be scalars: {bad}"})
            for key, value in params.items():
                want = _scalar_kind(defaults.get(key))
                if want and _scalar_kind(value) not in want:
                    raise serializers.ValidationError(
                        {"params": f"{algo} {key} must be {' or '.join(want)}, not {value!r}"}
                    )
        return attrs


def _scalar_kind(value: Any) -> tuple[str, ...]:
    """What kind of value a hyper-parameter takes, judged by its default (``()``: any)."""
    if isinstance(value, bool):
        return ("a boolean",)
    if isinstance(value, int | float):
        return ("a number",)
    if isinstance(value, str):
        return ("a string",)
    return ()


def _check_own_rig(take: Take) -> None:
    """400 unless ``take`` has a BVH rig of its own that can carry a deformable spine."""
    if take.kind == Take.Kind.MARKERS:
        raise serializers.ValidationError(
            {"rig": f"take {take.pk} is a C3D capture: it has no rig of its own; use rig "
                    "'standard'"}
        )  # fmt: skip
    if (take.provenance or {}).get("rig") == "standard":
        rigid = take.provenance.get("rigid_take")
        raise serializers.ValidationError(
            {"rig": f"take {take.pk} already plays a spine on the standard rig; start from its "
                    f"rigid take ({rigid}) for rig 'source'"}
        )  # fmt: skip


SPINE_RIGS = ("standard", "source")
SPINE_RIG_HELP = (
    "standard: the 17 standard joints plus a joint per spine point (what the spine view "
    "draws); source: the source BVH's own rig, names and fingers kept, its spine and neck "
    "joints given position channels that carry the deformation (for export to an animation "
    "package)"
)


class SpineReconstructParams(serializers.Serializer):
    """Put a learned deformable spine into a rigid take (8.3): UKF over time, template FK."""

    title = "Reconstruct a deformable spine"
    model = ModelRef("spine", help_text="a model from spine_train")
    take = AnyTake(
        requires=("standard_joints",),
        help_text="a take whose skeleton maps to the 17 standard joints",
    )
    filter = serializers.ChoiceField(
        choices=FILTERS,
        default="ukf",
        help_text="temporal filter: causal UKF, smoother, none",
    )
    rig = serializers.ChoiceField(choices=SPINE_RIGS, default="standard", help_text=SPINE_RIG_HELP)

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if attrs.get("rig") == "source":
            _check_own_rig(attrs["take"])
        return attrs


class SpineExaggerateParams(serializers.Serializer):
    """Squash and stretch (8.3): exaggerate (c > 0.5) or diminish (c < 0.5) a deformable spine."""

    title = "Exaggerate a deformable spine"
    take = AnyTake(
        requires=("deformable_spine",),
        help_text="a deformable take, or a take with its own spine (C3D / CMU / CC)",
    )
    c = serializers.FloatField(help_text="the knob: 0.5 neutral, above widens, below narrows")
    variant = serializers.ChoiceField(
        choices=VARIANTS, default="stable",
        help_text="stable: deviation from a low-pass scaled by 2c; recursion: the 8.3 recursion",
    )  # fmt: skip
    limbs = serializers.BooleanField(
        default=False, help_text="also exaggerate limbs whose movement coincides with the spine's"
    )
    rig = serializers.ChoiceField(choices=SPINE_RIGS, default="standard", help_text=SPINE_RIG_HELP)

    def validate_c(self, value: float) -> float:
        return _check_c(value)

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if attrs.get("rig") == "source":
            take = attrs["take"]
            rigid = (take.provenance or {}).get("rigid_take")
            if take.source == Take.Source.GENERATED and rigid is not None:
                source = Take.objects.filter(pk=rigid).first()
                if source is None:
                    raise serializers.ValidationError(
                        {"rig": f"the rigid take {rigid} this spine came from is gone: use "
                                "rig 'standard'"}
                    )  # fmt: skip
                _check_own_rig(source)
            else:
                _check_own_rig(take)
        return attrs


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "spine_train": SpineTrainParams,
    "spine_reconstruct": SpineReconstructParams,
    "spine_exaggerate": SpineExaggerateParams,
}
