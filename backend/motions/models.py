"""The motion database: performers, sessions, skeletons, takes, segments and marker data.

Metadata lives in the database; frame arrays live in media storage as binary ``.npz`` files
(see :mod:`motions.storage`), never as per-frame rows.
"""

from __future__ import annotations

from django.conf import settings
from django.core.exceptions import ValidationError
from django.db import models


class Performer(models.Model):
    name = models.CharField(max_length=200, unique=True)
    notes = models.TextField(blank=True)
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["name"]

    def __str__(self) -> str:
        return self.name


class CaptureSession(models.Model):
    name = models.CharField(max_length=200)
    performer = models.ForeignKey(
        Performer, null=True, blank=True, on_delete=models.SET_NULL, related_name="sessions"
    )
    date = models.DateField(null=True, blank=True)
    location = models.CharField(max_length=200, blank=True)
    notes = models.TextField(blank=True)
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["-created_at"]

    def __str__(self) -> str:
        return self.name


class Skeleton(models.Model):
    """A joint hierarchy. Identical hierarchies share one row (``signature`` is their hash)."""

    name = models.CharField(max_length=200)
    signature = models.CharField(max_length=64, unique=True)
    joint_names = models.JSONField()
    parents = models.JSONField()
    offsets = models.JSONField()
    channels = models.JSONField()
    end_sites = models.JSONField(default=list)
    end_site_parents = models.JSONField(default=list)
    rig = models.CharField(max_length=50, blank=True, help_text="Detected rig family, if known")
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["id"]

    def __str__(self) -> str:
        return f"{self.name} ({len(self.joint_names)} joints)"

    @property
    def joint_count(self) -> int:
        return len(self.joint_names)

    def same_joints(self, other: Skeleton | None) -> bool:
        """True when ``other`` has this skeleton's joint names and parents.

        What the rotation-space methods need of two takes (interpolation, band mixing, time
        normalisation, personality transfer; see ``motionlab.laban.interpolation``): rows that
        differ only in rest offsets or End Site offsets (Bandai Namco's "normal" takes carry
        End Sites the other styles zero) hold the same rig.
        """
        if other is None:
            return False
        return other.pk == self.pk or (
            list(other.joint_names) == list(self.joint_names)
            and [int(p) for p in other.parents] == [int(p) for p in self.parents]
        )

    def clean(self) -> None:
        n = len(self.joint_names)
        if not (len(self.parents) == len(self.offsets) == len(self.channels) == n):
            raise ValidationError("joint_names, parents, offsets and channels differ in length")


class Take(models.Model):
    class Intensity(models.TextChoices):
        NEUTRAL = "neutral"
        LOW = "low"
        HIGH = "high"

    class Source(models.TextChoices):
        CAPTURED = "captured"
        GENERATED = "generated"
        SYNTHETIC = "synthetic"

    class Kind(models.TextChoices):
        SKELETON = "skeleton", "Skeleton (joint rotations)"
        MARKERS = "markers", "Markers only"

    name = models.CharField(max_length=255)
    kind = models.CharField(max_length=16, choices=Kind.choices, default=Kind.SKELETON)
    skeleton = models.ForeignKey(
        Skeleton, null=True, blank=True, on_delete=models.PROTECT, related_name="takes"
    )
    performer = models.ForeignKey(
        Performer, null=True, blank=True, on_delete=models.SET_NULL, related_name="takes"
    )
    session = models.ForeignKey(
        CaptureSession, null=True, blank=True, on_delete=models.SET_NULL, related_name="takes"
    )
    fps = models.FloatField()
    frame_count = models.PositiveIntegerField()
    joint_count = models.PositiveIntegerField(default=0)
    content = models.CharField(max_length=100, blank=True, db_index=True)
    style = models.CharField(max_length=100, blank=True, db_index=True)
    intensity = models.CharField(
        max_length=16, choices=Intensity.choices, default=Intensity.NEUTRAL, db_index=True
    )
    labels = models.JSONField(default=dict, blank=True)
    source = models.CharField(
        max_length=16, choices=Source.choices, default=Source.CAPTURED, db_index=True
    )
    provenance = models.JSONField(default=dict, blank=True)
    source_takes = models.ManyToManyField(
        "self", symmetrical=False, blank=True, related_name="derived_takes"
    )
    source_job = models.ForeignKey(
        "learning.Job", null=True, blank=True, on_delete=models.SET_NULL, related_name="takes"
    )
    file_format = models.CharField(max_length=8, blank=True)
    original_filename = models.CharField(max_length=255, blank=True)
    file_sha256 = models.CharField(max_length=64, blank=True, db_index=True)
    data_path = models.CharField(max_length=255, help_text="Frame arrays, relative to MEDIA_ROOT")
    data_bytes = models.BigIntegerField(default=0)
    created_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL
    )
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["-created_at", "-id"]
        constraints = [
            models.CheckConstraint(condition=models.Q(fps__gt=0), name="take_fps_positive"),
            models.CheckConstraint(
                condition=models.Q(kind="markers") | models.Q(skeleton__isnull=False),
                name="skeleton_take_has_skeleton",
            ),
        ]

    def __str__(self) -> str:
        return self.name

    @property
    def duration(self) -> float:
        return self.frame_count / self.fps if self.fps else 0.0


