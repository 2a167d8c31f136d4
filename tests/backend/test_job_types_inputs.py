"""Eligibility: each job type states what its take inputs accept (GET /api/job-types/
``inputs``), each take lists what it has (``capabilities``), and the two agree with the
validation that refuses a take, because both come from ``motions.capabilities``.

All takes here are SYNTHETIC (made by motionlab.synthetic or random marker positions).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from django.db import connection
from django.test.utils import CaptureQueriesContext
from rest_framework import serializers

from learning.job_types import JOB_TYPES, take_requirements
from learning.models import Job
from motionlab import synthetic
from motionlab.spine import pipeline
from motionlab.spine.markersets import MARKER_SETS
from motions import services as motion_services
from motions.models import Take
from tests.backend.conftest import assert_error_shape
from tests.jobs.spine_fixtures import make_deformable_take, make_rigid_cmu_take

pytestmark = pytest.mark.django_db


class _Markers:
    """The shape motionlab.io.read_c3d returns (synthetic positions)."""

    rate = 100.0
    units = "mm"

    def __init__(self, labels: list[str]) -> None:
        self.labels = labels
        self.positions = np.random.default_rng(0).normal(size=(12, len(labels), 3))


def _markers_take(labels: list[str], name: str) -> Take:
    return motion_services.create_take_from_markers(
        markers=_Markers(labels), meta=motion_services.TakeMeta(name=name)
    )


def _motion_take(motion: Any, name: str) -> Take:
    return motion_services.create_take_from_motion(
        motion=motion, meta=motion_services.TakeMeta(name=name), source=Take.Source.SYNTHETIC
    )


@pytest.fixture
def zoo() -> dict[str, Take]:
    """One take of each situation a picker meets."""
    trunk = sorted(next(iter(MARKER_SETS.values())).markers)
    return {
        # A 20-joint figure of no known rig: no 17-joint mapping, no spine.
        "humanoid": _motion_take(synthetic.phrase("walk", seconds=1.0), "synthetic humanoid"),
        # The 17 standard joints (what a Bandai Namco take maps to): reconstructable, but its
        # one-joint spine is rigid, so it cannot train or be exaggerated.
        "rigid": _motion_take(pipeline.to_standard(synthetic.spine_rig(1.0)), "synthetic rigid"),
        # A CMU rig with a multi-joint spine: everything.
        "cmu": make_rigid_cmu_take(seconds=1.0),
        "trunk_markers": _markers_take(trunk, "synthetic trunk markers"),
        "two_markers": _markers_take(["A", "B"], "synthetic two markers"),
    }


def _inputs(client) -> dict[str, dict[str, Any]]:
    body = client.get("/api/job-types/").json()
    return {t["type"]: t["inputs"] for t in body["types"]}


def _eligible(take: dict[str, Any], needs: dict[str, list[str]]) -> bool:
    """The rule a picker applies to a take record (documented in the README)."""
    caps = set(take["capabilities"])
    return take["kind"] in needs["kind"] and all(r in caps for r in needs["requires"])


def test_job_types_state_the_takes_each_take_parameter_accepts(researcher):
    inputs = _inputs(researcher)
    assert inputs["spine_train"]["takes"] == {
        "kind": ["skeleton", "markers"],
        "requires": ["captured_spine"],
    }
    assert inputs["spine_train"]["test_takes"]["requires"] == ["captured_spine"]
    assert inputs["spine_reconstruct"]["take"]["requires"] == ["standard_joints"]
    assert inputs["spine_exaggerate"]["take"]["requires"] == ["deformable_spine"]
    assert inputs["interpolate"]["low_take"] == {"kind": ["skeleton"], "requires": []}
    assert inputs["intensity_train"]["high_takes"]["kind"] == ["skeleton"]
    # Non-take parameters have no entry; every take parameter has one.
    assert "c" not in inputs["spine_exaggerate"] and "model" not in inputs["spine_reconstruct"]
    types = {t["type"]: t for t in researcher.get("/api/job-types/").json()["types"]}
    for name, entry in types.items():
        take_fields = {f["name"] for f in entry["fields"] if f["kind"] in ("take", "takes")}
        assert take_fields == set(entry["inputs"]), name


def test_a_take_lists_its_capabilities(researcher, zoo):
    caps = {
        key: researcher.get(f"/api/takes/{t.pk}/").json()["capabilities"] for key, t in zoo.items()
    }
    assert caps["humanoid"] == ["skeleton"]
    assert caps["rigid"] == ["skeleton", "standard_joints"]
    assert caps["cmu"] == ["skeleton", "standard_joints", "captured_spine", "deformable_spine"]
    assert caps["trunk_markers"] == [
        "markers", "standard_joints", "captured_spine", "deformable_spine",
    ]  # fmt: skip
    assert caps["two_markers"] == ["markers"]


def test_the_picker_rule_and_the_validation_agree_for_every_take_input(researcher, zoo):
    """For each job type's take input and each take: eligible by ``capabilities`` exactly
    when the field that validates the input accepts it."""
    deformable = make_deformable_take()
    takes = {**zoo, "deformable": deformable}
    records = {k: researcher.get(f"/api/takes/{t.pk}/").json() for k, t in takes.items()}
    assert "spine_data" in records["deformable"]["capabilities"]
    inputs = _inputs(researcher)
    checked = 0
    for job_type, cls in JOB_TYPES.items():
        for name, field in cls().fields.items():
            needs = take_requirements(field)
            if needs is None:
                continue
            assert needs == inputs[job_type][name]
            one = field.child if isinstance(field, serializers.ListField) else field
            one = getattr(one, "child_relation", one)
            for key, take in takes.items():
                try:
                    one.run_validation(take.pk)
                    accepted = True
                except serializers.ValidationError:
                    accepted = False
                assert accepted == _eligible(records[key], needs), (job_type, name, key)
                checked += 1
    assert checked > 60


def test_spine_jobs_refuse_an_ineligible_take_with_the_reason_and_write_nothing(researcher, zoo):
    rigid, markers = zoo["rigid"], zoo["two_markers"]
    cases = [
        ("spine_exaggerate", {"take": rigid.pk, "c": 1.0}, "no deformable spine"),
        ("spine_train", {"takes": [rigid.pk], "test_takes": [zoo["cmu"].pk]}, "no deformable"),
        ("spine_exaggerate", {"take": markers.pk, "c": 1.0}, "no usable trunk markers"),
        ("interpolate", {"low_take": markers.pk, "high_take": rigid.pk}, "markers only"),
    ]
    for job_type, params, text in cases:
        response = researcher.post(
            "/api/jobs/", {"type": job_type, "params": params}, format="json"
        )
        err = assert_error_shape(response, 400)
        assert text in str(err["fields"]), (job_type, err)
    assert not Job.objects.exists()


def test_the_takes_list_computes_capabilities_without_a_query_per_take(researcher):
    def count() -> int:
        with CaptureQueriesContext(connection) as ctx:
            body = researcher.get("/api/takes/", {"page_size": 100}).json()
        assert all("capabilities" in t for t in body["results"])
        return len(ctx.captured_queries)

    for seed in range(2):
        make_rigid_cmu_take(seconds=0.5, seed=seed)
    count()  # the first request of a client also loads its session and user
    few = count()
    for seed in range(2, 8):
        make_rigid_cmu_take(seconds=0.5, seed=seed)
        _markers_take(["A", "B"], f"synthetic markers {seed}")
    assert count() == few
