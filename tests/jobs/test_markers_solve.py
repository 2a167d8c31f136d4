"""The ``solve_skeleton`` job: a C3D take becomes a playable, exportable BVH-rig take."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from learning.models import Job
from motionlab import io as mio
from motionlab.io import read_c3d
from motionlab.spine.markersets import CMU_41
from motions import services
from motions.models import Take
from tests.conftest import data_files, skip_or_fail

from ..backend.conftest import assert_error_shape
from .helpers import submit

pytestmark = pytest.mark.database

CMU_01_01 = "cmu-mocap/c3d/01_01.c3d"


def cmu_take(frames: int = 240) -> Take:
    files = data_files(CMU_01_01)
    if not files:
        skip_or_fail("the shared CMU C3D capture 01_01 is absent (MOTION_DATA_DIR)")
    md = read_c3d(files[0])
    md = replace(md, positions=md.positions[:frames])
    return services.create_take_from_markers(markers=md, meta=services.TakeMeta(name="01_01"))


def test_the_solved_take_plays_exports_and_reports_its_residuals(researcher):
    src = cmu_take()
    job = submit(researcher, "solve_skeleton", take=src.pk)
    assert job.state == "succeeded", job.error
    r = job.result
    assert r["markerset"] == "cmu-41" and r["frames"] == 240 and r["units"] == "m"
    assert r["residual"]["median_mm"] < 15.0
    n = len(CMU_41.markers)  # the markers the set's model carries
    assert [m["marker"] for m in r["residual"]["markers"]] == sorted(CMU_41.markers)
    table = r["residual_per_frame"]
    assert len(table["markers"]) == n and len(table["values"][0]) == n
    assert len(table["values"]) == len(table["first_frames"]) <= 120
    assert {"residual-per-frame", "residual-heatmap"} <= set(r["plots"])
    solved = Take.objects.get(pk=r["take"])
    assert solved.kind == Take.Kind.SKELETON and solved.frame_count == 240
    assert (
        solved.provenance["source_takes"] == [src.pk] and solved.provenance["markerset"] == "cmu-41"
    )
    # Exportable as BVH with the right frame count, and the viewer's frames stream serves it.
    bvh = researcher.get(f"/api/takes/{solved.pk}/export/?format=bvh")
    assert bvh.status_code == 200
    motion = mio.parse_bvh_text(bvh.content.decode())
    assert motion.n_frames == 240 and motion.skeleton.n_joints == 17
    assert researcher.get(f"/api/takes/{solved.pk}/frames/").status_code == 200


def test_a_posted_mapping_renames_the_capture_s_markers(researcher):
    src = cmu_take(frames=120)
    labels = list(src.markers.labels)
    # The same capture, its labels prefixed as another lab's software might write them.
    md = read_c3d(data_files(CMU_01_01)[0])
    renamed = tuple(f"S1_{lab}" for lab in labels)
    md = replace(md, labels=renamed, raw_labels=renamed, positions=md.positions[:120])
    other = services.create_take_from_markers(markers=md, meta=services.TakeMeta(name="renamed"))
    mapping = {"base": "cmu-41", "labels": {lab: f"S1_{lab}" for lab in labels}}
    job = submit(researcher, "solve_skeleton", take=other.pk, markerset=mapping, scale=100.0)
    assert job.state == "succeeded", job.error
    assert job.result["units"] == "cm" and job.result["residual"]["median_mm"] < 15.0


def _refused(client, params, field):
    takes, jobs = Take.objects.count(), Job.objects.count()
    r = client.post("/api/jobs/", {"type": "solve_skeleton", "params": params}, format="json")
    error = assert_error_shape(r, 400)
    assert Take.objects.count() == takes and Job.objects.count() == jobs
    assert field in error["fields"].get("params", error["fields"]), error
    return error


def test_a_markerset_the_take_lacks_is_a_400_with_nothing_written(researcher, take):
    src = cmu_take(frames=60)
    err = _refused(researcher, {"take": src.pk, "markerset": "plug-in-gait"}, "markerset")
    assert "LASI" in str(err["fields"])
    _refused(researcher, {"take": src.pk, "markerset": "nope"}, "markerset")
    _refused(
        researcher,
        {"take": src.pk, "markerset": {"base": "cmu-41", "labels": {"C7": "XX"}}},
        "markerset",
    )
    _refused(researcher, {"take": take.pk}, "take")  # a BVH take
    _refused(researcher, {"take": src.pk, "weights": {"NOPE": 1.0}}, "weights")


def test_viewers_cannot_solve(client_for):
    src = cmu_take(frames=60)
    r = client_for("viewer").post(
        "/api/jobs/", {"type": "solve_skeleton", "params": {"take": src.pk}}, format="json"
    )
    assert_error_shape(r, 403)


def test_the_engine_meets_the_residual_floor_on_the_shared_cmu_takes(motion_data_dir):
    from motionlab.markers.solve import solve_skeleton

    paths = [
        motion_data_dir / CMU_01_01,
        *sorted(motion_data_dir.glob("cmu-mocap-c3d-extra/85_*.c3d")),
    ]
    paths = [p for p in paths if p.is_file()]
    if len(paths) < 2:
        skip_or_fail("the shared CMU C3D takes 01_01 and subject 85 are absent")
    for path in paths:
        md = read_c3d(path)
        res = solve_skeleton(md, CMU_41)
        assert res.motion.n_frames == md.n_frames
        median = res.summary()["median_mm"]
        assert median is not None and median <= 15.0, (path.name, median)
        assert np.isfinite(res.motion.rotations).all()


THREE_BVH = """
import { readFileSync } from 'node:fs';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
const result = new BVHLoader().parse(readFileSync(process.argv[1], 'utf8'));
const times = result.clip.tracks.map((t) => t.times.length);
console.log(JSON.stringify({ frames: Math.max(...times), bones: result.skeleton.bones.length }));
"""

# Debian's Blender 3.4 BVH importer opens files with mode "rU", which Python 3.11 removed; the
# shim only drops the "U" so the real importer runs.
BLENDER_BVH = """
import builtins, sys, bpy
_open = builtins.open
builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)
bpy.ops.import_anim.bvh(filepath=sys.argv[-1], update_scene_duration=True)
arm = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"][0]
lo, hi = arm.animation_data.action.frame_range
print("EMS_BVH", int(round(hi - lo + 1)), len(arm.data.bones))
"""


def test_the_solved_bvh_loads_in_three_and_blender_with_the_right_frame_count(researcher, tmp_path):
    import json
    import shutil
    import subprocess

    from tests.conftest import REPO_ROOT

    src = cmu_take(frames=180)
    job = submit(researcher, "solve_skeleton", take=src.pk, scale=100.0)
    assert job.state == "succeeded", job.error
    path = tmp_path / "solved.bvh"
    path.write_bytes(researcher.get(f"/api/takes/{job.result['take']}/export/?format=bvh").content)
    node, blender = shutil.which("node"), shutil.which("blender")
    if not node or not (REPO_ROOT / "frontend" / "node_modules" / "three").is_dir():
        skip_or_fail("node and the frontend's three.js are needed (make setup)")
    out = subprocess.run(
        [node, "--input-type=module", "-e", THREE_BVH, str(path)],
        cwd=REPO_ROOT / "frontend", capture_output=True, text=True, timeout=60, check=True,
    )  # fmt: skip
    three = json.loads(out.stdout.strip().splitlines()[-1])
    assert three["frames"] == 180 and three["bones"] >= 17, three
    if not blender:
        skip_or_fail("Blender is not installed (apt-get install blender)")
    out = subprocess.run(
        [blender, "-b", "--factory-startup", "--python-expr", BLENDER_BVH, "--", str(path)],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    line = [x for x in out.stdout.splitlines() if x.startswith("EMS_BVH")]
    assert line, out.stdout[-2000:] + out.stderr[-2000:]
    frames, bones = map(int, line[0].split()[1:])
    assert frames == 180 and bones == 17, line
