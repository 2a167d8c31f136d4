"""Merge skeleton rows that differ only in offsets their position channels replace.

Until this revision the signature hashed every OFFSET, so each Bandai Namco file (its root
OFFSET is the capture's start place) got a skeleton row of its own and jobs that need two takes
on one skeleton refused every pair. Rows are re-signed with ``services.skeleton_signature`` and
rows that now share a signature are merged into the oldest: its takes gain the others' takes.
Lossless: the merged rows agree on every offset component a take's frames read (the replaced
ones come from each take's own stored translations).
"""

from collections import defaultdict

from django.db import migrations


def resign_and_merge(apps, schema_editor):
    from motions.services import skeleton_from_row, skeleton_signature

    Skeleton = apps.get_model("motions", "Skeleton")
    Take = apps.get_model("motions", "Take")
    groups = defaultdict(list)
    for row in Skeleton.objects.order_by("id"):
        groups[skeleton_signature(skeleton_from_row(row))].append(row)
    for signature, rows in groups.items():
        keep, others = rows[0], rows[1:]
        if others:
            Take.objects.filter(skeleton__in=others).update(skeleton=keep)
            Skeleton.objects.filter(pk__in=[r.pk for r in others]).delete()
        if keep.signature != signature:
            keep.signature = signature
            keep.save(update_fields=["signature"])


class Migration(migrations.Migration):
    dependencies = [("motions", "0002_marker_frames_up_axis")]

    operations = [migrations.RunPython(resign_and_merge, migrations.RunPython.noop)]
