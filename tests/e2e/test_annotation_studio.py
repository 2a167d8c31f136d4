"""Issue 21's browser acceptance: the annotation studio. An expert zooms the timeline (to single
frames on an 18-minute CMU take), drags an annotation edge to a frame, deletes and undoes, redoes,
loops a segment and reads the curves lane; each step asserts what the page shows."""

from __future__ import annotations

import itertools
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from laban import eaf
from laban.models import EffortAnnotation
from motionlab import synthetic
from motions import services
from motions.models import Segment, Take, TakeVideo
from tests.conftest import data_files, skip_or_fail
from tests.e2e.test_expert_flow import login as expert_login

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

READY = "() => window.__annotate && window.__annotate.ready === true"
SHOTS = Path(os.environ.get("EMS_SCREENSHOTS", tempfile.gettempdir()))


def make_take(name: str = "synthetic punch", seconds: float = 4.0) -> Take:
    return services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=seconds, intensity=1.2, seed=3),
        meta=services.TakeMeta(name=name, content="punch"),
        source=Take.Source.SYNTHETIC,
    )


def login(browser, live_server, django_user_model, username: str, role: str):
    """The expert flow's signed-in page, a little taller: the timeline's lanes and the video
    panel are dragged and clicked where they are, not scrolled to."""
    user, page, errors = expert_login(browser, live_server, django_user_model, username, role)
    page.set_viewport_size({"width": 1280, "height": 900})
    return user, page, errors


def open_page(page, live_server, take: Take) -> None:
    page.goto(f"{live_server.url}/annotate/{take.pk}/")
    page.wait_for_function(READY, timeout=60000)
    page.locator("canvas").first.click()  # keyboard focus on the page, not a form field


def view(page) -> dict:
    return page.evaluate("() => window.__annotate.view")


def boundary_x(page, track_selector: str, boundary: float) -> tuple[float, float]:
    """Page coordinates of frame boundary ``boundary`` on a track, in the current view."""
    box = page.locator(track_selector).first.bounding_box()
    v = view(page)
    x = box["x"] + (boundary - v["start"]) / (v["end"] - v["start"]) * box["width"]
    return x, box["y"] + box["height"] / 2


