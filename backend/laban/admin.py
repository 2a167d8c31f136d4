from django.contrib import admin

from .models import EffortAnnotation, Panel
from .services import close_panel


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
    """Panels open when created and close through the action, never through the form.

    Closing freezes what the experts made under the panel and agreement reads exactly those
    annotations: a closed panel ticked open again would unfreeze them and hide each expert's
    work from the others again, and changing its takes or experts would change its results.
    """

    list_display = ["name", "is_open", "created_at", "closed_at"]
    list_filter = ["is_open"]
    filter_horizontal = ["takes", "experts"]
    actions = ["close_panels"]

    def get_readonly_fields(self, request, obj=None):
        fixed = ["is_open", "closed_at", "created_by", "created_at"]
        if obj is not None and not obj.is_open:
            fixed += ["takes", "experts"]
        return fixed

    @admin.action(description="Close the selected panels (lift blinding)")
    def close_panels(self, request, queryset):
        for panel in queryset.filter(is_open=True):
            close_panel(panel=panel)
