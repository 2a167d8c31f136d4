"""Deformable-spine jobs (spine_train, spine_reconstruct, spine_exaggerate) and the spine API.

The job bodies run for real in this process (the broker path is covered by tests/integration),
on SYNTHETIC CMU-named rigs from :mod:`tests.jobs.spine_fixtures` and, when the shared data
is there, on a real CMU C3D capture.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from learning import services as job_services
from learning.models import Job, TrainedModel
from motionlab import io as mio
from motionlab import synthetic
from motionlab.kinematics import forward_kinematics, motion_world_positions
from motionlab.spine import pipeline
from motions import frames as emsf
from motions import services as motion_services
from motions import storage
from motions.models import Take
from tests.backend.conftest import assert_error_shape, make_user
from tests.conftest import data_files, skip_or_fail

from .spine_fixtures import make_deformable_take, make_rigid_cmu_take, run_job_now

pytestmark = pytest.mark.django_db

SPINE_KEYS = {
    "take", "rigid_take", "model", "frame_time", "frame_count", "c", "variant", "neutral_c",
    "points", "positions", "segments", "length_ratios", "angles", "ranges",
}  # fmt: skip
REQUIRED_LEARNERS = {"final", "global_pca", "nearest_neighbour", "ridge", "mean"}


def humanoid_take() -> Take:
    """SYNTHETIC 20-joint figure: no known rig, so no 17-joint mapping and no spine."""
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("walk", seconds=1.0),
        meta=motion_services.TakeMeta(name="synthetic humanoid"),
        source=Take.Source.SYNTHETIC,
    )


def widths(ranges: list[list[float]]) -> np.ndarray:
    r = np.asarray(ranges)
    return r[:, 1] - r[:, 0]


def post(client, job_type: str, params: dict):
    return client.post("/api/jobs/", {"type": job_type, "params": params}, format="json")


def run(job_id: int) -> Job:
    from jobs.tasks import run_job

    run_job(job_id)
    return Job.objects.get(pk=job_id)


# ---------------------------------------------------------------------------- the spine endpoint


def test_the_spine_endpoint_returns_the_contract_shape(researcher):
    take = make_deformable_take()
    body = researcher.get(f"/api/takes/{take.pk}/spine/").json()
    assert set(body) == SPINE_KEYS
    T, K = body["frame_count"], len(body["points"]["names"])
    S = len(body["segments"])
    assert body["take"] == take.pk and body["model"] is None
    assert body["rigid_take"] == take.source_takes.get().pk
    assert body["neutral_c"] == 0.5 and body["c"] == 0.5 and body["variant"] == "stable"
    assert body["points"]["parents"][0] == -1 and len(body["points"]["parents"]) == K
    assert S == K - 1 and body["segments"][0] == "Hips-Spine"
    assert np.asarray(body["positions"]).shape == (T, K, 3)
    assert np.asarray(body["length_ratios"]).shape == (T, S)
    assert np.asarray(body["angles"]).shape == (T, S)
    assert np.asarray(body["ranges"]["length_ratios"]).shape == (S, 2)
    assert np.asarray(body["ranges"]["angles"]).shape == (S, 2)
    assert body["frame_time"] == pytest.approx(1 / 60)


def test_spine_positions_are_the_deformable_takes_own_frames(researcher):
    take = make_deformable_take()
    body = researcher.get(f"/api/takes/{take.pk}/spine/").json()
    meta, pos = emsf.decode(
        b"".join(researcher.get(f"/api/takes/{take.pk}/frames/").streaming_content)
    )
    names = body["points"]["names"]
    idx = [0] + [meta["names"].index(f"SPINE_{n}") for n in names[1:]]
    assert_allclose(np.asarray(body["positions"]), pos[:, idx], atol=1e-3)  # float32 stream


def test_query_c_exaggerates_on_the_fly_and_widens_monotonically(researcher):
    take = make_deformable_take()
    url = f"/api/takes/{take.pk}/spine/"
    neutral = researcher.get(url).json()
    prev_l, prev_a = widths(neutral["ranges"]["length_ratios"]), widths(neutral["ranges"]["angles"])
    for c in (0.75, 1.0, 1.5):
        body = researcher.get(url, {"c": c}).json()
        assert body["c"] == c
        wl, wa = widths(body["ranges"]["length_ratios"]), widths(body["ranges"]["angles"])
        moving = prev_l > 1e-9  # the neck segments of the rig do not stretch
        assert np.all(wl[moving] > prev_l[moving]) and np.all(wa >= prev_a - 1e-12)
        assert wa.sum() > prev_a.sum()
        prev_l, prev_a = wl, wa
    back = researcher.get(url, {"c": 0.5}).json()
    assert_allclose(back["positions"], neutral["positions"], atol=1e-6)
    rec = researcher.get(url, {"c": 1.0, "variant": "recursion"}).json()
    assert rec["variant"] == "recursion" and rec["positions"] != neutral["positions"]


@pytest.mark.parametrize(
    "query", [{"c": "abc"}, {"c": "nan"}, {"c": "inf"}, {"c": "10"}, {"variant": "bouncy"}]
)
def test_a_bad_knob_is_a_400_in_the_error_shape(researcher, query):
    take = make_deformable_take()
    err = assert_error_shape(researcher.get(f"/api/takes/{take.pk}/spine/", query), 400)
    assert set(err["fields"]) <= {"c", "variant"} and err["fields"]


def test_a_take_without_spine_data_is_a_404_in_the_error_shape(researcher):
    rigid = make_rigid_cmu_take()
    assert_error_shape(researcher.get(f"/api/takes/{rigid.pk}/spine/"), 404, "not_found")
    assert_error_shape(researcher.get("/api/takes/987654/spine/"), 404, "not_found")


def test_every_role_reads_the_spine_and_nobody_else(client_for, users):
    take = make_deformable_take()
    url = f"/api/takes/{take.pk}/spine/"
    for role in ("viewer", "laban_expert", "researcher", "admin"):
        assert client_for(role).get(url).status_code == 200, role
    assert_error_shape(client_for(None).get(url), 401)
    from rest_framework.test import APIClient

    nobody = APIClient()
    nobody.force_authenticate(make_user(None, "no-role"))
    assert_error_shape(nobody.get(url), 403)
    assert client_for("viewer").post(url, {}).status_code in (403, 405)


# ---------------------------------------------------------------------------- spine_exaggerate


def test_spine_exaggerate_makes_a_generated_take_with_spine_data(researcher):
    source = make_rigid_cmu_take()
    r = post(researcher, "spine_exaggerate", {"take": source.pk, "c": 1.0})
    assert r.status_code == 202, r.json()
    job = run(r.json()["job"])
    assert job.state == "succeeded", job.error
    res = job.result
    assert set(res) == {
        "take", "source_take", "c", "variant", "limbs", "limb_weights", "ranges", "segments", "rig"
    }  # fmt: skip
    assert (
        len(res["segments"])
        == len(res["ranges"]["angles"])
        == len(res["ranges"]["input"]["angles"])
    )
    assert res["source_take"] == source.pk and res["c"] == 1.0 and res["variant"] == "stable"
    assert {"length_ratios", "angles", "input"} <= set(res["ranges"])
    assert widths(res["ranges"]["angles"]).sum() > widths(res["ranges"]["input"]["angles"]).sum()
    new = Take.objects.get(pk=res["take"])
    assert new.source == Take.Source.GENERATED and new.source_job_id == job.pk
    assert new.provenance["c"] == 1.0 and new.provenance["rigid_take"] == source.pk
    assert storage.media_path(f"{new.data_path}/spine.npz").is_file()
    assert researcher.get(f"/api/takes/{new.pk}/spine/").json()["c"] == 1.0
    # Every segment's length ratio is plotted, the input dashed in the same colour beside it.
    plot = researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"][0]
    names = [s["name"] for s in plot["series"]]
    assert len(names) == 2 * len(res["segments"])
    assert {n.rsplit(" ", 1)[0] for n in names} == set(res["segments"])
    for inp, out in zip(plot["series"][::2], plot["series"][1::2], strict=True):
        assert inp["name"].endswith(" input") and inp["dash"] and not out.get("dash")
        assert inp["color"] == out["color"]


def test_a_generated_take_keeps_its_sources_length_unit(researcher):
    """The demo's rigid take is in cm; its deformable take was 'unknown', so the viewer drew it
    100 times larger than the rigid one beside it."""
    source = make_rigid_cmu_take()
    Take.objects.filter(pk=source.pk).update(provenance={"units": "cm"})
    job = run_job_now("spine_exaggerate", {"take": source.pk, "c": 1.0})
    assert job.state == "succeeded", job.error
    new = Take.objects.get(pk=job.result["take"])
    assert new.provenance["units"] == "cm"
    meta, _ = emsf.decode(
        b"".join(researcher.get(f"/api/takes/{new.pk}/frames/").streaming_content)
    )
    assert meta["units"] == "cm"
    other = make_rigid_cmu_take(seed=1)
    assert motion_services.inherited_units([source, other]) == {}  # one knows, one does not
    Take.objects.filter(pk=other.pk).update(provenance={"units": "m"})
    other.refresh_from_db()
    source.refresh_from_db()
    assert motion_services.inherited_units([source, other]) == {}  # they disagree
    assert motion_services.inherited_units([source, source]) == {"units": "cm"}


def test_the_neutral_knob_reproduces_the_input_take(researcher):
    first = make_deformable_take(c=0.5)
    job = run_job_now("spine_exaggerate", {"take": first.pk, "c": 0.5})
    assert job.state == "succeeded", job.error
    second = Take.objects.get(pk=job.result["take"])
    a = researcher.get(f"/api/takes/{first.pk}/spine/").json()
    b = researcher.get(f"/api/takes/{second.pk}/spine/").json()
    assert_allclose(b["positions"], a["positions"], atol=1e-6)
    assert_allclose(b["length_ratios"], a["length_ratios"], atol=1e-6)
    ma, mb = (motion_services.load_motion(t) for t in (first, second))
    assert_allclose(motion_world_positions(mb), motion_world_positions(ma), atol=1e-6)
    for variant in ("recursion", "stable"):
        done = run_job_now("spine_exaggerate", {"take": first.pk, "c": 0.5, "variant": variant})
        m = motion_services.load_motion(Take.objects.get(pk=done.result["take"]))
        assert_allclose(motion_world_positions(m), motion_world_positions(ma), atol=1e-6)


def test_generated_takes_export_as_bvh_with_six_channels_on_the_spine_and_reimport(researcher):
    take = make_deformable_take(c=1.0)
    r = researcher.get(f"/api/takes/{take.pk}/export/", {"format": "bvh"})
    assert r.status_code == 200
    text = r.content.decode()
    back = mio.read_bvh(text.encode())
    assert "SPINE_Spine1" in back.skeleton.names
    j = back.skeleton.index("SPINE_Spine1")
    assert len(back.skeleton.channels[j]) == 6
    original = motion_services.load_motion(take)
    order = [back.skeleton.names.index(n) for n in original.skeleton.names]
    assert_allclose(
        motion_world_positions(back)[:, order], motion_world_positions(original), atol=1e-3
    )
    again = motion_services.import_motion_bytes(
        data=text.encode(), filename="deformable.bvh", meta=motion_services.TakeMeta()
    )
    assert again.frame_count == take.frame_count


def real_c3d(name: str, performer: str) -> Take:
    path = data_files(name)
    if not path:
        skip_or_fail(f"shared CMU C3D capture {name} not found under MOTION_DATA_DIR")
    return motion_services.import_motion_path(
        path=path[0], meta=motion_services.TakeMeta(performer=performer)
    )


@pytest.mark.data
def test_spine_train_on_real_c3d_captures_of_two_subjects(researcher):
    train = real_c3d("cmu-mocap-c3d-extra/85_02.c3d", "cmu-85")
    test = real_c3d("cmu-mocap-c3d-extra/cmu_02_05.c3d", "cmu-02")
    job = run_job_now(
        "spine_train",
        {"takes": [train.pk], "test_takes": [test.pk], "step": 8, "tables": False},
    )
    assert job.state == "succeeded", job.error
    m = job.result["metrics"]
    assert set(m["test_mse"]) >= REQUIRED_LEARNERS and m["selected"] in m["test_mse"]
    assert m["frames"]["train"] == -(-train.frame_count // 8)
    filt = m["filter"]
    assert filt["ukf"]["jitter"] <= filt["none"]["jitter"]
    assert filt["smoother"]["mse"] <= filt["none"]["mse"] * 1.03
    assert all(np.isfinite(v) for v in m["test_mse"].values())
    # The model puts its spine into the held-out C3D take (rigid body fitted to its markers).
    rec = run_job_now("spine_reconstruct", {"model": job.result["model"], "take": test.pk})
    assert rec.state == "succeeded", rec.error
    assert rec.result["frames"] == test.frame_count
    body = researcher.get(f"/api/takes/{rec.result['take']}/spine/").json()
    assert body["points"]["names"][:3] == ["pelvis", "T10", "C7"]


@pytest.mark.data
def test_spine_train_with_mirrored_copies_trains_on_them_and_tests_on_captures(researcher):
    train = real_c3d("cmu-mocap-c3d-extra/85_02.c3d", "cmu-85")
    test = real_c3d("cmu-mocap-c3d-extra/cmu_02_05.c3d", "cmu-02")
    params = {"takes": [train.pk], "test_takes": [test.pk], "step": 8, "tables": False}
    plain = run_job_now("spine_train", params)
    job = run_job_now("spine_train", {**params, "mirror": True})
    assert plain.state == job.state == "succeeded", (plain.error, job.error)
    frames = job.result["metrics"]["frames"]
    assert frames["train"] == frames["train_mirrored"] == -(-train.frame_count // 8)
    assert plain.result["metrics"]["frames"]["train_mirrored"] == 0
    assert TrainedModel.objects.get(pk=job.result["model"]).params["mirror"] is True
    # The copies change what every learner is fitted on, never the test takes or their count.
    a, b = plain.result["metrics"]["test_mse"], job.result["metrics"]["test_mse"]
    assert set(a) == set(b) and a["ridge"] != b["ridge"]
    assert job.result["metrics"]["frames"]["test"] == plain.result["metrics"]["frames"]["test"]


@pytest.mark.data
def test_spine_exaggerate_on_a_real_c3d_take_widens_ranges_with_c(researcher):
    src = real_c3d("cmu-mocap-c3d-extra/cmu_02_05.c3d", "cmu-02")
    assert src.kind == Take.Kind.MARKERS
    job = run_job_now("spine_exaggerate", {"take": src.pk, "c": 0.5})
    assert job.state == "succeeded", job.error
    assert Take.objects.get(pk=job.result["take"]).provenance["units"] == "m"  # the rigid fit's
    url = f"/api/takes/{job.result['take']}/spine/"
    neutral = researcher.get(url).json()
    prev = None
    for c in (0.5, 0.75, 1.0, 1.5, 2.0):
        body = researcher.get(url, {"c": c, "variant": "stable"}).json()
        axes = np.asarray(body["ranges"]["axis_angles"])  # (segments, 3, [min, max])
        assert axes.shape == (len(body["segments"]), 3, 2)
        w = np.concatenate(
            [
                widths(body["ranges"]["length_ratios"]),
                widths(body["ranges"]["angles"]),
                (axes[..., 1] - axes[..., 0]).ravel(),
            ]
        )
        if prev is not None:
            # A segment between two points bends about two axes; it has no twist (its y).
            moving = prev > 1e-9
            assert moving.sum() == moving.size - len(body["segments"])
            assert np.all(w[moving] > prev[moving]), c  # every ratio, angle and axis, strictly
        prev = w
    # The literal 8.3 recursion is neutral at 1/2 too, but on real 120 Hz data it only adds a
    # fraction of one frame's change, so its ranges are not monotone per segment (see
    # motionlab.spine.exaggeration); that is why "stable" is the default.
    rec = researcher.get(url, {"c": 0.5, "variant": "recursion"}).json()
    assert_allclose(rec["positions"], neutral["positions"], atol=1e-6)


# ---------------------------------------------------------------------------- validation


def test_bad_spine_params_are_400_and_create_no_job(researcher):
    a, b = make_rigid_cmu_take(seed=1), make_rigid_cmu_take(seed=2)
    plain = humanoid_take()
    other = TrainedModel.objects.create(algorithm="intensity", artifact_path="models/x.json")
    cases = [
        ("spine_train", {"takes": [a.pk, 99999], "test_takes": [b.pk]}, "does not exist"),
        ("spine_train", {"takes": [a.pk, plain.pk], "test_takes": [b.pk]}, "no deformable spine"),
        ("spine_train", {"takes": [a.pk, b.pk], "test_takes": [b.pk]}, "also training takes"),
        ("spine_train", {"takes": [a.pk], "test_takes": [b.pk], "algorithm": "magic"}, "algorithm"),
        (
            "spine_train",
            {"takes": [a.pk], "test_takes": [b.pk], "algorithm": "ridge", "params": {"k": 1}},
            "no parameters",
        ),
        (
            "spine_train",
            {
                "takes": [a.pk],
                "test_takes": [b.pk],
                "algorithm": "ridge",
                "params": {"alpha": "lots"},
            },
            "alpha must be a number",
        ),
        ("spine_train", {"takes": [a.pk], "test_takes": [b.pk], "stepp": 2}, "no parameter"),
        ("spine_train", {"takes": [], "test_takes": [b.pk]}, "takes"),
        ("spine_train", {"takes": [a.pk], "test_takes": [b.pk], "mirror": True}, "C3D captures"),
        ("spine_train", {"takes": [a.pk], "test_takes": [b.pk], "mirror": "sometimes"}, "mirror"),
        ("spine_reconstruct", {"model": other.pk, "take": a.pk}, "not a spine model"),
        ("spine_reconstruct", {"model": 424242, "take": a.pk}, "not a spine model"),
        ("spine_exaggerate", {"take": a.pk, "c": "nan"}, "valid number"),
        ("spine_exaggerate", {"take": a.pk, "c": 99}, "within"),
        ("spine_exaggerate", {"take": a.pk, "c": "x"}, "c"),
        ("spine_exaggerate", {"take": a.pk, "c": 1.0, "variant": "wobbly"}, "variant"),
        ("spine_exaggerate", {"take": plain.pk, "c": 1.0}, "no deformable spine"),
        ("spine_exaggerate", {"take": 31337, "c": 1.0}, "does not exist"),
    ]
    for job_type, params, text in cases:
        err = assert_error_shape(post(researcher, job_type, params), 400)
        assert text in str(err["fields"]), (job_type, params, err)
    assert not Job.objects.exists()


def test_reconstruct_refuses_a_skeleton_that_does_not_map_to_17_joints(researcher, spine_model):
    err = assert_error_shape(
        post(
            researcher, "spine_reconstruct", {"model": spine_model.pk, "take": humanoid_take().pk}
        ),
        400,
    )
    assert "17 standard joints" in str(err["fields"])
    assert not Job.objects.filter(type="spine_reconstruct").exists()


# ---------------------------------------------------------------------------- train and reconstruct


@pytest.fixture
def spine_model(researcher) -> TrainedModel:
    train = [make_rigid_cmu_take(seconds=3.0, seed=s, style=1.0 + 0.2 * s) for s in range(3)]
    test = make_rigid_cmu_take(seconds=3.0, seed=7, style=1.1)
    r = post(
        researcher,
        "spine_train",
        {"takes": [t.pk for t in train], "test_takes": [test.pk], "step": 3},
    )
    assert r.status_code == 202, r.json()
    job = run(r.json()["job"])
    assert job.state == "succeeded", job.error
    assert set(job.result) == {"model", "metrics"}
    model = TrainedModel.objects.get(pk=job.result["model"])
    model.job_result = job.result  # type: ignore[attr-defined]
    return model


def test_spine_train_reports_the_metrics_contract_and_stores_a_safe_model(researcher, spine_model):
    metrics = spine_model.job_result["metrics"]
    for key in ("train_mse", "test_mse", "selected", "jitter", "units", "tables"):
        assert key in metrics, key
    assert set(metrics["test_mse"]) >= REQUIRED_LEARNERS
    assert set(metrics["train_mse"]) >= REQUIRED_LEARNERS
    assert set(metrics["jitter"]) == set(metrics["test_mse"])
    assert all(set(v) == {"none", "ukf"} for v in metrics["jitter"].values())
    assert metrics["selected"] in metrics["test_mse"]
    cv = metrics["cv"]
    assert metrics["selected"] == min(cv, key=lambda k: cv[k]["cv_mse_cm2"])
    assert "cm²" in metrics["units"]
    assert {"8.1/8.2 PCA", "8.3 k-means", "8.4 local linear PCA", "8.3 final"} <= set(
        metrics["tables"]
    )
    assert all(v >= 0 for v in metrics["test_mse"].values())
    # A learner that reads the body beats predicting the mean on these takes.
    assert metrics["test_mse"][metrics["selected"]] < metrics["test_mse"]["mean"]
    assert (
        spine_model.algorithm == "spine" and spine_model.metrics["selected"] == metrics["selected"]
    )
    assert spine_model.training_takes.count() == 3
    art = job_services.load_model_artifact(spine_model)
    assert art["kind"] == "SpineModel" and art["arrays"].endswith(".npz")
    with np.load(storage.media_path(art["arrays"]), allow_pickle=False) as z:
        assert z.files  # plain arrays only; loading with allow_pickle=False succeeds
    plots = researcher.get(f"/api/jobs/{spine_model.job_id}/plots/").json()["plots"]
    assert {"spine-errors", "length-ratios"} <= {p["id"] for p in plots}
    # The errors' unit is the one these takes give, on the axis too (short enough to read).
    # (synthetic takes without an inferred unit: test_spine_errors_are_labelled_... maps units)
    assert metrics["error_units"] == "take units² x 10⁴"
    errors = next(p for p in plots if p["id"] == "spine-errors")
    assert metrics["error_units"] in errors["y_label"] and len(errors["y_label"]) <= 40
    # True and reconstructed curves share a colour per segment; the true ones are dashed.
    ratios = next(p for p in plots if p["id"] == "length-ratios")["series"]
    assert {s["name"].endswith(" true") for s in ratios} == {True, False}
    assert all(bool(s.get("dash")) == s["name"].endswith(" true") for s in ratios)


def test_spine_reconstruct_puts_a_learned_spine_into_a_rigid_take(researcher, spine_model):
    target = make_rigid_cmu_take(seconds=1.5, seed=11, style=0.9)
    for filt in ("ukf", "none"):
        r = post(
            researcher,
            "spine_reconstruct",
            {"model": spine_model.pk, "take": target.pk, "filter": filt},
        )
        assert r.status_code == 202, r.json()
        job = run(r.json()["job"])
        assert job.state == "succeeded", job.error
        res = job.result
        assert set(res) == {
            "take", "model", "source_take", "frames", "jitter", "jitter_pelvis_frame", "rig",
            "units",
        }  # fmt: skip
        assert "mm²/frame²" in res["units"]
        assert res["model"] == spine_model.pk and res["source_take"] == target.pk
        assert res["frames"] == target.frame_count
        assert {"none", "ukf", "smoother"} <= set(res["jitter"])
        assert res["jitter"]["ukf"] < res["jitter"]["none"]
        # In the pelvis frame only the spine's own shape counts: the filters act there.
        own = res["jitter_pelvis_frame"]
        assert set(own) == {"none", "ukf", "smoother"}
        assert own["smoother"] < own["ukf"] < own["none"]
        new = Take.objects.get(pk=res["take"])
        assert new.provenance["model"] == spine_model.pk and new.provenance["filter"] == filt
        body = researcher.get(f"/api/takes/{new.pk}/spine/").json()
        assert body["model"] == spine_model.pk and body["rigid_take"] == target.pk
        assert body["frame_count"] == target.frame_count
        assert body["points"]["names"] == ["Hips", "Spine", "Spine1", "Neck", "Neck1", "Head"]
    # The deformable take's body stays connected: it re-exports and its arms follow the spine.
    motion = motion_services.load_motion(new)
    back = mio.read_bvh(mio.write_bvh(motion).encode())
    assert back.n_frames == motion.n_frames
    # A deformable take is itself a 17-joint-mappable take: reconstruct again from it.
    again = run_job_now("spine_reconstruct", {"model": spine_model.pk, "take": new.pk})
    assert again.state == "succeeded", again.error


@pytest.mark.data
def test_reconstruct_works_on_a_bandai_bvh_take(researcher, spine_model):
    """Bandai Namco's joint frames run along its bones (pelvis X up), the training rig's are
    upright: the reconstructed spine still stands on the body, near its rigid trunk."""
    files = data_files("bandai-namco-motiondataset-1/data/*.bvh")
    if not files:
        skip_or_fail("shared Bandai Namco BVH files not found under MOTION_DATA_DIR")
    take = motion_services.import_motion_path(path=files[0], meta=motion_services.TakeMeta())
    job = run_job_now(
        "spine_reconstruct", {"model": spine_model.pk, "take": take.pk, "filter": "ukf"}
    )
    assert job.state == "succeeded", job.error
    assert job.result["frames"] == take.frame_count
    spine = np.asarray(
        researcher.get(f"/api/takes/{job.result['take']}/spine/").json()["positions"]
    )
    rigid = pipeline.to_standard(motion_services.load_motion(take))
    pos, _ = forward_kinematics(rigid.skeleton.parents, rigid.rotations, rigid.translations)
    top, trunk = spine[:, -1] - spine[:, 0], pos[:, 1] - pos[:, 0]
    cos = np.sum(top * trunk, -1) / np.linalg.norm(top, axis=-1) / np.linalg.norm(trunk, axis=-1)
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    # Measured on the bow take: median 20 degrees (the model learnt a synthetic walk, not a
    # bow); hung from the rig's own pelvis axes it was 89, the spine lying along the body.
    assert np.median(angle) < 30, (np.median(angle), angle.max())


def test_a_failed_job_keeps_its_error_and_earlier_results(researcher, monkeypatch):
    from tests.backend.conftest import media_files

    earlier = make_deformable_take()
    takes_before = set(Take.objects.values_list("pk", flat=True))
    files_before = set(media_files())
    real_write = storage.atomic_write

    def full_disk_for_spines(path, payload=None, chunks=None):
        if path.name == "spine.npz":
            raise OSError(28, "No space left on device")
        return real_write(path, payload, chunks)

    monkeypatch.setattr(storage, "atomic_write", full_disk_for_spines)
    job = run_job_now("spine_exaggerate", {"take": earlier.pk, "c": 1.2})
    assert job.state == "failed" and "No space left" in job.error
    assert set(Take.objects.values_list("pk", flat=True)) == takes_before
    left = {p for p in set(media_files()) - files_before if "/takes/" in str(p)}
    assert not left, left
    monkeypatch.undo()
    body = researcher.get(f"/api/takes/{earlier.pk}/spine/")
    assert body.status_code == 200 and body.json()["take"] == earlier.pk


def test_limbs_follow_the_knob_only_when_asked_and_the_neutral_knob_keeps_them(researcher):
    source = make_rigid_cmu_take(seconds=3.0)
    results = {}
    for c, limbs in ((0.5, True), (1.5, False), (1.5, True)):
        job = run_job_now("spine_exaggerate", {"take": source.pk, "c": c, "limbs": limbs})
        assert job.state == "succeeded", job.error
        results[(c, limbs)] = job.result
    w = results[(1.5, True)]["limb_weights"]
    assert set(w) >= {"LEFT_HUMERUS", "RIGHT_FEMUR"} and all(0.0 <= v <= 1.0 for v in w.values())
    assert max(w.values()) > 0.0 and results[(1.5, False)]["limb_weights"] == {}

    def world(key):
        take = Take.objects.get(pk=results[key]["take"])
        m = motion_services.load_motion(take)
        return m, motion_world_positions(m)

    plain_m, plain = world((1.5, False))
    _, limbs = world((1.5, True))
    _, neutral_limbs = world((0.5, True))
    names = plain_m.skeleton.names
    moved = {n: np.abs(limbs[:, i] - plain[:, i]).max() for i, n in enumerate(names)}
    assert max(moved.values()) > 1e-2  # the limbs that move with the spine moved more
    spine = [i for i, n in enumerate(plain_m.skeleton.names) if n.startswith("SPINE_")]
    assert_allclose(limbs[:, spine], plain[:, spine], atol=1e-9)  # the spine is the same
    rigid = motion_services.load_motion(source)
    body = run_job_now("spine_exaggerate", {"take": source.pk, "c": 0.5})
    m0 = motion_services.load_motion(Take.objects.get(pk=body.result["take"]))
    assert_allclose(neutral_limbs, motion_world_positions(m0), atol=1e-6)
    assert rigid.n_frames == m0.n_frames


def test_every_learner_survives_the_npz_artifact_round_trip():
    from .spine_fixtures import synthetic_cmu_motion

    takes = [
        pipeline.spine_take(synthetic_cmu_motion(1.5, 60, seed=s), subject=str(s)) for s in (1, 2)
    ]
    ds = __import__("motionlab.spine.representation", fromlist=["make_dataset"]).make_dataset(
        takes, step=2
    )
    for key, est in pipeline.learners_by_key(ds.layout).items():
        if key == "local_linear_pca":
            est.set_params(n_neighbors=20)
        est.fit(ds.X, ds.Y)
        model = pipeline.SpineModel(est, key, {}, ds.layout, takes[0].base, 1.0)
        spec, arrays = pipeline.save_model(model)
        import json

        spec = json.loads(json.dumps(spec))  # the JSON side really is JSON
        back = pipeline.load_model(
            spec, pipeline.arrays_from_bytes(pipeline.arrays_to_bytes(arrays))
        )
        assert_allclose(back.estimator.predict(ds.X), est.predict(ds.X), atol=1e-12, err_msg=key)
    with pytest.raises(ValueError, match="not allowed"):
        pipeline.load_model({**spec, "estimator": {"__estimator__": "os.system", "state": {}}}, {})
    with pytest.raises(ValueError, match="train it again"):
        pipeline.load_model({**spec, "format": "motionlab.spine/1"}, {})


def test_the_spine_rides_the_source_rig_when_asked(researcher, spine_model):
    """rig='source': the generated take is the source BVH's own skeleton (names, joint count,
    end sites), every joint keeps the source's world rotation, the thorax (CMU Spine1) and the
    head move exactly as the standard-rig version moves them away from the rigid body, the
    joints in between take a share of it, and the take exports and re-reads."""
    target = make_rigid_cmu_take(seconds=1.5, seed=11, style=0.9)
    source = motion_services.load_motion(target)
    out, ids = {}, {}
    for rig in ("standard", "source"):
        job = run_job_now("spine_reconstruct", {"model": spine_model.pk, "take": target.pk,
                                                "rig": rig})  # fmt: skip
        assert job.state == "succeeded", job.error
        assert job.result["rig"] == rig
        ids[rig] = job.result["take"]
        out[rig] = motion_services.load_motion(Take.objects.get(pk=ids[rig]))
    on_rig, std = out["source"], out["standard"]
    assert on_rig.skeleton.names == source.skeleton.names
    assert on_rig.skeleton.end_sites.shape == source.skeleton.end_sites.shape
    p_src, w_src = forward_kinematics(source.skeleton.parents, source.rotations,
                                      source.translations)  # fmt: skip
    p_new, w_new = forward_kinematics(on_rig.skeleton.parents, on_rig.rotations,
                                      on_rig.translations)  # fmt: skip
    assert pipeline.rot.distance(w_new, w_src).max() < 1e-6
    p_std, _ = forward_kinematics(std.skeleton.parents, std.rotations, std.translations)
    names = source.skeleton.names
    for joint, std_joint in (("Spine1", "THORAX"), ("Head", "HEAD")):
        # Where the standard-rig version puts them (not that version's move from the rigid
        # body added to the source's own bend: that counted the source's bend twice).
        at = p_new[:, names.index(joint)]
        assert_allclose(at, p_std[:, std.skeleton.index(std_joint)], atol=1e-3)  # float32
        assert np.abs(at - p_src[:, names.index(joint)]).max() > 1e-3  # the trunk does move
    # Legs and hips stay: only the trunk and what hangs from it moves.
    for joint in ("Hips", "LeftUpLeg", "RightFoot"):
        assert_allclose(p_new[:, names.index(joint)], p_src[:, names.index(joint)], atol=1e-3)
    spine_joints = [n for n, ch in zip(names, on_rig.skeleton.channels, strict=True)
                    if "Xposition" in ch]  # fmt: skip
    assert {"Hips", "Spine", "Spine1", "Neck", "Head"} <= set(spine_joints)
    back = mio.read_bvh(mio.write_bvh(on_rig).encode())
    assert back.skeleton.names == names
    bp, _ = forward_kinematics(back.skeleton.parents, back.rotations, back.translations)
    assert_allclose(bp, p_new, atol=1e-3)
    # The spine view still reads it, and an exaggeration of either take can ride the rig.
    assert researcher.get(f"/api/takes/{ids['source']}/spine/").status_code == 200
    job = run_job_now("spine_exaggerate", {"take": ids["standard"], "c": 1.0, "rig": "source"})
    assert job.state == "succeeded", job.error
    wider = motion_services.load_motion(Take.objects.get(pk=job.result["take"]))
    assert wider.skeleton.names == names
    p_wide, _ = forward_kinematics(wider.skeleton.parents, wider.rotations, wider.translations)
    spread = [np.ptp(np.linalg.norm(p[:, names.index("Spine1")] - p[:, 0], axis=-1))
              for p in (p_new, p_wide)]  # fmt: skip
    assert spread[1] > spread[0]  # c = 1 stretches the trunk more than the reconstruction


def test_the_neutral_knob_on_a_bvh_spine_returns_the_source_on_its_own_rig(researcher):
    """A CMU-named take's own spine exaggerated with c = 0.5 onto its own rig is the take."""
    take = make_rigid_cmu_take(seconds=1.0, seed=3, style=1.0)
    job = run_job_now("spine_exaggerate", {"take": take.pk, "c": 0.5, "rig": "source"})
    assert job.state == "succeeded", job.error
    out = motion_services.load_motion(Take.objects.get(pk=job.result["take"]))
    src = motion_services.load_motion(take)
    assert out.skeleton.names == src.skeleton.names
    assert_allclose(motion_world_positions(out), motion_world_positions(src), atol=1e-3)


