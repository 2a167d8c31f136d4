"""The admin dashboard's data: counts, jobs, workers, surveys, agreement, models, storage."""

from __future__ import annotations

import pytest

from learning.models import Job, TrainedModel
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape

pytestmark = pytest.mark.django_db


def test_the_dashboard_counts_what_the_lab_has(researcher, client_for):
    for seconds in (2.0, 4.0):
        motion_services.create_take_from_motion(
            motion=synthetic.phrase("walk", seconds=seconds),
            meta=motion_services.TakeMeta(name="synthetic walk", performer="P"),
            source=Take.Source.SYNTHETIC,
        )
    Job.objects.create(type="positions", state="running", progress=0.4, message="half")
    Job.objects.create(type="positions", state="failed", error="boom\ntraceback...")
    body = researcher.get("/api/dashboard/").json()
    counts = body["counts"]
    assert counts["takes"] == 2 and counts["performers"] == 1
    assert counts["hours_of_motion"] == pytest.approx(6.0 / 3600, abs=1e-3)
    assert counts["hours_captured"] == 0.0  # synthetic motion is not captured
    assert counts["takes_by_source"] == {"synthetic": 2}
    assert [j["state"] for j in body["jobs"]["live"]] == ["running"]
    assert body["jobs"]["failed"][0]["error"] == "boom"  # first line only
    assert body["jobs"]["by_state"] == {"running": 1, "failed": 1}
    assert "reachable" in body["workers"]
    assert body["storage"]["media_bytes"] > 0
    assert_error_shape(client_for("viewer").get("/api/dashboard/"), 403)
    assert_error_shape(client_for("laban_expert").get("/api/dashboard/"), 403)


def test_the_model_registry_shows_per_learner_errors_for_the_learner_in_use(researcher):
    TrainedModel.objects.create(
        algorithm="spine", artifact_path="models/x.npz",
        metrics={
            "selected": "final", "test_mse": {"final": 25.5, "mean": 92.0},
            "jitter": {"final": {"none": 12.6}}, "tables": {"8.3 final": [{"clusters": 8}]},
            "cv_accuracy": 0.5,
        },
    )  # fmt: skip
    (row,) = researcher.get("/api/dashboard/").json()["models"]
    assert row["metrics"] == {"selected": "final", "test_mse": {"final": 25.5}, "cv_accuracy": 0.5}


def test_the_dashboard_page_is_for_researchers_and_admins(client, users):
    client.force_login(users["viewer"])
    assert client.get("/dashboard/").status_code == 403
    client.force_login(users["laban_expert"])
    page = client.get("/dashboard/")
    text = page.content.decode()
    # An expert has a role: the page says whom it is for and where to go, not "no role".
    assert page.status_code == 403
    assert "for researchers or admins" in text and "signed in as a Laban expert" in text
    assert 'href="/surveys/"' in text and "No role assigned" not in text
    client.force_login(users["researcher"])
    assert client.get("/dashboard/").status_code == 200


def test_agreement_shows_r_wg_where_alpha_is_undefined_as_the_annotate_page_does(researcher, take):
    """One span per expert: every frame holds the same values, so alpha is undefined; the
    annotate page showed r_wg (0.76) where the dashboard showed a dash."""
    from .conftest import expert_client

    for name, weight in (("ann", 0.4), ("bob", 0.0)):
        span = {"take": take.pk, "start_frame": 0, "end_frame": take.frame_count}
        assert (
            expert_client(name).post("/api/annotations/", {**span, "weight": weight}).status_code
            == 201
        )
    (row,) = researcher.get("/api/dashboard/").json()["agreement"]
    page = researcher.get(f"/api/takes/{take.pk}/agreement/").json()["segments"][0]["factors"]
    assert row["alpha"]["weight"] is None and page["weight"]["alpha"] is None
    assert (
        row["rwg"]["weight"] == pytest.approx(page["weight"]["rwg"]) == pytest.approx(1 - 0.08 * 3)
    )


def test_motion_captured_counts_captured_takes_only(researcher):
    """The tile says "Motion captured": synthetic and generated takes are not captures."""
    for seconds, source in ((3.0, Take.Source.CAPTURED), (5.0, Take.Source.SYNTHETIC)):
        motion_services.create_take_from_motion(
            motion=synthetic.phrase("walk", seconds=seconds),
            meta=motion_services.TakeMeta(name="walk"),
            source=source,
        )
    counts = researcher.get("/api/dashboard/").json()["counts"]
    assert counts["hours_captured"] == pytest.approx(3.0 / 3600, abs=1e-3)
    assert counts["hours_of_motion"] == pytest.approx(8.0 / 3600, abs=1e-3)
