"""Job family ``personality``: classify takes into personalities and transfer one (7.6).

Handlers: ``workers/jobs/personality.py``; engine: ``motionlab.laban.personality``.
"""

from __future__ import annotations

from typing import Any

from rest_framework import serializers

from .fields import ModelRef, SkeletonTake, take_list


class PersonalityTrainParams(serializers.Serializer):
    """Classify takes into personalities (7.6): states/drives from annotations, or style."""

    title = "Train a personality classifier"
    takes = take_list(help_text="labelled takes")
    label = serializers.ChoiceField(choices=("style", "state_drive"), default="style")  # type: ignore[assignment]
    method = serializers.ChoiceField(choices=("lda", "forest", "logistic"), default="lda")
    group_by = serializers.ChoiceField(
        choices=("content", "performer"),
        default="content",
        help_text="cross-validation leaves one of these out at a time",
    )

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        takes = attrs["takes"]
        if attrs["label"] == "style":
            unlabelled = [t.pk for t in takes if not (t.style or "").strip()]
            if unlabelled:
                raise serializers.ValidationError(
                    {"takes": f"takes {unlabelled} have no style (label='style' reads it)"}
                )
            # Styles and contents are compared as stored, as the worker labels and groups them.
            if len({t.style for t in takes}) < 2:
                raise serializers.ValidationError({"takes": "the takes need two styles or more"})
        if attrs["group_by"] == "content":
            groups = {t.content for t in takes}
        else:
            groups = {t.performer_id for t in takes}
        if len(groups) < 2:
            raise serializers.ValidationError(
                {"group_by": f"cross-validation by {attrs['group_by']} needs two groups or more; "
                 "the takes have one"}
            )  # fmt: skip
        if attrs["label"] == "style" and attrs["method"] == "lda":
            # LDA fits only on more takes than classes; each fold trains without one group.
            classes = len({t.style for t in takes})
            keys = [t.content if attrs["group_by"] == "content" else t.performer_id for t in takes]
            fewest = min(sum(k != g for k in keys) for g in set(keys))
            if fewest <= classes:
                raise serializers.ValidationError(
                    {"takes": f"leaving one {attrs['group_by']} out leaves {fewest} training takes "
                     f"for {classes} styles; LDA needs more takes than classes (add takes, or "
                     "use method 'forest' or 'logistic')"}
                )  # fmt: skip
        return attrs


class PersonalityApplyParams(serializers.Serializer):
    """Give a take the personality of a class (7.6, Pullen-style band transfer)."""

    title = "Apply a personality"
    model = ModelRef("personality", help_text="a model from personality_train")
    take = SkeletonTake(help_text="the take to restyle")
    target = serializers.CharField(help_text="class to move towards (e.g. a style name)")
    amount = serializers.FloatField(default=1.0, min_value=0.0, max_value=2.0)

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        metrics = attrs["model"].metrics or {}
        classes = [str(c) for c in metrics.get("classes") or metrics.get("labels") or []]
        if classes and attrs["target"] not in classes:
            raise serializers.ValidationError(
                {"target": f"model {attrs['model'].pk} knows the classes {classes}"}
            )
        # The transfer copies bands from the model's training takes with the take's joints;
        # a take of another rig would only fail in the worker.
        take = attrs["take"]
        trained = list(attrs["model"].training_takes.select_related("skeleton"))
        if trained and not any(
            take.skeleton is not None and take.skeleton.same_joints(t.skeleton) for t in trained
        ):
            joints = take.skeleton.joint_count if take.skeleton else 0
            raise serializers.ValidationError(
                {"take": f"model {attrs['model'].pk} was trained on takes of other rigs: none "
                 f"has the joints of take {take.pk} ({joints} joints) to transfer from"}
            )  # fmt: skip
        return attrs


JOB_TYPES: dict[str, type[serializers.Serializer]] = {
    "personality_train": PersonalityTrainParams,
    "personality_apply": PersonalityApplyParams,
}
