"""The viewer plays takes in a real headless Chromium: the canvas shows a drawn, moving skeleton."""

from __future__ import annotations

import pytest

from motionlab import synthetic
from motions import services
from motions.models import Take

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

# Reads the WebGL canvas back through a 2D canvas: the count of pixels unlike the corner
# (background) colour, and a coarse 32x32 signature of the image to compare two frames.
CANVAS_PROBE = """() => {
  const src = document.querySelector('canvas');
  const c = document.createElement('canvas');
  c.width = src.width; c.height = src.height;
  const g = c.getContext('2d');
  g.drawImage(src, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  const bg = [d[0], d[1], d[2]];
  let drawn = 0;
  const sig = new Array(32 * 32).fill(0);
  for (let y = 0; y < c.height; y++) {
    for (let x = 0; x < c.width; x++) {
      const i = (y * c.width + x) * 4;
      const diff = Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]);
      if (diff > 60) {
        drawn++;
        sig[Math.floor(y * 32 / c.height) * 32 + Math.floor(x * 32 / c.width)]++;
      }
    }
  }
  return {drawn, sig, width: c.width, height: c.height};
}"""


def make_take(name: str, phrase: str) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase(phrase, seconds=2.0, intensity=1.5),
        meta=services.TakeMeta(name=name, content=phrase),
        source=Take.Source.SYNTHETIC,
    )


def open_viewer(page, live_server, takes: list[Take]) -> None:
    ids = ",".join(str(t.pk) for t in takes)
    page.goto(f"{live_server.url}/viewer/?takes={ids}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)


def test_the_viewer_draws_a_skeleton_that_moves_between_frames(logged_in_page, live_server):
    page = logged_in_page
    take = make_take("synthetic wave", "wave")
    open_viewer(page, live_server, [take])
    page.evaluate("() => window.__viewer.pause()")
    page.evaluate("() => window.__viewer.setFrame(0)")
    first = page.evaluate(CANVAS_PROBE)
    page.evaluate("() => window.__viewer.setFrame(25)")
    later = page.evaluate(CANVAS_PROBE)
    assert first["drawn"] > 500, first["drawn"]  # a skeleton, not an empty scene
    moved = sum(abs(a - b) for a, b in zip(first["sig"], later["sig"], strict=True))
    assert moved > 100, moved
    assert page.js_errors == []


def test_playing_advances_the_frame_and_the_label_says_synthetic(logged_in_page, live_server):
    page = logged_in_page
    takes = [make_take("synthetic walk", "walk"), make_take("synthetic punch", "punch")]
    open_viewer(page, live_server, takes)
    page.evaluate("() => { window.__viewer.setFrame(0); window.__viewer.play(); }")
    page.wait_for_function("() => window.__viewer.frame > 5", timeout=10000)
    assert page.evaluate("() => window.__viewer.playing") is True
    text = page.inner_text("body").lower()
    assert "synthetic" in text and "synthetic walk" in text and "synthetic punch" in text
    page.screenshot(path=str(live_server_screenshot()))
    assert page.js_errors == []


def test_a_paused_viewer_stops_drawing_and_draws_again_when_orbited(logged_in_page, live_server):
    """Rendering is on demand: no GPU work while paused and still, a redraw on a drag."""
    page = logged_in_page
    take = make_take("synthetic wave", "wave")
    open_viewer(page, live_server, [take])
    page.evaluate("() => { window.__viewer.pause(); window.__viewer.setFrame(10); }")
    page.wait_for_timeout(1500)  # let the orbit damping settle
    before = page.evaluate("() => window.__viewer.renders")
    page.wait_for_timeout(1000)
    assert page.evaluate("() => window.__viewer.renders") == before
    assert page.evaluate(CANVAS_PROBE)["drawn"] > 500  # the last frame stays on screen

    box = page.locator("canvas").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 120, y + 10, steps=6)
    page.mouse.up()
    page.wait_for_timeout(300)
    assert page.evaluate("() => window.__viewer.renders") > before
    page.evaluate("() => window.__viewer.play()")
    page.wait_for_function("() => window.__viewer.frame > 15", timeout=10000)
    assert page.evaluate("() => window.__viewer.renders") > before + 3
    assert page.js_errors == []