def test_an_expert_zooms_drags_an_edge_deletes_undoes_and_loops(
    browser, live_server, django_user_model
):
    take = make_take()
    n = take.frame_count
    expert, page, errors = login(browser, live_server, django_user_model, "lma-a", "laban_expert")
    segment = Segment.objects.create(take=take, name="Reach", start_frame=40, end_frame=70)
    open_page(page, live_server, take)

    # an annotation over frames 10-30 (end exclusive), saved through the page
    page.evaluate("() => window.__annotate.mark(10, 30)")
    page.evaluate("() => window.__annotate.save()")
    page.wait_for_function("() => window.__annotate.annotations.length === 1")
    ann = EffortAnnotation.objects.get(take=take)
    assert (ann.start_frame, ann.end_frame) == (10, 30)

    # 1. zoom: + zooms about the playhead, the label says which frames are in view; \ shows all
    assert page.locator("#tl-zoom-label").inner_text() == f"whole take ({n} frames)"
    page.keyboard.press("Escape")
    page.keyboard.press("+")
    page.keyboard.press("+")
    v = view(page)
    assert v["end"] - v["start"] == pytest.approx(n / 2.25, rel=1e-6)
    assert "in view" in page.locator("#tl-zoom-label").inner_text()
    assert page.locator("#tl-mm-window").is_visible()
    page.keyboard.press("\\")
    assert view(page) == {"start": 0, "end": n}
    # the wheel over a track zooms about the pointer: the frame under it stays under it
    x, y = boundary_x(page, ".tl-ruler .tl-track", n / 4)
    page.mouse.move(x, y)
    page.mouse.wheel(0, -300)
    page.wait_for_function(f"() => window.__annotate.view.end - window.__annotate.view.start < {n}")
    v = view(page)
    assert (n / 4 - v["start"]) / (v["end"] - v["start"]) == pytest.approx(0.25, abs=0.01)
    # Shift+wheel scrolls the zoomed view later
    page.keyboard.down("Shift")
    page.mouse.wheel(0, 200)
    page.keyboard.up("Shift")
    page.wait_for_function(f"() => window.__annotate.view.start > {v['start'] + 0.5}")

    # 2. drag the annotation's end edge to frame boundary 37 in a view of frames 0-50
    page.evaluate("() => window.__annotate.setView(0, 50)")
    block = f".tl-ann[data-annotation='{ann.pk}']"
    edge = page.locator(f"{block} .tl-edge-end")
    ebox = edge.bounding_box()
    page.mouse.move(ebox["x"] + ebox["width"] / 2, ebox["y"] + ebox["height"] / 2)
    page.mouse.down()
    x, y = boundary_x(page, ".tl-region .tl-track", 37.2)  # snaps to 37
    page.mouse.move(x - 20, y, steps=3)
    page.mouse.move(x, y, steps=3)
    page.mouse.up()
    page.wait_for_function(
        f"() => window.__annotate.annotations.find((a) => a.id === {ann.pk}).end_frame === 37"
    )
    ann.refresh_from_db()
    assert (ann.start_frame, ann.end_frame) == (10, 37)
    # frames 10-37 of the 0-50 view: 20% in, 54% wide
    assert page.locator(block).evaluate("(b) => [b.style.left, b.style.width]") == ["20%", "54%"]
    assert "move end" in page.evaluate("() => window.__annotate.history.undo")

    # 3. Ctrl+Z puts the edge back, Ctrl+Shift+Z moves it again
    page.locator("canvas").first.click()
    page.keyboard.press("Control+z")
    page.wait_for_function(
        f"() => window.__annotate.annotations.find((a) => a.id === {ann.pk}).end_frame === 30"
    )
    ann.refresh_from_db()
    assert ann.end_frame == 30
    page.keyboard.press("Control+Shift+z")
    page.wait_for_function(
        f"() => window.__annotate.annotations.find((a) => a.id === {ann.pk}).end_frame === 37"
    )
    assert EffortAnnotation.objects.get(pk=ann.pk).end_frame == 37

    # 4. delete with the key: no confirm, an "Undo" toast; Ctrl+Z restores it with its values
    page.evaluate(f"() => window.__annotate.select({ann.pk})")
    page.locator("canvas").first.click()
    page.keyboard.press("Delete")
    page.wait_for_function("() => window.__annotate.annotations.length === 0")
    toast = page.locator("#an-undo")
    assert toast.is_visible()
    assert "Deleted whole body 10–37" in toast.inner_text()
    assert page.locator("#an-undo-btn").inner_text() == "Undo"
    assert not EffortAnnotation.objects.filter(take=take).exists()
    page.keyboard.press("Control+z")
    page.wait_for_function("() => window.__annotate.annotations.length === 1")
    restored = EffortAnnotation.objects.get(take=take)
    assert (restored.start_frame, restored.end_frame, restored.annotator_id) == (10, 37, expert.pk)
    assert page.locator(f".tl-ann[data-annotation='{restored.pk}']").count() == 1
    # ... and the edge move made before the deletion undoes on the re-created annotation
    page.keyboard.press("Control+z")
    page.wait_for_function("() => window.__annotate.annotations[0].end_frame === 30")
    assert EffortAnnotation.objects.get(pk=restored.pk).end_frame == 30

    # 5. loop the segment: L loops the selected segment, the playhead stays inside it
    page.keyboard.press("\\")
    page.locator(f".tl-seg[data-segment='{segment.pk}']").click()
    page.evaluate("() => window.__annotate.select(null)")
    page.locator("canvas").first.click()
    page.keyboard.press("l")
    assert page.locator("#btn-loop").inner_text() == "⟲ Loop 40–70"
    assert page.locator("#tl-loop").is_visible()
    frames = []
    for _ in range(30):
        page.wait_for_timeout(80)
        frames.append(page.evaluate("() => window.__annotate.viewer().frame"))
    assert all(40 <= f < 70 for f in frames), frames
    assert any(b < a for a, b in itertools.pairwise(frames)), "the loop never wrapped"
    page.keyboard.press("l")
    assert page.locator("#btn-loop").inner_text() == "⟲ Loop"

    # 6. , and . step between annotations; ? opens the keyboard map
    page.keyboard.press(" ")
    page.evaluate("() => window.__annotate.viewer().pause()")
    page.evaluate("() => window.__annotate.viewer().setFrame(0)")
    page.keyboard.press(".")
    assert page.evaluate("() => window.__annotate.viewer().frame") == 10
    assert page.evaluate("() => window.__annotate.state.selectedId") == restored.pk
    page.keyboard.press("?")
    assert page.locator("#keys-panel").evaluate("(d) => d.open")
    assert "Ctrl" in page.locator("#keys-panel").inner_text()

    # 7. the curves lane: speed and acceleration of the chosen region, on the timeline's zoom
    lane = page.locator("#tl-curves")
    assert lane.is_visible()
    speed = page.locator("#tl-curves .tl-curve-speed").get_attribute("d")
    assert speed.startswith("M") and speed.count("L") > 50  # a value per frame of the take
    page.select_option("#tl-curves-choice", "region:right_arm")
    assert (
        page.locator("#tl-curves")
        .get_attribute("aria-label")
        .startswith("Motion curves of Right arm")
    )
    arm = page.locator("#tl-curves .tl-curve-speed").get_attribute("d")
    assert arm != speed
    page.evaluate("() => window.__annotate.setView(20, 40)")
    assert page.locator(".tl-curves-svg").get_attribute("viewBox") == "20.000 0 20.000 100"
    page.evaluate("() => window.__annotate.viewer().setFrame(30)")
    now = page.locator("#tl-curves-now").inner_text()
    assert now.startswith("at the playhead: ") and "/s ·" in now and "/s²" in now
    # 8. ELAN: the export link, and an .eaf imported through the Import button
    assert page.locator("#export-eaf").get_attribute("href") == (
        f"/api/takes/{take.pk}/annotations/eaf/"
    )
    before = list(
        EffortAnnotation.objects.filter(take=take).values_list("start_frame", "end_frame")
    )
    body = eaf.export_eaf(take=take, annotations=EffortAnnotation.objects.filter(take=take))
    EffortAnnotation.objects.filter(take=take).delete()
    path = SHOTS / f"take-{take.pk}.eaf"
    path.write_bytes(body)
    page.set_input_files("#import-file", str(path))
    page.wait_for_function(
        "() => /Imported 1 annotation from/.test(document.getElementById('io-status').textContent)"
    )
    after = list(EffortAnnotation.objects.filter(take=take).values_list("start_frame", "end_frame"))
    assert after == before == [(10, 30)]
    page.wait_for_function("() => window.__annotate.annotations.length === 1")

    page.locator("#timeline").scroll_into_view_if_needed()
    page.locator("#timeline").screenshot(path=str(SHOTS / "annotation-studio.png"))
    assert errors == []


