"""``GET /api/takes/{id}/export/?format=glb`` and ``GET /api/takes/export/?ids=..&format=glb``.

The files are checked by their consumers, not by the writer: the Khronos glTF-Validator and
three.js's GLTFLoader in Node (frontend/test/node/gltf_check.js) and Blender's own glTF
importer (tests/tools/blender_gltf_probe.py). Each of those skips where the tool is absent
and fails under CI=true. Real takes come from MOTION_DATA_DIR (a Bandai walk, two CMU
rigs) beside the project's synthetic figure.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from motionlab import kinematics, synthetic
from motionlab.io import MarkerData, gltf
from motions import services
from motions.models import Take
from tests.conftest import REPO_ROOT, data_dir, data_files, skip_or_fail
from tests.tools.glb import parse_glb

from .conftest import assert_error_shape

pytestmark = pytest.mark.django_db

FRONTEND = REPO_ROOT / "frontend"
NODE_CHECK = FRONTEND / "test" / "node" / "gltf_check.js"
BLENDER_PROBE = REPO_ROOT / "tests" / "tools" / "blender_gltf_probe.py"

REAL = {
    "bandai-walk": "bandai-namco-motiondataset-1/data/dataset-1_walk_normal_001.bvh",
    "cmu-cgspeed": "cmu-mocap/bvh-cgspeed/walking_136_743.bvh",
    "cmu-cc-rig": "cmu-mocap/bvh-iclone-ccrig/007_02.bvh",
}


def synthetic_take(phrase: str = "walk", seconds: float = 2.0, **kw) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase(phrase, seconds=seconds, **kw),
        meta=services.TakeMeta(name=f"synthetic {phrase}"),
        source=Take.Source.SYNTHETIC,
        provenance={"units": "cm"},
    )


def real_take(key: str) -> Take:
    paths = data_files(REAL[key])
    if not paths:
        skip_or_fail(f"{REAL[key]} is absent from {data_dir()}; set MOTION_DATA_DIR")
    return services.import_motion_path(path=paths[0], meta=services.TakeMeta())


def marker_take() -> Take:
    p = np.random.default_rng(1).normal(size=(30, 2, 3)) * 100
    md = MarkerData(labels=("LFHD", "RFHD"), rate=60.0, units="mm", positions=p, first_frame=1)
    return services.create_take_from_markers(markers=md, meta=services.TakeMeta(name="raw"))


def take_metres(take: Take) -> tuple[kinematics.Motion, np.ndarray, float]:
    """The take's motion, its joint world positions in metres (T, J, 3), and the scale."""
    motion = services.load_motion(take)
    scale, _ = gltf.metres_per_unit(motion, take.provenance.get("units"))
    return motion, kinematics.motion_world_positions(motion) * scale, scale


def download(client, url: str, tmp_path: Path, name: str = "take.glb") -> Path:
    response = client.get(url)
    assert response.status_code == 200, response.content[:400]
    assert response["Content-Type"] == "model/gltf-binary"
    path = tmp_path / name
    path.write_bytes(response.content)
    return path


# ----------------------------------------------------------------------------------- the API


def test_a_take_exports_as_a_glb_named_after_it(researcher, tmp_path):
    take = synthetic_take()
    response = researcher.get(f"/api/takes/{take.pk}/export/", {"format": "glb"})
    assert response.status_code == 200
    assert response["Content-Type"] == "model/gltf-binary"
    assert response["Content-Disposition"].startswith('attachment; filename="synthetic_walk.glb"')
    doc, _ = parse_glb(response.content)
    assert len(doc["skins"][0]["joints"]) == 20
    (animation,) = doc["animations"]
    assert animation["name"] == "synthetic walk"
    assert animation["extras"] == {"fps": 30.0, "frames": take.frame_count}
    extras = doc["asset"]["extras"]
    assert extras["units"] == "cm" and extras["metres_per_unit"] == 0.01
    assert extras["size"] == "measured"
    assert extras["takes"] == [{"id": take.pk, "name": take.name, "source": "synthetic"}]


@pytest.mark.parametrize("role", ["viewer", "laban_expert", "researcher", "admin"])
def test_every_role_may_export_glb_and_anonymous_users_may_not(client_for, role):
    take = synthetic_take(seconds=0.5)
    assert client_for(role).get(f"/api/takes/{take.pk}/export/?format=glb").status_code == 200
    url = f"/api/takes/export/?ids={take.pk}&format=glb"
    assert client_for(role).get(url).status_code == 200
    assert client_for(None).get(url).status_code == 401
    assert client_for(None).get(f"/api/takes/{take.pk}/export/?format=glb").status_code == 401


