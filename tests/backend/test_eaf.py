"""ELAN interchange (issue 21): a take's annotations as EAF 3.0 and back.

The exported file validates against the EAF 3.0 XSD (the copy in ../shared/reference/eaf);
export -> import into a fresh take gives equal annotations; an EAF written from scratch with
pympi-ling (two annotators, two regions) imports with the right values; what cannot be mapped is
a 400 naming it, with nothing written.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from pympi import Elan
from rest_framework.test import APIClient

from laban import eaf
from laban.models import EffortAnnotation
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from tests.conftest import REPO_ROOT, skip_or_fail

from .conftest import assert_error_shape, client_of, make_user

pytestmark = [pytest.mark.django_db, pytest.mark.database]

XSD = REPO_ROOT.parent / "shared" / "reference" / "eaf" / "EAFv3.0.xsd"


def _xsd_path() -> Path:
    """``EAF_XSD``, else beside the shared data (``MOTION_DATA_DIR/../reference``), else the
    checkout's sibling ``shared`` folder."""
    if os.environ.get("EAF_XSD"):
        return Path(os.environ["EAF_XSD"])
    data = os.environ.get("MOTION_DATA_DIR")
    beside = Path(data).parent / "reference" / "eaf" / "EAFv3.0.xsd" if data else None
    return beside if beside is not None and beside.is_file() else XSD


VALUES = ("start_frame", "end_frame", "body_region", "space", "weight", "time", "flow")
ALL = (*VALUES, "state_drive", "confidence", "comment")


def schema():
    import xmlschema

    path = _xsd_path()
    if not path.is_file():
        skip_or_fail(f"the EAF 3.0 schema is absent ({path}); see ../shared/reference/eaf")
    return xmlschema.XMLSchema(str(path))


def make_take(fps: float = 60.0, seconds: float = 4.0) -> Take:
    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=seconds, fps=fps),
        meta=motion_services.TakeMeta(name="synthetic punch"),
        source=Take.Source.SYNTHETIC,
    )


def annotate(take: Take, who, **values) -> EffortAnnotation:
    return EffortAnnotation.objects.create(take=take, annotator=who, **values)


def eaf_url(take: Take) -> str:
    return f"/api/takes/{take.pk}/annotations/eaf/"


def post_eaf(client: APIClient, take: Take, data: bytes, name: str = "study.eaf"):
    return client.post(eaf_url(take), {"file": SimpleUploadedFile(name, data)}, format="multipart")


def stored(take: Take) -> list[tuple]:
    rows = EffortAnnotation.objects.filter(take=take).select_related("annotator")
    return sorted((a.annotator.username, *(getattr(a, f) for f in ALL)) for a in rows)


@pytest.fixture
def study():
    """Two experts, two regions, overlapping spans of one expert in one region, off-grid values,
    a state, a confidence and a comment."""
    take = make_take()
    a = make_user("laban_expert", "lma_a")
    b = make_user("laban_expert", "lma_b")
    annotate(take, a, start_frame=0, end_frame=30, body_region="right_arm", space=0.35,
             weight=-0.2, time=1.0, flow=0.0, state_drive="action", confidence=0.8,
             comment="reaches, then \u201cpresses\u201d")  # fmt: skip
    annotate(take, a, start_frame=20, end_frame=50, body_region="right_arm", space=-0.333,
             weight=0.5)  # fmt: skip
    annotate(take, a, start_frame=50, end_frame=51, body_region="whole_body", flow=-1.0)
    annotate(take, b, start_frame=10, end_frame=240, body_region="left_arm", weight=0.05,
             time=-0.75, state_drive="dream")  # fmt: skip
    annotate(take, b, start_frame=100, end_frame=120, body_region="right_arm", space=1.0)
    return take, a, b


