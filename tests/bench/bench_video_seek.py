"""Benchmark: seeking a 500 MB reference video on the annotation page (issue 21).

Run as a script; prints a Markdown section. Uses the test settings with a throwaway SQLite
database and media folder, serves the site from a live-server thread, and plays the video in
Debian's Chromium through Playwright, as the e2e tests do.

The video is made by Debian's ffmpeg from its own test pattern with noise (so it does not
compress away): a 20 s 720p H.264 chunk at about 8 Mbit/s (a camera's session footage) with a
keyframe every second, copied end to end (no re-encoding) until the file passes 500 MB,
``faststart`` (the index first, as camera exports and ffmpeg's web presets write it). It is
attached to a synthetic take (labelled synthetic) through the service the upload calls.

Measured in the same run:

* seek in the browser: the annotation page's 3D view jumps to a frame (``setFrame``); the time
  until the video element has sought there and has the frame to show (``seeked`` and
  ``readyState >= 2``), over 20 frames spread over the take in a shuffled order;
* range request on the server: time to the last byte of a 1 MiB ``Range`` at 20 offsets over
  the file, straight from the live server (what each browser seek costs the server).

Target (issue 21): the video seeks within 300 ms on a 500 MB file on this machine.
"""

from __future__ import annotations

import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
for sub in ("backend", "workers", ""):
    sys.path.insert(0, str(REPO / sub))

from tests.bench.live_site import configure, serve, session_cookie, signed_in_page  # noqa: E402

_tmp = configure("ems-bench-video-")

from django.core.files import File  # noqa: E402

from motionlab import synthetic  # noqa: E402
from motions import services, video  # noqa: E402
from motions.models import Take  # noqa: E402

TARGET_BYTES = 500 * 1024 * 1024
CHUNK_SECONDS = 20
BITRATE = "8M"
FPS = 30
SEEKS = 20

SEEK = """async (frame) => {
  const v = window.__annotate.video();
  const t0 = performance.now();
  const done = new Promise((resolve) => {
    const check = () => (v.readyState >= 2 && !v.seeking ? resolve() : setTimeout(check, 2));
    v.addEventListener('seeked', check, { once: true });
  });
  window.__annotate.viewer().setFrame(frame);
  await done;
  return performance.now() - t0; }"""


# The same wait with the video element sought directly: the seek without the 3D view's frame.
SEEK_VIDEO = SEEK.replace(
    "window.__annotate.viewer().setFrame(frame);",
    "v.currentTime = window.__annotate.state.video.offset_s"
    " + (frame + 0.5) / window.__annotate.state.fps;",
)


# The video element sought to just after a keyframe (one every second): what is left of a
# seek when no frame before the wanted one has to be decoded.
SEEK_KEYFRAME = SEEK.replace(
    "window.__annotate.viewer().setFrame(frame);", "v.currentTime = Math.floor(frame / 30) + 0.01;"
)


