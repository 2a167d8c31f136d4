"""A take's reference video (issue 21): upload checked by content and codec, stored beside the
take's arrays, served with HTTP range requests to every role, removed with the take.

The test videos are made here by ffmpeg (Debian's ``ffmpeg``) from its own test pattern."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.test import override_settings
from pympi import Elan
from rest_framework.test import APIClient

from motions import services, storage
from motions.models import TakeVideo
from motions.video import parse_range
from tests.backend.test_object_storage import s3, s3_endpoint  # noqa: F401  # fixtures
from tests.conftest import skip_or_fail

from .conftest import assert_error_shape, client_of, make_user

pytestmark = [pytest.mark.django_db, pytest.mark.database]


def ffmpeg_video(folder: Path, name: str, codec: list[str], seconds: float = 2.0) -> bytes:
    exe = shutil.which("ffmpeg")
    if not exe:
        skip_or_fail("ffmpeg is not installed (apt-get install ffmpeg)")
    out = folder / name
    subprocess.run(
        [exe, "-v", "error", "-y", "-f", "lavfi", "-i",
         f"testsrc=size=64x48:rate=30:duration={seconds}", *codec, "-an", str(out)],
        check=True, timeout=120,
    )  # fmt: skip
    return out.read_bytes()


@pytest.fixture(scope="module")
def videos(tmp_path_factory) -> dict[str, bytes]:
    folder = tmp_path_factory.mktemp("videos")
    return {
        "webm": ffmpeg_video(folder, "clip.webm", ["-c:v", "libvpx", "-b:v", "200k"]),
        "mp4": ffmpeg_video(folder, "clip.mp4", ["-c:v", "libx264", "-pix_fmt", "yuv420p"]),
        # MPEG-4 part 2 in an MP4: a real video no browser here plays
        "mp4v": ffmpeg_video(folder, "old.mp4", ["-c:v", "mpeg4"]),
    }


def upload(client: APIClient, take, data: bytes, name: str = "clip.webm", **extra):
    return client.post(
        f"/api/takes/{take.pk}/video/",
        {"file": SimpleUploadedFile(name, data), **extra},
        format="multipart",
    )


def test_an_expert_uploads_a_webm_and_an_mp4_read_from_their_content(
    take, videos, django_capture_on_commit_callbacks
):
    expert = client_of(make_user("laban_expert", "lma"))
    response = upload(expert, take, videos["webm"], offset_s="0.5")
    assert response.status_code == 201, response.json()
    body = response.json()
    assert (body["mime_type"], body["codec"], body["size"]) == (
        "video/webm",
        "V_VP8",
        len(videos["webm"]),
    )
    assert body["duration_s"] == pytest.approx(2.0, abs=0.05)
    assert (body["offset_s"], body["rate"]) == (0.5, 1.0)
    stored = TakeVideo.objects.get(take=take)
    assert stored.file_name.startswith(take.data_path + "/")
    assert storage.read_bytes(stored.file_name) == videos["webm"]
    # the MP4 (named .webm: the content decides) replaces it, and the old file goes
    old = stored.file_name
    with django_capture_on_commit_callbacks(execute=True):
        with_mp4 = upload(expert, take, videos["mp4"], name="renamed.webm")
    assert with_mp4.status_code == 201, with_mp4.json()
    assert (with_mp4.json()["mime_type"], with_mp4.json()["codec"]) == ("video/mp4", "avc1")
    assert with_mp4.json()["offset_s"] == 0.5  # the sync stays unless given
    assert TakeVideo.objects.count() == 1
    assert not storage.exists(old)


def test_range_requests_return_206_with_the_right_bytes(take, videos):
    data = videos["mp4"]
    upload(client_of(make_user("laban_expert", "lma")), take, data, name="clip.mp4")
    viewer = client_of(make_user("viewer", "watcher"))
    url = f"/api/takes/{take.pk}/video/file/"
    part = viewer.get(url, HTTP_RANGE="bytes=100-1099")
    assert part.status_code == 206
    assert b"".join(part.streaming_content) == data[100:1100]
    assert part["Content-Range"] == f"bytes 100-1099/{len(data)}"
    assert part["Content-Length"] == "1000"
    assert part["Content-Type"] == "video/mp4"
    assert part["Accept-Ranges"] == "bytes"
    tail = viewer.get(url, HTTP_RANGE="bytes=-64")
    assert (tail.status_code, b"".join(tail.streaming_content)) == (206, data[-64:])
    open_end = viewer.get(url, HTTP_RANGE=f"bytes={len(data) - 10}-")
    assert b"".join(open_end.streaming_content) == data[-10:]
    whole = viewer.get(url)
    assert (whole.status_code, b"".join(whole.streaming_content)) == (200, data)
    past = viewer.get(url, HTTP_RANGE=f"bytes={len(data)}-")
    assert past.status_code == 416 and past["Content-Range"] == f"bytes */{len(data)}"


def test_a_viewer_may_watch_and_an_anonymous_user_may_not(take, videos):
    upload(client_of(make_user("laban_expert", "lma")), take, videos["webm"])
    url = f"/api/takes/{take.pk}/video/file/"
    viewer = client_of(make_user("viewer", "watcher"))
    assert viewer.get(url, HTTP_RANGE="bytes=0-9").status_code == 206
    assert viewer.get(f"/api/takes/{take.pk}/video/").status_code == 200
    anonymous = APIClient()
    assert anonymous.get(url).status_code in (401, 403)
    assert anonymous.get(url, HTTP_RANGE="bytes=0-9").status_code in (401, 403)
    assert_error_shape(anonymous.get(f"/api/takes/{take.pk}/video/"), 401)
    # watching is not uploading, nudging or deleting
    assert_error_shape(upload(viewer, take, videos["webm"]), 403)
    assert_error_shape(viewer.patch(f"/api/takes/{take.pk}/video/", {"offset_s": 1}), 403)
    assert_error_shape(viewer.delete(f"/api/takes/{take.pk}/video/"), 403)


def test_refused_uploads_are_4xx_in_the_error_shape_with_nothing_stored(
    take, videos, synthetic_bvh, no_new_files
):
    expert = client_of(make_user("laban_expert", "lma"))
    renamed = assert_error_shape(
        upload(expert, take, synthetic_bvh, name="walk.mp4"), 415, "unsupported_file_type"
    )
    assert "not an MP4 or WebM video" in renamed["message"]
    codec = assert_error_shape(
        upload(expert, take, videos["mp4v"], name="old.mp4"), 415, "unsupported_codec"
    )
    assert "'mp4v'" in codec["message"] and "H.264 (avc1)" in codec["message"]
    with override_settings(VIDEO_MAX_BYTES=len(videos["webm"]) - 1):
        big = assert_error_shape(upload(expert, take, videos["webm"]), 413, "file_too_large")
    assert "limit" in big["message"]
    cut = assert_error_shape(upload(expert, take, videos["mp4"][:2000], name="cut.mp4"), 415)
    assert "cut short" in cut["message"] or "no video track" in cut["message"]
    bad_rate = assert_error_shape(upload(expert, take, videos["webm"], rate="0"), 400)
    assert bad_rate["fields"] == {"rate": ["a number from 0.25 to 4"]}
    assert not TakeVideo.objects.exists()
    no_new_files()


def test_a_take_without_a_video_answers_204(take):
    viewer = client_of(make_user("viewer", "watcher"))
    assert viewer.get(f"/api/takes/{take.pk}/video/").status_code == 204
    assert_error_shape(viewer.get(f"/api/takes/{take.pk}/video/file/"), 404)
    assert_error_shape(viewer.get("/api/takes/999999/video/"), 404)


def test_the_expert_nudges_offset_and_rate(take, videos):
    expert = client_of(make_user("laban_expert", "lma"))
    upload(expert, take, videos["webm"])
    url = f"/api/takes/{take.pk}/video/"
    response = expert.patch(url, {"offset_s": -0.0333, "rate": 1.001}, format="json")
    assert response.status_code == 200, response.json()
    assert (response.json()["offset_s"], response.json()["rate"]) == (-0.0333, 1.001)
    error = assert_error_shape(expert.patch(url, {"offset_s": "soon"}, format="json"), 400)
    assert "offset_s" in error["fields"]
    assert TakeVideo.objects.get().offset_s == -0.0333


def test_the_video_goes_with_the_take_and_can_be_removed_alone(
    take, videos, django_capture_on_commit_callbacks
):
    expert = client_of(make_user("laban_expert", "lma"))
    upload(expert, take, videos["webm"])
    name = TakeVideo.objects.get().file_name
    with django_capture_on_commit_callbacks(execute=True):
        assert expert.delete(f"/api/takes/{take.pk}/video/").status_code == 204
    assert not storage.exists(name) and not TakeVideo.objects.exists()
    upload(expert, take, videos["webm"])
    name = TakeVideo.objects.get().file_name
    with django_capture_on_commit_callbacks(execute=True):
        services.delete_take(take=take)
    assert not storage.exists(name) and not TakeVideo.objects.exists()


def test_the_eaf_export_links_the_video(take, videos, tmp_path):
    upload(client_of(make_user("laban_expert", "lma")), take, videos["mp4"], name="session.mp4")
    TakeVideo.objects.update(offset_s=1.25)
    body = client_of(make_user("researcher", "res")).get(f"/api/takes/{take.pk}/annotations/eaf/")
    path = tmp_path / "t.eaf"
    path.write_bytes(body.content)
    media = Elan.Eaf(str(path)).media_descriptors
    assert len(media) == 1
    assert media[0]["MEDIA_URL"].endswith(f"/api/takes/{take.pk}/video/file/")
    assert (media[0]["MIME_TYPE"], media[0]["TIME_ORIGIN"]) == ("video/mp4", "1250")
    assert media[0]["RELATIVE_MEDIA_URL"] == "session.mp4"


def test_range_headers_are_read_as_rfc_9110_says():
    assert parse_range(None, 100) is None
    assert parse_range("bytes=0-9", 100) == (0, 9)
    assert parse_range("bytes=90-200", 100) == (90, 99)
    assert parse_range("bytes=-10", 100) == (90, 99)
    assert parse_range("bytes=-500", 100) == (0, 99)
    assert parse_range("bytes=100-", 100) == "unsatisfiable"
    assert parse_range("bytes=0-1,5-6", 100) is None  # several ranges: the whole file
    assert parse_range("items=0-1", 100) is None
    assert parse_range("bytes=5-2", 100) is None
    # malformed: ignored (the whole file), never a 416 or an int() accident
    for bad in ("bytes=--5", "bytes=1_0-20", "bytes=+3-9", "bytes=-", "bytes=a-b", "bytes=0-9-"):
        assert parse_range(bad, 100) is None, bad


def test_a_multi_range_request_gets_the_whole_file(take, videos):
    expert = client_of(make_user("laban_expert", "lma"))
    assert upload(expert, take, videos["webm"]).status_code == 201
    viewer = client_of(make_user("viewer", "watcher"))
    response = viewer.get(f"/api/takes/{take.pk}/video/file/", HTTP_RANGE="bytes=0-1,5-6")
    assert response.status_code == 200
    assert b"".join(response.streaming_content) == videos["webm"]


def test_on_object_storage_the_video_is_one_object_and_ranges_are_ranged_gets(
    s3,  # noqa: F811  # the fixture: media storage is a fresh bucket for this test
    videos,
    django_capture_on_commit_callbacks,
):
    from motionlab import synthetic
    from motions import services as motion_services
    from motions.models import Take

    take = motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=1.0),
        meta=motion_services.TakeMeta(name="synthetic punch in a bucket"),
        source=Take.Source.SYNTHETIC,
    )
    data = videos["webm"]
    assert upload(client_of(make_user("laban_expert", "lma")), take, data).status_code == 201
    name = TakeVideo.objects.get().file_name
    assert s3.get(name) == data
    viewer = client_of(make_user("viewer", "watcher"))
    part = viewer.get(f"/api/takes/{take.pk}/video/file/", HTTP_RANGE="bytes=1000-2999")
    assert part.status_code == 206
    assert b"".join(part.streaming_content) == data[1000:3000]
    with django_capture_on_commit_callbacks(execute=True):
        motion_services.delete_take(take=take)
    assert name not in s3.keys(prefix=name)


class CountingUploadHandler:
    """Counts the bytes Django's multipart parser hands to upload handlers (then refuses them:
    nothing of an oversized body may be read)."""

    received = 0

    def __init__(self, request=None):
        pass

    def handle_raw_input(self, *args, **kwargs):
        return None

    def new_file(self, *args, **kwargs):
        pass

    def receive_data_chunk(self, raw_data, start):
        CountingUploadHandler.received += len(raw_data)
        return None

    def file_complete(self, file_size):
        return None

    def upload_complete(self):
        pass

    def upload_interrupted(self):
        pass


@pytest.mark.parametrize("url", ["/api/takes/{pk}/video/", "/api/takes/"])
def test_an_oversized_browser_upload_is_refused_before_its_body_is_read(take, videos, url):
    """With a browser session the CSRF check reads the form, and so the whole body, before the
    view runs: the limit is checked on the Content-Length first (video and take uploads)."""
    from django.test import Client

    expert = make_user("researcher", "uploader")
    browser = Client(enforce_csrf_checks=True)
    browser.force_login(expert)
    CountingUploadHandler.received = 0
    handler = "tests.backend.test_take_video.CountingUploadHandler"
    with override_settings(
        VIDEO_MAX_BYTES=1000, MAX_UPLOAD_BYTES=1000, FILE_UPLOAD_HANDLERS=[handler]
    ):
        response = browser.post(
            url.format(pk=take.pk),
            # over both limits (a video's allows 64 KiB of multipart envelope on top)
            {"file": SimpleUploadedFile("clip.webm", videos["webm"] + bytes(200_000))},
        )
    assert_error_shape(response, 413, "file_too_large")
    assert CountingUploadHandler.received == 0
    assert not TakeVideo.objects.exists()