def test_limbs_ride_the_own_rig_too(researcher):
    """limbs with rig "source": the take keeps its own joints, its trunk is the limb-free
    result's and its limbs swing as on the standard rig (the neutral knob is the take)."""
    take = make_rigid_cmu_take(seconds=2.0, seed=3, style=1.0)
    runs = {}
    for c, limbs in ((0.5, True), (1.5, False), (1.5, True)):
        job = run_job_now("spine_exaggerate", {"take": take.pk, "c": c, "rig": "source",
                                               "limbs": limbs})  # fmt: skip
        assert job.state == "succeeded", job.error
        assert job.result["rig"] == "source" and job.result["limbs"] is limbs
        runs[(c, limbs)] = motion_services.load_motion(Take.objects.get(pk=job.result["take"]))
    src = motion_services.load_motion(take)
    names = src.skeleton.names
    assert all(m.skeleton.names == names for m in runs.values())
    assert_allclose(motion_world_positions(runs[(0.5, True)]), motion_world_positions(src),
                    atol=1e-3)  # fmt: skip
    plain, limbs = (motion_world_positions(runs[(1.5, k)]) for k in (False, True))
    trunk = [names.index(n) for n in ("Spine1", "Head")]
    assert_allclose(limbs[:, trunk], plain[:, trunk], atol=1e-9)
    assert np.abs(limbs - plain).max() > 1e-2