def make_video(folder: Path) -> Path:
    """A >= 500 MB faststart MP4, cached in the temp folder between runs."""
    cached = Path(tempfile.gettempdir()) / f"ems-bench-video-500mb-{BITRATE}.mp4"
    if cached.is_file() and cached.stat().st_size >= TARGET_BYTES:
        return cached
    exe = shutil.which("ffmpeg")
    chunk = folder / "chunk.mp4"
    subprocess.run(
        [exe, "-v", "error", "-y", "-f", "lavfi", "-i",
         f"testsrc2=size=1280x720:rate={FPS}:duration={CHUNK_SECONDS}",
         "-vf", "noise=alls=12:allf=t", "-c:v", "libx264", "-preset", "ultrafast",
         "-b:v", BITRATE, "-maxrate", BITRATE, "-bufsize", BITRATE, "-g", str(FPS),
         "-pix_fmt", "yuv420p", str(chunk)],
        check=True,
    )  # fmt: skip
    copies = -(-TARGET_BYTES // chunk.stat().st_size)
    listing = folder / "list.txt"
    listing.write_text("".join(f"file '{chunk}'\n" for _ in range(copies)))
    subprocess.run(
        [exe, "-v", "error", "-y", "-f", "concat", "-safe", "0", "-i", str(listing),
         "-c", "copy", "-movflags", "+faststart", str(cached)],
        check=True,
    )  # fmt: skip
    chunk.unlink()
    return cached


def attach(path: Path) -> tuple[Take, float]:
    with path.open("rb") as fh:
        probe = video.probe(fh, path.stat().st_size)
    seconds = probe.duration_s or 0.0
    take = services.create_take_from_motion(
        motion=synthetic.phrase("walk", seconds=seconds, fps=FPS),
        meta=services.TakeMeta(name="synthetic walk with a 500 MB video", content="bench"),
        source=Take.Source.SYNTHETIC,
    )
    with path.open("rb") as fh:
        video.store_video(take=take, upload=File(fh, name=path.name))
    return take, seconds


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def main() -> int:
    executable = shutil.which("chromium") or shutil.which("chromium-browser")
    if not executable or not shutil.which("ffmpeg"):
        print("### Video seek (issue 21): skipped (needs Debian's chromium and ffmpeg)\n")
        return 0
    from playwright.sync_api import sync_playwright

    t0 = time.perf_counter()
    path = make_video(_tmp)
    made = time.perf_counter() - t0
    take, seconds = attach(path)
    size = path.stat().st_size
    cookie = session_cookie("bench-expert", "laban_expert")
    server, url = serve()

    rng = random.Random(21)
    ranges = []
    for _ in range(SEEKS):
        start = rng.randrange(0, size - (1 << 20))
        req = urllib.request.Request(
            f"{url}/api/takes/{take.pk}/video/file/",
            headers={
                "Cookie": f"sessionid={cookie}",
                "Range": f"bytes={start}-{start + (1 << 20) - 1}",
            },
        )
        s = time.perf_counter()
        with urllib.request.urlopen(req) as response:  # our own live server
            body = response.read()
            assert response.status == 206 and len(body) == 1 << 20
        ranges.append((time.perf_counter() - s) * 1000)

    frames = [int(take.frame_count * (i + 0.5) / SEEKS) for i in range(SEEKS)]
    rng.shuffle(frames)
    with sync_playwright() as pw:
        browser, page = signed_in_page(pw, executable, url, cookie)
        page.goto(f"{url}/annotate/{take.pk}/")
        page.wait_for_function("() => window.__annotate && window.__annotate.ready", timeout=180000)
        page.wait_for_function(
            "() => { const v = window.__annotate.video(); return v && v.readyState >= 2; }",
            timeout=60000,
        )
        seeks = [page.evaluate(SEEK, f) for f in frames]
        direct = [page.evaluate(SEEK_VIDEO, f) for f in reversed(frames)]
        keyframe = [page.evaluate(SEEK_KEYFRAME, f + 7 * FPS) for f in frames]
        browser.close()
    server.terminate()

    p50, p90, worst = statistics.median(seeks), percentile(seeks, 0.9), max(seeks)
    print("### Reference video seek (issue 21): a 500 MB MP4 on the annotation page\n")
    print(
        f"{size / 1e6:.0f} MB H.264 MP4 (1280x720, {FPS} fps, {BITRATE}bit/s, {seconds:.0f} s, "
        f"keyframe every second, faststart; ffmpeg test pattern with noise, made in {made:.0f} s "
        f"or cached) on a synthetic take of {take.frame_count} frames; headless Chromium, "
        f"{SEEKS} seeks in a shuffled order spread over the take.\n"
    )
    print("| measure | median (ms) | p90 (ms) | max (ms) |")
    print("|---|---:|---:|---:|")
    row = "browser seek: setFrame -> video sought and frame ready"
    print(f"| {row} | {p50:.0f} | {p90:.0f} | {worst:.0f} |")
    row = "video element alone: currentTime -> sought and frame ready"
    print(
        f"| {row} | {statistics.median(direct):.0f} | {percentile(direct, 0.9):.0f} | "
        f"{max(direct):.0f} |"
    )
    row = "video element alone, just after a keyframe"
    print(
        f"| {row} | {statistics.median(keyframe):.0f} | {percentile(keyframe, 0.9):.0f} | "
        f"{max(keyframe):.0f} |"
    )
    print(
        f"| server: 1 MiB Range request, last byte | {statistics.median(ranges):.1f} | "
        f"{percentile(ranges, 0.9):.1f} | {max(ranges):.1f} |"
    )
    print()
    verdict = "met" if p90 <= 300 else "NOT met"
    load = os.getloadavg()[0]
    print(
        f"- seek within 300 ms on a 500 MB file: {verdict} (p90 {p90:.0f} ms, max {worst:.0f} ms; "
        f"load average {load:.1f} on {os.cpu_count()} cores at the end)."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
