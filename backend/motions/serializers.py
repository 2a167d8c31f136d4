from __future__ import annotations

from typing import Any

from django.db import transaction
from rest_framework import serializers

from common.params import MAX_ID
from common.parsers import BoundedJSONField

from .capabilities import capabilities_of
from .models import CaptureSession, Performer, Segment, Skeleton, Take
from .services import BULK_UPDATE_MAX, link_take


class PerformerSerializer(serializers.ModelSerializer):
    class Meta:
        model = Performer
        fields = ["id", "name", "notes", "created_at"]


class CaptureSessionSerializer(serializers.ModelSerializer):
    class Meta:
        model = CaptureSession
        fields = ["id", "name", "performer", "date", "location", "notes", "created_at"]


class SkeletonSerializer(serializers.ModelSerializer):
    joint_count = serializers.IntegerField(read_only=True)

    class Meta:
        model = Skeleton
        fields = [
            "id",
            "name",
            "rig",
            "joint_count",
            "joint_names",
            "parents",
            "offsets",
            "channels",
            "end_sites",
            "end_site_parents",
        ]


class TakeSerializer(serializers.ModelSerializer):
    joints = serializers.SerializerMethodField()
    performer: serializers.SlugRelatedField = serializers.SlugRelatedField(
        slug_field="name", read_only=True
    )
    session: serializers.SlugRelatedField = serializers.SlugRelatedField(
        slug_field="name", read_only=True
    )
    duration = serializers.FloatField(read_only=True)
    source_takes: serializers.Field = serializers.PrimaryKeyRelatedField(many=True, read_only=True)
    markers = serializers.SerializerMethodField()
    capabilities = serializers.SerializerMethodField(
        help_text="what the take's data can feed (motions.capabilities): a job type's take "
        "input accepts it when its `inputs` requirements are all listed here"
    )

    class Meta:
        model = Take
        fields = [
            "id",
            "name",
            "kind",
            "fps",
            "frame_count",
            "joint_count",
            "duration",
            "joints",
            "skeleton",
            "content",
            "style",
            "intensity",
            "labels",
            "source",
            "performer",
            "session",
            "provenance",
            "source_takes",
            "source_job",
            "file_format",
            "original_filename",
            "markers",
            "capabilities",
            "created_at",
        ]
        read_only_fields = fields

    def get_capabilities(self, take: Take) -> list[str]:
        # One memo per response: the takes of a page share a few skeletons (rig detection).
        context = self.context
        cache = context.setdefault("capabilities_cache", {}) if isinstance(context, dict) else None
        return capabilities_of(take, cache)

    def get_joints(self, take: Take) -> list[str]:
        if take.skeleton is not None:
            return list(take.skeleton.joint_names)
        return list(take.markers.labels) if hasattr(take, "markers") else []

    def get_markers(self, take: Take) -> dict[str, Any] | None:
        if take.kind != Take.Kind.MARKERS or not hasattr(take, "markers"):
            return None
        m = take.markers
        return {
            "count": m.marker_count,
            "rate": m.rate,
            "units": m.units,
            "gap_fraction": m.gap_fraction,
        }


PERFORMER_HELP = (
    "a performer id (a whole number, which must exist) or a name (made if new), as the "
    "takes list's performer filter reads it"
)


def labels_object(value: Any) -> dict[str, Any]:
    """Free labels are a JSON object on upload and on edit alike (filters read its keys)."""
    if not isinstance(value, dict):
        raise serializers.ValidationError("labels must be a JSON object")
    return value