def test_a_missing_take_shows_an_error_instead_of_a_blank_page(logged_in_page, live_server):
    page = logged_in_page
    page.goto(f"{live_server.url}/viewer/?takes=987654")
    page.wait_for_function(
        "() => window.__viewer && window.__viewer.errors && window.__viewer.errors.length > 0",
        timeout=20000,
    )
    assert "987654" in page.inner_text("body") or "not found" in page.inner_text("body").lower()


def test_the_take_list_links_into_the_viewer(logged_in_page, live_server):
    page = logged_in_page
    take = make_take("synthetic reach", "reach")
    page.goto(f"{live_server.url}/takes/")
    page.wait_for_selector("text=synthetic reach", timeout=20000)
    link = page.locator("a", has_text="synthetic reach").first
    assert f"takes={take.pk}" in (link.get_attribute("href") or "")


def test_a_take_of_unknown_units_is_drawn_at_the_height_of_the_known_ones(
    logged_in_page, live_server
):
    """A BVH that declares no unit (CMU cgspeed) beside one in cm: it was drawn 1 unit = 1 m,
    a giant beside a dot. It is now scaled to the known take's height, the readout and the
    legend say so, and picking on it still reports positions in its own file units."""
    page = logged_in_page
    known = services.create_take_from_motion(
        motion=synthetic.phrase("walk", seconds=2.0, intensity=1.0),
        meta=services.TakeMeta(name="walk in cm", content="walk"),
        source=Take.Source.SYNTHETIC,
        provenance={"units": "cm"},
    )
    # No unit in the provenance: the frames say "unknown", as for an undeclared BVH import.
    unknown = services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0, intensity=1.5, seed=3),
        meta=services.TakeMeta(name="punch of unknown units", content="punch"),
        source=Take.Source.SYNTHETIC,
    )
    open_viewer(page, live_server, [known, unknown])
    page.evaluate("() => { window.__viewer.pause(); window.__viewer.setFrame(0); }")
    state = page.evaluate(
        """() => { const v = window.__viewer.viewer;
          return { units: v.actors.map((a) => a.units), fitted: v.actors.map((a) => a.fitted),
                   heights: v.actors.map((a) => a.bounds.height),
                   framing: v.framing().map((f) => f.height),
                   hud: document.getElementById('viewer-hud').textContent,
                   legend: document.getElementById('take-legend').innerText }; }"""
    )
    assert state["units"] == ["cm", "unknown"] and state["fitted"] == [False, True]
    assert state["heights"][1] == pytest.approx(state["heights"][0], rel=1e-3)
    ratio = state["framing"][1] / state["framing"][0]
    assert 0.75 < ratio < 1.33, state["framing"]
    assert "1 take of unknown units (punch of unknown units) scaled" in state["hud"]
    assert "not to scale" not in state["hud"]
    assert "units unknown · scaled ×" in state["legend"]

    # Click the fitted take's highest joint where it is drawn: it is picked, in file units.
    spot = page.evaluate(
        """() => { const v = window.__viewer.viewer; const a = v.actors[1];
          let best = -1; let y = -Infinity;
          for (let p = 0; p < a.points; p += 1) {
            const py = a.positions[(a.frame * a.points + p) * 3 + 1];
            if (!a.hiddenPoints[p] && py > y) { y = py; best = p; } }
          const w = a.worldPoint(best, a.offset.clone()).project(v.camera);
          const r = v.renderer.domElement.getBoundingClientRect();
          const i = (a.frame * a.points + best) * 3;
          return { x: r.left + ((w.x + 1) / 2) * r.width, y: r.top + ((1 - w.y) / 2) * r.height,
                   point: best, raw: Array.from(a._frames.positions.slice(i, i + 3)) }; }"""
    )
    picked = page.evaluate(f"() => window.__viewer.pickAt({spot['x']}, {spot['y']})")
    assert picked is not None and picked["take"] == 1, picked
    assert picked["point"] == spot["point"]
    assert picked["units"] == "unknown"
    assert picked["position"] == pytest.approx(spot["raw"], rel=1e-4, abs=1e-3)
    assert page.js_errors == []


def live_server_screenshot():
    import tempfile
    from pathlib import Path

    return Path(tempfile.gettempdir()) / "ems-e2e-viewer.png"