def test_a_marker_only_take_is_a_400_for_glb(researcher):
    take = marker_take()
    error = assert_error_shape(
        researcher.get(f"/api/takes/{take.pk}/export/", {"format": "glb"}), 400, "invalid"
    )
    assert "markers only" in error["message"] and "csv" in error["message"]
    skeleton = synthetic_take(seconds=0.5)
    many = researcher.get(f"/api/takes/export/?ids={skeleton.pk},{take.pk}")
    assert str(take.pk) in assert_error_shape(many, 400, "invalid")["message"]


def test_an_unknown_format_names_glb_among_the_choices(researcher):
    take = synthetic_take(seconds=0.5)
    error = assert_error_shape(
        researcher.get(f"/api/takes/{take.pk}/export/", {"format": "fbx"}), 400, "invalid"
    )
    assert error["fields"] == {"format": ["bvh, csv, glb or c3d"]}


def test_several_takes_on_one_rig_export_as_one_glb_with_an_animation_each(researcher):
    walk = synthetic_take("walk", 1.0)
    wave = synthetic_take("wave", 2.0, fps=24.0)
    response = researcher.get(f"/api/takes/export/?ids={wave.pk},{walk.pk}&format=glb")
    assert response.status_code == 200
    assert response["Content-Disposition"] == (
        f'attachment; filename="takes-{wave.pk}-{walk.pk}.glb"'
    )
    doc, _ = parse_glb(response.content)
    assert [(a["name"], a["extras"]) for a in doc["animations"]] == [
        ("synthetic wave", {"fps": 24.0, "frames": 48}),
        ("synthetic walk", {"fps": 30.0, "frames": 30}),
    ]
    assert [t["id"] for t in doc["asset"]["extras"]["takes"]] == [wave.pk, walk.pk]


def test_takes_on_different_rigs_are_a_400_naming_the_rig(researcher):
    walk = synthetic_take("walk", 1.0)
    bandai = real_take("bandai-walk")
    error = assert_error_shape(
        researcher.get(f"/api/takes/export/?ids={walk.pk},{bandai.pk}"), 400, "invalid"
    )
    assert "different rig" in error["message"] and "ids" in error["fields"]


def test_takes_in_different_units_are_a_400(researcher):
    a = synthetic_take("walk", 1.0)
    b = synthetic_take("wave", 1.0)
    Take.objects.filter(pk=b.pk).update(provenance={"units": "mm"})
    error = assert_error_shape(researcher.get(f"/api/takes/export/?ids={a.pk},{b.pk}"), 400)
    assert "units" in error["message"]


@pytest.mark.parametrize(
    "query, field",
    [
        ("", "ids"),
        ("ids=", "ids"),
        ("ids=1,x", "ids"),
        ("ids=0", "ids"),
        ("ids=" + ",".join(str(i) for i in range(1, 22)), "ids"),
        ("ids=1&format=bvh", "format"),
    ],
)
def test_bad_ids_or_format_for_several_takes_are_a_400_naming_the_parameter(
    researcher, query, field
):
    error = assert_error_shape(researcher.get(f"/api/takes/export/?{query}"), 400)
    assert field in error["fields"]


def test_an_id_nobody_may_see_is_a_404_naming_it(researcher, client_for):
    take = synthetic_take(seconds=0.5)
    error = assert_error_shape(
        researcher.get(f"/api/takes/export/?ids={take.pk},987654"), 404, "not_found"
    )
    assert "987654" in error["message"]
    # Survey clips stay blind to whoever is not a researcher: not exportable by id either.
    Take.objects.filter(pk=take.pk).update(labels={"survey": "1"})
    hidden = client_for("laban_expert").get(f"/api/takes/export/?ids={take.pk}")
    assert_error_shape(hidden, 404, "not_found")


def test_a_take_of_unknown_units_is_scaled_to_a_person_and_the_file_says_so(researcher):
    take = real_take("cmu-cgspeed")
    assert take.provenance.get("units") in (None, "unknown")
    response = researcher.get(f"/api/takes/{take.pk}/export/?format=glb")
    doc, _ = parse_glb(response.content)
    extras = doc["asset"]["extras"]
    assert extras["size"] == "fitted to 1.7 m (units unknown)"
    assert 0.03 < extras["metres_per_unit"] < 0.08  # about 27 units stand 1.7 m tall


# --------------------------------------------------------------- the validator and three.js


