from __future__ import annotations

from typing import Any

from drf_spectacular.utils import extend_schema_field
from rest_framework import serializers

from common.fields import IdField
from common.roles import LABAN_EXPERT, RESEARCHER, has_role
from laban.models import FACTORS
from motions.models import Take

from . import services
from .models import Campaign, Response


@extend_schema_field(
    {"oneOf": [{"type": "integer"}, {"type": "array", "items": {"type": "integer"}}]}
)
class EffortJobsField(serializers.Field):
    """One ``effort_edit`` job id (a family of edits) or a list of them (edits of one take)."""

    def to_internal_value(self, data: Any) -> list[int]:
        ids = data if isinstance(data, list) else [data]
        if (
            not ids
            or len(ids) > services.MAX_ALPHAS
            or any(isinstance(i, bool) or not isinstance(i, int) or i < 1 for i in ids)
        ):
            raise serializers.ValidationError(
                f"an effort_edit job id, or a list of 1 to {services.MAX_ALPHAS} of them"
            )
        return ids

    def to_representation(self, value: Any) -> Any:
        return value


class CampaignSerializer(serializers.ModelSerializer):
    low_take = IdField(  # type: ignore[var-annotated]
        queryset=Take.objects.filter(kind=Take.Kind.SKELETON), required=False
    )
    high_take = IdField(  # type: ignore[var-annotated]
        queryset=Take.objects.filter(kind=Take.Kind.SKELETON), required=False
    )
    effort_job = EffortJobsField(
        required=False,
        write_only=True,
        help_text="in place of low_take/high_take: the effort_edit job of a family of edits "
        "(or a list of edit jobs of one take); the campaign asks about the factor turned, with "
        "the unedited take as control",
    )
    effort_jobs: Any = serializers.PrimaryKeyRelatedField(many=True, read_only=True)
    # Bounds of a real study (why these numbers: surveys.services, above MAX_ALPHAS); the
    # service checks them again together with the total number of questions.
    alphas = serializers.ListField(
        child=serializers.FloatField(min_value=-2.0, max_value=2.0),
        required=False,
        max_length=services.MAX_ALPHAS,
    )
    factor = serializers.ChoiceField(choices=FACTORS, required=False)
    pole = serializers.CharField(
        required=False, max_length=16, help_text="the pole asked about (effort: default the + pole)"
    )
    questions_per_segment = serializers.IntegerField(
        required=False,
        min_value=1,
        max_value=services.MAX_REPETITIONS,
        help_text="Repetitions of each (alpha, control) pair",
    )
    segments = serializers.ListField(
        child=serializers.DictField(),
        required=False,
        write_only=True,
        max_length=services.MAX_SEGMENTS,
    )
    segment_list = serializers.SerializerMethodField()
    questions = serializers.SerializerMethodField()
    my_progress = serializers.SerializerMethodField(
        help_text='The requesting Laban expert\'s own progress, {"answered", "total", "finished"}; '
        "null for users who are not Laban experts"
    )

    class Meta:
        model = Campaign
        fields = [
            "id",
            "name",
            "low_take",
            "high_take",
            "effort_job",
            "effort_jobs",
            "alphas",
            "controls",
            "questions_per_segment",
            "factor",
            "pole",
            "attention_checks",
            "segments",
            "segment_list",
            "state",
            "job",
            "questions",
            "created_at",
            "closed_at",
            "my_progress",
        ]
        read_only_fields = ["id", "state", "job", "created_at", "closed_at"]

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        if attrs.get("effort_job") is not None:
            given = sorted(k for k in ("low_take", "high_take", "segments", "alphas") if k in attrs)
            if given:
                refused: dict[str, Any] = {
                    k: ["an effort campaign takes its takes and values from effort_job"]
                    for k in given
                }
                raise serializers.ValidationError(refused)
            return attrs
        missing = [k for k in ("low_take", "high_take", "factor", "pole") if k not in attrs]
        if missing:
            raise serializers.ValidationError(
                {k: ["This field is required (or give effort_job)."] for k in missing}
            )
        return attrs

    def get_segment_list(self, campaign: Campaign) -> list[dict]:
        return [
            {
                "name": s.name,
                "low_range": [s.low_start, s.low_end],
                "high_range": [s.high_start, s.high_end],
                "factor": s.factor,
                "pole": s.pole,
            }
            for s in campaign.segments.all()
        ]

    def get_questions(self, campaign: Campaign) -> int:
        annotated = getattr(campaign, "n_questions", None)  # CampaignViewSet's one query
        return annotated if annotated is not None else campaign.questions.count()

    @extend_schema_field(
        {
            "type": "object",
            "nullable": True,
            "properties": {
                "answered": {"type": "integer"},
                "total": {"type": "integer"},
                "finished": {"type": "boolean"},
            },
        }
    )
    def get_my_progress(self, campaign: Campaign) -> dict[str, Any] | None:
        request = self.context.get("request")
        user = getattr(request, "user", None)
        if user is None or not has_role(user, LABAN_EXPERT):
            return None
        answered = getattr(campaign, "my_answered", None)
        if answered is None:
            answered = Response.objects.filter(question__campaign=campaign, expert=user).count()
        total = self.get_questions(campaign)
        # Every question counts, attention checks too: the same numbers as ``next/`` sends.
        return {"answered": answered, "total": total, "finished": total > 0 and answered >= total}

    #: What an expert taking the survey does not see: which takes (and frame ranges) the
    #: clips come from, and the job that made them, so the sources cannot be studied first.
    SOURCES = ("low_take", "high_take", "segment_list", "job", "effort_jobs")

    def to_representation(self, instance: Campaign) -> dict[str, Any]:
        data: dict[str, Any] = super().to_representation(instance)
        request = self.context.get("request")
        if request is not None and not has_role(request.user, RESEARCHER):
            for key in self.SOURCES:
                data.pop(key, None)
        return data


class ResponseSerializer(serializers.Serializer):
    question = serializers.IntegerField()
    choice = serializers.ChoiceField(choices=Response.Choice.choices)
    response_ms = serializers.IntegerField(
        required=False, allow_null=True, min_value=0, max_value=3_600_000
    )
    note = serializers.CharField(required=False, allow_blank=True, max_length=2000)
    new_quality = serializers.BooleanField(required=False, default=False)


class StoredResponseSerializer(serializers.ModelSerializer):
    class Meta:
        model = Response
        fields = ["id", "question", "choice", "response_ms", "note", "new_quality", "created_at"]
