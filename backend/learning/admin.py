from django.contrib import admin, messages

from common.errors import ServiceError

from . import services
from .models import Job, TrainedModel


@admin.register(Job)
class JobAdmin(admin.ModelAdmin):
    """Jobs are watched here and moved only through their services: Retry and Cancel.

    A row the form wrote would reach no worker (a job added here is never enqueued) and a
    state typed in would lie about one (a succeeded job set back to running shows as live
    forever), so every field is read-only and there is no Add."""

    list_display = [
        "id",
        "type",
        "state",
        "progress",
        "message",
        "created_by",
        "created_at",
        "finished_at",
    ]
    list_filter = ["state", "type"]
    search_fields = ["type", "error", "message"]
    readonly_fields = [
        "type",
        "state",
        "progress",
        "message",
        "params",
        "result",
        "error",
        "attempts",
        "celery_task_id",
        "created_by",
        "created_at",
        "started_at",
        "finished_at",
    ]
    actions = ["retry", "cancel"]

    def has_add_permission(self, request):
        return False

    @admin.action(description="Retry selected failed/cancelled jobs")
    def retry(self, request, queryset):
        n = 0
        for job in queryset.filter(state__in=[Job.State.FAILED, Job.State.CANCELLED]):
            try:
                services.retry_job(job=job, user=request.user)
            except ServiceError as exc:  # e.g. an upload's import, or the broker is down
                messages.error(request, f"Job {job.pk} was not retried: {exc}")
                continue
            n += 1
        messages.success(request, f"Resubmitted {n} job(s).")

    @admin.action(description="Cancel selected unfinished jobs")
    def cancel(self, request, queryset):
        n = 0
        for job in queryset.exclude(state__in=Job.FINISHED):
            services.cancel_job(job=job)
            n += 1
        messages.success(request, f"Cancelled {n} job(s).")


@admin.register(TrainedModel)
class TrainedModelAdmin(admin.ModelAdmin):
    list_display = ["id", "algorithm", "name", "created_at"]
    list_filter = ["algorithm"]
    search_fields = ["name", "algorithm"]
