"""The take list as the roles use it: an expert reaches the annotation page from it (and from
the nav and the viewer), a researcher uploads a take through the browser form, and viewers
get neither."""

from __future__ import annotations

import pytest

from learning.models import Job
from motionlab import io as mio
from motionlab import synthetic
from motions.models import Take
from tests.e2e.test_expert_flow import login, make_take

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def test_an_expert_reaches_the_annotation_page_from_the_take_list_nav_and_viewer(
    browser, live_server, django_user_model
):
    take = make_take("punch low", 0.2, seed=1)
    _, page, errors = login(browser, live_server, django_user_model, "e2e-expert", "laban_expert")
    page.goto(f"{live_server.url}/takes/")
    link = page.locator(f'tr[data-take="{take.pk}"] a.action-annotate')
    link.wait_for()
    assert link.get_attribute("href") == f"/annotate/{take.pk}/"
    # The nav's "Annotate" opens the list in annotate mode: names lead to the annotation page.
    page.click("nav.ems-nav >> text=Annotate")
    page.wait_for_selector("#annotate-hint:not([hidden])")
    name = page.locator(f'tr[data-take="{take.pk}"] td.col-name a').first
    assert name.get_attribute("href") == f"/annotate/{take.pk}/"
    name.click()
    page.wait_for_function("() => window.__annotate && window.__annotate.ready", timeout=20000)
    assert page.evaluate("document.body.dataset.annotateMode") == "edit"
    page.goto(f"{live_server.url}/viewer/?takes={take.pk}")
    page.wait_for_selector(f'#take-legend a[href="/annotate/{take.pk}/"]')
    assert errors == []


def test_a_viewer_sees_no_annotate_upload_or_job_launcher(browser, live_server, django_user_model):
    take = make_take("punch low", 0.2, seed=1)
    _, page, errors = login(browser, live_server, django_user_model, "e2e-viewer2", "viewer")
    page.goto(f"{live_server.url}/takes/")
    page.wait_for_selector(f'tr[data-take="{take.pk}"] a.export-link')
    assert page.locator("a.action-annotate").count() == 0
    assert page.locator("#upload-toggle").count() == 0
    assert page.locator("nav.ems-nav >> text=Annotate").count() == 0
    page.goto(f"{live_server.url}/jobs/new/")
    page.wait_for_selector("#role-notice")
    assert page.locator("#submit-job").count() == 0
    assert errors == []


def test_a_researcher_uploads_a_bvh_sees_field_errors_and_gets_a_link_to_the_take(
    browser, live_server, django_user_model, tmp_path
):
    _, page, errors = login(browser, live_server, django_user_model, "e2e-res", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    assert "up to 200 MB" in page.inner_text("#upload-limits")
    # Checked before sending: a wrong type never reaches the server.
    bad = tmp_path / "notes.txt"
    bad.write_text("hello")
    page.set_input_files("#up-file", str(bad))
    assert "is not a .bvh, .c3d, .trc or .amc file" in page.inner_text('[data-errors="file"]')
    # The API's field errors land next to their field.
    broken = tmp_path / "broken.bvh"
    broken.write_text("HIERARCHY\nROOT Hips\n{\n")
    page.set_input_files("#up-file", str(broken))
    page.click("#upload-submit")
    page.wait_for_function(
        "() => document.querySelector('[data-errors=\"file\"]').textContent.includes('MOTION')"
    )
    assert Take.objects.count() == 0
    good = tmp_path / "walk.bvh"
    good.write_text(mio.write_bvh(synthetic.phrase("walk", seconds=1.0)))
    page.set_input_files("#up-file", str(good))
    page.fill('input[name="name"]', "browser walk")
    page.fill('input[name="performer"]', "subject 7")
    page.fill('input[name="content"]', "walk")
    page.select_option('select[name="intensity"]', "high")
    page.click("#upload-submit")
    page.wait_for_selector("#upload-open")
    take = Take.objects.get(name="browser walk")
    assert (take.performer.name, take.content, take.intensity) == ("subject 7", "walk", "high")
    assert page.get_attribute("#upload-open", "href") == f"/viewer/?takes={take.pk}"
    page.wait_for_selector(f'tr[data-take="{take.pk}"]')
    assert errors == []


def test_a_large_upload_links_to_its_import_job(
    browser, live_server, django_user_model, tmp_path, settings
):
    settings.SYNC_IMPORT_MAX_BYTES = 1024  # anything bigger is imported by a job (202)
    _, page, errors = login(browser, live_server, django_user_model, "e2e-res2", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    good = tmp_path / "walk.bvh"
    good.write_text(mio.write_bvh(synthetic.phrase("walk", seconds=1.0)))
    page.set_input_files("#up-file", str(good))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-job")
    job = Job.objects.get(type="import")
    assert page.get_attribute("#upload-job", "href") == f"/jobs/{job.pk}/"
    assert errors == []
