"""``manage.py import_motions``: imports a folder, reports and skips bad files."""

from __future__ import annotations

import io
import json

import pytest
from django.core.management import CommandError, call_command

from motionlab import io as mio
from motionlab import synthetic
from motions.models import Take

pytestmark = pytest.mark.django_db


def write_folder(tmp_path):
    good = mio.write_bvh(synthetic.phrase("walk", seconds=1.0))
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "walk.bvh").write_text(good)
    (tmp_path / "a" / "walk.json").write_text(json.dumps({"content": "walk", "style": "proud"}))
    (tmp_path / "b.BVH").write_text(mio.write_bvh(synthetic.phrase("walk", seconds=1.2)))
    (tmp_path / "empty.bvh").write_bytes(b"")
    (tmp_path / "nomotion.bvh").write_text(good.split("MOTION")[0])
    (tmp_path / "broken.c3d").write_bytes(b"\x00" * 100)
    (tmp_path / "notes.txt").write_text("not motion")


def test_it_imports_good_files_and_reports_the_bad_ones(tmp_path):
    write_folder(tmp_path)
    out = io.StringIO()
    with pytest.raises(SystemExit) as exit_info:
        call_command(
            "import_motions",
            str(tmp_path),
            "--performer",
            "Ann",
            "--label",
            "lab=nyu",
            "--no-progress",
            stdout=out,
        )
    assert exit_info.value.code == 1
    text = out.getvalue()
    assert "Imported 2 of 5 file(s)" in text
    for name in ("empty.bvh", "nomotion.bvh", "broken.c3d"):
        assert name in text
    takes = Take.objects.order_by("name")
    assert takes.count() == 2
    assert {t.performer.name for t in takes} == {"Ann"}
    assert all(t.labels == {"lab": "nyu"} for t in takes)
    walk = Take.objects.get(original_filename="walk.bvh")
    assert (walk.content, walk.style) == ("walk", "proud")  # from the JSON sidecar


def test_a_missing_folder_is_a_clear_error(tmp_path):
    with pytest.raises(CommandError, match="does not exist"):
        call_command("import_motions", str(tmp_path / "nope"))


def test_a_bad_label_is_a_clear_error(tmp_path):
    write_folder(tmp_path)
    with pytest.raises(CommandError, match="K=V"):
        call_command("import_motions", str(tmp_path), "--label", "novalue")
