#!/usr/bin/env python3
"""Smoke-test the built pages in headless Chromium and save screenshots.

Starts dev/mock_server.py on a free port (unless --base is given), opens the viewer and the
take list, checks the test hooks, that two frames differ in pixels, joint picking, the
error path; then the job pages (list with live refresh, cancel and retry; job detail with
plots, error and polling; the launcher with prefill, field errors and the take picker) and
the viewer's family mode with its alpha slider (figures clear of the legend); the annotation
page (tiers, [ ] marking while playing, editor keys, save/patch/delete, drag, segments,
import, read-only); the survey player (Left/Right only, keys, prefetch, resume, done), the
campaign list and create form, and the analysis; and writes PNGs to --out.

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


def jobs_checks(page, base: str, out: Path, failures: list[str]) -> None:
    """The job pages and the viewer's family mode against the mock's canned jobs."""
    # Job list: live refresh while jobs run, cancel, retry.
    page.goto(f"{base}/jobs/")
    page.wait_for_selector("#jobs-body tr[data-job]", timeout=15000)
    states = page.eval_on_selector_all("#jobs-body tr[data-job]", "rows => rows.map(r => r.dataset.state)")
    check({"running", "failed", "succeeded"} <= set(states), f"job list shows running, failed and succeeded jobs ({states})", failures)
    page.screenshot(path=str(out / "jobs.png"))
    before = page.evaluate("window.__jobs.lastLoaded")
    page.wait_for_timeout(2600)
    after = page.evaluate("window.__jobs.lastLoaded")
    check(after > before, f"list refreshes every 2 s while a job runs (+{after - before} ms)", failures)
    page.click('#jobs-body tr[data-job="4"] button[data-action="cancel"]')
    page.wait_for_selector('#jobs-body tr[data-job="4"][data-state="cancelled"]', timeout=5000)
    check(True, "Cancel turns a queued job into cancelled", failures)
    count = page.evaluate("window.__jobs.count")
    page.click('#jobs-body tr[data-job="3"] button[data-action="retry"]')
    page.wait_for_function(f"window.__jobs.count > {count}", timeout=5000)
    check(True, "Retry adds a new job", failures)
    page.select_option("#job-filters select[name=state]", "failed")
    page.wait_for_function("location.search.includes('state=failed') && window.__jobs.results.every(j => j.state === 'failed') && !window.__jobs.loading", timeout=5000)
    check(page.locator("#jobs-body tr[data-job]").count() >= 1, "state filter goes to the URL and the table", failures)
    page.screenshot(path=str(out / "jobs-filtered.png"))

    # Finished interpolation: params, result, generated takes, five plots.
    page.goto(f"{base}/jobs/1/")
    page.wait_for_function("window.__jobPage && window.__jobPage.ready", timeout=20000)
    n = page.evaluate("window.__jobPage.plotsRendered")
    check(n == 5 and page.locator("#job-plots svg").count() == 5, f"job 1 draws its 5 plots ({n})", failures)
    kinds = page.evaluate("window.__jobPage.plots.map(p => p.kind)")
    check({"line", "scatter", "bar", "heatmap"} <= set(kinds), f"every plot kind is drawn ({kinds})", failures)
    check(page.locator("#job-takes tr[data-take]").count() == 5, "job 1 lists its 5 generated takes", failures)
    check(page.get_attribute("#open-family", "href") == "/viewer/?family=1", "Open family in viewer link", failures)
    check("format=bvh" in (page.get_attribute("#job-takes a:has-text('Export BVH')", "href") or ""), "Export BVH links", failures)
    page.screenshot(path=str(out / "job-interpolate.png"), full_page=True)
    page.screenshot(path=str(out / "job-interpolate-top.png"))

    page.goto(f"{base}/jobs/5/")
    page.wait_for_function("window.__jobPage && window.__jobPage.ready", timeout=20000)
    check(page.locator(".matrix-table").count() == 1, "classifier result shows the confusion matrix as a table", failures)
    page.screenshot(path=str(out / "job-classify.png"), full_page=True)

    page.goto(f"{base}/jobs/3/")
    page.wait_for_function("window.__jobPage && window.__jobPage.ready", timeout=20000)
    head = page.inner_text("#error-headline")
    check(head.startswith("Not enough labelled takes") and not page.is_visible("#error-traceback"), "failed job: headline shown, traceback collapsed", failures)
    page.click(".error-detail summary")
    check(page.is_visible("#error-traceback"), "traceback expands", failures)
    page.screenshot(path=str(out / "job-failed.png"), full_page=True)

    page.goto(f"{base}/jobs/2/")
    page.wait_for_function("window.__jobPage && window.__jobPage.job", timeout=10000)
    p1 = page.evaluate("window.__jobPage.job.progress")
    page.wait_for_timeout(2200)
    p2 = page.evaluate("window.__jobPage.job.progress")
    check(p2 > p1 and page.evaluate("window.__jobPage.ready") is False, f"running job polls ({p1:.3f} -> {p2:.3f}), not ready", failures)
    page.screenshot(path=str(out / "job-running.png"))

    page.goto(f"{base}/jobs/6/")  # finishes ~12 s after the mock starts
    page.wait_for_function("window.__jobPage && window.__jobPage.ready", timeout=30000)
    check(page.evaluate("window.__jobPage.job.state") == "succeeded", "polling follows a job to success", failures)

    page.goto(f"{base}/jobs/999/")
    page.wait_for_selector("#job-load-error:not([hidden])", timeout=10000)
    check("does not exist" in page.inner_text("#job-load-error"), "missing job says so", failures)

    # Family mode in the viewer.
    page.goto(f"{base}/viewer/?family=1")
    page.wait_for_function("window.__viewer && window.__viewer.ready", timeout=30000)
    fam = page.evaluate("window.__viewer.family")
    check(page.evaluate("window.__viewer.alpha") == 0.5 and fam["visible"] == "103", f"family starts at the middle alpha ({fam['visible']})", failures)
    canvas = page.locator("canvas.mv-canvas")
    a = canvas.screenshot()
    page.screenshot(path=str(out / "viewer-family.png"))
    clear, min_x, legend_right = family_legend_clear(page)
    check(clear, f"family figures frame clear of the legend (leftmost joint {min_x:.0f}px, legend ends {legend_right:.0f}px)", failures)
    hidden_drawn = page.evaluate("window.__viewer.viewer.actors.filter(a => a.hidden && (a.group.visible || (a.label && a.label.style.display !== 'none'))).length")
    check(hidden_drawn == 0, "hidden family takes draw nothing (no figure, shadow or label)", failures)
    shown = page.evaluate("window.__viewer.setAlpha(1.4)")
    page.wait_for_timeout(100)
    check(shown == 1.5 and page.evaluate("window.__viewer.family.visible") == "105", "setAlpha snaps to the nearest stop", failures)
    labels = page.eval_on_selector_all(".mv-label", "els => els.filter(e => e.style.display !== 'none').map(e => e.querySelector('.mv-label-title').firstChild.textContent)")
    check(labels == ["low · α=0", "α=1.5 (generated)", "high · α=1"], f"slot labels {labels}", failures)
    b = canvas.screenshot()
    check(a != b, "switching alpha changes the middle figure", failures)
    page.focus("#alpha-slider")
    page.keyboard.press("ArrowLeft")
    check(page.evaluate("window.__viewer.alpha") == 0.75, "arrow keys walk the alpha stops", failures)
    page.evaluate("window.__viewer.setAlpha(-0.5); window.__viewer.setFrame(40)")
    page.wait_for_timeout(100)
    check(page.evaluate("window.__viewer.frame") == 40, "setFrame still works in family mode", failures)
    check(page.evaluate("Number(document.getElementById('alpha-slider').value)") == -0.5, "slider thumb follows setAlpha", failures)
    page.screenshot(path=str(out / "viewer-family-extrapolated.png"))

    # Launcher: prefill, server-side errors, take picker, submit.
    page.goto(f"{base}/jobs/new/?type=interpolate&low_take=11&high_take=11")
    page.wait_for_function("window.__jobNew && window.__jobNew.ready", timeout=10000)
    page.wait_for_selector('[data-field="high_take"] .chip-text:has-text("Walk")', timeout=5000)
    check(page.evaluate("window.__jobNew.raw.interpolate.low_take") == "11", "launcher prefills from the query string", failures)
    page.click("#submit-job")
    page.wait_for_selector("#form-error:not([hidden])", timeout=5000)
    check("must be different" in page.inner_text("#form-error"), "non-field error shown", failures)
    page.fill("#f-alphas", "0.5, nope")
    page.click("#submit-job")
    check(page.locator('[data-field="alphas"].has-error').count() == 1, "bad numbers flagged next to the field", failures)
    page.fill("#f-alphas", "-0.5, 0.5, 1.5")
    page.click("#f-high_take")
    page.keyboard.type("proud")
    page.wait_for_selector('#f-high_take-results li[data-take="12"]', timeout=5000)
    page.screenshot(path=str(out / "job-new-picker.png"))
    page.click('#f-high_take-results li[data-take="12"]')
    page.click("#submit-job")
    page.wait_for_url("**/jobs/*/", timeout=5000)
    check(True, f"submitting goes to the new job ({page.url})", failures)

    page.goto(f"{base}/jobs/new/?type=classify&takes=1,2&test_fraction=2")
    page.wait_for_function("window.__jobNew && window.__jobNew.ready", timeout=10000)
    page.click("#submit-job")
    page.wait_for_selector('[data-field="test_fraction"].has-error', timeout=5000)
    check("between 0 and 1" in page.inner_text('[data-field="test_fraction"] .field-errors'), "API field error next to its field", failures)
    page.screenshot(path=str(out / "job-new-error.png"), full_page=True)


def family_legend_clear(page) -> tuple[bool, float, float]:
    """Every visible joint projects to the right of the take legend."""
    return page.evaluate(
        """() => {
          const v = window.__viewer.viewer; const r = v.renderer.domElement.getBoundingClientRect();
          const legend = document.getElementById('take-legend').getBoundingClientRect();
          let minX = Infinity;
          for (const a of v.actors) { if (a.hidden) continue;
            for (let p = 0; p < a.points; p++) { const q = a.worldPoint(p).project(v.camera);
              minX = Math.min(minX, r.left + (q.x + 1) / 2 * r.width); } }
          return [minX > legend.right, minX, legend.right];
        }"""
    )


def annotate_checks(page, base: str, out: Path, failures: list[str]) -> None:
    """Annotation page: tiers, real-time marking with [ ], editor keys, save/delete, drag, segments, read-only."""
    page.goto(f"{base}/annotate/1/")
    page.wait_for_function("window.__annotate && window.__annotate.ready", timeout=30000)
    page.wait_for_selector("#agreement-body table", timeout=10000)
    n0 = page.evaluate("window.__annotate.annotations.length")
    annotators = page.evaluate("[...new Set(window.__annotate.annotations.map(a => a.annotator))].length")
    check(n0 == 14 and annotators == 3, f"annotate loads 14 annotations by 3 annotators ({n0}, {annotators})", failures)
    check(page.locator(".tl-region").count() == 5, f"one tier per annotated region ({page.locator('.tl-region').count()})", failures)
    check(page.locator(".tl-seg").count() == 3 and page.locator(".tl-dis").count() >= 1, "segment tier and disagreement spans drawn", failures)
    check(page.locator(".tl-ann.is-other").count() > 0 and page.locator(".tl-ann.is-own").count() > 0, "own annotations editable colour, others muted", failures)
    check(page.locator("#agreement-body tbody tr").count() == 4, "agreement table: whole take + 3 segments", failures)
    page.screenshot(path=str(out / "annotate.png"))

    # Real-time marking: [ at frame 30 while playing, ] a moment later.
    page.evaluate("window.__annotate.viewer().setFrame(30); window.__annotate.viewer().play()")
    page.keyboard.press("[")
    start = page.evaluate("window.__annotate.state.mark.start")
    page.wait_for_timeout(700)
    page.screenshot(path=str(out / "annotate-marking.png"))
    page.keyboard.press("]")
    d = page.evaluate("window.__annotate.state.draft")
    check(d is not None and d["start_frame"] == start and d["end_frame"] > start + 5, f"[ … ] while playing marks a span ({start}–{d and d['end_frame']})", failures)
    page.evaluate("window.__annotate.viewer().pause()")
    page.keyboard.press("2")
    focused = page.evaluate("document.activeElement.dataset.factor")
    for _ in range(3):
        page.keyboard.press("ArrowRight")
    page.keyboard.press("Shift+ArrowRight")
    w = page.evaluate("window.__annotate.state.draft.weight")
    check(focused == "weight" and abs(w - 0.4) < 1e-9, f"2 focuses Weight, → nudges by 0.05, Shift+→ by 0.25 ({focused}, {w})", failures)
    page.keyboard.press("1")
    page.keyboard.press("ArrowLeft")
    check(abs(page.evaluate("window.__annotate.state.draft.space") + 0.05) < 1e-9, "1 then ← moves Space towards Indirect", failures)
    page.select_option("#ed-state-drive", "action")
    page.screenshot(path=str(out / "annotate-editor.png"))
    page.focus("#ed-save")
    page.evaluate("document.activeElement.blur()")
    f0 = page.evaluate("window.__annotate.viewer().frame")
    page.keyboard.press("ArrowRight")
    check(page.evaluate("window.__annotate.viewer().frame") == f0 + 1, "arrow keys step frames when the editor has no focus", failures)
    page.keyboard.press("Enter")
    page.wait_for_function(f"window.__annotate.annotations.length === {n0 + 1}", timeout=5000)
    saved = page.evaluate("window.__annotate.annotations.find(a => a.id === window.__annotate.state.selectedId)")
    check(saved["weight"] == 0.4 and saved["state_drive"] == "action" and saved["annotator"] == "ana", "Enter saves the annotation (POST)", failures)
    page.keyboard.press("Delete")
    page.wait_for_function(f"window.__annotate.annotations.length === {n0}", timeout=5000)
    check(True, "Delete removes the selected own annotation", failures)

    # Hook: mark + save, then edit it (PATCH).
    span = page.evaluate("window.__annotate.mark(10, 50)")
    page.evaluate("window.__annotate.state.draft.flow = -0.5")
    saved = page.evaluate("window.__annotate.save()")
    check(span == {"start": 10, "end": 50} and saved and saved["end_frame"] == 50 and saved["flow"] == -0.5, "mark(10, 50) + save() via the hook", failures)
    page.evaluate("window.__annotate.state.draft.comment = 'edited'")
    patched = page.evaluate("window.__annotate.save()")
    check(patched and patched["id"] == saved["id"] and patched["comment"] == "edited", "saving an own annotation again PATCHes it", failures)

    # Others' annotations are read-only.
    other = page.evaluate("window.__annotate.annotations.find(a => a.annotator !== 'ana').id")
    page.click(f'.tl-ann[data-annotation="{other}"]')
    check(page.evaluate("window.__annotate.state.draft") is None and page.is_hidden("#ed-save"), "others' annotations open read-only", failures)
    page.keyboard.press("Escape")

    # Drag on the torso tier selects a span for that region.
    box = page.locator('.tl-track[data-region="torso"]').bounding_box()
    y = box["y"] + box["height"] / 2
    page.mouse.move(box["x"] + 20, y)
    page.mouse.down()
    page.mouse.move(box["x"] + 80, y, steps=4)
    page.mouse.move(box["x"] + 140, y, steps=4)
    page.mouse.up()
    d = page.evaluate("window.__annotate.state.draft")
    check(d is not None and d["body_region"] == "torso" and d["end_frame"] - d["start_frame"] > 10, f"drag on a tier selects a span for its region ({d and (d['body_region'], d['start_frame'], d['end_frame'])})", failures)
    page.screenshot(path=str(out / "annotate-drag.png"))
    page.keyboard.press("Escape")
    check(page.evaluate("window.__annotate.state.draft") is None, "Esc cancels the draft", failures)

    # Segments: split at frame 40 (inside "Approach").
    page.evaluate("window.__annotate.viewer().setFrame(40)")
    page.fill("#seg-name", "Reach")
    page.click("#seg-split")
    page.wait_for_function("window.__annotate.state.segments.length === 4", timeout=5000)
    names = page.evaluate("window.__annotate.state.segments.map(s => [s.name, s.start_frame, s.end_frame]).sort((a, b) => a[1] - b[1])")
    check(names[0] == ["Approach", 0, 40] and names[1] == ["Reach", 40, 80], f"split at the playhead creates a named segment ({names[:2]})", failures)

    # Import a CSV.
    csv_path = out / "import-test.csv"
    csv_path.write_text("take,start_frame,end_frame,body_region,space,weight,time,flow\n1,0,30,head,0.2,0,0,0\n1,30,60,head,0,0.3,0,0\n")
    page.set_input_files("#import-file", str(csv_path))
    page.wait_for_function("document.getElementById('io-status').textContent.startsWith('Imported')", timeout=5000)
    check("Imported 2" in page.inner_text("#io-status"), "import posts the file and reports the count", failures)

    # Read-only for viewers.
    page.context.add_cookies([{"name": "mockroles", "value": "viewer", "url": base}])
    page.goto(f"{base}/annotate/1/")
    page.wait_for_function("window.__annotate && window.__annotate.ready", timeout=30000)
    page.keyboard.press("[")
    check(page.is_hidden("#mark-buttons") and page.evaluate("window.__annotate.state.mark.phase") == "idle" and page.is_hidden("#import-label"), "viewers get a read-only page", failures)
    page.screenshot(path=str(out / "annotate-readonly.png"))
    page.context.clear_cookies()


def survey_checks(page, base: str, out: Path, failures: list[str]) -> None:
    """Survey player, campaign list + create form, analysis."""
    page.goto(f"{base}/survey/1/")
    page.wait_for_function("window.__survey && window.__survey.ready", timeout=30000)
    q = page.evaluate("window.__survey.question")
    labels = page.eval_on_selector_all(".mv-label", "els => els.map(e => e.textContent.trim())")
    text = page.inner_text("body")
    check(labels == ["Left", "Right"], f"pair labelled only Left / Right ({labels})", failures)
    check(not any(w in text.lower() for w in ("generated", "synthetic", "walk", "α=")) and page.locator(".badge, .take-legend").count() == 0,
          "no take names, badges or legend on the survey page", failures)
    check(page.evaluate("window.__survey.viewer().playing && window.__survey.viewer().loop"), "the pair loops in sync", failures)
    page.screenshot(path=str(out / "survey.png"))
    page.wait_for_timeout(400)
    page.keyboard.press("1")
    t0 = time.time()
    page.wait_for_function(f"window.__survey.ready && window.__survey.question.id !== {q['id']}", timeout=10000)
    dt = time.time() - t0
    check(page.evaluate("window.__survey.answered") == 1 and page.evaluate("window.__survey.lastResponseMs") >= 300, "key 1 answers Left with the response time", failures)
    check(dt < 1.0, f"the prefetched next pair shows at once ({dt * 1000:.0f} ms)", failures)
    page.keyboard.press("ArrowDown")
    page.wait_for_function("window.__survey.ready && window.__survey.answered === 2", timeout=10000)
    page.fill("#sv-note", "felt heavy")
    page.check("#sv-new-quality")
    page.keyboard.press("Escape")
    page.keyboard.press("ArrowRight")
    page.wait_for_function("window.__survey.ready && window.__survey.answered === 3", timeout=10000)
    check(page.input_value("#sv-note") == "" and not page.is_checked("#sv-new-quality"), "note and checkbox reset for the next pair", failures)
    # Resumable: a reload continues at the same count.
    page.reload()
    page.wait_for_function("window.__survey && window.__survey.ready", timeout=30000)
    check(page.evaluate("window.__survey.answered") == 3, "reloading resumes where the expert left off", failures)
    page.screenshot(path=str(out / "survey-resumed.png"))
    t0 = time.time()
    while not page.evaluate("window.__survey.done") and time.time() - t0 < 60:
        page.wait_for_function("window.__survey.ready || window.__survey.done", timeout=10000)
        if page.evaluate("window.__survey.done"):
            break
        page.evaluate("window.__survey.answer('left')")
    check(page.evaluate("window.__survey.done") and page.evaluate("window.__survey.answered") == 30, f"all 30 answered, done screen ({time.time() - t0:.1f} s for 27 pairs)", failures)
    page.screenshot(path=str(out / "survey-done.png"))

    page.goto(f"{base}/surveys/")
    page.wait_for_function("window.__surveys && window.__surveys.ready", timeout=10000)
    check(page.locator("#surveys-body tr[data-survey]").count() == 3, "campaign list", failures)
    page.screenshot(path=str(out / "surveys.png"))
    page.click("#toggle-create")
    page.click("#submit-survey")
    check(page.locator(".form-field.has-error").count() >= 3, "empty form: field errors", failures)
    page.fill("#f-name", "Space · direct (e2e)")
    for picker, term, tid in (("#f-low_take", "tired", 11), ("#f-high_take", "proud", 12)):
        page.click(picker)
        page.keyboard.type(term)
        page.wait_for_selector(f'{picker}-results li[data-take="{tid}"]', timeout=5000)
        page.click(f'{picker}-results li[data-take="{tid}"]')
    page.select_option("#f-factor", "space")
    poles = page.eval_on_selector_all("#f-pole option", "os => os.map(o => o.value)")
    check(poles == ["indirect", "direct"], f"pole options follow the factor ({poles})", failures)
    page.click("#add-segment")
    page.fill('input[aria-label="low_start of segment 1"]', "0")
    page.fill('input[aria-label="low_end of segment 1"]', "90")
    page.fill('input[aria-label="high_start of segment 1"]', "0")
    page.fill('input[aria-label="high_end of segment 1"]', "90")
    # (a full-page screenshot here makes the next click miss the button in headless Chromium)
    page.locator("#survey-fields").scroll_into_view_if_needed()
    page.screenshot(path=str(out / "surveys-form.png"))
    page.click("#submit-survey")
    try:
        page.wait_for_selector("#gen-progress .progress", timeout=5000)
    except Exception:
        print("form state:", page.inner_text("#form-error"), "|", page.inner_text("#submit-status"), "|", page.inner_text("#gen-progress"))
        raise
    page.screenshot(path=str(out / "surveys-generating.png"), full_page=True)
    page.wait_for_selector("#open-campaign", timeout=20000)
    check(True, "creating shows the generation job, then links to the campaign", failures)
    page.screenshot(path=str(out / "surveys-created.png"), full_page=True)

    page.goto(f"{base}/surveys/1/")
    page.wait_for_function("window.__analysis && window.__analysis.ready", timeout=10000)
    check(page.evaluate("window.__analysis.plotsRendered") == 2, "analysis draws the rate and Bradley-Terry plots", failures)
    check(page.locator("#experts tbody tr").count() == 4 and page.locator("#psychometric tbody tr").count() == 2, "expert and psychometric tables", failures)
    page.screenshot(path=str(out / "survey-analysis.png"))
    page.screenshot(path=str(out / "survey-analysis-full.png"), full_page=True)


def dashboard_checks(page, base: str, out: Path, failures: list[str]) -> None:
    """/dashboard/: tiles, worker badge, live/failed tables with Cancel/Retry, charts, surveys,
    agreement colours, models; the 5 s refresh; a PNG at the viewport size."""
    page.goto(f"{base}/dashboard/")
    page.wait_for_function("window.__dashboard && window.__dashboard.ready", timeout=15000)
    page.wait_for_timeout(300)
    page.screenshot(path=str(out / "dashboard.png"))
    page.screenshot(path=str(out / "dashboard-full.png"), full_page=True)
    tiles = page.locator(".tile").count()
    check(tiles == 7, f"dashboard shows 7 stat tiles ({tiles})", failures)
    badge = page.locator("#worker-badge").inner_text()
    check(page.locator("#worker-badge.is-ok").count() == 1 and "2 workers" in badge, f"worker badge is green ({badge!r})", failures)
    live = page.locator("#live-body tr[data-job]").count()
    check(live >= 1 and page.locator("#live-body .progress").count() == live, f"live jobs with progress bars ({live})", failures)
    failed = page.locator("#failed-body tr[data-job]").count()
    err = page.locator("#failed-body .job-message").first.inner_text() if failed else ""
    check(failed >= 1 and "\n" not in err and err, f"failed jobs show the first error line ({err!r})", failures)
    bars = page.locator("#chart-per-day svg rect title").count()
    check(bars > 10, f"jobs-per-day stacked bars drawn ({bars} pieces)", failures)
    check(page.locator("#chart-sources svg rect title").count() == 3, "takes-by-source bars drawn", failures)
    check(page.locator("#surveys .expert-row").count() >= 4, "per-expert survey progress rows", failures)
    levels = set(page.locator("#agreement-body .alpha").evaluate_all("els => els.map(e => e.dataset.level)"))
    check({"low", "mid", "high", "none"} <= levels, f"agreement alphas coloured by band ({sorted(levels)})", failures)
    links = page.locator("#models-body a[href^='/api/models/']").count()
    check(links >= 3, f"model rows link to /api/models/<id>/ ({links})", failures)
    check(page.locator("#models-body .metric[data-metric='accuracy']").count() >= 1, "models show headline accuracy", failures)
    r0 = page.evaluate("window.__dashboard.refreshes")
    page.wait_for_function(f"window.__dashboard.refreshes > {r0}", timeout=8000)
    check(True, "auto-refresh after 5 s", failures)
    # Cancel the first live job, retry the first failed one.
    job = page.locator("#live-body tr[data-job]").first.get_attribute("data-job")
    page.locator("#live-body tr[data-job] button[data-action=cancel]").first.click()
    page.wait_for_function(f"!window.__dashboard.data.jobs.live.some(j => String(j.id) === '{job}')", timeout=5000)
    check(True, f"cancel removes job #{job} from the live table", failures)
    page.locator("#failed-body button[data-action=retry]").first.click()
    page.wait_for_function("/retried as/.test(document.getElementById('dash-updated').textContent)", timeout=5000)
    check(True, "retry reports the new job", failures)
    page.screenshot(path=str(out / "dashboard-after-actions.png"))


def spine_checks(page, base: str, out: Path, failures: list[str]) -> None:
    """Spine view: both takes, one chart line per segment, a debounced ?c= preview, no-spine, job pages."""
    fetched: list[str] = []
    page.on("request", lambda r: fetched.append(r.url) if "/spine/?" in r.url else None)
    page.goto(f"{base}/spine/22/")
    page.wait_for_function("window.__spine && window.__spine.state !== 'loading'", timeout=30000)
    check(page.evaluate("window.__spine.state") == "ready", "spine view ready", failures)
    segments = page.evaluate("window.__spine.segments.length")
    lines = page.evaluate("window.__spine.charts.length_ratios.lines")
    check(segments > 0 and lines == segments, f"length-ratio chart: {lines} lines for {segments} segments", failures)
    check(page.evaluate("window.__spine.viewer.actors.length") == 2, "rigid and deformable takes drawn", failures)
    before = page.evaluate("window.__spine.charts.length_ratios.signature")
    page.fill("#knob-slider", "1.5")  # one input event; the fetch waits for the debounce
    page.wait_for_function("window.__spine.preview && window.__spine.preview.c === 1.5", timeout=10000)
    check(sum("c=1.5" in u for u in fetched) == 1, f"one debounced ?c=1.5 fetch ({fetched})", failures)
    check(page.evaluate("window.__spine.charts.length_ratios.signature") != before, "the chart changes with c", failures)
    check(page.evaluate("window.__spine.playing") is True, "the takes keep playing during the preview", failures)
    page.screenshot(path=str(out / "spine.png"), full_page=True)
    page.click("#btn-create")
    page.wait_for_selector("#created-job-link", timeout=10000)
    check(bool(page.evaluate("window.__spine.job")), "create exaggerated take queues a job", failures)
    page.goto(f"{base}/spine/23/")
    page.wait_for_function("window.__spine && window.__spine.state !== 'loading'", timeout=30000)
    check(page.evaluate("window.__spine.c") == 1.2, "an exaggerated take opens at its own c", failures)
    page.goto(f"{base}/spine/1/")
    page.wait_for_function("window.__spine && window.__spine.state !== 'loading'", timeout=30000)
    check(page.evaluate("window.__spine.state") == "no-spine", "a take without spine data says so", failures)
    page.screenshot(path=str(out / "spine-none.png"))
    for job, selector in ((16, "#learner-table tr.is-selected"), (17, "#open-spine"), (18, "#open-spine")):
        page.goto(f"{base}/jobs/{job}/")
        page.wait_for_function("window.__jobPage && window.__jobPage.ready", timeout=30000)
        check(page.locator(selector).count() == 1, f"job #{job} shows {selector}", failures)
    page.screenshot(path=str(out / "job-spine.png"), full_page=True)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", help="site to test (default: start the mock server)")
    ap.add_argument("--out", default="/tmp/ems-shots")
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=800)
    ap.add_argument("--big", action="store_true", help="also load the 100k-frame take and time playback")
    ap.add_argument("--only", choices=["dashboard", "spine"], help="run only these checks")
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

            if args.only:
                {"dashboard": dashboard_checks, "spine": spine_checks}[args.only](page, base, out, failures)
                browser.close()
                errors = [line for line in logs if line.startswith(("error", "pageerror"))]
                errors = [e for e in errors if "404" not in e]  # favicon
                check(not errors, f"no console errors {errors}", failures)
                print(f"screenshots in {out}")
                return 1 if failures else 0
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

            jobs_checks(page, base, out, failures)
            annotate_checks(page, base, out, failures)
            survey_checks(page, base, out, failures)
            dashboard_checks(page, base, out, failures)
            spine_checks(page, base, out, failures)

            browser.close()
            errors = [line for line in logs if line.startswith(("error", "pageerror"))]
            # the error paths log their 404s (missing take/job) and 400s (rejected params) on purpose
            unexpected = [e for e in errors if "404" not in e and "400" not in e]
            check(not unexpected, f"no unexpected console errors {unexpected}", failures)
    finally:
        if server:
            server.terminate()
            server.wait(5)
    print(f"screenshots in {out}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