def test_source_rig_refusals_are_400s(researcher, spine_model):
    take = make_deformable_take()
    r = post(researcher, "spine_reconstruct", {"model": spine_model.pk, "take": take.pk,
                                                "rig": "sideways"})  # fmt: skip
    assert "rig" in str(assert_error_shape(r, 400)["fields"])
    # A take already playing a spine on the standard rig has no rig of its own to carry one.
    target = make_rigid_cmu_take(seconds=1.0, seed=5, style=1.0)
    std = run_job_now("spine_reconstruct", {"model": spine_model.pk, "take": target.pk})
    r = post(researcher, "spine_reconstruct",
             {"model": spine_model.pk, "take": std.result["take"], "rig": "source"})  # fmt: skip
    assert "rigid take" in assert_error_shape(r, 400)["message"]


def test_spine_errors_are_labelled_in_the_unit_the_training_takes_give():
    from jobs.spine import error_units

    def take(kind: str, units: str | None = None) -> Take:
        return Take(kind=kind, provenance={"units": units} if units else {})

    c3d, bvh = Take.Kind.MARKERS, Take.Kind.SKELETON
    assert error_units([take(c3d), take(c3d)]) == "cm²"  # C3D rigid fits are in metres
    assert error_units([take(bvh, "m")]) == "cm²"
    assert error_units([take(bvh, "cm"), take(bvh, "cm")]) == "cm² x 10⁴"
    assert error_units([take(bvh)]) == "take units² x 10⁴"
    assert error_units([take(c3d), take(bvh, "cm")]) == "take units² x 10⁴"
