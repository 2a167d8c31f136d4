"""Handlers of the ``style`` family (``workers/jobs/style.py``): bands, band mix, band gain and
time normalisation, run through the real task function in this process."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from learning.models import Job
from motionlab import synthetic
from motions import services as motion_services
from motions.models import Take
from tests.backend.conftest import assert_error_shape

from .helpers import (
    max_angle,
    submit,
    synthetic_take,
    take_with_end_sites,
)

pytestmark = pytest.mark.django_db


def test_bands_plots_every_chosen_joint(researcher):
    take = synthetic_take("punch", "high", 1)
    job = submit(researcher, "bands", take=take.pk, joints=["RightForeArm", "Chest"])
    assert job.state == "succeeded", job.error
    assert job.result["joints"] == ["RightForeArm", "Chest"]
    assert job.result["band_count"] == len(job.result["bands"]) >= 3
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"bands-RightForeArm", "bands-Chest", "band-energy"} <= set(plots)
    # Each band says which frequencies it holds (half-power edges; 30 fps: L0 from 3.9 Hz up
    # to Nyquist), in the legend, the heatmap and the result.
    hz = job.result["band_hz"]
    assert [b["band"] for b in hz] == job.result["bands"] and hz[-1]["low"] == 0.0
    assert hz[0]["low"] == pytest.approx(30 / np.pi * np.arccos(2**-0.125), abs=1e-3)
    assert hz[0]["high"] == 15.0 and all(a["low"] == b["high"] for a, b in itertools.pairwise(hz))
    assert plots["band-energy"]["x_ticks"][0] == "L0 · 3.9–15 Hz"
    assert plots["band-energy"]["x_ticks"][-1].startswith(job.result["bands"][-1] + " · < ")
    names = [s["name"] for s in plots["bands-Chest"]["series"]]
    assert names[:2] == ["L0 · 3.9–15 Hz", "L1 · 1.8–3.9 Hz"] and names[-1] == "signal"


def test_bad_band_parameters_are_400s_at_submit_naming_the_field(researcher):
    """Checked before anything is queued: a typo'd joint, too many levels or values for the
    take's frames, non-finite or out-of-range gains, an unknown parameter name."""
    take = synthetic_take("wave", "low", 1)  # 120 frames: 6 levels, 7 bands
    other = synthetic_take("wave", "high", 2)
    cases = [
        ("bands", {"take": take.pk, "joints": ["Tail"]}, "Tail"),
        ("bands", {"take": take.pk, "levels": 16}, "at most 6 levels"),
        ("band_gain", {"take": take.pk, "gains": []}, "at least one"),
        ("band_gain", {"take": take.pk, "gains": [1.0] * 8}, "at most 7 bands"),
        ("band_gain", {"take": take.pk, "gains": [1e308]}, "less than or equal to 10"),
        ("band_gain", {"take": take.pk, "gains": [1.0], "joints": ["Nope"]}, "Nope"),
        ("band_mix", {"take_a": take.pk, "take_b": other.pk, "deltas": [1.0] * 17}, "bands"),
        ("timenorm", {"takes": [take.pk, other.pk], "joints": ["Nope"]}, "Nope"),
        ("interpolate", {"low_take": take.pk, "high_take": other.pk, "alphas": [0.5] * 5000},
         "no more than 16"),
        ("interpolate", {"low_take": take.pk, "high_take": other.pk, "alphas": [0.5, 1, 0.5]},
         "alphas repeat: 0.5"),
        ("bands", {"take": take.pk, "jionts": ["Chest"]}, "no parameter 'jionts'"),
        # An id is an integer: 1.5 was taken for take 1.
        ("bands", {"take": take.pk + 0.5}, "expected a take id, got float"),
        ("bands", {"take": True}, "expected a take id, got bool"),
        ("interpolate", {"low_take": str(take.pk), "high_take": [other.pk]}, "got list"),
    ]  # fmt: skip
    for job_type, params, words in cases:
        response = researcher.post("/api/jobs/", {"type": job_type, "params": params})
        assert response.status_code == 400, (job_type, params)
        assert words in json.dumps(response.json()), (job_type, response.json())
    long = synthetic_take("wave", "high", 3)
    Take.objects.filter(pk=long.pk).update(frame_count=5000)
    for job_type, params in (
        ("interpolate", {"low_take": long.pk, "high_take": long.pk}),
        ("band_mix", {"take_a": long.pk, "take_b": long.pk, "deltas": [1.0]}),
    ):
        response = researcher.post("/api/jobs/", {"type": job_type, "params": params})
        assert response.status_code == 400 and "frame pairs" in json.dumps(response.json())
    short = synthetic_take("wave", "high", 4)
    Take.objects.filter(pk=short.pk).update(frame_count=1)
    for job_type, params in (
        ("bands", {"take": short.pk}),
        ("band_gain", {"take": short.pk, "gains": [1.0]}),
        ("band_mix", {"take_a": take.pk, "take_b": short.pk, "deltas": [1.0]}),
    ):
        response = researcher.post("/api/jobs/", {"type": job_type, "params": params})
        assert response.status_code == 400 and "2 frames" in json.dumps(response.json())
    assert not Job.objects.exists()


