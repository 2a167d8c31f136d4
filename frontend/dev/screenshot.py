#!/usr/bin/env python3
"""Smoke-test the built pages in headless Chromium and save screenshots.

Starts dev/mock_server.py on a free port (unless --base is given), opens the viewer and the
take list, checks the test hooks, that two frames differ in pixels, joint picking, the
error path, and writes PNGs to --out.

    npm run build
    /work/main/.venv/bin/python dev/screenshot.py --out /tmp/ems-shots

Needs the `playwright` Python package and a Chromium binary (`chromium` on PATH).
"""

from __future__ import annotations

import argparse
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path
from urllib.request import urlopen

from playwright.sync_api import sync_playwright

HERE = Path(__file__).resolve().parent
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(url: str, timeout: float = 15) -> None:
    end = time.time() + timeout
    while time.time() < end:
        try:
            urlopen(url, timeout=1).read()
            return
        except OSError:
            time.sleep(0.1)
    raise SystemExit(f"server at {url} did not come up")


def check(cond: bool, message: str, failures: list[str]) -> None:
    print(("ok   " if cond else "FAIL ") + message)
    if not cond:
        failures.append(message)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", help="site to test (default: start the mock server)")
    ap.add_argument("--out", default="/tmp/ems-shots")
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=800)
    ap.add_argument("--big", action="store_true", help="also load the 100k-frame take and time playback")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    server = None
    base = args.base
    if not base:
        port = free_port()
        server = subprocess.Popen(
            [sys.executable, str(HERE / "mock_server.py"), "--port", str(port), "--quiet"],
            stdout=subprocess.DEVNULL,
        )
        base = f"http://127.0.0.1:{port}"
    failures: list[str] = []
    try:
        wait_for(f"{base}/api/takes/")
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, args=ARGS)
            page = browser.new_page(viewport={"width": args.width, "height": args.height})
            logs: list[str] = []
            page.on("console", lambda m: logs.append(f"{m.type}: {m.text}"))
            page.on("pageerror", lambda e: logs.append(f"pageerror: {e}"))

            page.goto(f"{base}/viewer/?takes=1,2")
            page.wait_for_function("window.__viewer && window.__viewer.ready", timeout=30000)
            check(page.evaluate("window.__viewer.frame") == 0, "viewer starts at frame 0", failures)
            check(page.evaluate("window.__viewer.playing") is False, "viewer starts paused", failures)
            page.screenshot(path=str(out / "viewer-side-f0.png"))
            canvas = page.locator("canvas.mv-canvas")
            a = canvas.screenshot()
            page.evaluate("window.__viewer.setFrame(22)")
            page.wait_for_timeout(100)
            check(page.evaluate("window.__viewer.frame") == 22, "setFrame(22) shows frame 22", failures)
            b = canvas.screenshot()
            page.screenshot(path=str(out / "viewer-side-f22.png"))
            check(a != b, "two frames differ in pixels", failures)

            # readPixels works because of preserveDrawingBuffer
            lit = page.evaluate(
                """() => {
                  const c = document.querySelector('canvas.mv-canvas');
                  const gl = c.getContext('webgl2') || c.getContext('webgl');
                  const px = new Uint8Array(c.width * c.height * 4);
                  gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
                  let bright = 0;
                  for (let i = 0; i < px.length; i += 4) if (px[i] + px[i+1] + px[i+2] > 300) bright++;
                  return bright;
                }"""
            )
            check(lit > 200, f"readPixels sees the skeletons ({lit} bright pixels)", failures)

            page.evaluate("window.__viewer.play()")
            page.wait_for_timeout(700)
            f1 = page.evaluate("window.__viewer.frame")
            check(page.evaluate("window.__viewer.playing") and f1 > 0, f"play() advances (frame {f1})", failures)
            page.keyboard.press("Space")
            check(page.evaluate("window.__viewer.playing") is False, "space pauses", failures)
            before = page.evaluate("window.__viewer.frame")
            page.keyboard.press("ArrowRight")
            check(page.evaluate("window.__viewer.frame") == before + 1, "arrow right steps one frame", failures)

            # joint picking: click on the projected Head of take 1
            page.evaluate("window.__viewer.setFrame(0)")
            xy = page.evaluate(
                """() => {
                  const v = window.__viewer.viewer; const a = v.actors[0];
                  const p = a.worldPoint(4).project(v.camera);
                  const r = v.renderer.domElement.getBoundingClientRect();
                  return [r.left + (p.x + 1) / 2 * r.width, r.top + (1 - p.y) / 2 * r.height];
                }"""
            )
            page.mouse.click(xy[0], xy[1])
            page.wait_for_timeout(100)
            picked = page.evaluate("window.__viewer.picked")
            check(bool(picked) and picked["name"] == "Head", f"click picks a joint ({picked and picked['name']})", failures)
            page.screenshot(path=str(out / "viewer-picked.png"))

            page.evaluate("window.__viewer.setLayout('overlay')")
            page.evaluate("window.__viewer.setFrame(40)")
            page.wait_for_timeout(100)
            page.screenshot(path=str(out / "viewer-overlay.png"))

            page.goto(f"{base}/viewer/?takes=1")
            page.wait_for_function("window.__viewer && window.__viewer.ready", timeout=30000)
            page.evaluate("window.__viewer.setFrame(10)")
            page.screenshot(path=str(out / "viewer-single.png"))

            page.goto(f"{base}/viewer/?takes=1,4,999")
            page.wait_for_selector(".viewer-message-error", timeout=30000)
            text = page.inner_text("#viewer-message")
            check("999" in text and "4" in text, "failed takes are reported in the page", failures)
            check(page.evaluate("window.__viewer.ready") is False, "ready stays false when a take fails", failures)
            page.screenshot(path=str(out / "viewer-error.png"))

            if args.big:
                page.goto(f"{base}/viewer/?takes=3")
                page.wait_for_function("window.__viewer && window.__viewer.ready", timeout=120000)
                page.evaluate("window.__viewer.setFrame(50000)")
                fps = page.evaluate(
                    """() => new Promise((res) => {
                      window.__viewer.play(); let n = 0; const t0 = performance.now();
                      const f = () => { n++; if (performance.now() - t0 < 2000) requestAnimationFrame(f);
                                        else res(n / ((performance.now() - t0) / 1000)); };
                      requestAnimationFrame(f);
                    })"""
                )
                print(f"info 100k-frame take plays at {fps:.1f} rAF/s in headless SwiftShader")
                page.screenshot(path=str(out / "viewer-big.png"))

            page.goto(f"{base}/takes/")
            page.wait_for_selector("#takes-body tr[data-take]", timeout=15000)
            rows = page.locator("#takes-body tr[data-take]").count()
            check(rows > 0, f"take list shows rows ({rows})", failures)
            page.locator("#takes-body tr[data-take] input[type=checkbox]").nth(0).check()
            page.locator("#takes-body tr[data-take] input[type=checkbox]").nth(1).check()
            page.screenshot(path=str(out / "takes.png"), full_page=True)
            page.click("#open-viewer")
            page.wait_for_url("**/viewer/?takes=*")
            check("takes=" in page.url, f"open in viewer goes to {page.url}", failures)

            browser.close()
            errors = [line for line in logs if line.startswith(("error", "pageerror"))]
            # the error-path page logs its 404s on purpose
            unexpected = [e for e in errors if "404" not in e]
            check(not unexpected, f"no unexpected console errors {unexpected}", failures)
    finally:
        if server:
            server.terminate()
            server.wait(5)
    print(f"screenshots in {out}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
