"""Expert Effort annotation (dissertation 7.1, 7.2, 7.6).

Each Effort factor is one signed value in [-1, 1]; 0 means "not exhibited":

=======  ===================  ==================
factor   -1                   +1
=======  ===================  ==================
Space    Indirect             Direct
Weight   Light                Strong
Time     Sustained            Sudden
Flow     Free                 Bound
=======  ===================  ==================
"""

from __future__ import annotations

from django.conf import settings
from django.db import models
from django.db.models import Q

FACTORS = ("space", "weight", "time", "flow")
POLES = {
    "space": ("indirect", "direct"),
    "weight": ("light", "strong"),
    "time": ("sustained", "sudden"),
    "flow": ("free", "bound"),
}


class BodyRegion(models.TextChoices):
    WHOLE_BODY = "whole_body", "Whole body"
    TORSO = "torso", "Torso"
    HEAD = "head", "Head"
    LEFT_ARM = "left_arm", "Left arm"
    RIGHT_ARM = "right_arm", "Right arm"
    LEFT_LEG = "left_leg", "Left leg"
    RIGHT_LEG = "right_leg", "Right leg"


class StateDrive(models.TextChoices):
    """The six states (two factors) and four drives (three factors) of 7.6."""

    AWAKE = "awake", "Awake state (Space + Time)"
    DREAM = "dream", "Dream state (Weight + Flow)"
    REMOTE = "remote", "Remote state (Space + Flow)"
    RHYTHM = "rhythm", "Rhythm state (Weight + Time)"
    STABLE = "stable", "Stable state (Space + Weight)"
    MOBILE = "mobile", "Mobile state (Time + Flow)"
    ACTION = "action", "Action drive (Space + Weight + Time)"
    PASSION = "passion", "Passion drive (Weight + Time + Flow)"
    VISION = "vision", "Vision drive (Space + Time + Flow)"
    SPELL = "spell", "Spell drive (Space + Weight + Flow)"


class Panel(models.Model):
    """Experts assigned to annotate takes; while open, each sees only their own annotations."""

    name = models.CharField(max_length=200)
    takes = models.ManyToManyField("motions.Take", related_name="panels")
    experts = models.ManyToManyField(settings.AUTH_USER_MODEL, related_name="panels")
    is_open = models.BooleanField(default=True)
    created_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, on_delete=models.SET_NULL, related_name="+"
    )
    created_at = models.DateTimeField(auto_now_add=True)
    closed_at = models.DateTimeField(null=True, blank=True)

    class Meta:
        ordering = ["-created_at"]

    def __str__(self) -> str:
        return self.name


def _unit(field: str) -> Q:
    return Q(**{f"{field}__gte": -1.0}) & Q(**{f"{field}__lte": 1.0})


class EffortAnnotation(models.Model):
    annotator = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="annotations"
    )
    take = models.ForeignKey("motions.Take", on_delete=models.CASCADE, related_name="annotations")
    segment = models.ForeignKey(
        "motions.Segment",
        null=True,
        blank=True,
        on_delete=models.SET_NULL,
        related_name="annotations",
    )
    panel = models.ForeignKey(
        Panel, null=True, blank=True, on_delete=models.SET_NULL, related_name="annotations"
    )
    start_frame = models.PositiveIntegerField()
    end_frame = models.PositiveIntegerField(help_text="Exclusive")
    body_region = models.CharField(
        max_length=16, choices=BodyRegion.choices, default=BodyRegion.WHOLE_BODY
    )
    space = models.FloatField(default=0.0)
    weight = models.FloatField(default=0.0)
    time = models.FloatField(default=0.0)
    flow = models.FloatField(default=0.0)
    state_drive = models.CharField(max_length=16, choices=StateDrive.choices, blank=True)
    confidence = models.FloatField(null=True, blank=True)
    comment = models.TextField(blank=True)
    created_at = models.DateTimeField(auto_now_add=True)
    updated_at = models.DateTimeField(auto_now=True)

    class Meta:
        ordering = ["take", "start_frame", "id"]
        indexes = [models.Index(fields=["take", "annotator"])]
        constraints = [
            models.CheckConstraint(
                condition=models.Q(end_frame__gt=models.F("start_frame")),
                name="annotation_nonempty_range",
            ),
            models.CheckConstraint(
                condition=_unit("space") & _unit("weight") & _unit("time") & _unit("flow"),
                name="annotation_factors_in_unit_range",
            ),
            models.CheckConstraint(
                condition=Q(confidence__isnull=True)
                | (Q(confidence__gte=0.0) & Q(confidence__lte=1.0)),
                name="annotation_confidence_in_unit_range",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.annotator} on {self.take} [{self.start_frame}, {self.end_frame})"


class EffortSuggestion(models.Model):
    """A model's per-frame reading of a take's Effort: a machine suggestion, never an expert
    annotation. It enters no agreement statistic; the annotation page shows it in a lane of its
    own, from which an expert may copy values into an annotation of their own."""

    take = models.ForeignKey(
        "motions.Take", on_delete=models.CASCADE, related_name="effort_suggestions"
    )
    model = models.ForeignKey(
        "learning.TrainedModel", null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    model_name = models.CharField(max_length=200, help_text="kept if the model is deleted")
    job = models.ForeignKey(
        "learning.Job", null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    body_region = models.CharField(
        max_length=16, choices=BodyRegion.choices, default=BodyRegion.WHOLE_BODY
    )
    values = models.JSONField(help_text="take-level value per factor")
    frames = models.PositiveIntegerField()
    frame_step = models.PositiveIntegerField(default=1)
    curves = models.JSONField(help_text="per factor, the value at frames 0, step, 2 step, ...")
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["-created_at", "-id"]

    def __str__(self) -> str:
        return f"{self.model_name} on {self.take}"
