from rest_framework import serializers

from .models import Job, TrainedModel


class JobSerializer(serializers.ModelSerializer):
    created_by: serializers.SlugRelatedField = serializers.SlugRelatedField(
        slug_field="username", read_only=True
    )

    class Meta:
        model = Job
        fields = [
            "id",
            "type",
            "params",
            "state",
            "progress",
            "message",
            "error",
            "result",
            "attempts",
            "created_by",
            "created_at",
            "started_at",
            "finished_at",
        ]
        read_only_fields = fields


class JobSubmitSerializer(serializers.Serializer):
    type = serializers.CharField()
    params = serializers.JSONField(required=False, default=dict)


class TrainedModelSerializer(serializers.ModelSerializer):
    class Meta:
        model = TrainedModel
        fields = [
            "id",
            "algorithm",
            "name",
            "params",
            "metrics",
            "training_takes",
            "job",
            "created_at",
        ]
        read_only_fields = fields
