"""The ``interpolate`` handler (``workers/jobs/interpolation.py``), run through the real task
function in this process."""

from __future__ import annotations

import itertools

import pytest

from motions import services as motion_services
from motions.models import Take
from tests.backend.conftest import assert_error_shape, media_files

from .helpers import (
    max_angle,
    submit,
    synthetic_take,
)

pytestmark = pytest.mark.django_db


def test_interpolate_reproduces_the_inputs_at_alpha_0_and_1(researcher):
    low, high = synthetic_take("wave", "low", 5), synthetic_take("wave", "high", 6)
    job = submit(
        researcher,
        "interpolate",
        low_take=low.pk,
        high_take=high.pk,
        alphas=[0.0, 1.0, 2.0],
        timing="low",
    )
    assert job.state == "succeeded", job.error
    assert job.result["alphas"] == [0.0, 1.0, 2.0] and len(job.result["takes"]) == 3
    assert (job.result["low_take"], job.result["high_take"]) == (low.pk, high.pk)
    at0 = motion_services.load_motion(Take.objects.get(pk=job.result["takes"][0]))
    assert max_angle(at0.rotations, motion_services.load_motion(low).rotations) < 1e-6
    high_job = submit(
        researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[1.0], timing="high"
    )
    at1 = motion_services.load_motion(Take.objects.get(pk=high_job.result["takes"][0]))
    assert max_angle(at1.rotations, motion_services.load_motion(high).rotations) < 1e-6
    generated = Take.objects.get(pk=job.result["takes"][2])
    assert generated.provenance["alpha"] == 2.0 and generated.source == "generated"


def test_interpolate_plants_the_feet_by_default_and_reports_it(researcher):
    low, high = synthetic_take("wave", "low", 5), synthetic_take("wave", "high", 6)
    job = submit(
        researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[0.0, 2.0],
        timing="low",
    )  # fmt: skip
    assert job.state == "succeeded", job.error
    feet = job.result["feet"]
    assert feet["mode"] == "contact" and feet["note"] is None
    assert [r["alpha"] for r in feet["per_alpha"]] == [0.0, 2.0]
    assert feet["per_alpha"][0] == {
        "alpha": 0.0, "frames": 0, "max_correction": 0.0, "max_lift": 0.0, "max_residual": 0.0,
        "max_drop": 0.0, "max_toe_lift": 0.0,
    }  # fmt: skip
    generated = Take.objects.get(pk=job.result["takes"][1])
    assert generated.provenance["feet"] == "contact"
    free = submit(
        researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[2.0], feet="free"
    )
    assert free.result["feet"]["mode"] == "free"
    assert free.result["feet"]["per_alpha"][0]["frames"] == 0
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "interpolate",
                "params": {"low_take": low.pk, "high_take": high.pk, "feet": "glued"},
            },
        ),
        400,
    )
    assert "feet" in str(error["fields"])


def test_interpolate_refuses_alphas_outside_the_range(researcher):
    low, high = synthetic_take("wave", "low", 5), synthetic_take("wave", "high", 6)
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "interpolate",
                "params": {"low_take": low.pk, "high_take": high.pk, "alphas": [3.0]},
            },
        ),
        400,
    )
    assert "alphas" in str(error["fields"])


@pytest.mark.database  # one transaction for the family, on each database
def test_an_interpolated_family_that_fails_half_way_leaves_no_take_and_no_file(
    researcher, monkeypatch
):
    """The family is one transaction; a failure after some takes were written (the audit
    deleted an input mid-job: a foreign key refused at commit) left their folders behind."""
    import jobs.interpolation as handlers

    low, high = synthetic_take("reach", "low", 3), synthetic_take("reach", "high", 4)
    before = set(Take.objects.values_list("pk", flat=True))
    files = set(media_files())
    real = handlers.save_generated
    calls = itertools.count()

    def fail_on_the_third(*args, **kwargs):
        if next(calls) == 2:
            raise RuntimeError("disk went away")
        return real(*args, **kwargs)

    monkeypatch.setattr(handlers, "save_generated", fail_on_the_third)
    job = submit(researcher, "interpolate", low_take=low.pk, high_take=high.pk,
                 alphas=[0.0, 0.5, 1.0, 2.0])  # fmt: skip
    assert job.state == "failed" and "disk went away" in job.error
    assert set(Take.objects.values_list("pk", flat=True)) == before
    assert set(media_files()) == files