def test_band_gain_of_one_reproduces_the_take(researcher):
    take = synthetic_take("wave", "high", 2)
    job = submit(researcher, "band_gain", take=take.pk, gains=[1, 1, 1, 1])
    assert job.state == "succeeded", job.error
    out = Take.objects.get(pk=job.result["takes"][0])
    assert out.source == "generated" and out.provenance["job"] == job.pk
    assert list(out.source_takes.values_list("pk", flat=True)) == [take.pk]
    original = motion_services.load_motion(take)
    assert max_angle(motion_services.load_motion(out).rotations, original.rotations) < 1e-6
    # Feet are planted by default; with gains of 1 there is nothing to correct.
    assert {k: v for k, v in job.result["feet"].items() if k != "units"} == {
        "mode": "contact", "note": None, "frames": 0, "max_correction": 0.0, "max_lift": 0.0,
        "max_drop": 0.0, "max_residual": 0.0, "max_toe_lift": 0.0,
    }  # fmt: skip
    assert out.provenance["feet"] == "contact"
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert "gain-energy" in plots and sum(i.startswith("gain-") for i in plots) >= 2
    heat = plots["gain-energy"]
    assert [t.split(" · ")[1] for t in heat["y_ticks"][:2]] == ["input", "output"]
    assert heat["z"][0] == pytest.approx(heat["z"][1], rel=1e-6)  # gains of 1: the same bands


def test_band_gain_plots_show_the_gained_band_change(researcher):
    take = synthetic_take("wave", "high", 2)
    job = submit(researcher, "band_gain", take=take.pk, gains=[2, 1, 1, 1], joints=["RightArm"])
    assert job.state == "succeeded", job.error
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"gain-RightArm", "gain-energy"} <= set(plots)
    before, after = plots["gain-energy"]["z"]
    assert after[0] > 3 * before[0]  # the highest band doubled in amplitude
    assert after[-1] == pytest.approx(before[-1], rel=0.05)