def long_cmu_take(minutes: float = 18.0) -> Take:
    """An 18-minute take of a real CMU walk (MOTION_DATA_DIR), its frames repeated end to end
    at 30 fps: the length the issue was tried on. Skips cleanly without the data."""
    from motionlab.io import bvh
    from motionlab.kinematics import Motion

    files = data_files("cmu-mocap/bvh-cgspeed/*.bvh")
    if not files:
        skip_or_fail("no CMU BVH under MOTION_DATA_DIR (cmu-mocap/bvh-cgspeed/)")
    walk = bvh.read_bvh(files[0])
    step = max(1, round(1 / (30 * walk.frame_time)))
    rot = walk.rotations[::step]
    tr = walk.translations[::step]
    frames = round(minutes * 60 * 30)
    reps = -(-frames // rot.shape[0])
    motion = Motion(
        skeleton=walk.skeleton,
        frame_time=walk.frame_time * step,
        rotations=np.tile(rot, (reps, 1, 1))[:frames],
        translations=np.tile(tr, (reps, 1, 1))[:frames],
    )
    return services.create_take_from_motion(
        motion=motion,
        meta=services.TakeMeta(name=f"CMU {files[0].stem}, 18 min", content="walk"),
        source=Take.Source.CAPTURED,
    )


def test_the_timeline_zooms_to_single_frames_on_an_18_minute_cmu_take(
    browser, live_server, django_user_model
):
    take = long_cmu_take()
    n = take.frame_count
    assert n / take.fps == pytest.approx(18 * 60, rel=1e-3)
    _, page, errors = login(browser, live_server, django_user_model, "lma-b", "laban_expert")
    open_page(page, live_server, take)
    page.evaluate("() => window.__annotate.viewer().setFrame(20000)")
    presses = 0
    while view(page)["end"] - view(page)["start"] > 8 and presses < 40:
        page.keyboard.press("+")
        presses += 1
    v = view(page)
    assert v["end"] - v["start"] == 8
    assert v["start"] <= 20000 < v["end"]
    label = page.locator("#tl-zoom-label").inner_text()
    assert label.startswith(f"frames {int(v['start'])}–") and "8.0 in view" in label
    # one tick per frame on the ruler, and a click on a frame's cell goes to that frame
    ticks = [
        int(t) for t in page.locator(".tl-ruler .tl-tick > span:first-child").all_inner_texts()
    ]
    assert ticks == list(range(ticks[0], ticks[0] + len(ticks))) and len(ticks) >= 7
    target = ticks[3]
    x, y = boundary_x(page, ".tl-ruler .tl-track", target + 0.5)
    page.mouse.click(x, y)
    page.wait_for_function(f"() => window.__annotate.viewer().frame === {target}")
    readout = page.locator("#frame-readout").inner_text()
    assert readout.strip().startswith(str(target)) and readout.endswith(f"/ {n - 1}")
    assert page.locator("#tl-playhead").is_visible()
    assert errors == []


def webm(folder: Path, seconds: float, fps: int = 30) -> Path:
    """A VP8 WebM of ffmpeg's own test pattern (Debian's ffmpeg), ``fps`` frames a second."""
    exe = shutil.which("ffmpeg")
    if not exe:
        skip_or_fail("ffmpeg is not installed (apt-get install ffmpeg)")
    out = folder / "session.webm"
    subprocess.run(
        [exe, "-v", "error", "-y", "-f", "lavfi", "-i",
         f"testsrc=size=160x120:rate={fps}:duration={seconds}", "-c:v", "libvpx", "-b:v",
         "300k", "-g", "1", str(out)],
        check=True, timeout=120,
    )  # fmt: skip
    return out


def test_an_expert_uploads_a_video_nudges_it_and_video_and_figure_follow_each_other(
    browser, live_server, django_user_model, tmp_path
):
    take = make_take(seconds=4.0)  # 120 frames at 30 fps
    fps = take.fps
    _, page, errors = login(browser, live_server, django_user_model, "lma-v", "laban_expert")
    open_page(page, live_server, take)
    assert page.locator("#video-none").is_visible()

    # upload: the panel shows the video and what it is
    page.set_input_files("#video-file", str(webm(tmp_path, 4.0)))
    page.wait_for_function(
        "() => { const v = document.getElementById('an-video'); return v && v.readyState >= 1; }",
        timeout=30000,
    )
    assert "Attached session.webm: VP8" in page.locator("#video-status").inner_text()
    assert TakeVideo.objects.get(take=take).codec == "V_VP8"
    duration = page.evaluate("() => document.getElementById('an-video').duration")
    assert duration == pytest.approx(4.0, abs=0.05)

    # nudge the offset three frames later: said at once, saved shortly after
    for _ in range(3):
        page.click("#video-offset-fwd")
    assert page.locator("#video-offset").inner_text() == "+0.100 s (+3 frames)"
    page.wait_for_function(
        "() => document.getElementById('video-status').textContent === 'Sync saved.'"
    )
    assert TakeVideo.objects.get(take=take).offset_s == pytest.approx(0.1, abs=1e-6)

    # scrub the video: the figure goes to the frame the video shows, (t - offset) * fps
    page.evaluate("() => { document.getElementById('an-video').currentTime = 2.0; }")
    expected = int((2.0 - 0.1) * fps)  # 57
    page.wait_for_function(f"() => window.__annotate.viewer().frame === {expected}", timeout=10000)
    readout = page.locator("#frame-readout").inner_text().strip()
    assert readout.startswith(str(expected))

    # ... and back: the 3D view's frame moves the video to that frame's time
    page.evaluate("() => window.__annotate.viewer().setFrame(90)")
    want = 0.1 + (90 + 0.5) / fps
    page.wait_for_function(
        f"() => Math.abs(document.getElementById('an-video').currentTime - {want}) < 0.002",
        timeout=10000,
    )
    page.wait_for_timeout(300)  # the video's seek settles without moving the figure
    assert page.evaluate("() => window.__annotate.viewer().frame") == 90
    # the timeline's ruler seeks the video too
    x, y = boundary_x(page, ".tl-ruler .tl-track", 30.5)
    page.mouse.click(x, y)
    want = 0.1 + 30.5 / fps
    page.wait_for_function(
        f"() => Math.abs(document.getElementById('an-video').currentTime - {want}) < 0.002"
    )
    # playing the 3D view plays the video along, on the same frame; pausing pauses both
    page.evaluate("() => window.__annotate.viewer().setFrame(10)")
    page.locator("canvas").first.click()
    page.keyboard.press(" ")
    page.wait_for_timeout(1200)
    playing = page.evaluate(
        """() => { const v = document.getElementById('an-video'); const w = window.__annotate;
        return { paused: v.paused, t: v.currentTime, frame: w.viewer().frame }; }"""
    )
    assert not playing["paused"] and playing["frame"] > 10
    assert playing["t"] == pytest.approx(0.1 + (playing["frame"] + 0.5) / fps, abs=0.25)
    page.evaluate("() => window.__annotate.viewer().pause()")
    page.wait_for_function("() => document.getElementById('an-video').paused")
    page.locator("#video-panel").screenshot(path=str(SHOTS / "annotation-video.png"))
    page.screenshot(path=str(SHOTS / "annotation-page.png"), full_page=True)
    assert errors == []
