"""Annotation import: whom each row is credited to, atomicity, and the error messages."""

from __future__ import annotations

import json

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from rest_framework.test import APIClient

from laban.models import EffortAnnotation
from motions.models import Take

from .conftest import assert_error_shape, client_of, make_user

pytestmark = pytest.mark.django_db

HEADER = (
    "id,take,annotator,start_frame,end_frame,body_region,space,weight,time,flow,"
    "state_drive,confidence,comment,segment\n"
)


def upload(client: APIClient, name: str, text: str):
    return client.post(
        "/api/annotations/import/",
        {"file": SimpleUploadedFile(name, text.encode())},
        format="multipart",
    )


def row(take: Take, annotator: str, space: float = 0.5, state: str = "dream") -> str:
    return f"1,{take.pk},{annotator},0,10,whole_body,{space},0,0,0,{state},,,\n"


def test_an_expert_cannot_import_rows_credited_to_someone_else(take):
    make_user("laban_expert", "lma_expert2")
    expert3 = client_of(make_user("laban_expert", "lma_expert3"))
    text = HEADER + row(take, "lma_expert3") + row(take, "lma_expert2") + row(take, "ghost")
    error = assert_error_shape(upload(expert3, "a.csv", text), 403, "permission_denied")
    assert "rows 2" not in error["message"]  # each name gets its own rows
    assert "row 2" in error["message"] and "lma_expert2" in error["message"]
    assert "row 3" in error["message"] and "ghost" in error["message"]
    assert "without the CSV header" in error["message"]
    assert error["fields"]["row"] == [2, 3]
    assert not EffortAnnotation.objects.exists()  # nothing half-imported


def test_an_expert_imports_their_own_rows_and_rows_without_an_annotator(take):
    expert = client_of(make_user("laban_expert", "ann"))
    text = HEADER + row(take, "ann") + row(take, "")
    response = upload(expert, "a.csv", text)
    assert response.status_code == 201, response.json()
    assert list(EffortAnnotation.objects.values_list("annotator__username", flat=True)) == [
        "ann",
        "ann",
    ]


def test_importing_the_same_file_again_stores_nothing_twice(take):
    expert = client_of(make_user("laban_expert", "ann"))
    text = HEADER + row(take, "ann") + row(take, "ann", space=-0.25)
    first = upload(expert, "a.csv", text).json()
    assert (first["imported"], first["duplicates"]) == (2, [])
    again = upload(expert, "a.csv", text + row(take, "ann", space=0.75))
    assert again.status_code == 201, again.json()
    assert (again.json()["imported"], again.json()["duplicates"]) == (1, [1, 2])
    assert EffortAnnotation.objects.count() == 3


@pytest.mark.parametrize("role", ["researcher", "admin"])
def test_researchers_and_admins_import_a_study_credited_to_its_experts(take, role, users):
    make_user("laban_expert", "lma_expert2")
    make_user("laban_expert", "lma_expert3")
    importer = client_of(users[role])
    text = HEADER + row(take, "lma_expert2", 0.25) + row(take, "lma_expert3", -0.25)
    response = upload(importer, "study.csv", text)
    assert response.status_code == 201, response.json()
    credited = dict(EffortAnnotation.objects.values_list("annotator__username", "space"))
    assert credited == {"lma_expert2": 0.25, "lma_expert3": -0.25}


def test_a_study_import_refuses_unknown_users_and_non_experts_atomically(take, researcher):
    make_user("laban_expert", "lma_expert2")
    make_user("viewer", "vic")
    text = (
        HEADER
        + row(take, "lma_expert2")
        + row(take, "nobody")
        + row(take, "vic")
        + row(take, "")  # a researcher does not annotate: the row must name its expert
    )
    error = assert_error_shape(upload(researcher, "study.csv", text), 400)
    for expected in ("row 2", "nobody", "row 3", "vic", "row 4", "laban_expert"):
        assert expected in error["message"], (expected, error["message"])
    assert error["fields"]["row"] == [2, 3, 4]
    assert not EffortAnnotation.objects.exists()


def test_row_numbers_say_how_they_count(take):
    expert = client_of(make_user("laban_expert", "ann"))
    text = HEADER + row(take, "ann") + row(take, "ann", space=7)
    error = assert_error_shape(upload(expert, "bad.csv", text), 400)
    assert "row 2 (line 3 of the file; rows are counted without the header)" in error["message"]
    bad = [{"take": take.pk, "start_frame": 0, "end_frame": 5, "space": 3}]
    error = assert_error_shape(upload(expert, "bad.json", json.dumps(bad)), 400)
    assert "row 1 (entry 1 of the JSON list)" in error["message"]
    assert not EffortAnnotation.objects.exists()


def test_state_drive_labels_are_accepted_in_any_case(take):
    expert = client_of(make_user("laban_expert", "ann"))
    rows = [
        {"take": take.pk, "start_frame": 0, "end_frame": 5, "state_drive": "Dream"},
        {"take": take.pk, "start_frame": 5, "end_frame": 9, "state_drive": "ACTION DRIVE"},
        {"take": take.pk, "start_frame": 9, "end_frame": 12, "state_drive": " remote "},
        {
            "take": take.pk,
            "start_frame": 12,
            "end_frame": 15,
            "state_drive": "Spell drive (Space + Weight + Flow)",
        },
    ]
    response = upload(expert, "a.json", json.dumps(rows))
    assert response.status_code == 201, response.json()
    assert list(EffortAnnotation.objects.values_list("state_drive", flat=True)) == [
        "dream",
        "action",
        "remote",
        "spell",
    ]


def test_an_unknown_state_drive_lists_the_valid_values_once(take):
    expert = client_of(make_user("laban_expert", "ann"))
    error = assert_error_shape(
        upload(expert, "a.csv", HEADER + row(take, "ann", state="Dreamy")), 400
    )
    message = error["message"]
    assert "row 1" in message and "'Dreamy'" in message
    assert message.count("awake") == 1 and message.count("spell") == 1
    assert "awake, dream, remote, rhythm, stable, mobile, action, passion, vision, spell" in message
    assert not EffortAnnotation.objects.exists()
