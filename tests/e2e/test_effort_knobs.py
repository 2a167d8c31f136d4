"""Issue 18's browser acceptance: the four Effort knobs move the figure, the created take appears
and plays, and the model's suggestion lane shows on the annotation page and can be copied into
an expert's annotation (saved only by the expert's own save)."""

from __future__ import annotations

import math

import pytest
from django.contrib.auth.models import Group
from django.test import Client

from laban.models import EffortAnnotation
from learning.models import Job
from motionlab import synthetic
from motions import services
from motions.models import Take

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

FACTORS = ("space", "weight", "time", "flow")

# The joints as drawn: the translation of every instance matrix of the first take's joint mesh
# (what the GPU is given for the current frame), in world units.
# The shown frame's points in world space: what the shaded body (the default drawing) and
# the stick figure are both drawn from.
DRAWN_JOINTS = """(i) => {
  const a = window.__viewer.viewer.actors[i];
  const out = [];
  for (let p = 0; p < a.points; p++) { const v = a.worldPoint(p); out.push([v.x, v.y, v.z]); }
  return {frame: a.frame, points: out};
}"""


def make_take(name: str, seed: int = 1) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0, intensity=1.0, seed=seed),
        meta=services.TakeMeta(name=name, content="punch"),
        source=Take.Source.SYNTHETIC,
    )


def make_reference_takes() -> list[Take]:
    """Synthetic takes the descriptor prior is scaled on (it needs two at least): a knob unit
    is half a standard deviation of a factor over these."""
    return [
        services.create_take_from_motion(
            motion=synthetic.phrase(phrase, seconds=2.0, intensity=intensity, seed=20 + i),
            meta=services.TakeMeta(name=f"synthetic {phrase} reference", content=phrase),
            source=Take.Source.SYNTHETIC,
        )
        for i, (phrase, intensity) in enumerate([("walk", 0.6), ("wave", 1.4), ("reach", 1.0)])
    ]


def login(browser, live_server, django_user_model, username: str, role: str):
    user = django_user_model.objects.create_user(username, password="x-Test-pw-9")
    user.groups.add(Group.objects.get_or_create(name=role)[0])
    client = Client()
    client.force_login(user)
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    context.add_cookies(
        [{"name": "sessionid", "value": client.cookies["sessionid"].value, "url": live_server.url}]
    )
    page = context.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda exc: problems.append(f"pageerror: {exc}"))
    page.on(
        "console",
        lambda msg: problems.append(f"console: {msg.text}") if msg.type == "error" else None,
    )
    return user, page, problems


def run_job_now(job_type: str, params: dict, user=None) -> Job:
    """Validate ``params`` as POST /api/jobs/ would, then run the real task body here."""
    from jobs.tasks import run_job
    from learning.job_types import validate_params

    job = Job.objects.create(
        type=job_type, params=validate_params(job_type, params), created_by=user
    )
    run_job(job.pk)
    job.refresh_from_db()
    assert job.state == "succeeded", job.error
    return job


def js_round_tenth(v: float) -> float:
    """Math.round(v * 10) / 10 within [-1, 1], as the page rounds (half up, not half even)."""
    return math.floor(max(-1.0, min(1.0, v)) * 10 + 0.5) / 10


def expected_means(suggestion: dict, start: int, end: int) -> dict[str, float]:
    step = max(int(suggestion["frame_step"]), 1)
    out = {}
    for f in FACTORS:
        curve = suggestion["curves"][f]
        vals = [
            v
            for i, v in enumerate(curve)
            if start <= i * step < end and v is not None and math.isfinite(v)
        ]
        # No sample in the span: the page leaves the factor as it was (0 in a new draft).
        out[f] = js_round_tenth(sum(vals) / len(vals)) if vals else 0.0
    return out


