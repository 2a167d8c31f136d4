"""Effort annotation: who may write, the [-1, 1] rules, blind panels, agreement, import/export."""

from __future__ import annotations

import csv
import io
import json

import krippendorff
import numpy as np
import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from statsmodels.stats.inter_rater import aggregate_raters, fleiss_kappa

from laban.models import EffortAnnotation, StateDrive
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take

from .conftest import assert_error_shape, expert_client, make_user

pytestmark = pytest.mark.django_db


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


def test_a_closed_panels_agreement_stays_as_it_was(take, researcher):
    """?panel= reads only the panel's annotations: later work on the take leaves it alone."""
    ann, bob, cy = expert_client("ann"), expert_client("bob"), expert_client("cy")
    pid = researcher.post(
        "/api/panels/", {"name": "p1", "takes": [take.pk], "experts": ["ann", "bob"]}
    ).json()["id"]
    ann.post("/api/annotations/", annotation(take, space=0.5))
    bob.post("/api/annotations/", annotation(take, space=0.3))
    researcher.post(f"/api/panels/{pid}/close/")
    before = researcher.get(f"/api/takes/{take.pk}/agreement/", {"panel": pid}).json()
    cy.post("/api/annotations/", annotation(take, space=-1.0))  # not a member
    after = researcher.get(f"/api/takes/{take.pk}/agreement/", {"panel": pid}).json()
    everyone = researcher.get(f"/api/takes/{take.pk}/agreement/").json()
    assert after == before and after["panel"] == pid
    assert after["segments"][0]["factors"]["space"]["mean"] == pytest.approx(0.4)
    assert everyone["segments"][0]["factors"]["space"]["annotators"] == 3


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


def test_one_span_per_expert_gets_rwg_not_a_meaningless_alpha_and_poles_are_flagged(
    take, researcher
):
    """Three experts mark the same span once each (as in a quick panel): every frame holds the
    same three values, so alpha has nothing to compare (None, not the -0.5 it computes);
    rwg reads their agreement: Time (-0.7, -0.6, -0.6) near 1, Space (-0.3, -0.2, +0.5) low.
    Opposite poles (Space, Flow) are flagged over the whole span."""
    values = {
        "ann": {"time": -0.7, "space": -0.3, "flow": -0.2, "weight": 0.1},
        "bob": {"time": -0.6, "space": -0.2, "flow": -0.3, "weight": 0.1},
        "cy": {"time": -0.6, "space": 0.5, "flow": 0.8, "weight": 0.2},
    }
    for name, v in values.items():
        r = expert_client(name).post(
            "/api/annotations/", annotation(take, start_frame=21, end_frame=52, **v)
        )
        assert r.status_code == 201, r.json()
    report = researcher.get(f"/api/takes/{take.pk}/agreement/").json()
    whole = report["segments"][0]["factors"]
    for factor in ("time", "space", "flow", "weight"):
        assert whole[factor]["alpha"] is None
        got = [v[factor] for v in values.values()]
        assert whole[factor]["rwg"] == pytest.approx(1 - np.var(got, ddof=1) * 3)
    assert whole["time"]["rwg"] > 0.95 and whole["space"]["rwg"] < 0.5
    flagged = {d["factor"]: (d["start_frame"], d["end_frame"]) for d in report["disagreements"]}
    assert flagged == {"space": (21, 52), "flow": (21, 52)}


def test_annotations_export_and_import_as_csv_and_json(take, researcher):
    ann = expert_client("ann")
    ann.post("/api/annotations/", annotation(take, space=0.25, comment="a, b"))
    csv_text = researcher.get("/api/annotations/export/", {"format": "csv"}).content.decode()
    assert csv_text.splitlines()[0].startswith("id,take,annotator")
    rows = researcher.get("/api/annotations/export/").json()["annotations"]
    assert rows[0]["space"] == 0.25 and rows[0]["comment"] == "a, b"
    for fmt in ("csv", "json"):  # named after the take, not download.json
        one = researcher.get("/api/annotations/export/", {"format": fmt, "take": take.pk})
        assert (
            one["Content-Disposition"] == f'attachment; filename="annotations-take-{take.pk}.{fmt}"'
        )
    # The export names its annotator: an expert may not import ann's rows as their own; a
    # researcher loading a study's data credits them to ann.
    bob = expert_client("bob")
    response = bob.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("a.csv", csv_text.encode())},
        format="multipart",
    )
    assert response.status_code == 403, response.json()
    assert not EffortAnnotation.objects.filter(annotator__username="bob").exists()
    response = researcher.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("a.csv", csv_text.encode())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    # ann's own annotation is already stored: the row is reported, not stored twice.
    assert (response.json()["imported"], response.json()["duplicates"]) == (0, [1])
    assert EffortAnnotation.objects.filter(annotator__username="ann", space=0.25).count() == 1
    for row in rows:
        row["annotator"] = ""  # one's own rows, without a name: credited to the importer
    response = bob.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("a.json", json.dumps(rows).encode())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    assert EffortAnnotation.objects.filter(annotator__username="bob", space=0.25).count() == 1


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


def test_a_comment_that_a_spreadsheet_would_run_is_exported_as_text_and_imports_back(take):
    """Exported comments are typed by users: '=HYPERLINK(...)' came through as a formula."""
    ann = expert_client("ann")
    evil = '=HYPERLINK("http://example.invalid","x")'
    ann.post("/api/annotations/", annotation(take, space=0.25, comment=evil))
    text = ann.get("/api/annotations/export/", {"format": "csv"}).content.decode()
    row = next(csv.DictReader(io.StringIO(text)))
    assert row["comment"] == "'" + evil and row["space"] == "0.25"
    assert ann.get("/api/annotations/export/").json()["annotations"][0]["comment"] == evil
    EffortAnnotation.objects.all().delete()
    response = ann.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile("a.csv", text.encode())},
        format="multipart",
    )
    assert response.status_code == 201, response.json()
    assert EffortAnnotation.objects.get().comment == evil


@pytest.mark.parametrize(
    "text", ["=1+1", "'=1+1", "'-)", " =HYPERLINK(1)", "-", "'plain", "plain", "''=a", "@x", ""]
)
def test_csv_cells_round_trip_whatever_was_typed(text):
    from common.csvsafe import cell, read_cell

    assert read_cell(cell(text)) == text
    written = cell(text)
    assert not written.lstrip(" ").startswith(("=", "+", "-", "@"))  # never a formula
