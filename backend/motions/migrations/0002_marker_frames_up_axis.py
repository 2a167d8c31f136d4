"""Drop the cached viewer frames of markers-only takes.

Until this revision every frame stream said ``up: "y"``, so Z-up C3D captures (most of them)
lay flat in the viewer. The streams are a cache: the frames endpoint writes them again on the
next request (``services.ensure_frames``), now with the capture's own up axis.
"""

from django.db import migrations


def drop_marker_frames(apps, schema_editor):
    from motions import storage  # the cache's location; no model state involved

    Take = apps.get_model("motions", "Take")
    for data_path in Take.objects.filter(kind="markers").values_list("data_path", flat=True):
        try:
            storage.delete(storage.frames_name(data_path))
        except Exception:  # noqa: BLE001 - a missing or unreachable cache file: nothing to drop
            continue


class Migration(migrations.Migration):
    dependencies = [("motions", "0001_initial")]

    operations = [migrations.RunPython(drop_marker_frames, migrations.RunPython.noop)]