def test_band_mix_makes_a_generated_take_from_both_inputs(researcher):
    a, b = synthetic_take("reach", "low", 3), synthetic_take("reach", "high", 4)
    job = submit(researcher, "band_mix", take_a=a.pk, take_b=b.pk, deltas=[1, 1, 0, 0])
    assert job.state == "succeeded", job.error
    out = Take.objects.get(pk=job.result["takes"][0])
    assert set(out.source_takes.values_list("pk", flat=True)) == {a.pk, b.pk}
    assert job.result["feet"]["mode"] == "free" and job.result["feet"]["frames"] == 0
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert "mix-energy" in plots and sum(i.startswith("mix-") for i in plots) == 4
    line = next(p for i, p in plots.items() if i != "mix-energy")
    assert [s["name"] for s in line["series"]] == ["a (aligned)", "b (aligned)", "mix"]
    # delta 1 keeps take_a's band (7.3), 0 takes take_b's: on the mix's clock the mix's energy
    # in L0 is nearer a's, in L2 nearer b's (rows per joint: a, b, mix). Nearer on a log
    # scale: decomposing the mix again spreads each band into its neighbours.
    z = np.log10(np.maximum(np.asarray(plots["mix-energy"]["z"], dtype=float), 1e-12))
    labels = plots["mix-energy"]["x_ticks"]
    l0, l2 = (next(i for i, t in enumerate(labels) if t.startswith(f"{b} ")) for b in ("L0", "L2"))
    checked = 0
    for ea, eb, em in (z[i : i + 3] for i in range(0, len(z), 3)):
        if abs(ea[l0] - eb[l0]) > 0.3:  # the inputs differ there by 2x or more
            assert abs(em[l0] - ea[l0]) < abs(em[l0] - eb[l0])
            checked += 1
        if abs(ea[l2] - eb[l2]) > 0.3:
            assert abs(em[l2] - eb[l2]) < abs(em[l2] - ea[l2])
            checked += 1
    assert checked >= 2
    assert "keeps take_a" in plots["mix-energy"]["note"]


def test_timenorm_groups_by_intensity_and_fits_the_band_regression(researcher):
    takes = [
        synthetic_take("punch", level, seed)
        for seed, level in enumerate(["low", "high", "low", "high", "high"])
    ]
    job = submit(
        researcher, "timenorm", takes=[t.pk for t in takes], length=200, joints=["RightForeArm"]
    )
    assert job.state == "succeeded", job.error
    assert sorted(job.result["groups"]) == ["high", "low"]
    assert job.result["counts"] == {"low": 2, "high": 3}
    assert len(job.result["band_regression"]["pairs"]) == 2
    # The third high take has no low partner: named, not silently left out.
    assert job.result["unpaired_takes"] == [takes[4].pk]
    plots = {p["id"]: p for p in researcher.get(f"/api/jobs/{job.pk}/plots/").json()["plots"]}
    assert {"timenorm-RightForeArm", "band-regression"} <= set(plots)
    assert f"takes {takes[4].pk}" in plots["band-regression"]["note"]


def test_takes_of_one_rig_with_other_end_sites_interpolate_mix_and_time_normalise(researcher):
    low = take_with_end_sites("wave", "low", 1, 0.0)
    high = take_with_end_sites("wave", "high", 2, 10.0)
    assert low.skeleton_id != high.skeleton_id  # two rows, one hierarchy
    family = submit(researcher, "interpolate", low_take=low.pk, high_take=high.pk, alphas=[0.5])
    assert family.state == "succeeded", family.error
    mix = submit(researcher, "band_mix", take_a=low.pk, take_b=high.pk, deltas=[0.0])
    assert mix.state == "succeeded", mix.error
    norm = submit(researcher, "timenorm", takes=[low.pk, high.pk], length=50)
    assert norm.state == "succeeded", norm.error


def test_takes_of_other_joints_are_refused_naming_both(researcher):
    low = take_with_end_sites("wave", "low", 1, 0.0)
    other = motion_services.create_take_from_motion(
        motion=synthetic.spine_rig(seconds=1.0),
        meta=motion_services.TakeMeta(name="other rig"),
        source=Take.Source.SYNTHETIC,
    )
    error = assert_error_shape(
        researcher.post(
            "/api/jobs/",
            {
                "type": "interpolate",
                "params": {"low_take": low.pk, "high_take": other.pk, "alphas": [0.5]},
            },
        ),
        400,
    )
    message = error["message"]
    assert "must share one skeleton" in message and f"take {other.pk}" in message
    assert not Job.objects.exists()
