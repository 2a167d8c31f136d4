"""Benchmark: the viewer in headless Chromium, 8 takes x 5,000 frames, shaded bodies vs sticks.

Run as a script; prints a Markdown section. Uses the test settings with a throwaway SQLite
database and media folder, serves the site from a live-server thread, and drives Debian's
Chromium through Playwright (software WebGL, SwiftShader, as in the e2e tests).

Measured in the same run, once with the shaded body and once with the stick figure:

* fps: frames drawn per second while playing (the viewer's own render count over 5 s);
* frame time: one full frame, every take posed and the scene drawn, waited for with a
  one-pixel read-back, median of 9;
* JS frame preparation: the time ``SkeletonActor.showFrame`` takes per take per frame (instance
  matrices of the body or the stick figure), averaged over 8 x 600 poses.

Targets (issue 22): >= 30 fps with bodies, or the body's frame time reported against the stick
figure's in the same run when the software renderer cannot reach it; preparation <= 2 ms per
take per frame.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
for sub in ("backend", "workers", ""):
    sys.path.insert(0, str(REPO / sub))

from tests.bench.live_site import configure, serve, session_cookie  # noqa: E402

configure("ems-bench-viewer-")

from motionlab import synthetic  # noqa: E402
from motions import services  # noqa: E402
from motions.models import Take  # noqa: E402
from tests.e2e.conftest import CHROMIUM_ARGS  # noqa: E402

TAKES = 8
FRAMES = 5000
FPS = 30

PREP = """(n) => { const v = window.__viewer.viewer; v.pause();
  const t0 = performance.now();
  for (let i = 0; i < n; i += 1) for (const a of v.actors) a.showFrame((i * 7 + 1) % a.frames);
  return (performance.now() - t0) / (n * v.actors.length); }"""

FRAME_TIME = """(n) => { const v = window.__viewer.viewer; v.pause();
  const gl = v.renderer.getContext(); const px = new Uint8Array(4); const times = [];
  for (let i = 0; i < n; i += 1) {
    const t0 = performance.now();
    v.setFrame((i * 13) % v.frameCount);
    // Reading a pixel back waits for the GPU process (gl.finish does not, in Chromium).
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    times.push(performance.now() - t0);
  }
  times.sort((a, b) => a - b); return times[Math.floor(times.length / 2)]; }"""

FPS_PROBE = """async (ms) => { const v = window.__viewer.viewer; v.setFrame(0); v.play();
  await new Promise((r) => setTimeout(r, 500));
  const r0 = v.renderCount; const t0 = performance.now();
  await new Promise((r) => setTimeout(r, ms));
  const fps = (v.renderCount - r0) / ((performance.now() - t0) / 1000); v.pause(); return fps; }"""


def make_takes() -> list[int]:
    ids = []
    for i in range(TAKES):
        motion = synthetic.phrase(
            ("walk", "wave", "punch", "reach")[i % 4], seconds=FRAMES / FPS, fps=FPS, seed=i
        )
        take = services.create_take_from_motion(
            motion=motion,
            meta=services.TakeMeta(name=f"synthetic bench {i}", content="bench"),
            source=Take.Source.SYNTHETIC,
        )
        ids.append(take.pk)
    return ids


def main() -> int:
    executable = shutil.which("chromium") or shutil.which("chromium-browser")
    from playwright.sync_api import sync_playwright

    if not executable:
        print("### Viewer in the browser: skipped (Chromium is not installed)\n")
        return 0
    ids = make_takes()
    cookie = session_cookie("bench-viewer", "viewer")
    server, url = serve()
    rows = {}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
        context = browser.new_context(viewport={"width": 1280, "height": 800})
        context.add_cookies([{"name": "sessionid", "value": cookie, "url": url}])
        page = context.new_page()
        page.goto(f"{url}/viewer/?takes={','.join(map(str, ids))}")
        page.wait_for_function("() => window.__viewer && window.__viewer.ready", timeout=180000)
        drawn = page.evaluate("() => window.__viewer.viewer.actors.map((a) => a.drawn)")
        # Interleaved twice and the best kept: the machine is shared, so load comes and goes.
        for mode in ("body", "stick", "body", "stick"):
            page.evaluate(f"() => window.__viewer.viewer.setDrawing('{mode}')")
            prep = min(page.evaluate(PREP, 600) for _ in range(3))
            frame = page.evaluate(FRAME_TIME, 9)
            fps = page.evaluate(FPS_PROBE, 5000)
            old = rows.get(mode, (0.0, float("inf"), float("inf")))
            rows[mode] = (max(fps, old[0]), min(frame, old[1]), min(prep, old[2]))
        page.evaluate("() => window.__viewer.viewer.setDrawing('body')")
        browser.close()
    server.terminate()
    body, stick = rows["body"], rows["stick"]
    print("### Viewer in headless Chromium (issue 22): 8 takes x 5,000 frames\n")
    print(
        f"Synthetic takes (labelled synthetic), {TAKES} x {FRAMES} frames at {FPS} fps, 1280x800 "
        f"viewport, software WebGL; drawn as: {', '.join(sorted(set(drawn)))}.\n"
    )
    print(
        "| drawing | fps while playing | frame time (pose + draw, ms) "
        "| JS prep per take per frame (ms) |"
    )
    print("|---|---:|---:|---:|")
    for mode, (fps, frame, prep) in rows.items():
        print(f"| {mode} | {fps:.1f} | {frame:.1f} | {prep:.3f} |")
    print()
    verdict_fps = "met" if body[0] >= 30 else "not met by the software renderer"
    verdict_prep = "met" if body[2] <= 2.0 else "NOT met"
    print(
        f"- >= 30 fps with bodies: {verdict_fps} ({body[0]:.1f} fps; the stick figure "
        f"{stick[0]:.1f} fps; body frame {body[1]:.1f} ms vs stick {stick[1]:.1f} ms, "
        f"x{body[1] / max(stick[1], 1e-9):.2f})."
    )
    print(f"- JS preparation <= 2 ms per take per frame: {verdict_prep} ({body[2]:.3f} ms).")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"- load average at the end: {load:.2f} on {os.cpu_count()} cores "
        "(software WebGL shares them)."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