def test_the_knobs_preview_in_place_and_create_a_take_that_plays(
    browser, live_server, django_user_model
):
    take = make_take("synthetic punch knobs")
    make_reference_takes()
    researcher, page, problems = login(
        browser, live_server, django_user_model, "knob-researcher", "researcher"
    )
    previews: list[str] = []
    page.on("request", lambda r: previews.append(r.url) if "/effort/preview/" in r.url else None)
    page.goto(f"{live_server.url}/viewer/?takes={take.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)
    page.wait_for_selector("#effort-panel:not([hidden])", timeout=10000)
    # Four sliders, -2..2 step 0.1, the poles at their ends.
    for f, left, right in [
        ("space", "Indirect", "Direct"),
        ("weight", "Light", "Strong"),
        ("time", "Sustained", "Sudden"),
        ("flow", "Free", "Bound"),
    ]:
        slider = page.locator(f"#ek-{f}")
        assert (slider.get_attribute("min"), slider.get_attribute("max")) == ("-2", "2")
        assert slider.get_attribute("step") == "0.1"
        assert page.inner_text(f"#ek-left-{f}") == left
        assert page.inner_text(f"#ek-right-{f}") == right
    assert page.is_hidden("#ek-badge")
    assert page.is_disabled("#ek-create")  # nothing turned yet

    page.evaluate("() => { __viewer.pause(); __viewer.setFrame(30); }")
    before = page.evaluate(DRAWN_JOINTS, 0)
    assert before["frame"] == 30

    # Drag the Time knob towards Sudden with the mouse (input events while dragging, one
    # debounced preview after), then wait for the preview to be drawn.
    box = page.locator("#ek-time").bounding_box()
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + box["width"] / 2, y)
    page.mouse.down()
    for k in range(1, 9):
        page.mouse.move(box["x"] + box["width"] * (0.5 + 0.04 * k), y)
        page.wait_for_timeout(20)
    page.mouse.up()
    page.wait_for_function(
        """() => { const e = __viewer.effort; return e.shown !== null
                   && e.phase === 'idle' && e.shown.time === e.values.time; }""",
        timeout=30000,
    )
    effort = page.evaluate("() => __viewer.effort")
    value = effort["values"]["time"]
    assert 0.5 <= value <= 2, effort["values"]
    assert effort["previewError"] is None
    # Debounced: far fewer requests than the drag's input events, and the last one is the value.
    assert 1 <= len(previews) <= 4, previews
    assert f"time={value:g}" in previews[-1] and "space=0" in previews[-1], previews[-1]
    assert page.is_visible("#ek-badge")
    assert page.locator(".legend-item .badge-preview").count() == 1
    assert page.inner_text("#ek-value-time") == f"+{value:g}"
    assert "Sudden" in page.inner_text("#ek-readout-time")
    assert page.inner_text("#ek-pred-time").startswith("model: ") and "→" in page.inner_text(
        "#ek-pred-time"
    )

    # Same slot, same playback time, and the figure is drawn elsewhere.
    after = page.evaluate(DRAWN_JOINTS, 0)
    assert page.evaluate("() => __viewer.frame") == 30
    assert page.evaluate("() => __viewer.viewer.actors.length") == 1
    assert len(after["points"]) == len(before["points"])
    moved = max(
        abs(a - b)
        for pa, pb in zip(after["points"], before["points"], strict=True)
        for a, b in zip(pa, pb, strict=True)
    )
    assert moved > 1e-3, moved

    # Reset draws the take itself again, with no request.
    n = len(previews)
    page.click("#ek-reset")
    page.wait_for_function("() => __viewer.effort.shown === null", timeout=5000)
    assert len(previews) == n
    again = page.evaluate(DRAWN_JOINTS, 0)
    flat = [c for p in again["points"] for c in p]
    assert flat == pytest.approx([c for p in before["points"] for c in p], abs=1e-6)
    assert page.is_hidden("#ek-badge")

    # Back to the turned knob (keyboard this time), then Create take.
    page.evaluate("(v) => __viewer.setKnob('time', v, {now: true})", value)
    page.wait_for_function("() => __viewer.effort.shown !== null", timeout=30000)
    page.wait_for_timeout(200)
    page.screenshot(path="/tmp/ems-e2e-effort-viewer.png")
    page.click("#ek-create")
    page.wait_for_function("() => __viewer.effort.jobId !== null", timeout=15000)
    job_id = page.evaluate("() => __viewer.effort.jobId")
    job = Job.objects.get(pk=job_id)
    assert job.type == "effort_edit"
    assert job.params["take"] == take.pk
    assert job.params["time"] == pytest.approx(value)
    assert all(job.params[f] == 0 for f in ("space", "weight", "flow"))
    assert job.created_by_id == researcher.pk
    # The worker's part, here and now (as tests/e2e/test_job_pages.py runs jobs).
    from jobs.tasks import run_job

    run_job(job_id)
    job.refresh_from_db()
    assert job.state == "succeeded", job.error
    created = str(job.result["take"])
    page.wait_for_function(f"() => __viewer.effort.createdTake === '{created}'", timeout=30000)
    assert [t["id"] for t in page.evaluate("() => __viewer.takes")] == [str(take.pk), created]
    assert f"Created take #{created}" in page.inner_text("#ek-job")
    assert f"takes={take.pk},{created}" in page.url
    legend = page.inner_text("#take-legend")
    assert Take.objects.get(pk=created).name in legend
    # ... and it plays: the clock runs and the new take's figure changes frame.
    assert page.evaluate("() => __viewer.playing") is True
    f0 = page.evaluate("() => __viewer.viewer.actors[1].frame")
    page.wait_for_function(f"() => __viewer.viewer.actors[1].frame !== {f0}", timeout=10000)
    page.evaluate("() => __viewer.pause()")
    page.wait_for_timeout(200)
    page.screenshot(path="/tmp/ems-e2e-effort-viewer-created.png")
    assert page.is_hidden("#viewer-message")
    assert problems == []