class TakeUpdateSerializer(serializers.ModelSerializer):
    """What PATCH /api/takes/{id}/ may change. Any other field (``skeleton``, ``fps``, ...)
    is refused by name rather than silently dropped, so a client knows nothing changed.

    ``performer`` is an id or a name and ``session`` a name, as on upload: a new name makes
    the performer or session, ``""`` or ``null`` unlinks the take."""

    performer = serializers.CharField(
        required=False, allow_blank=True, allow_null=True, max_length=200, help_text=PERFORMER_HELP
    )
    session = serializers.CharField(
        required=False, allow_blank=True, allow_null=True, max_length=200
    )

    class Meta:
        model = Take
        fields = ["name", "content", "style", "intensity", "labels", "performer", "session"]

    def update(self, instance: Take, validated_data: dict[str, Any]) -> Take:
        links = {k: validated_data.pop(k) for k in ("performer", "session") if k in validated_data}
        with transaction.atomic():
            link_take(instance, **links)
            return super().update(instance, validated_data)

    def to_internal_value(self, data: Any) -> Any:
        if hasattr(data, "keys"):
            fixed = sorted(k for k in data if k not in self.Meta.fields)
            if fixed:
                editable = ", ".join(self.Meta.fields)
                raise serializers.ValidationError(
                    {k: [f"cannot be changed here; editable fields: {editable}"] for k in fixed}
                )
        return super().to_internal_value(data)

    def validate_labels(self, value: Any) -> dict[str, Any]:
        return labels_object(value)


class TakeBulkUpdateSerializer(serializers.Serializer):
    """POST /api/takes/bulk-update/: one set of edits for many takes, all or none.

    ``set`` takes the fields of PATCH /api/takes/{id}/ under the same rules
    (:class:`TakeUpdateSerializer`), except ``name``, which names one take."""

    ids = serializers.ListField(
        child=serializers.IntegerField(min_value=1, max_value=MAX_ID),
        allow_empty=False,
        max_length=BULK_UPDATE_MAX,
        help_text=f"the takes to change (at most {BULK_UPDATE_MAX})",
    )
    set = serializers.DictField(help_text="fields to set on every take, as PATCH takes them")

    def validate_set(self, value: dict[str, Any]) -> dict[str, Any]:
        if not value:
            raise serializers.ValidationError("name at least one field to set")
        if "name" in value:
            raise serializers.ValidationError(
                {"name": ["a name is set one take at a time (PATCH /api/takes/{id}/)"]}
            )
        form = TakeUpdateSerializer(data=value, partial=True)
        if not form.is_valid():
            raise serializers.ValidationError(form.errors)
        return dict(form.validated_data)


class TakeUploadSerializer(serializers.Serializer):
    file = serializers.FileField()
    asf = serializers.FileField(
        required=False,
        help_text="the skeleton (.asf) of an .amc motion file sent as file (CMU ASF/AMC)",
    )
    name = serializers.CharField(required=False, allow_blank=True, max_length=255)
    performer = serializers.CharField(
        required=False, allow_blank=True, max_length=200, help_text=PERFORMER_HELP
    )
    session = serializers.CharField(required=False, allow_blank=True, max_length=200)
    content = serializers.CharField(required=False, allow_blank=True, max_length=100)
    style = serializers.CharField(required=False, allow_blank=True, max_length=100)  # type: ignore[assignment]
    intensity = serializers.ChoiceField(choices=Take.Intensity.choices, required=False)
    labels = BoundedJSONField(required=False)
    allow_duplicate = serializers.BooleanField(
        required=False,
        default=False,
        help_text="store the file even when a take already holds the same bytes (else a 409 "
        "duplicate_take naming that take)",
    )

    def validate_labels(self, value: Any) -> dict[str, Any]:
        return labels_object(value)


class SegmentSerializer(serializers.ModelSerializer):
    created_by: serializers.SlugRelatedField = serializers.SlugRelatedField(
        slug_field="username", read_only=True
    )

    class Meta:
        model = Segment
        fields = [
            "id", "take", "name", "start_frame", "end_frame", "notes", "created_by", "created_at",
        ]  # fmt: skip
        read_only_fields = ["id", "created_by", "created_at"]

    def validate(self, attrs: dict[str, Any]) -> dict[str, Any]:
        take = attrs.get("take") or getattr(self.instance, "take", None)
        start = attrs.get("start_frame", getattr(self.instance, "start_frame", 0))
        end = attrs.get("end_frame", getattr(self.instance, "end_frame", 0))
        if take is not None and not 0 <= start < end <= take.frame_count:
            raise serializers.ValidationError(
                {"end_frame": f"range must satisfy 0 <= start < end <= {take.frame_count}"}
            )
        return attrs
