"""The viewer page plays a take's reference video beside the 3D view (issue 21, item 1): a
viewer-role user sees it, the video follows the figure's frame and the figure follows the
video, through the take's sync (offset, rate) and the compare mode's own time offset."""

from __future__ import annotations

import pytest
from django.test import Client

from tests.e2e.test_annotation_studio import make_take, webm
from tests.e2e.test_expert_flow import login

pytestmark = [pytest.mark.e2e, pytest.mark.django_db(transaction=True)]


def attach_video(take, path, django_user_model, offset_s: float = 0.1) -> None:
    expert = django_user_model.objects.create_user("lma-video", password="x-Test-pw-9")
    from django.contrib.auth.models import Group

    expert.groups.add(Group.objects.get_or_create(name="laban_expert")[0])
    client = Client()
    client.force_login(expert)
    with path.open("rb") as fh:
        response = client.post(f"/api/takes/{take.pk}/video/", {"file": fh})
    assert response.status_code == 201, response.content
    patched = client.patch(
        f"/api/takes/{take.pk}/video/", {"offset_s": offset_s}, content_type="application/json"
    )
    assert patched.status_code == 200, patched.content


VIDEO = "document.getElementById('viewer-video-player')"


def test_the_viewer_plays_the_takes_video_and_the_two_follow_each_other(
    browser, live_server, django_user_model, tmp_path
):
    take = make_take(seconds=4.0)  # 120 frames at 30 fps
    plain = make_take("no video", seconds=4.0)
    fps = take.fps
    attach_video(take, webm(tmp_path, 4.0), django_user_model, offset_s=0.1)
    _, page, errors = login(browser, live_server, django_user_model, "e2e-vv", "viewer")
    page.set_viewport_size({"width": 1400, "height": 900})

    page.goto(f"{live_server.url}/viewer/?takes={plain.pk},{take.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true")
    page.wait_for_function(f"() => {VIDEO} && {VIDEO}.readyState >= 1", timeout=30000)
    assert "synthetic punch" in page.inner_text("#viewer-video")
    # the figure's frame moves the video to that frame's time in the footage
    page.evaluate("() => window.__viewer.setFrame(90)")
    want = 0.1 + (90 + 0.5) / fps
    page.wait_for_function(f"() => Math.abs({VIDEO}.currentTime - {want}) < 0.002")
    page.wait_for_timeout(300)  # the video's own seek does not move the figure
    assert page.evaluate("() => window.__viewer.frame") == 90
    # scrubbing the video moves the figure to the frame it shows
    page.evaluate(f"() => {{ {VIDEO}.currentTime = 2.0; }}")
    expected = int((2.0 - 0.1) * fps)
    page.wait_for_function(f"() => window.__viewer.frame === {expected}", timeout=10000)
    # past the footage's end (frame 119 is at 0.1 + 119.5 / 30 s of a 4 s video), it says so
    page.evaluate("() => window.__viewer.setFrame(119)")
    page.wait_for_function("() => !document.getElementById('viewer-video-nofootage').hidden")
    page.evaluate("() => window.__viewer.setFrame(60)")
    page.wait_for_function("() => document.getElementById('viewer-video-nofootage').hidden")
    page.screenshot(path=str(tmp_path / "viewer-video.png"))
    assert errors == []


def test_a_take_without_video_shows_no_panel(browser, live_server, django_user_model):
    take = make_take("plain", seconds=2.0)
    _, page, errors = login(browser, live_server, django_user_model, "e2e-vv2", "viewer")
    page.goto(f"{live_server.url}/viewer/?takes={take.pk}")
    page.wait_for_function("() => window.__viewer && window.__viewer.ready === true")
    page.wait_for_timeout(500)
    assert not page.is_visible("#viewer-video")
    assert errors == []
