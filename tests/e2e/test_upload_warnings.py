"""An upload the reader accepted leniently says so on the takes page (issue 23)."""

from __future__ import annotations

import pytest

from motionlab import io as mio
from motionlab import synthetic
from motions.models import Take
from tests.e2e.test_expert_flow import login

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def test_a_bvh_with_one_row_more_than_declared_shows_the_import_warning(
    browser, live_server, django_user_model, tmp_path
):
    text = mio.write_bvh(synthetic.phrase("walk", seconds=1.0))
    n = mio.read_bvh(text).n_frames
    last = text.rstrip("\n").rsplit("\n", 1)[1]
    path = tmp_path / "offbyone.bvh"
    path.write_text(text + last + "\n")
    _, page, errors = login(browser, live_server, django_user_model, "e2e-warn", "researcher")
    page.goto(f"{live_server.url}/takes/")
    page.click("#upload-toggle")
    page.set_input_files("#up-file", str(path))
    page.click("#upload-submit")
    page.wait_for_selector("#upload-warning")
    shown = page.inner_text("#upload-warning")
    assert shown == (
        f"Imported with a warning: the file holds {n + 1} frame rows but declares Frames: {n}; "
        f"read the declared {n} (a known exporter off-by-one)"
    )
    take = Take.objects.get()
    assert take.frame_count == n
    assert page.get_attribute("#upload-open", "href") == f"/viewer/?takes={take.pk}"
    # The long line wraps inside the result box instead of widening the page.
    assert page.evaluate(
        "() => document.documentElement.scrollWidth <= document.documentElement.clientWidth"
    )
    box = page.evaluate(
        "() => { const r = document.getElementById('upload-result').getBoundingClientRect();"
        " const w = document.getElementById('upload-warning').getBoundingClientRect();"
        " return w.right <= r.right + 0.5 && w.left >= r.left - 0.5; }"
    )
    assert box
    assert errors == []