class MarkerData(models.Model):
    """Marker trajectories of a take (C3D): labels and units here, positions in the take file."""

    take = models.OneToOneField(Take, on_delete=models.CASCADE, related_name="markers")
    labels = models.JSONField()
    rate = models.FloatField()
    units = models.CharField(max_length=16, default="mm")
    marker_count = models.PositiveIntegerField()
    gap_fraction = models.FloatField(default=0.0, help_text="Fraction of marker samples missing")

    def __str__(self) -> str:
        return f"markers of {self.take}"


class TakeVideo(models.Model):
    """A take's reference video (MP4 or WebM), stored beside its frame arrays.

    ``offset_s`` and ``rate`` map take time to video time: frame ``f`` shows at video time
    ``offset_s + rate * f / fps``; the expert nudges both until the figure and the footage agree.
    """

    take = models.OneToOneField(Take, on_delete=models.CASCADE, related_name="video")
    file_name = models.CharField(max_length=255, help_text="Media name, in the take's folder")
    original_name = models.CharField(max_length=255, blank=True)
    mime_type = models.CharField(max_length=32)
    codec = models.CharField(max_length=32, help_text="The video track's codec (avc1, vp09, ...)")
    size = models.BigIntegerField()
    duration_s = models.FloatField(null=True, blank=True)
    offset_s = models.FloatField(default=0.0)
    rate = models.FloatField(default=1.0)
    uploaded_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL, related_name="+"
    )
    created_at = models.DateTimeField(auto_now_add=True)
    updated_at = models.DateTimeField(auto_now=True)

    class Meta:
        constraints = [
            models.CheckConstraint(condition=models.Q(rate__gt=0), name="take_video_rate_positive"),
        ]

    def __str__(self) -> str:
        return f"video of {self.take}"


class Segment(models.Model):
    """A named frame range of a take: a phrase component or an annotated span."""

    take = models.ForeignKey(Take, on_delete=models.CASCADE, related_name="segments")
    name = models.CharField(max_length=200)
    start_frame = models.PositiveIntegerField()
    end_frame = models.PositiveIntegerField(help_text="Exclusive")
    notes = models.TextField(blank=True)
    created_by = models.ForeignKey(
        settings.AUTH_USER_MODEL, null=True, blank=True, on_delete=models.SET_NULL
    )
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["take", "start_frame"]
        constraints = [
            models.CheckConstraint(
                condition=models.Q(end_frame__gt=models.F("start_frame")),
                name="segment_nonempty_range",
            )
        ]

    def __str__(self) -> str:
        return f"{self.take}: {self.name} [{self.start_frame}, {self.end_frame})"

    def clean(self) -> None:
        if self.end_frame > self.take.frame_count:
            raise ValidationError({"end_frame": "Segment ends after the take's last frame."})
