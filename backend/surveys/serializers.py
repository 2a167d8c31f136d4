from __future__ import annotations

from typing import Any

from rest_framework import serializers

from common.fields import IdField
from common.roles import RESEARCHER, has_role
from laban.models import FACTORS
from motions.models import Take

from . import services
from .models import Campaign, Response


class CampaignSerializer(serializers.ModelSerializer):
    low_take = IdField(  # type: ignore[var-annotated]
        queryset=Take.objects.filter(kind=Take.Kind.SKELETON)
    )
    high_take = IdField(  # type: ignore[var-annotated]
        queryset=Take.objects.filter(kind=Take.Kind.SKELETON)
    )
    # Bounds of a real study (why these numbers: surveys.services, above MAX_ALPHAS); the
    # service checks them again together with the total number of questions.
    alphas = serializers.ListField(
        child=serializers.FloatField(min_value=-2.0, max_value=2.0),
        required=False,
        max_length=services.MAX_ALPHAS,
    )
    factor = serializers.ChoiceField(choices=FACTORS)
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

    class Meta:
        model = Campaign
        fields = [
            "id",
            "name",
            "low_take",
            "high_take",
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
        ]
        read_only_fields = ["id", "state", "job", "created_at", "closed_at"]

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
        return campaign.questions.count()

    #: What an expert taking the survey does not see: which takes (and frame ranges) the
    #: clips come from, and the job that made them, so the sources cannot be studied first.
    SOURCES = ("low_take", "high_take", "segment_list", "job")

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
