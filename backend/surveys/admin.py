from django.contrib import admin, messages

from common.errors import ServiceError

from .models import Campaign, Clip, Question, Response, Serve, SurveySegment
from .services import close_campaign


class SegmentInline(admin.TabularInline):
    model = SurveySegment
    extra = 0
    can_delete = False
    readonly_fields = [
        "name", "low_start", "low_end", "high_start", "high_end", "factor", "pole", "order",
    ]  # fmt: skip

    def has_add_permission(self, request, obj=None):
        return False


@admin.register(Campaign)
class CampaignAdmin(admin.ModelAdmin):
    """Campaigns are made by ``POST /api/surveys/`` (which queues the job generating their
    clips and questions) and closed by the action; here only the name changes.

    Every other field defines questions already served and answered: a closed campaign set
    back to ready would take answers again, other takes or alphas would no longer be what the
    experts compared, and a campaign added here would stay "generating" with no questions.
    """

    list_display = ["name", "state", "factor", "pole", "controls", "created_at"]
    list_filter = ["state", "factor"]
    search_fields = ["name"]
    inlines = [SegmentInline]
    readonly_fields = [
        "state", "low_take", "high_take", "alphas", "controls", "questions_per_segment",
        "factor", "pole", "attention_checks", "job", "created_by", "created_at", "closed_at",
    ]  # fmt: skip
    actions = ["close_campaigns"]

    def has_add_permission(self, request):
        return False

    @admin.action(description="Close the selected campaigns (they take no more answers)")
    def close_campaigns(self, request, queryset):
        closed = 0
        for campaign in queryset.exclude(state=Campaign.State.CLOSED):
            try:
                close_campaign(campaign=campaign)
            except ServiceError as exc:  # still generating its clips
                messages.error(request, f"{campaign.name!r} was not closed: {exc}")
                continue
            closed += 1
        messages.success(request, f"Closed {closed} campaign(s).")


@admin.register(Question)
class QuestionAdmin(admin.ModelAdmin):
    list_display = ["id", "campaign", "kind", "alpha", "control_kind", "factor", "pole"]
    list_filter = ["campaign", "kind", "control_kind"]


@admin.register(Response)
class ResponseAdmin(admin.ModelAdmin):
    list_display = [
        "id",
        "question",
        "expert",
        "choice",
        "chose_generated",
        "response_ms",
        "created_at",
    ]
    list_filter = ["choice", "new_quality", "question__campaign"]
    search_fields = ["expert__username", "note"]


admin.site.register(Clip)
admin.site.register(Serve)
