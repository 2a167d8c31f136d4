from django.contrib import admin, messages

from . import services
from .models import Job, TrainedModel


@admin.register(Job)
class JobAdmin(admin.ModelAdmin):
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
    readonly_fields = ["created_at", "started_at", "finished_at", "celery_task_id", "attempts"]
    actions = ["retry", "cancel"]

    @admin.action(description="Retry selected failed/cancelled jobs")
    def retry(self, request, queryset):
        n = 0
        for job in queryset.filter(state__in=[Job.State.FAILED, Job.State.CANCELLED]):
            services.retry_job(job=job, user=request.user)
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