def node_check(path: Path) -> dict:
    """The Khronos validator's report and what three.js's GLTFLoader made of ``path``."""
    node = shutil.which("node")
    if node is None:
        skip_or_fail("node is not installed (Debian package nodejs)")
    for package in ("gltf-validator", "three"):
        if not (FRONTEND / "node_modules" / package).is_dir():
            skip_or_fail(f"frontend/node_modules/{package} is absent: run npm ci in frontend/")
    done = subprocess.run(
        [node, str(NODE_CHECK), str(path)],
        cwd=FRONTEND,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


CASES = ["synthetic", *REAL]


def case_take(case: str) -> Take:
    return synthetic_take() if case == "synthetic" else real_take(case)


@pytest.mark.parametrize("case", CASES)
def test_the_khronos_validator_finds_no_error_and_three_loads_every_joint_and_key(
    researcher, tmp_path, case
):
    take = case_take(case)
    motion = services.load_motion(take)
    path = download(researcher, f"/api/takes/{take.pk}/export/?format=glb", tmp_path)
    report = node_check(path)
    assert report["validator"]["errors"] == 0, report["validator"]["messages"]
    assert report["validator"]["warnings"] == 0, report["validator"]["messages"]
    (skinned,) = report["three"]["skinned"]
    assert skinned["bones"] == list(motion.skeleton.names)
    (clip,) = report["three"]["animations"]
    assert clip["name"] == take.name
    assert {t["keys"] for t in clip["tracks"]} == {take.frame_count}
    rotations = [t for t in clip["tracks"] if t["name"].endswith(".quaternion")]
    assert len(rotations) == motion.n_joints
    assert clip["duration"] == pytest.approx((take.frame_count - 1) / take.fps, rel=1e-5)


def test_the_validator_and_three_accept_a_multi_take_file(researcher, tmp_path):
    walk, wave = synthetic_take("walk", 1.0), synthetic_take("wave", 1.5)
    url = f"/api/takes/export/?ids={walk.pk},{wave.pk}&format=glb"
    report = node_check(download(researcher, url, tmp_path))
    assert report["validator"]["errors"] == 0, report["validator"]["messages"]
    clips = report["three"]["animations"]
    assert [c["name"] for c in clips] == ["synthetic walk", "synthetic wave"]
    assert [{t["keys"] for t in c["tracks"]} for c in clips] == [{30}, {45}]


# ------------------------------------------------------------------------------------ Blender


def blender_probe(path: Path, fps: float, frames: list[int], tmp_path: Path) -> dict:
    blender = shutil.which("blender")
    if blender is None:
        skip_or_fail("blender is not installed (Debian packages blender and python3-numpy)")
    out = tmp_path / "blender.json"
    done = subprocess.run(
        [blender, "-b", "--factory-startup", "--python", str(BLENDER_PROBE), "--",
         str(path), str(out), repr(fps), ",".join(map(str, frames))],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0 and out.is_file(), (done.stdout + done.stderr)[-3000:]
    return json.loads(out.read_text())


@pytest.mark.parametrize("case", CASES)
def test_blender_imports_an_armature_with_the_takes_frames_and_joint_positions(
    researcher, tmp_path, case
):
    take = case_take(case)
    motion, fk, _ = take_metres(take)
    path = download(researcher, f"/api/takes/{take.pk}/export/?format=glb", tmp_path)
    T = take.frame_count
    sampled = sorted({0, T // 3, T // 2, T - 1})
    report = blender_probe(path, take.fps, sampled, tmp_path)
    assert report["bones"] == list(motion.skeleton.names)
    (action,) = report["actions"]
    first, last = action["frame_range"]
    assert round(last - first) + 1 == T and action["key_frames"] == T
    for f in sampled:
        heads = action["positions"][str(f)]
        got = np.array([heads[name] for name in motion.skeleton.names])
        error = np.linalg.norm(got - fk[f], axis=-1).max()
        assert error < 1e-3, (f, error)  # metres: within 1 mm


def test_blender_imports_each_take_of_a_multi_take_file_as_its_own_action(researcher, tmp_path):
    walk, wave = synthetic_take("walk", 1.0), synthetic_take("wave", 2.0)
    url = f"/api/takes/export/?ids={walk.pk},{wave.pk}"
    report = blender_probe(download(researcher, url, tmp_path), 30.0, [0, 29], tmp_path)
    ranges = {a["name"].split("_")[0]: a for a in report["actions"]}
    assert set(ranges) == {"synthetic walk", "synthetic wave"}
    assert ranges["synthetic walk"]["key_frames"] == 30
    assert ranges["synthetic wave"]["key_frames"] == 60
    for take in (walk, wave):
        _, fk, _ = take_metres(take)
        heads = ranges[take.name]["positions"]["29"]
        got = np.array([heads[n] for n in services.load_motion(take).skeleton.names])
        assert np.linalg.norm(got - fk[29], axis=-1).max() < 1e-3
