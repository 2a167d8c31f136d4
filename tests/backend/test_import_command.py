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


def write_bandai_layout(root):
    """A small folder in the Bandai Namco layout (made here, synthetic motion): cfg/ label
    lists and data/ BVH files, each with a JSON sidecar of label indices."""
    (root / "cfg").mkdir(parents=True)
    styles = ["active", "elderly", "exhausted", "normal", "youthful"]
    (root / "cfg" / "style_label.txt").write_text(
        "\n".join(f"dataset-2_{s}" for s in styles) + "\n"
    )
    (root / "cfg" / "content_label.txt").write_text("dataset-2_walk\ndataset-2_run\n")
    (root / "data").mkdir()
    for i, style in enumerate(styles):
        stem = f"dataset-2_walk_{style}_001"
        motion = synthetic.phrase("walk", seconds=0.5 + 0.1 * i)
        (root / "data" / f"{stem}.bvh").write_text(mio.write_bvh(motion))
        (root / "data" / f"{stem}.json").write_text(json.dumps({"content": 0, "style": i}))


def test_bandai_styles_that_are_intensity_levels_set_the_intensity_and_say_so(tmp_path):
    write_bandai_layout(tmp_path)
    out = io.StringIO()
    call_command("import_motions", str(tmp_path), "--no-progress", stdout=out)
    got = {t.style: t for t in Take.objects.all()}
    assert {s: t.intensity for s, t in got.items()} == {
        "active": "high",
        "exhausted": "low",
        "normal": "neutral",
        "elderly": "neutral",
        "youthful": "neutral",
    }
    assert all(t.content == "walk" for t in got.values())
    assert got["active"].provenance["intensity_from_style"]["style"] == "active"
    assert got["exhausted"].provenance["intensity_from_style"]["intensity"] == "low"
    assert "intensity_from_style" not in got["elderly"].provenance  # a manner, not a level
    assert "units" in got["active"].provenance  # kept beside the note
    text = out.getvalue()
    assert "Intensity set from the Bandai Namco style for 3 take(s)" in text
    assert "1 active -> high" in text and "1 exhausted -> low" in text


def test_an_intensity_given_on_the_command_line_wins_over_the_style(tmp_path):
    write_bandai_layout(tmp_path)
    out = io.StringIO()
    call_command(
        "import_motions", str(tmp_path), "--intensity", "neutral", "--no-progress", stdout=out
    )
    assert set(Take.objects.values_list("intensity", flat=True)) == {"neutral"}
    assert not any("intensity_from_style" in t.provenance for t in Take.objects.all())
    assert "Intensity set from" not in out.getvalue()


def test_a_folder_import_job_reads_the_intensity_from_the_style_too(tmp_path, settings):
    from motions import services

    write_bandai_layout(tmp_path)
    report = services.import_folder(root=tmp_path, meta=services.TakeMeta())
    assert report["imported"] == 5
    assert Take.objects.get(style="active").intensity == "high"
    low = services.import_folder(
        root=tmp_path, meta=services.TakeMeta(intensity="low"), allow_duplicate=True
    )
    assert {Take.objects.get(pk=pk).intensity for pk in low["takes"]} == {"low"}


def test_the_real_bandai_sidecars_name_intensity_levels(motion_data_dir):
    from motions import services

    files = sorted(motion_data_dir.glob("bandai-namco-motiondataset-2/data/*_exhausted_*.bvh"))
    if not files:
        pytest.skip("no Bandai Namco dataset-2 exhausted takes under MOTION_DATA_DIR")
    assert services._read_sidecar(files[0]) == {
        "content": "raise-up-both-hands",
        "style": "exhausted",
        "intensity": "low",
    }
