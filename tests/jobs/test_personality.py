"""Handlers of the ``personality`` family (``workers/jobs/personality.py``), run through the real
task function in this process."""

from __future__ import annotations

import itertools

import pytest

from learning.models import Job
from motions.models import Take
from tests.backend.conftest import assert_error_shape

from .helpers import (
    submit,
    synthetic_take,
    take_with_end_sites,
)

pytestmark = pytest.mark.django_db


def test_personality_train_and_apply_on_style_labels(researcher):
    takes = []
    for i, phrase in enumerate(("walk", "wave", "punch", "reach")):
        for level in ("low", "high"):
            t = synthetic_take(phrase, level, 20 + i * 2 + (level == "high"))
            Take.objects.filter(pk=t.pk).update(style=f"{level}-energy")
            takes.append(t)
    job = submit(researcher, "personality_train", takes=[t.pk for t in takes], label="style")
    assert job.state == "succeeded", job.error
    assert job.result["chance"] == 0.5 and job.result["accuracy"] >= 0.75
    assert sorted(job.result["classes"]) == ["high-energy", "low-energy"]
    subject = synthetic_take("wave", "low", 99)
    applied = submit(
        researcher,
        "personality_apply",
        model=job.result["model"],
        take=subject.pk,
        target="high-energy",
    )
    assert applied.state == "succeeded", applied.error
    assert applied.result["after"] >= applied.result["before"]
    assert Take.objects.get(pk=applied.result["takes"][0]).source == "generated"


def test_personality_apply_takes_a_take_of_the_rig_with_other_end_sites(researcher):
    takes = [take_with_end_sites(p, lv, 30 + i, 0.0) for i, (p, lv) in
             enumerate(itertools.product(("walk", "wave", "punch"), ("low", "high")))]  # fmt: skip
    model = submit(researcher, "personality_train", takes=[t.pk for t in takes], label="style")
    assert model.state == "succeeded", model.error
    subject = take_with_end_sites("wave", "low", 99, 10.0)  # a second Skeleton row
    applied = submit(
        researcher, "personality_apply", model=model.result["model"], take=subject.pk,
        target="active",
    )  # fmt: skip
    assert applied.state == "succeeded", applied.error


def test_personality_train_refuses_folds_lda_cannot_fit(researcher):
    # Two contents of two styles: each fold would train LDA on 2 takes of 2 classes, which
    # sklearn refuses ("The number of samples must be more than the number of classes").
    takes = [take_with_end_sites(p, lv, 40 + i, 0.0) for i, (p, lv) in
             enumerate(itertools.product(("walk", "wave"), ("low", "high")))]  # fmt: skip
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {"type": "personality_train", "params": {"takes": [t.pk for t in takes]}},
        ),
        400,
    )
    assert "LDA needs more takes than classes" in str(error["fields"]["params"]["takes"])
    assert not Job.objects.exists()
