"""Effort annotation: who may write, the [-1, 1] rules, blind panels, agreement, import/export."""

from __future__ import annotations

import json

import krippendorff
import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from rest_framework.test import APIClient
from statsmodels.stats.inter_rater import aggregate_raters, fleiss_kappa

from laban.models import EffortAnnotation, StateDrive
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape, make_user

pytestmark = pytest.mark.django_db


@pytest.fixture
def take(db) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0),
        meta=motion_services.TakeMeta(name="synthetic punch"),
        source=Take.Source.SYNTHETIC,
    )


def expert_client(name: str) -> APIClient:
    client = APIClient()
    client.force_authenticate(make_user("laban_expert", name))
    return client


def annotation(take: Take, **values) -> dict:
    return {
        "take": take.pk,
        "start_frame": 0,
        "end_frame": 10,
        "body_region": "whole_body",
        **values,
    }


def test_an_expert_annotates_a_span_with_signed_effort_values(take):
    client = expert_client("ann")
    response = client.post(
        "/api/annotations/",
        annotation(
            take,
            space=0.5,
            weight=-1.0,
            time=1.0,
            flow=0.0,
            state_drive="action",
            confidence=0.8,
            comment="punchy",
        ),
    )
    assert response.status_code == 201, response.json()
    body = response.json()
    assert body["annotator"] == "ann" and body["weight"] == -1.0 and body["state_drive"] == "action"


@pytest.mark.parametrize("role", ["viewer", "researcher"])
def test_only_laban_experts_annotate(role, take, client_for):
    response = client_for(role).post("/api/annotations/", annotation(take, space=0.2))
    assert_error_shape(response, 403)
    assert not EffortAnnotation.objects.exists()


@pytest.mark.parametrize(
    "bad",
    [
        {"space": 1.5},
        {"time": -1.01},
        {"confidence": 2},
        {"start_frame": 50, "end_frame": 999},
        {"start_frame": 5, "end_frame": 5},
        {"state_drive": "sleepy"},
        {"body_region": "tail"},
    ],
)
def test_bad_values_are_refused_and_change_nothing(bad, take):
    response = expert_client("ann").post("/api/annotations/", annotation(take, **bad))
    assert_error_shape(response, 400)
    assert not EffortAnnotation.objects.exists()


def test_the_database_itself_refuses_values_outside_the_unit_range(take):
    from django.db import IntegrityError, transaction

    user = make_user("laban_expert", "raw")
    with pytest.raises(IntegrityError), transaction.atomic():
        EffortAnnotation.objects.create(
            annotator=user, take=take, start_frame=0, end_frame=5, weight=3.0
        )


def test_experts_edit_and_delete_only_their_own(take):
    ann, bob = expert_client("ann"), expert_client("bob")
    aid = ann.post("/api/annotations/", annotation(take, space=0.1)).json()["id"]
    assert ann.patch(f"/api/annotations/{aid}/", {"space": -0.4}).json()["space"] == -0.4
    assert_error_shape(bob.patch(f"/api/annotations/{aid}/", {"space": 1.0}), 403)
    assert_error_shape(bob.delete(f"/api/annotations/{aid}/"), 403)
    assert_error_shape(ann.patch(f"/api/annotations/{aid}/", {"flow": 9}), 400)
    assert ann.delete(f"/api/annotations/{aid}/").status_code == 204


def test_an_open_panel_is_blind_until_it_closes(take, researcher):
    ann, bob = expert_client("ann"), expert_client("bob")
    panel = researcher.post(
        "/api/panels/", {"name": "p1", "takes": [take.pk], "experts": ["ann", "bob"]}
    )
    assert panel.status_code == 201, panel.json()
    ann.post("/api/annotations/", annotation(take, space=0.5))
    bob.post("/api/annotations/", annotation(take, space=-0.5))
    seen_by_ann = ann.get("/api/annotations/", {"take": take.pk}).json()["results"]
    assert [a["annotator"] for a in seen_by_ann] == ["ann"]
    assert researcher.get("/api/annotations/", {"take": take.pk}).json()["count"] == 2
    assert researcher.post(f"/api/panels/{panel.json()['id']}/close/").status_code == 200
    assert ann.get("/api/annotations/", {"take": take.pk}).json()["count"] == 2


