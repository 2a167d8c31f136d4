"""Issue 22 in a real headless Chromium: the shaded body, the overlays, compare offsets and a
framing that keeps walks large."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from tests.e2e.test_viewer import CANVAS_PROBE, make_take, open_viewer

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

SHOTS = Path(tempfile.gettempdir())


def drawn_pixels(page) -> int:
    return page.evaluate(CANVAS_PROBE)["drawn"]


def test_the_body_is_drawn_and_covers_far_more_than_the_stick_figure(logged_in_page, live_server):
    page = logged_in_page
    take = make_take("synthetic reach", "reach")
    open_viewer(page, live_server, [take])
    page.evaluate("() => { window.__viewer.pause(); window.__viewer.setFrame(20); }")
    assert page.evaluate("() => window.__viewer.viewer.actors[0].drawn") == "body"
    body = drawn_pixels(page)
    page.screenshot(path=str(SHOTS / "ems-e2e-body.png"))
    page.keyboard.press("b")
    assert page.evaluate("() => window.__viewer.viewer.actors[0].drawn") == "stick"
    stick = drawn_pixels(page)
    page.screenshot(path=str(SHOTS / "ems-e2e-stick.png"))
    assert body > 1.8 * stick, (body, stick)
    # A click on the middle of the body's thigh (no joint near) picks a joint of that bone.
    page.keyboard.press("b")
    spot = page.evaluate(
        """() => { const v = window.__viewer.viewer; const a = v.actors[0];
          const hip = a.names.indexOf('LeftUpLeg'); const knee = a.names.indexOf('LeftLeg');
          const m = a.worldPoint(hip).lerp(a.worldPoint(knee), 0.5).project(v.camera);
          const r = v.renderer.domElement.getBoundingClientRect();
          return { x: r.left + ((m.x + 1) / 2) * r.width,
                   y: r.top + ((1 - m.y) / 2) * r.height }; }"""
    )
    page.mouse.click(spot["x"], spot["y"])
    assert page.evaluate("() => window.__viewer.picked?.name") in {"LeftUpLeg", "LeftLeg"}
    page.keyboard.press("Escape")
    page.keyboard.press("b")
    # Remembered for the next page, and one key brings the body back.
    page.reload()
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true")
    assert page.evaluate("() => window.__viewer.viewer.drawing") == "stick"
    page.keyboard.press("b")
    assert page.evaluate("() => window.__viewer.viewer.actors[0].drawn") == "body"
    assert page.js_errors == []


def pick_joint(page, take: int, name: str) -> int:
    """Pick a joint by name (as a click on it would) and return its index."""
    return page.evaluate(
        f"""() => {{ const v = window.__viewer.viewer; const a = v.actors[{take}];
          const p = a.names.indexOf({name!r});
          v.setPicked(v._pickResult({take}, p)); return p; }}"""
    )


def test_trails_and_curves_follow_the_playhead(logged_in_page, live_server):
    page = logged_in_page
    take = make_take("synthetic wave", "wave")
    open_viewer(page, live_server, [take])
    page.evaluate("() => window.__viewer.pause()")
    page.check("#vt-trails")
    page.check("#vt-axes")
    hand = pick_joint(page, 0, "RightHand")
    assert page.is_visible("#viewer-curves")
    probe = f"""() => {{ const v = window.__viewer.viewer; const a = v.actors[0];
        const d = a.overlays.drawn; const t = window.__viewerTools.charts;
        const i = (a.frame * a.points + {hand}) * 3;
        const m = new v.marker.matrix.constructor();
        a.overlays.dots.getMatrixAt(0, m);
        return {{ frame: a.frame, trails: d.trails,
                  newest: [m.elements[12], m.elements[13], m.elements[14]],
                  joint: Array.from(a.positions.slice(i, i + 3)),
                  axes: a.overlays.axes.visible,
                  head: Number(t.speed._playhead.getAttribute('x1')),
                  expected: t.speed.model.x(v.time),
                  lines: t.speed.lineCount + t.angle.lineCount }}; }}"""
    page.evaluate("() => window.__viewer.setFrame(10)")
    early = page.evaluate(probe)
    page.evaluate("() => window.__viewer.setFrame(45)")
    late = page.evaluate(probe)
    for s in (early, late):
        assert s["trails"][0]["joint"] == hand and s["trails"][0]["dots"] > 5
        # The trail ends at the joint, now; the curves' playhead is at the clock.
        assert s["newest"] == pytest.approx(s["joint"], abs=1e-5)
        assert s["head"] == pytest.approx(s["expected"], abs=0.15)
        assert s["axes"] is True and s["lines"] == 2
    assert late["head"] > early["head"] + 50
    assert late["newest"] != pytest.approx(early["newest"], abs=1e-3)
    # Clicking the curve seeks the clock.
    box = page.locator("#curve-speed .time-chart-svg").bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.3, box["y"] + box["height"] / 2)
    assert page.evaluate("() => window.__viewer.frame") < 45
    page.screenshot(path=str(SHOTS / "ems-e2e-trails.png"))
    assert "trails=1" in page.url and "axes=1" in page.url
    assert page.js_errors == []


def test_a_time_offset_moves_one_takes_phrase_and_is_kept_in_the_url(logged_in_page, live_server):
    page = logged_in_page
    takes = [make_take("synthetic punch A", "punch"), make_take("synthetic punch B", "punch")]
    open_viewer(page, live_server, takes)
    page.evaluate("() => { window.__viewer.pause(); window.__viewer.setFrame(30); }")
    frames = page.evaluate("() => window.__viewer.viewer.actors.map((a) => a.frame)")
    assert frames == [30, 30]
    page.fill("#vt-offset-1", "0.5")
    page.dispatch_event("#vt-offset-1", "change")
    page.evaluate("() => window.__viewer.setFrame(30)")
    frames = page.evaluate("() => window.__viewer.viewer.actors.map((a) => a.frame)")
    assert frames == [30, 15]  # 30 fps: half a second later, 15 frames behind
    assert "offsets=0,0.5" in page.url
    # Dragging B's bar to the right shifts it further.
    bar = page.locator('.vt-bar[data-take="1"]').bounding_box()
    x, y = bar["x"] + bar["width"] / 2, bar["y"] + bar["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 80, y, steps=5)
    page.mouse.up()
    offset = page.evaluate("() => window.__viewer.viewer.actors[1].timing.offset")
    assert offset > 0.6
    # Rate: B at 2x reaches frame 30 of its own by global frame 15 past its start.
    page.fill("#vt-offset-1", "0")
    page.dispatch_event("#vt-offset-1", "change")
    page.fill("#vt-rate-1", "2")
    page.dispatch_event("#vt-rate-1", "change")
    page.evaluate("() => window.__viewer.setFrame(15)")
    assert page.evaluate("() => window.__viewer.viewer.actors.map((a) => a.frame)") == [15, 30]
    page.reload()
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true")
    timing = page.evaluate("() => window.__viewer.viewer.actors.map((a) => a.timing)")
    assert timing == [{"offset": 0, "rate": 1}, {"offset": 0, "rate": 2}]
    assert page.js_errors == []


def test_a_rig_the_body_cannot_map_is_a_stick_figure_with_a_note(logged_in_page, live_server):
    import dataclasses

    from motionlab import synthetic
    from motions import services
    from motions.models import Take

    motion = synthetic.phrase("wave", seconds=1.0)
    names = tuple(f"j{i}" for i in range(len(motion.skeleton.names)))
    skeleton = dataclasses.replace(motion.skeleton, names=names)
    odd = services.create_take_from_motion(
        motion=dataclasses.replace(motion, skeleton=skeleton),
        meta=services.TakeMeta(name="synthetic odd rig", content="wave"),
        source=Take.Source.SYNTHETIC,
    )
    open_viewer(page := logged_in_page, live_server, [odd])
    page.evaluate("() => { window.__viewer.pause(); window.__viewer.setFrame(10); }")
    assert page.evaluate("() => window.__viewer.viewer.actors[0].drawn") == "stick"
    note = page.locator(".mv-note")
    assert note.is_visible() and "stick figure" in note.inner_text()
    assert drawn_pixels(page) > 500  # never a blank canvas
    assert page.js_errors == []


SHARE = """(frames) => { const v = window.__viewer.viewer; const a = v.actors[0];
  const w = v.container.clientWidth; const h = v.container.clientHeight; const out = [];
  for (const f of frames) { v.setFrame(f); const b = a.screenBox(v.camera, w, h);
    const inside = b && b.x0 >= -2 && b.x1 <= w + 2 && b.y0 >= -2 && b.y1 <= h + 2;
    out.push(b ? { f, share: (b.y1 - b.y0) / h, inside } : { f, share: 0, inside: false }); }
  return out; }"""


def test_a_bandai_walk_stays_large_at_every_frame_and_frame_all_is_one_key_away(
    logged_in_page, live_server, motion_data_dir
):
    from motions import services

    path = (
        motion_data_dir / "bandai-namco-motiondataset-1" / "data" / "dataset-1_walk_active_001.bvh"
    )
    if not path.is_file():
        from tests.conftest import skip_or_fail

        skip_or_fail(f"{path} is absent")
    take = services.import_motion_path(path=path, meta=services.TakeMeta(name="Bandai walk"))
    page = logged_in_page
    open_viewer(page, live_server, [take])
    page.evaluate("() => window.__viewer.pause()")
    count = page.evaluate("() => window.__viewer.frameCount")
    frames = [round(i * (count - 1) / 11) for i in range(12)]
    assert page.evaluate("() => window.__viewer.viewer.framingUsed") == "body"
    assert page.evaluate("() => window.__viewer.viewer.followRoot") is True
    close = page.evaluate(SHARE, frames)
    page.screenshot(path=str(SHOTS / "ems-e2e-bandai-walk.png"))
    assert all(s["inside"] for s in close), close
    assert min(s["share"] for s in close) > 0.35, close
    # A frames the whole path: the walker is smaller; F comes back to the body.
    page.locator("canvas").focus()
    page.keyboard.press("a")
    assert page.evaluate("() => window.__viewer.viewer.framingUsed") == "all"
    whole = page.evaluate(SHARE, frames)
    assert min(s["share"] for s in whole) < min(s["share"] for s in close)
    page.keyboard.press("f")
    assert page.evaluate("() => window.__viewer.viewer.framingUsed") == "body"
    # Foot contacts: a walk plants its feet in turn (both at times, one at others).
    page.check("#vt-contacts")
    planted = page.evaluate(
        """(frames) => { const v = window.__viewer.viewer; const a = v.actors[0];
          return frames.map((f) => {
            v.setFrame(f); return a.overlays.drawn.planted.length; }); }""",
        list(range(0, count, 3)),
    )
    ankles = page.evaluate("() => window.__viewer.viewer.actors[0].overlays.ankles.length")
    assert ankles == 2
    assert sum(1 for n in planted if n >= 1) > len(planted) * 0.4, planted
    assert any(n < ankles for n in planted), planted
    page.evaluate(f"() => window.__viewer.setFrame({planted.index(max(planted)) * 3})")
    page.screenshot(path=str(SHOTS / "ems-e2e-contacts.png"))
    assert page.js_errors == []


def test_the_survey_shows_clip_and_control_with_the_same_body(
    browser, live_server, django_user_model
):
    from tests.e2e.test_expert_flow import login, ready_campaign
    from tests.e2e.test_expert_flow import make_take as make_punch

    researcher, page, errors = login(browser, live_server, django_user_model, "r22", "researcher")
    campaign = ready_campaign(
        researcher,
        make_punch("synthetic punch low", 0.5, 2),
        make_punch("synthetic punch high", 1.5, 3),
    )
    page.goto(f"{live_server.url}/survey/{campaign.pk}/")
    page.wait_for_function("() => window.__survey && window.__survey.ready", timeout=30_000)
    sides = page.evaluate(
        """() => window.__survey.viewer().actors.map((a) => ({ drawn: a.drawn,
             parts: a.body.plan.capsules.length + a.body.plan.ellipsoids.length,
             color: '#' + a.color.getHexString() }))"""
    )
    assert len(sides) == 2
    assert [s["drawn"] for s in sides] == ["body", "body"]
    # Same body plan and colour on both sides: only the motion differs.
    assert sides[0]["parts"] == sides[1]["parts"] > 20
    assert sides[0]["color"] == sides[1]["color"]
    page.screenshot(path=str(SHOTS / "ems-e2e-survey-body.png"))
    assert errors == []
