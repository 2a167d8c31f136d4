"""Fixtures for backend tests: users in each role, API clients, motion files made here."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from django.conf import settings
from django.contrib.auth.models import Group, User
from rest_framework.test import APIClient

from motionlab import io as mio
from motionlab import synthetic

ROLES = ("viewer", "laban_expert", "researcher", "admin")


def make_user(role: str | None, username: str | None = None) -> User:
    user = User.objects.create_user(
        username=username or f"user-{role or 'none'}", password="x-Test-pw-9"
    )
    if role == "admin":
        user.is_superuser = True
        user.is_staff = True
        user.save()
    if role:
        user.groups.add(Group.objects.get_or_create(name=role)[0])
    return user


def client_of(user: User) -> APIClient:
    client = APIClient()
    client.force_authenticate(user)
    return client


def expert_client(name: str) -> APIClient:
    """An API client of a new laban_expert user called ``name``."""
    return client_of(make_user("laban_expert", name))


@pytest.fixture
def take(db) -> Any:
    """A synthetic two-second punch: the take annotation and panel tests work on."""
    from motions import services as motion_services
    from motions.models import Take

    return motion_services.create_take_from_motion(
        motion=synthetic.phrase("punch", seconds=2.0),
        meta=motion_services.TakeMeta(name="synthetic punch"),
        source=Take.Source.SYNTHETIC,
    )


@pytest.fixture
def users(db) -> dict[str, User]:
    return {role: make_user(role) for role in ROLES}


@pytest.fixture
def client_for(users) -> Callable[[str | None], APIClient]:
    def build(role: str | None) -> APIClient:
        client = APIClient()
        if role is not None:
            client.force_authenticate(users[role])
        return client

    return build


@pytest.fixture
def researcher(client_for) -> APIClient:
    return client_for("researcher")


@pytest.fixture
def synthetic_bvh() -> bytes:
    """A BVH the project generated itself (synthetic walk), as bytes."""
    return mio.write_bvh(synthetic.phrase("walk", seconds=2.0)).encode()


def media_files() -> list[Path]:
    root = Path(settings.MEDIA_ROOT)
    return sorted(p for p in root.rglob("*") if p.is_file()) if root.exists() else []


@pytest.fixture
def no_new_files():
    """Asserts a block leaves no file behind in media storage."""
    before = set(media_files())

    def check() -> None:
        after = set(media_files())
        assert after == before, f"files left behind: {sorted(after - before)}"

    return check


def assert_error_shape(response, status: int, code: str | None = None) -> dict:
    assert response.status_code == status, (response.status_code, getattr(response, "data", None))
    body = response.json()
    assert set(body) == {"error"}, body
    assert isinstance(body["error"]["message"], str) and body["error"]["message"]
    assert isinstance(body["error"]["code"], str)
    # The documented shape always has fields ({} when no field is to blame).
    assert isinstance(body["error"].get("fields"), dict), body
    if code is not None:
        assert body["error"]["code"] == code, body
    return body["error"]


def angle_between(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    dot = np.abs(np.sum(q1 * q2, axis=-1)).clip(0, 1)
    return 2 * np.arccos(dot)
