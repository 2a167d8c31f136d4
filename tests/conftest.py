"""Shared test fixtures.

Tests that need third-party capture files, a server or a browser ask for one of the fixtures
below. On a user's machine a missing resource skips the test with the reason; when ``CI=true``
is set (CI sets it) the same absence fails the run, so CI can never go green by skipping.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in {"1", "true", "yes"}


def skip_or_fail(reason: str) -> None:
    """Skip locally, fail under CI: CI must exercise every real component."""
    if in_ci():
        pytest.fail(f"{reason} (CI=true, so this is a failure, not a skip)")
    pytest.skip(reason)


def data_dir() -> Path:
    return Path(os.environ.get("MOTION_DATA_DIR", REPO_ROOT.parent / "shared" / "data")).resolve()


@pytest.fixture(scope="session")
def motion_data_dir() -> Path:
    """Folder of real third-party captures (never committed); see ../shared/data/README.md."""
    path = data_dir()
    if not path.is_dir():
        skip_or_fail(
            f"motion data folder {path} is absent; set MOTION_DATA_DIR to use real captures"
        )
    return path


def data_files(pattern: str) -> list[Path]:
    """Files under the data folder matching a glob, sorted; empty when the folder is absent."""
    path = data_dir()
    return sorted(path.glob(pattern)) if path.is_dir() else []
