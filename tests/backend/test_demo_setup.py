"""`make demo`'s database: demo_setup makes labelled synthetic takes and a spine demo job."""

from __future__ import annotations

import io

import pytest
from django.core.management import call_command

from learning.models import Job
from motions import frames, services, storage
from motions.models import Take

pytestmark = pytest.mark.django_db


def test_demo_setup_builds_synthetic_takes_and_a_deformable_take_once(monkeypatch):
    monkeypatch.setenv("DJANGO_SUPERUSER_PASSWORD", "a-Demo-pw-chosen-by-the-user-4")
    monkeypatch.delenv("MOTION_DATA_DIR", raising=False)
    out = io.StringIO()
    call_command("demo_setup", stdout=out)
    takes = Take.objects.all()
    assert takes.count() >= 9 and all(t.source == Take.Source.SYNTHETIC for t in takes)
    job = Job.objects.get(type="spine_exaggerate")
    assert job.state == "queued" and "Queued job" in out.getvalue()

    from jobs.tasks import run_job

    run_job(job.pk)  # what the demo's worker does once it starts
    job.refresh_from_db()
    assert job.state == "succeeded", job.error
    deformable = Take.objects.get(pk=job.result["take"])
    assert deformable.source == Take.Source.GENERATED

    assert deformable.provenance["units"] == "cm"  # drawn at its rigid source's scale

    # A demo database built before generated takes inherited units gets them on reuse.
    provenance = {k: v for k, v in deformable.provenance.items() if k != "units"}
    Take.objects.filter(pk=deformable.pk).update(provenance=provenance)
    services.ensure_frames(take=Take.objects.get(pk=deformable.pk), force=True)

    again = io.StringIO()
    call_command("demo_setup", stdout=again)  # a second `make demo` reuses the first's
    assert "reusing it" in again.getvalue()
    assert Job.objects.filter(type="spine_exaggerate").count() == 1
    assert "Gave 1 generated take(s)" in again.getvalue()
    deformable.refresh_from_db()
    assert deformable.provenance["units"] == "cm"
    meta, _ = frames.decode(storage.read_bytes(storage.frames_name(deformable.data_path)))
    assert meta["units"] == "cm"


def test_the_demo_has_annotated_effort_takes_a_model_a_suggestion_and_an_edited_family(
    monkeypatch,
):
    """A newcomer sees the knobs working after `make demo`: the demo's worker runs the queued
    Effort jobs (here in turn, as its single worker does)."""
    from jobs.tasks import run_job
    from laban.models import EffortAnnotation, EffortSuggestion

    monkeypatch.setenv("DJANGO_SUPERUSER_PASSWORD", "a-Demo-pw-chosen-by-the-user-4")
    monkeypatch.delenv("MOTION_DATA_DIR", raising=False)
    call_command("demo_setup", stdout=io.StringIO())
    annotations = EffortAnnotation.objects.filter(annotator__username="synthetic-annotator")
    assert annotations.count() == 12 and all("SYNTHETIC" in a.comment for a in annotations)
    assert not annotations.first().annotator.has_usable_password()
    for job_type in ("effort_train", "effort_predict", "effort_edit"):
        job = Job.objects.get(type=job_type)
        run_job(job.pk)
        job.refresh_from_db()
        assert job.state == "succeeded", (job_type, job.error)
    trained = Job.objects.get(type="effort_train")
    # Twelve takes of three phrases: Weight, Time and Flow are learnt (about 0.7-0.9); Space,
    # read from wrist-path directness, is not on so few mixed phrases (issue 18 note).
    assert all(trained.result["cv"][f]["spearman"] > 0.5 for f in ("weight", "time", "flow"))
    assert EffortSuggestion.objects.count() == 1
    edit = Job.objects.get(type="effort_edit")
    assert edit.result["model"]["kind"] == "learned" and len(edit.result["takes"]) == 2