# Krippendorff (2011), "Computing Krippendorff's alpha-reliability": 4 coders, 12 units.
KRIPPENDORFF_EXAMPLE = [
    [1, 2, 3, 3, 2, 1, 4, 1, 2, None, None, None],
    [1, 2, 3, 3, 2, 2, 4, 1, 2, 5, None, 3],
    [None, 3, 3, 3, 2, 3, 4, 2, 2, 5, 1, None],
    [1, 2, 3, 3, 2, 4, 4, 1, 2, 5, 1, None],
]


def test_agreement_equals_the_reference_implementation_on_a_known_fixture(researcher):
    take = motion_services.create_take_from_motion(
        motion=synthetic.phrase("wave", seconds=12 / 30),  # 12 frames: one unit per frame
        meta=motion_services.TakeMeta(name="synthetic fixture"),
        source=Take.Source.SYNTHETIC,
    )
    states = StateDrive.values
    for c, row in enumerate(KRIPPENDORFF_EXAMPLE):
        user = make_user("laban_expert", f"coder{c}")
        for frame, v in enumerate(row):
            if v is not None:
                EffortAnnotation.objects.create(
                    annotator=user,
                    take=take,
                    start_frame=frame,
                    end_frame=frame + 1,
                    weight=(v - 3) / 2,  # affine map into [-1, 1]: interval alpha is invariant
                    state_drive=states[v - 1],
                )
    report = researcher.get(f"/api/takes/{take.pk}/agreement/").json()
    whole = report["segments"][0]
    data = np.array([[np.nan if v is None else v for v in row] for row in KRIPPENDORFF_EXAMPLE])
    reference = krippendorff.alpha(reliability_data=data, level_of_measurement="interval")
    assert whole["factors"]["weight"]["alpha"] == pytest.approx(reference, abs=1e-9)
    assert round(whole["factors"]["weight"]["alpha"], 3) == 0.849  # the published value
    nominal = krippendorff.alpha(reliability_data=data, level_of_measurement="nominal")
    assert whole["state_drive"]["alpha_nominal"] == pytest.approx(nominal, abs=1e-9)
    assert round(whole["state_drive"]["alpha_nominal"], 3) == 0.743
    complete = data[:, ~np.isnan(data).any(axis=0)].T.astype(int)
    table, _ = aggregate_raters(complete)
    assert whole["state_drive"]["fleiss_kappa"] == pytest.approx(fleiss_kappa(table), abs=1e-9)
    assert whole["factors"]["weight"]["annotators"] == 4


def test_agreement_reports_consensus_and_flags_disagreement(take, researcher):
    ann, bob = expert_client("ann"), expert_client("bob")
    ann.post("/api/annotations/", annotation(take, start_frame=0, end_frame=30, weight=0.8))
    bob.post("/api/annotations/", annotation(take, start_frame=0, end_frame=30, weight=0.6))
    bob.post("/api/annotations/", annotation(take, start_frame=30, end_frame=60, weight=-1.0))
    ann.post("/api/annotations/", annotation(take, start_frame=30, end_frame=60, weight=1.0))
    report = researcher.get(f"/api/takes/{take.pk}/agreement/").json()
    weight = report["segments"][0]["factors"]["weight"]
    assert weight["annotators"] == 2 and weight["mean"] == pytest.approx(0.35)
    flagged = [d for d in report["disagreements"] if d["factor"] == "weight"]
    assert flagged and flagged[0]["start_frame"] == 30 and flagged[0]["end_frame"] == 60


def test_annotations_export_and_import_as_csv_and_json(take, researcher):
    ann = expert_client("ann")
    ann.post("/api/annotations/", annotation(take, space=0.25, comment="a, b"))
    csv_text = researcher.get("/api/annotations/export/", {"format": "csv"}).content.decode()
    assert csv_text.splitlines()[0].startswith("id,take,annotator")
    rows = researcher.get("/api/annotations/export/").json()["annotations"]
    assert rows[0]["space"] == 0.25 and rows[0]["comment"] == "a, b"
    bob = expert_client("bob")
    response = bob.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("a.csv", csv_text.encode())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    assert EffortAnnotation.objects.filter(annotator__username="bob", space=0.25).count() == 1
    payload = json.dumps(rows).encode()
    response = bob.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("a.json", payload)},
        format="multipart",
    )
    assert response.status_code == 201


def test_a_bad_import_row_rejects_the_whole_file(take):
    bob = expert_client("bob")
    text = f"take,start_frame,end_frame,space\n{take.pk},0,10,0.5\n{take.pk},0,10,7\n"
    response = bob.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("bad.csv", text.encode())},
        format="multipart",
    )
    error = assert_error_shape(response, 400)
    assert "row 2" in error["message"]
    assert not EffortAnnotation.objects.exists()