def test_the_export_validates_against_the_eaf_3_0_schema(study):
    take, _, _ = study
    response = client_of(make_user("researcher", "res")).get(eaf_url(take))
    assert response.status_code == 200
    assert response["Content-Type"].startswith("application/xml")
    assert f'filename="annotations-take-{take.pk}.eaf"' in response["Content-Disposition"]
    body = response.content
    schema().validate(body)  # raises with the first violation
    doc = Elan.Eaf(write_temp(body))
    assert doc.adocument["VERSION"] == "3.0"
    spans = sorted(t for t in doc.tiers if not doc.tiers[t][2].get("PARENT_REF"))
    # one tier per annotator and region; lma_a's overlapping right-arm spans take two
    assert spans == [
        "left_arm@lma_b", "right_arm@lma_a", "right_arm@lma_a 2", "right_arm@lma_b",
        "whole_body@lma_a",
    ]  # fmt: skip
    assert doc.tiers["right_arm@lma_a"][2]["ANNOTATOR"] == "lma_a"
    # the Effort values name entries of the form's controlled vocabulary (or are exact numbers)
    cv_values = {e[0][0][0] for e in doc.controlled_vocabularies["ems-space"][1].values()}
    assert {"+0.35", "-1.00", "0.00", "+1.00"} <= cv_values and len(cv_values) == 41
    assert doc.linguistic_types["ems-space"]["CONTROLLED_VOCABULARY_REF"] == "ems-space"
    space = [v for _, _, v, _ in doc.get_ref_annotation_data_for_tier("right_arm@lma_a space")]
    assert space == ["+0.35"]
    assert [
        v for _, _, v, _ in doc.get_ref_annotation_data_for_tier("right_arm@lma_a 2 space")
    ] == ["-0.333"]
    # milliseconds at 60 fps: frames 20-50 are 333-833 ms
    assert doc.get_annotation_data_for_tier("right_arm@lma_a 2")[0][:2] == (333, 833)
    assert (
        dict(doc.properties)["ems:take"] == str(take.pk)
        or dict(doc.properties)["ems:take"] == take.pk
    )


def write_temp(data: bytes) -> str:
    fd, path = tempfile.mkstemp(suffix=".eaf")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    return path


def test_export_then_import_into_a_fresh_take_gives_equal_annotations(study):
    take, _, _ = study
    researcher = client_of(make_user("researcher", "res"))
    before = stored(take)
    body = researcher.get(eaf_url(take)).content
    # a fresh database for the annotations: the take and everything on it gone
    take.delete()
    assert not EffortAnnotation.objects.exists()
    fresh = make_take()
    response = post_eaf(researcher, fresh, body)
    assert response.status_code == 201, response.json()
    assert response.json()["imported"] == len(before) == 5
    assert stored(fresh) == before
    # the same file again: nothing stored twice, every annotation reported as a duplicate
    again = post_eaf(researcher, fresh, body).json()
    assert (again["imported"], again["duplicates"]) == (0, [1, 2, 3, 4, 5])
    assert stored(fresh) == before


@pytest.mark.parametrize("fps", [24.0, 25.0, 29.97, 60.0, 120.0, 480.0, 1000.0])
def test_every_frame_survives_the_millisecond_round_trip(fps):
    frames = range(0, 200_000, 7)
    assert all(eaf.ms_frame(eaf.frame_ms(f, fps), fps) == f for f in frames)


def scratch_eaf(fps: float, tiers: dict[str, dict]) -> bytes:
    """An EAF written from scratch with pympi-ling as an ELAN user's file would be: span tiers
    with ELAN's ANNOTATOR field and Symbolic_Association child tiers of plain numbers."""
    doc = Elan.Eaf(author="test")
    doc.add_linguistic_type("value", constraints="Symbolic_Association", timealignable=False)
    for tier, spec in tiers.items():
        doc.add_tier(tier, ann=spec.get("annotator"))
        fields = sorted({k for span in spec["spans"] for k in span if k not in ("start", "end")})
        for field in fields:
            doc.add_tier(f"{tier} {field}", ling="value", parent=tier)
        for span in spec["spans"]:
            start, end = round(span["start"] * 1000 / fps), round(span["end"] * 1000 / fps)
            doc.add_annotation(tier, start, end, "effort")
            for field in fields:
                if field in span:
                    doc.add_ref_annotation(
                        f"{tier} {field}", tier, (start + end + 1) // 2, str(span[field])
                    )
    return Elan.to_string(doc).encode("utf-8")


