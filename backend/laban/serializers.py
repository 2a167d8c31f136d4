from __future__ import annotations

from typing import Any

from django.contrib.auth import get_user_model
from django.db.models import Count
from rest_framework import serializers

from common.fields import IdField
from common.params import MAX_ID
from common.roles import LABAN_EXPERT, RESEARCHER, has_role
from motions.models import Segment, Take

from .models import BodyRegion, EffortAnnotation, Panel, StateDrive

#: The Effort values an annotation holds, in the order the API and the import files list them.
EFFORT_FIELDS = ("body_region", "space", "weight", "time", "flow", "state_drive", "confidence")


class _EffortValuesSerializer(serializers.ModelSerializer):
    """The values of an annotation, checked one way for the API and for imported files."""

    body_region = serializers.ChoiceField(choices=BodyRegion.choices, default="whole_body")
    state_drive = serializers.ChoiceField(
        choices=StateDrive.choices, required=False, allow_blank=True
    )
    space = serializers.FloatField(default=0.0, min_value=-1.0, max_value=1.0)
    weight = serializers.FloatField(default=0.0, min_value=-1.0, max_value=1.0)
    time = serializers.FloatField(default=0.0, min_value=-1.0, max_value=1.0)
    flow = serializers.FloatField(default=0.0, min_value=-1.0, max_value=1.0)
    confidence = serializers.FloatField(
        required=False, allow_null=True, min_value=0.0, max_value=1.0
    )


class EffortAnnotationSerializer(_EffortValuesSerializer):
    annotator = serializers.SlugRelatedField(slug_field="username", read_only=True)  # type: ignore[var-annotated]
    take = IdField(queryset=Take.objects.all())  # type: ignore[var-annotated]
    segment = IdField(  # type: ignore[var-annotated]
        queryset=Segment.objects.all(), required=False, allow_null=True
    )

    class Meta:
        model = EffortAnnotation
        fields = [
            "id",
            "take",
            "segment",
            "panel",
            "annotator",
            "start_frame",
            "end_frame",
            *EFFORT_FIELDS,
            "comment",
            "created_at",
            "updated_at",
        ]
        read_only_fields = ["id", "panel", "annotator", "created_at", "updated_at"]

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        take = attrs.get("take") or getattr(self.instance, "take", None)
        start = attrs.get("start_frame", getattr(self.instance, "start_frame", None))
        end = attrs.get("end_frame", getattr(self.instance, "end_frame", None))
        if take is not None and (
            start is None or end is None or not 0 <= start < end <= take.frame_count
        ):
            raise serializers.ValidationError(
                {"end_frame": [f"range must satisfy 0 <= start < end <= {take.frame_count}"]}
            )
        segment = attrs.get("segment")
        if segment is not None and take is not None and segment.take_id != take.pk:
            raise serializers.ValidationError({"segment": ["belongs to another take"]})
        return attrs


class AnnotationImportRowSerializer(_EffortValuesSerializer):
    """One row of an imported file: the API's rules, with the take given by id (the service
    loads every row's take at once and checks the frame range against it)."""

    take = serializers.IntegerField(min_value=0, max_value=MAX_ID)
    # Who the row is by (the export's column); the service decides whom it is credited to.
    annotator = serializers.CharField(required=False, allow_blank=True, max_length=150)

    class Meta:
        model = EffortAnnotation
        fields = [
            "take",
            "annotator",
            "start_frame",
            "end_frame",
            *EFFORT_FIELDS,
            "comment",
        ]


PROGRESS_KEY = "_panel_progress"


def panel_progress(panel_ids: list[int]) -> dict[tuple[int, int], tuple[set[int], int]]:
    """(panel, expert) -> (the takes they annotated under the panel, their annotations), in
    one aggregate query for any number of panels."""
    rows = (
        EffortAnnotation.objects.filter(panel__in=panel_ids)
        .values("panel", "annotator", "take")
        .annotate(n=Count("id"))
        .order_by()
    )
    out: dict[tuple[int, int], tuple[set[int], int]] = {}
    for row in rows:
        takes, n = out.get((row["panel"], row["annotator"]), (set(), 0))
        takes.add(row["take"])
        out[(row["panel"], row["annotator"])] = (takes, n + row["n"])
    return out


