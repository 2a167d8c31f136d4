from django.contrib import admin

from .models import EffortAnnotation, Panel


@admin.register(EffortAnnotation)
class EffortAnnotationAdmin(admin.ModelAdmin):
    list_display = [
        "id",
        "take",
        "annotator",
        "start_frame",
        "end_frame",
        "body_region",
        "space",
        "weight",
        "time",
        "flow",
        "state_drive",
        "confidence",
    ]
    list_filter = ["body_region", "state_drive", "annotator"]
    search_fields = ["take__name", "annotator__username", "comment"]


@admin.register(Panel)
class PanelAdmin(admin.ModelAdmin):
    list_display = ["name", "is_open", "created_at", "closed_at"]
    list_filter = ["is_open"]
    filter_horizontal = ["takes", "experts"]
    actions = ["close_panels"]

    @admin.action(description="Close the selected panels (lift blinding)")
    def close_panels(self, request, queryset):
        from .services import close_panel

        for panel in queryset.filter(is_open=True):
            close_panel(panel=panel)