def test_an_eaf_written_from_scratch_with_pympi_imports_with_the_right_values():
    take = make_take(fps=120.0)
    make_user("laban_expert", "expert_one")
    make_user("laban_expert", "expert_two")
    data = scratch_eaf(
        120.0,
        {
            "Right arm": {
                "annotator": "expert_one",
                "spans": [
                    {
                        "start": 12,
                        "end": 60,
                        "space": 0.5,
                        "weight": -0.25,
                        "state_drive": "Action drive",
                    },
                    {
                        "start": 60,
                        "end": 200,
                        "time": 1,
                        "confidence": 0.6,
                        "comment": "sudden flick",
                    },
                ],
            },
            "Left arm": {
                "annotator": "expert_one",
                "spans": [{"start": 0, "end": 24, "flow": -0.8}],
            },
            "right_arm@expert_two": {
                "spans": [{"start": 30, "end": 90, "space": -0.7, "flow": 0.3}]
            },
            "LEFT_ARM@expert_two": {"spans": [{"start": 100, "end": 101, "weight": 1.0}]},
        },
    )
    response = post_eaf(client_of(make_user("researcher", "res")), take, data)
    assert response.status_code == 201, response.json()
    assert response.json()["imported"] == 5
    got = {
        (a.annotator.username, a.body_region, a.start_frame): a
        for a in EffortAnnotation.objects.filter(take=take).select_related("annotator")
    }
    assert set(got) == {
        ("expert_one", "right_arm", 12), ("expert_one", "right_arm", 60),
        ("expert_one", "left_arm", 0), ("expert_two", "right_arm", 30),
        ("expert_two", "left_arm", 100),
    }  # fmt: skip
    first = got[("expert_one", "right_arm", 12)]
    assert (first.end_frame, first.space, first.weight, first.time, first.flow) == (
        60,
        0.5,
        -0.25,
        0.0,
        0.0,
    )
    assert first.state_drive == "action"
    second = got[("expert_one", "right_arm", 60)]
    assert (second.end_frame, second.time, second.confidence, second.comment) == (
        200,
        1.0,
        0.6,
        "sudden flick",
    )
    assert got[("expert_one", "left_arm", 0)].flow == -0.8
    two = got[("expert_two", "right_arm", 30)]
    assert (two.end_frame, two.space, two.flow) == (90, -0.7, 0.3)
    assert (
        got[("expert_two", "left_arm", 100)].end_frame,
        got[("expert_two", "left_arm", 100)].weight,
    ) == (101, 1.0)


def test_an_expert_imports_only_their_own_tiers(study):
    take, a, _ = study
    body = client_of(make_user("researcher", "res")).get(eaf_url(take)).content
    EffortAnnotation.objects.all().delete()
    error = assert_error_shape(post_eaf(client_of(a), take, body), 403, "permission_denied")
    assert "lma_b" in error["message"] and "tier 'left_arm@lma_b'" in error["message"]
    assert "tier 'right_arm@lma_a'" not in error["message"]
    assert not EffortAnnotation.objects.exists()
    # their own tiers alone import
    own = scratch_eaf(60.0, {"right_arm@lma_a": {"spans": [{"start": 0, "end": 6, "space": 0.2}]}})
    response = post_eaf(client_of(a), take, own)
    assert response.status_code == 201, response.json()
    assert stored(take) == [("lma_a", 0, 6, "right_arm", 0.2, 0.0, 0.0, 0.0, "", None, "")]


def unmappable_cases(take: Take) -> list[tuple[str, bytes, str]]:
    fps = float(take.fps)
    good = {"start": 0, "end": 10, "space": 0.5}
    return [
        (
            "no region",
            scratch_eaf(fps, {"Gesture@lma_a": {"spans": [good]}}),
            "tier 'Gesture@lma_a'",
        ),
        (
            "unknown field",
            scratch_eaf(fps, {"torso@lma_a": {"spans": [{**good, "colour": 1}]}}),
            "tier 'torso@lma_a colour'",
        ),
        (
            "not a number",
            scratch_eaf(fps, {"torso@lma_a": {"spans": [{**good, "space": "direct"}]}}),
            "tier 'torso@lma_a', annotation 1",
        ),
        (
            "out of range",
            scratch_eaf(fps, {"torso@lma_a": {"spans": [{**good, "weight": 1.5}]}}),
            "weight",
        ),
        (
            "past the take",
            scratch_eaf(
                fps, {"torso@lma_a": {"spans": [{"start": 0, "end": take.frame_count + 5}]}}
            ),
            "tier 'torso@lma_a', annotation 1",
        ),
        (
            "unknown expert",
            scratch_eaf(fps, {"torso@nobody": {"spans": [good]}}),
            "tier 'torso@nobody'",
        ),
        ("not XML", b"%PDF-1.4 not an eaf", "not an ELAN annotation file"),
    ]


def test_what_cannot_be_mapped_is_a_400_naming_it_and_nothing_is_written(study):
    take, _, _ = study
    before = stored(take)
    researcher = client_of(make_user("researcher", "res"))
    for label, data, named in unmappable_cases(take):
        # nothing written (a good tier beside a bad one: test_one_bad_tier_beside_good_ones...)
        response = post_eaf(researcher, take, data)
        error = assert_error_shape(response, 400)
        assert named in error["message"], (label, error["message"])
        assert stored(take) == before, label


