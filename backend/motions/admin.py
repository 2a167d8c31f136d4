from django.contrib import admin, messages

from . import services
from .models import CaptureSession, MarkerData, Performer, Segment, Skeleton, Take


@admin.register(Performer)
class PerformerAdmin(admin.ModelAdmin):
    list_display = ["name", "created_at"]
    search_fields = ["name"]


@admin.register(CaptureSession)
class CaptureSessionAdmin(admin.ModelAdmin):
    list_display = ["name", "performer", "date", "location"]
    list_filter = ["performer"]
    search_fields = ["name", "location"]


@admin.register(Skeleton)
class SkeletonAdmin(admin.ModelAdmin):
    list_display = ["id", "name", "rig", "joint_count", "created_at"]
    list_filter = ["rig"]
    search_fields = ["name"]
    readonly_fields = ["signature"]


class SegmentInline(admin.TabularInline):
    model = Segment
    extra = 0


@admin.register(Take)
class TakeAdmin(admin.ModelAdmin):
    list_display = [
        "id",
        "name",
        "kind",
        "source",
        "performer",
        "content",
        "style",
        "intensity",
        "fps",
        "frame_count",
        "created_at",
    ]
    list_filter = ["source", "kind", "intensity", "content", "style", "performer", "skeleton"]
    search_fields = ["name", "original_filename", "content", "style"]
    readonly_fields = ["data_path", "data_bytes", "file_sha256", "created_at"]
    inlines = [SegmentInline]
    actions = ["recompute_frames"]

    @admin.action(description="Recompute viewer frames (world positions)")
    def recompute_frames(self, request, queryset):
        for take in queryset:
            services.ensure_frames(take=take, force=True)
        messages.success(request, f"Recomputed frames of {queryset.count()} take(s).")

    def delete_model(self, request, obj):
        services.delete_take(take=obj)

    def delete_queryset(self, request, queryset):
        for take in queryset:
            services.delete_take(take=take)


@admin.register(Segment)
class SegmentAdmin(admin.ModelAdmin):
    list_display = ["name", "take", "start_frame", "end_frame"]
    search_fields = ["name", "take__name"]


@admin.register(MarkerData)
class MarkerDataAdmin(admin.ModelAdmin):
    list_display = ["take", "marker_count", "rate", "units", "gap_fraction"]
