from django.contrib import admin

from .models import Campaign, Clip, Question, Response, Serve, SurveySegment


class SegmentInline(admin.TabularInline):
    model = SurveySegment
    extra = 0


@admin.register(Campaign)
class CampaignAdmin(admin.ModelAdmin):
    list_display = ["name", "state", "factor", "pole", "controls", "created_at"]
    list_filter = ["state", "factor"]
    search_fields = ["name"]
    inlines = [SegmentInline]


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