def test_roles_on_the_eaf_endpoint(study):
    take, _, _ = study
    viewer = client_of(make_user("viewer", "watcher"))
    assert viewer.get(eaf_url(take)).status_code == 200
    data = scratch_eaf(60.0, {"torso@watcher": {"spans": [{"start": 0, "end": 10}]}})
    assert_error_shape(post_eaf(viewer, take, data), 403)
    anonymous = APIClient()
    assert anonymous.get(eaf_url(take)).status_code in (401, 403)
    assert post_eaf(anonymous, take, data).status_code in (401, 403)
    assert (
        client_of(make_user("researcher", "res"))
        .get("/api/takes/999999/annotations/eaf/")
        .status_code
        == 404
    )


def included_in_eaf(fps: float, *, child_ms: tuple[int, int], span_ms=(0, 500)) -> bytes:
    """SYNTHETIC: ELAN's other child kind, a time-aligned ``Included_In`` tier of values."""
    doc = Elan.Eaf(author="test")
    doc.add_linguistic_type("aligned", constraints="Included_In", timealignable=True)
    doc.add_tier("right_arm@expert_one")
    doc.add_tier("right_arm@expert_one space", ling="aligned", parent="right_arm@expert_one")
    doc.add_annotation("right_arm@expert_one", *span_ms, "effort")
    doc.add_annotation("right_arm@expert_one space", *child_ms, "0.5")
    return Elan.to_string(doc).encode("utf-8")


def test_a_time_aligned_child_value_belongs_to_the_span_that_holds_it():
    """Its span starts at 0 ms (a 0 once read as "no time slot"), and the child lies inside
    it without sharing its edges: the value is read, not dropped as "not exhibited"."""
    take = make_take(fps=60.0)
    make_user("laban_expert", "expert_one")
    researcher = client_of(make_user("researcher", "res"))
    response = post_eaf(researcher, take, included_in_eaf(60.0, child_ms=(100, 400)))
    assert response.status_code == 201, response.json()
    (row,) = EffortAnnotation.objects.filter(take=take)
    assert (row.start_frame, row.end_frame, row.space) == (0, 30, 0.5)


def test_a_child_value_inside_no_span_is_a_400_and_nothing_is_written():
    take = make_take(fps=60.0)
    make_user("laban_expert", "expert_one")
    researcher = client_of(make_user("researcher", "res"))
    error = assert_error_shape(
        post_eaf(researcher, take, included_in_eaf(60.0, child_ms=(600, 900))), 400
    )
    assert "tier 'right_arm@expert_one space'" in error["message"]
    assert "inside no annotation" in error["message"]
    assert not EffortAnnotation.objects.filter(take=take).exists()


def test_one_bad_tier_beside_good_ones_writes_nothing():
    take = make_take(fps=60.0)
    make_user("laban_expert", "expert_one")
    good = {"start": 0, "end": 10, "space": 0.5}
    data = scratch_eaf(
        60.0,
        {"right_arm@expert_one": {"spans": [good]}, "torso@nobody": {"spans": [good]}},
    )
    error = assert_error_shape(post_eaf(client_of(make_user("researcher", "res")), take, data), 400)
    assert "tier 'torso@nobody'" in error["message"]
    assert not EffortAnnotation.objects.filter(take=take).exists()


def test_a_doctype_or_entity_declaration_is_refused_before_parsing():
    take = make_take(fps=60.0)
    bomb = (
        b'<?xml version="1.0"?><!DOCTYPE a [<!ENTITY x "xxxxxxxxxx"><!ENTITY y "&x;&x;&x;">]>'
        b"<ANNOTATION_DOCUMENT>&y;</ANNOTATION_DOCUMENT>"
    )
    error = assert_error_shape(post_eaf(client_of(make_user("researcher", "res")), take, bomb), 400)
    assert "no DOCTYPE or ENTITY declarations" in error["message"]


def test_an_oversized_eaf_is_a_413(monkeypatch):
    take = make_take(fps=60.0)
    monkeypatch.setattr(eaf, "MAX_EAF_BYTES", 100)
    data = scratch_eaf(60.0, {"right_arm@res": {"spans": [{"start": 0, "end": 6, "space": 0.2}]}})
    response = post_eaf(client_of(make_user("researcher", "res")), take, data)
    assert_error_shape(response, 413, "file_too_large")
    assert not EffortAnnotation.objects.filter(take=take).exists()