def test_viewers_get_no_knobs(browser, live_server, django_user_model):
    take = make_take("synthetic punch for a viewer")
    _, page, problems = login(browser, live_server, django_user_model, "just-viewer", "viewer")
    page.goto(f"{live_server.url}/viewer/?takes={take.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)
    assert page.is_hidden("#effort-panel")
    assert page.evaluate("() => __viewer.effort") is None
    assert problems == []


def test_an_expert_copies_the_model_suggestion_into_an_annotation(
    browser, live_server, django_user_model
):
    take = make_take("synthetic punch suggested", seed=2)
    make_reference_takes()
    expert, page, problems = login(
        browser, live_server, django_user_model, "lma-suggest", "laban_expert"
    )
    # No suggestion yet: no lane.
    page.goto(f"{live_server.url}/annotate/{take.pk}/")
    page.wait_for_function(
        "() => window.__annotate && window.__annotate.ready === true", timeout=30000
    )
    assert page.evaluate("() => document.body.dataset.suggestion") == "none"
    assert page.locator("#tl-suggestion").count() == 0

    run_job_now("effort_predict", {"take": take.pk})
    page.reload()
    page.wait_for_function(
        "() => window.__annotate && window.__annotate.ready === true", timeout=30000
    )
    page.wait_for_selector("#tl-suggestion", timeout=10000)
    sug = page.evaluate("() => __annotate.suggestion")
    label = page.inner_text("#tl-suggestion-label")
    assert label == f"Model suggestion ({sug['model_name']}) — not an expert annotation"
    assert page.locator("#tl-suggestion path.tl-sug-curve").count() >= 1
    # The lane is not an annotation: no annotation block, nothing stored.
    assert page.locator(".tl-ann").count() == 0
    assert EffortAnnotation.objects.count() == 0

    frames = page.evaluate("() => __annotate.state.frameCount")
    start, end = 10, 10 + frames // 2
    page.evaluate(f"() => __annotate.mark({start}, {end})")
    page.click("#btn-copy-suggestion")
    want = expected_means(sug, start, end)
    draft = page.evaluate("() => __annotate.state.draft")
    assert (draft["start_frame"], draft["end_frame"]) == (start, end)
    for f in FACTORS:
        assert draft[f] == pytest.approx(want[f], abs=1e-9), (f, draft, want)
        assert float(page.input_value(f"#f-{f}")) == pytest.approx(want[f], abs=1e-9)
    assert "Copied the model's mean" in page.inner_text("#mark-status")
    page.wait_for_timeout(300)
    page.screenshot(path="/tmp/ems-e2e-effort-annotate.png", full_page=True)
    # Pre-filled only: nothing is saved until the expert saves.
    assert EffortAnnotation.objects.count() == 0

    # The expert corrects one factor and saves through the normal path.
    page.focus("#f-weight")
    page.keyboard.press("ArrowRight")  # +0.05
    page.click("#ed-save")
    page.wait_for_function("() => window.__annotate.annotations.length === 1", timeout=10000)
    saved = EffortAnnotation.objects.get(annotator=expert, take=take)
    assert (saved.start_frame, saved.end_frame, saved.body_region) == (start, end, "whole_body")
    assert saved.space == pytest.approx(want["space"], abs=1e-6)
    assert saved.time == pytest.approx(want["time"], abs=1e-6)
    assert saved.flow == pytest.approx(want["flow"], abs=1e-6)
    assert saved.weight == pytest.approx(min(want["weight"] + 0.05, 1.0), abs=1e-6)

    # With nothing selected, Copy reads the suggestion's whole take (and still saves nothing).
    page.locator("canvas").first.click()
    page.keyboard.press("Escape")
    page.keyboard.press("Escape")
    page.wait_for_function("() => __annotate.state.draft === null", timeout=5000)
    page.click("#btn-copy-suggestion")
    draft = page.evaluate("() => __annotate.state.draft")
    assert (draft["start_frame"], draft["end_frame"]) == (0, min(sug["frames"], frames))
    assert draft["id"] is None
    whole = expected_means(sug, 0, min(sug["frames"], frames))
    assert all(draft[f] == pytest.approx(whole[f], abs=1e-9) for f in FACTORS), (draft, whole)
    assert EffortAnnotation.objects.count() == 1
    assert problems == []
