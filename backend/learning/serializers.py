import functools
from collections.abc import Iterable
from typing import Any

from django.utils import timezone
from drf_spectacular.utils import extend_schema_field, inline_serializer
from rest_framework import serializers

from common.parsers import BoundedJSONField
from common.roles import ADMIN, role_names

from .models import Job, TrainedModel
from .services import public_error


@functools.cache
def take_params() -> dict[str, tuple[tuple[str, bool], ...]]:
    """Per job type, its parameters that name takes: (name, is a list), in field order."""
    from .job_types import describe_job_types  # the registry imports the job families

    return {
        t["type"]: tuple(
            (f["name"], f["kind"] == "takes") for f in t["fields"] if f["kind"] in ("take", "takes")
        )
        for t in describe_job_types()
    }


def job_take_refs(job: Job) -> list[tuple[str, int]]:
    """(parameter, take id) of every take a job's params name, in parameter order."""
    params = job.params if isinstance(job.params, dict) else {}
    refs = []
    for name, many in take_params().get(job.type, ()):
        value = params.get(name)
        for v in value if many and isinstance(value, list) else [value]:
            if isinstance(v, int) and not isinstance(v, bool):
                refs.append((name, v))
    return refs


def take_names(jobs: Iterable[Job]) -> dict[int, str]:
    """{take id: name} of every take the ``jobs`` name, in one query (the list's page)."""
    from motions.models import Take

    ids = {pk for job in jobs for _, pk in job_take_refs(job)}
    if not ids:
        return {}
    return dict(Take.objects.filter(pk__in=ids).values_list("pk", "name"))


_INPUT = inline_serializer(
    "JobInput",
    {
        "param": serializers.CharField(help_text="the parameter that names the take"),
        "take": serializers.IntegerField(),
        "name": serializers.CharField(allow_null=True, help_text="null if it was deleted"),
    },
    many=True,
)


class JobSerializer(serializers.ModelSerializer):
    created_by: serializers.SlugRelatedField = serializers.SlugRelatedField(
        slug_field="username", read_only=True
    )
    error = serializers.SerializerMethodField(
        help_text="What went wrong; admins also see the worker's traceback."
    )
    inputs = serializers.SerializerMethodField(
        help_text="The takes the job's params name, by name: one entry per take parameter "
        "value, in parameter order, {param, take, name} (name null for a deleted take)."
    )
    duration_s = serializers.SerializerMethodField(
        help_text="Run time in seconds: started to finished, or started to now while it "
        "runs; null before a worker starts it."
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
            "worker",
            "inputs",
            "duration_s",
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

    @extend_schema_field(_INPUT)
    def get_inputs(self, job: Job) -> list[dict[str, Any]]:
        # A list view puts the names of its whole page in the context (one query); a single
        # job looks its own up.
        names = self.context.get("take_names")
        if names is None:
            names = take_names([job])
        return [
            {"param": param, "take": pk, "name": names.get(pk)} for param, pk in job_take_refs(job)
        ]

    @extend_schema_field(serializers.FloatField(allow_null=True))
    def get_duration_s(self, job: Job) -> float | None:
        if job.started_at is None or (job.is_finished and job.finished_at is None):
            return None
        end = job.finished_at or timezone.now()
        return round(max(0.0, (end - job.started_at).total_seconds()), 3)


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
