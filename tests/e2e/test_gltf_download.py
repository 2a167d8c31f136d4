"""The take list offers a glTF download beside BVH for skeleton takes (not for marker-only
takes), and the link's download is a binary glTF of the take, as a browser receives it."""

from __future__ import annotations

import numpy as np
import pytest

from motionlab.io import MarkerData
from motions import services
from tests.e2e.test_expert_flow import login, make_take
from tests.tools.glb import parse_glb

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def marker_take():
    """SYNTHETIC: a marker-only take (glTF needs a skeleton)."""
    p = np.random.default_rng(3).normal(size=(20, 2, 3)) * 100
    return services.create_take_from_markers(
        markers=MarkerData(labels=("A", "B"), rate=60.0, units="mm", positions=p, first_frame=1),
        meta=services.TakeMeta(name="markers only"),
    )


def test_the_take_list_offers_gltf_beside_bvh_and_the_link_downloads_a_glb(
    browser, live_server, django_user_model, tmp_path
):
    take = make_take("punch for glTF", 0.5, seed=2)
    markers = marker_take()
    _, page, errors = login(browser, live_server, django_user_model, "e2e-gltf", "viewer")
    page.goto(f"{live_server.url}/takes/")
    row = page.locator(f'tr[data-take="{take.pk}"]')
    link = row.locator("a.export-glb")
    link.wait_for()
    texts = row.locator("a.export-link").all_inner_texts()
    assert texts[texts.index("BVH") + 1] == "glTF"  # right beside the BVH export
    assert link.get_attribute("href") == f"/api/takes/{take.pk}/export/?format=glb"
    page.locator(f'tr[data-take="{markers.pk}"] a.export-link').first.wait_for()
    assert page.locator(f'tr[data-take="{markers.pk}"] a.export-glb').count() == 0
    # a marker take exports as C3D instead (and a skeleton take does not)
    c3d = page.locator(f'tr[data-take="{markers.pk}"] a.export-c3d')
    assert c3d.get_attribute("href") == f"/api/takes/{markers.pk}/export/?format=c3d"
    assert row.locator("a.export-c3d").count() == 0
    with page.expect_download() as info:
        link.click()
    download = info.value
    assert download.suggested_filename == "punch for glTF.glb"  # filename* keeps the name
    saved = tmp_path / "take.glb"
    download.save_as(saved)
    doc, _ = parse_glb(saved.read_bytes())
    assert doc["animations"][0]["extras"]["frames"] == take.frame_count
    assert errors == []


def test_selected_takes_download_as_one_glb_and_a_refusal_is_shown(
    browser, live_server, django_user_model, tmp_path
):
    """ "Download 2 as glTF" saves one file with an animation per take; a marker take in the
    selection is refused in words on the page, and nothing is downloaded."""
    a = make_take("punch A", 0.5, seed=2)
    b = make_take("punch B", 1.5, seed=3)
    markers = marker_take()
    _, page, errors = login(browser, live_server, django_user_model, "e2e-glb-many", "viewer")
    page.goto(f"{live_server.url}/takes/")
    for take in (a, b):
        page.locator(f'tr[data-take="{take.pk}"] input[type=checkbox]').check()
    assert page.inner_text("#export-selected") == "Download 2 as glTF"
    with page.expect_download() as info:
        page.click("#export-selected")
    saved = tmp_path / "two.glb"
    info.value.save_as(saved)
    doc, _ = parse_glb(saved.read_bytes())
    assert [anim["extras"]["frames"] for anim in doc["animations"]] == [
        a.frame_count,
        b.frame_count,
    ]
    page.locator(f'tr[data-take="{markers.pk}"] input[type=checkbox]').check()
    page.click("#export-selected")
    page.wait_for_function(
        "() => document.querySelector('#takes-notice').innerText.includes('Could not export')"
    )
    assert "markers only" in page.inner_text("#takes-notice")
    assert errors == []
