"""Pairwise survey campaigns (dissertation 7.5).

An expert watches a generated motion (interpolated or extrapolated at ``alpha``) beside a
control and picks the one that better demonstrates an Effort quality. Which side shows the
generated motion is randomised per question and expert and is never sent to the expert.
"""

from __future__ import annotations

from typing import Any

from django.conf import settings
from django.db import models

from common.errors import ServiceError
from learning.models import Job


class Campaign(models.Model):
    class Controls(models.TextChoices):
        HIGH = "high"
        LOW = "low"
        BOTH = "both"

    class State(models.TextChoices):
        GENERATING = "generating"
        READY = "ready"
        FAILED = "failed"
        CLOSED = "closed"

    name = models.CharField(max_length=200)
    low_take = models.ForeignKey("motions.Take", on_delete=models.PROTECT, related_name="+")
    high_take = models.ForeignKey("motions.Take", on_delete=models.PROTECT, related_name="+")
    alphas = models.JSONField()
    controls = models.CharField(max_length=8, choices=Controls.choices, default=Controls.BOTH)
    questions_per_segment = models.PositiveIntegerField(
        default=1, help_text="Repetitions of each (alpha, control) pair"
    )
    factor = models.CharField(max_length=16)
    pole = models.CharField(max_length=16)
    attention_checks = models.BooleanField(default=True)
    state = models.CharField(max_length=16, choices=State.choices, default=State.GENERATING)
    job = models.ForeignKey(
        "learning.Job", null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    #: An Effort-knob campaign (``effort_jobs``): its clips are the edits of ``low_take`` made
    #: by these ``effort_edit`` jobs, at their knob values (``alphas``), each beside the
    #: unedited take (control alpha 0); ``high_take`` is ``low_take``.
    effort_jobs = models.ManyToManyField("learning.Job", blank=True, related_name="+")
    created_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, on_delete=models.SET_NULL, related_name="+"
    )
    created_at = models.DateTimeField(auto_now_add=True)
    closed_at = models.DateTimeField(
        null=True, blank=True, help_text="When it stopped taking answers (the first close)"
    )

    class Meta:
        ordering = ["-created_at"]

    def check_regenerable(self, *, job: Any = None) -> None:
        """Refuse (409) to generate the clips again once an expert has seen any of them.

        Generating replaces the campaign's clips and questions; a question served to an expert
        (let alone answered) would go with its serves and responses. Also refused while another
        generation job of the campaign is queued or running (``job`` is the caller's own, if
        any), and for a closed campaign: the job would make it ready again, taking answers.
        """
        if self.state == Campaign.State.CLOSED:
            raise closed_error(self, "its clips and questions cannot be generated again")
        if Serve.objects.filter(question__campaign=self).exists() or (
            Response.objects.filter(question__campaign=self).exists()
        ):
            raise ServiceError(
                f"campaign {self.pk} has been shown to experts; its clips and questions cannot "
                "be generated again (that would delete their answers). Create a new campaign.",
                code="conflict",
                status_code=409,
                fields={"campaign": ["already served to experts"]},
            )
        running = generating_job(self, exclude=job)
        if running is not None:
            raise ServiceError(
                f"job {running} is already generating campaign {self.pk}",
                code="conflict",
                status_code=409,
                fields={"campaign": ["being generated"]},
            )

    def __str__(self) -> str:
        return self.name


class SurveySegment(models.Model):
    campaign = models.ForeignKey(Campaign, on_delete=models.CASCADE, related_name="segments")
    name = models.CharField(max_length=200)
    low_start = models.PositiveIntegerField()
    low_end = models.PositiveIntegerField()
    high_start = models.PositiveIntegerField()
    high_end = models.PositiveIntegerField()
    factor = models.CharField(max_length=16)
    pole = models.CharField(max_length=16)
    order = models.PositiveIntegerField(default=0)

    class Meta:
        ordering = ["campaign", "order"]

    def __str__(self) -> str:
        return f"{self.campaign}: {self.name}"


class Clip(models.Model):
    """A segment's motion at one alpha (0 and 1 are the DTW-aligned low and high controls)."""

    segment = models.ForeignKey(SurveySegment, on_delete=models.CASCADE, related_name="clips")
    alpha = models.FloatField()
    take = models.ForeignKey("motions.Take", on_delete=models.PROTECT, related_name="+")

    class Meta:
        constraints = [
            models.UniqueConstraint(fields=["segment", "alpha"], name="one_clip_per_alpha")
        ]


class Question(models.Model):
    class Kind(models.TextChoices):
        COMPARISON = "comparison"
        IDENTICAL = "identical", "Attention check: identical pair"
        OBVIOUS = "obvious", "Attention check: obvious answer"

    campaign = models.ForeignKey(Campaign, on_delete=models.CASCADE, related_name="questions")
    segment = models.ForeignKey(SurveySegment, on_delete=models.CASCADE, related_name="questions")
    kind = models.CharField(max_length=16, choices=Kind.choices, default=Kind.COMPARISON)
    generated = models.ForeignKey(Clip, on_delete=models.CASCADE, related_name="+")
    control = models.ForeignKey(Clip, on_delete=models.CASCADE, related_name="+")
    control_kind = models.CharField(max_length=8)  # "high" or "low"
    alpha = models.FloatField()
    factor = models.CharField(max_length=16)
    pole = models.CharField(max_length=16)
    repetition = models.PositiveIntegerField(default=0)

    class Meta:
        ordering = ["campaign", "id"]

    def __str__(self) -> str:
        return f"Q{self.pk} alpha={self.alpha} vs {self.control_kind}"


class Serve(models.Model):
    """A question as shown to one expert: which take is on which side."""

    question = models.ForeignKey(Question, on_delete=models.CASCADE, related_name="serves")
    expert = models.ForeignKey(settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="+")
    generated_on_left = models.BooleanField()
    served_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        constraints = [
            models.UniqueConstraint(fields=["question", "expert"], name="one_serve_per_expert")
        ]


class Response(models.Model):
    class Choice(models.TextChoices):
        LEFT = "left"
        RIGHT = "right"
        CANNOT_TELL = "cannot_tell"

    question = models.ForeignKey(Question, on_delete=models.CASCADE, related_name="responses")
    expert = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.CASCADE, related_name="survey_responses"
    )
    choice = models.CharField(max_length=16, choices=Choice.choices)
    chose_generated = models.BooleanField(null=True)
    response_ms = models.PositiveIntegerField(null=True, blank=True)
    note = models.TextField(blank=True)
    new_quality = models.BooleanField(
        default=False, help_text="The expert saw another Effort quality appear"
    )
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["created_at", "id"]
        constraints = [
            models.UniqueConstraint(fields=["question", "expert"], name="one_response_per_expert")
        ]


def generating_job(campaign: Campaign, *, exclude: Job | None = None) -> int | None:
    """The id of a queued or running generation job of ``campaign`` (other than ``exclude``)."""
    others = Job.objects.filter(
        type="survey_generate",
        params__campaign=campaign.pk,
        state__in=[Job.State.QUEUED, Job.State.RUNNING],
    )
    if exclude is not None:
        others = others.exclude(pk=exclude.pk)
    return others.values_list("pk", flat=True).first()


def closed_error(campaign: Campaign, consequence: str) -> ServiceError:
    return ServiceError(
        f"campaign {campaign.pk} is closed: {consequence}",
        code="campaign_closed",
        status_code=409,
    )
