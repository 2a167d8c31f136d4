from typing import Any

from rest_framework import serializers

from common.parsers import BoundedJSONField
from common.roles import ADMIN, role_names

from .models import Job, TrainedModel
from .services import public_error


class JobSerializer(serializers.ModelSerializer):
    created_by: serializers.SlugRelatedField = serializers.SlugRelatedField(
        slug_field="username", read_only=True
    )
    error = serializers.SerializerMethodField(
        help_text="What went wrong; admins also see the worker's traceback."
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

    def get_error(self, job: Job) -> str:
        # Without a request (a serializer built outside a view) nobody is known to be an admin.
        request: Any = self.context.get("request")
        user = getattr(request, "user", None)
        if user is not None and ADMIN in role_names(user):
            return job.error
        return public_error(job.error)


class JobSubmitSerializer(serializers.Serializer):
    type = serializers.CharField()
    params = BoundedJSONField(required=False, default=dict)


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
