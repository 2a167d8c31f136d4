"""Job family ``surveys``: generate a pairwise survey campaign's clips and questions (7.5).

Handler: ``workers/jobs/surveys.py``; engine: ``motionlab.laban.interpolation`` (the clips
are DTW-aligned interpolations). Campaigns are started by ``POST /api/surveys/``.

The surveys app builds on this one (it creates and enqueues its generation jobs), so this
family reads campaigns through Django's app registry rather than importing the surveys app:
the layers contract in ``pyproject.toml`` keeps ``learning`` below ``surveys``.
"""

from __future__ import annotations

from django.apps import apps
from rest_framework import serializers


class SurveyGenerateParams(serializers.Serializer):
    """Generate a survey campaign's clips and questions (started by POST /api/surveys/)."""

    title = "Generate survey clips"
    campaign = serializers.IntegerField(help_text="campaign id")

    def validate_campaign(self, value: int) -> int:
        campaign = apps.get_model("surveys", "Campaign").objects.filter(pk=value).first()
        if campaign is None:
            raise serializers.ValidationError(f"campaign {value} does not exist")
        campaign.check_regenerable()  # 409 once experts have seen or answered its questions
        return value


JOB_TYPES: dict[str, type[serializers.Serializer]] = {"survey_generate": SurveyGenerateParams}
