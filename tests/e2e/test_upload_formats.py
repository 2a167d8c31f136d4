"""A TRC marker file and an Optotrak-style C3D uploaded through the takes page (issue 23): the
TRC becomes a marker take that the viewer draws, the C3D says what it read leniently; an
ASF/AMC take plays as a moving skeleton."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from motions.models import Take
from tests.e2e.test_expert_flow import login
from tests.engine.test_io_asfamc import amc_text, asf_text, motion_values
from tests.engine.test_io_c3d_quirks import with_last_frame, write_ezc3d
from tests.engine.test_io_trc import LABELS, marker_take, trc_text

from .test_viewer import CANVAS_PROBE

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]

SHOT = Path(tempfile.gettempdir()) / "ems-trc-viewer.png"
AMC_SHOT = Path(tempfile.gettempdir()) / "ems-amc-viewer.png"


def test_a_trc_uploaded_on_the_takes_page_plays_in_the_viewer(
    browser, live_server, django_user_model, tmp_path
):
    path = tmp_path / "walk.trc"
    path.write_text(trc_text(marker_take(frames=60), LABELS, rate=60))
    _, page, errors = login(browser, live_server, django_user_model, "e2e-trc", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    assert "TRC" in page.inner_text("#upload-limits")
    page.set_input_files("#up-file", str(path))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-open")
    take = Take.objects.get()
    assert (take.kind, take.file_format, take.frame_count) == ("markers", "trc", 60)
    page.goto(f"{live_server.url}/viewer/?takes={take.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)
    page.evaluate("() => window.__viewer.pause()")
    page.evaluate("() => window.__viewer.setFrame(0)")
    assert page.evaluate(CANVAS_PROBE)["drawn"] > 0
    page.screenshot(path=str(SHOT))
    assert errors == []


def test_an_optotrak_style_c3d_upload_shows_its_warning(
    browser, live_server, django_user_model, tmp_path
):
    write_ezc3d(tmp_path / "good.c3d", frames=29, markers=6)
    path = tmp_path / "opto.c3d"
    path.write_bytes(with_last_frame((tmp_path / "good.c3d").read_bytes(), 1149))
    _, page, errors = login(browser, live_server, django_user_model, "e2e-opto", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    page.set_input_files("#up-file", str(path))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-warning")
    assert page.inner_text("#upload-warning") == (
        "Imported with a warning: the C3D header says 1149 frames (frames 1 to 1149) but "
        "POINT:FRAMES and the data section hold 29; read 29 (as ezc3d and BTK do)"
    )
    assert Take.objects.get().frame_count == 29
    assert errors == []


def test_an_asf_amc_take_plays_as_a_skeleton(logged_in_page, live_server):
    from motions import services

    take = services.import_motion_bytes(
        data=amc_text(motion_values(frames=40)).encode(),
        filename="07_01.amc",
        meta=services.TakeMeta(name="synthetic ASF/AMC leg and spine"),
        asf=(asf_text().encode(), "07.asf"),
    )
    page = logged_in_page
    page.goto(f"{live_server.url}/viewer/?takes={take.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true", timeout=30000)
    page.evaluate("() => window.__viewer.pause()")
    page.evaluate("() => window.__viewer.setFrame(0)")
    first = page.evaluate(CANVAS_PROBE)
    page.evaluate("() => window.__viewer.setFrame(30)")
    later = page.evaluate(CANVAS_PROBE)
    assert first["drawn"] > 0 and first["sig"] != later["sig"]  # drawn, and it moves
    page.screenshot(path=str(AMC_SHOT))
    assert page.js_errors == []


def test_an_amc_with_its_asf_uploads_on_the_takes_page(
    browser, live_server, django_user_model, tmp_path
):
    """The skeleton field shows once an .amc is chosen; without it the page says what is
    missing and sends nothing; with it the take is a skeleton take."""
    amc, asf = tmp_path / "07_01.amc", tmp_path / "07.asf"
    amc.write_text(amc_text(motion_values(frames=40)))
    asf.write_text(asf_text())
    _, page, errors = login(browser, live_server, django_user_model, "e2e-amc", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    assert not page.is_visible("#up-asf")
    page.set_input_files("#up-file", str(amc))
    page.wait_for_selector("#up-asf", state="visible")
    page.click("#upload-submit")
    assert "skeleton (.asf)" in page.inner_text("[data-errors=file]")
    assert not Take.objects.exists()
    page.set_input_files("#up-asf", str(asf))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-open")
    take = Take.objects.get()
    assert (take.kind, take.frame_count) == ("skeleton", 40)
    assert not page.is_visible("#up-asf")  # the form is reset for the next file
    assert errors == []