class PanelListSerializer(serializers.ListSerializer):
    """A page of panels counts its experts' progress in one query, not one per panel."""

    def to_representation(self, data: Any) -> list[Any]:
        items = list(data.all() if hasattr(data, "all") else data)
        context: dict[str, Any] = self.context  # type: ignore[assignment]  # the view's dict
        context[PROGRESS_KEY] = panel_progress([p.pk for p in items])
        return super().to_representation(items)


class PanelSerializer(serializers.ModelSerializer):
    """A panel; while it is open, a reader who is not a researcher or admin sees only
    themselves among its experts (``expert_count`` gives the size), so the panel stays blind."""

    experts = serializers.SlugRelatedField(  # type: ignore[var-annotated]
        slug_field="username",
        many=True,
        allow_empty=False,
        queryset=get_user_model().objects.all(),
        error_messages={"empty": "a panel needs at least one Laban expert to annotate"},
    )
    expert_count = serializers.SerializerMethodField()
    take_list = serializers.SerializerMethodField(help_text="the panel's takes: id and name")
    progress = serializers.SerializerMethodField(
        help_text="per expert (while the panel is open, experts see only their own row): "
        "the panel's takes they annotated under it (`takes`, ids), their number "
        "(`annotated_takes`) and the number of annotations (`annotations`)"
    )
    created_by = serializers.SlugRelatedField(  # type: ignore[var-annotated]
        slug_field="username", read_only=True
    )

    class Meta:
        model = Panel
        fields = [
            "id",
            "name",
            "takes",
            "experts",
            "expert_count",
            "take_list",
            "progress",
            "is_open",
            "created_by",
            "created_at",
            "closed_at",
        ]
        read_only_fields = ["id", "is_open", "created_by", "created_at", "closed_at"]
        extra_kwargs = {
            "takes": {
                "allow_empty": False,
                "error_messages": {"empty": "a panel needs at least one take to annotate"},
            }
        }
        list_serializer_class = PanelListSerializer

    def get_expert_count(self, panel: Panel) -> int:
        return len(panel.experts.all())

    def get_take_list(self, panel: Panel) -> list[dict[str, Any]]:
        return [{"id": t.pk, "name": t.name} for t in sorted(panel.takes.all(), key=lambda t: t.pk)]

    def get_progress(self, panel: Panel) -> list[dict[str, Any]]:
        known = self.context.get(PROGRESS_KEY)
        counts = known if known is not None else panel_progress([panel.pk])
        rows = []
        for expert in panel.experts.all():
            takes, annotations = counts.get((panel.pk, expert.pk), ((), 0))
            rows.append(
                {
                    "expert": expert.username,
                    "takes": sorted(takes),
                    "annotated_takes": len(takes),
                    "annotations": annotations,
                }
            )
        return rows

    def validate_experts(self, value: list[Any]) -> list[Any]:
        """Only Laban experts annotate, so only they sit on a panel."""
        others = sorted(u.username for u in value if not has_role(u, LABAN_EXPERT))
        if others:
            raise serializers.ValidationError(
                f"not Laban experts (only they annotate): {', '.join(others)}"
            )
        return value

    def to_representation(self, instance: Panel) -> dict[str, Any]:
        data: dict[str, Any] = super().to_representation(instance)
        request = self.context.get("request")
        user = getattr(request, "user", None)
        if instance.is_open and not has_role(user, RESEARCHER):
            name = getattr(user, "username", None)
            data["experts"] = [e for e in data["experts"] if e == name]
            data["progress"] = [row for row in data["progress"] if row["expert"] == name]
        return data


class AnnotationImportSerializer(serializers.Serializer):
    file = serializers.FileField()
    format = serializers.ChoiceField(choices=("csv", "json"), required=False)
