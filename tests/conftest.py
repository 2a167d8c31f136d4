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


#: Backend test modules whose tests exercise database behaviour (transactions and rollbacks,
#: races and locks, constraints, JSON-field queries, vendor-specific SQL, aggregates and date
#: functions, query counts). ``make test`` runs them on SQLite and again on PostgreSQL; the
#: others (schema, plumbing, file formats, object storage) run once, on SQLite.
DATABASE_MODULES = {
    "test_admin_invariants",
    "test_admin_role_and_login",
    "test_annotations",
    "test_close_races",
    "test_concurrency_and_deploy",
    "test_dashboard",
    "test_demo_setup",
    "test_error_paths",
    "test_import_command",
    "test_import_leniency",
    "test_jobs_api",
    "test_jobs_list",
    "test_laban_import",
    "test_laban_panels",
    "test_laban_segments",
    "test_permissions",
    "test_request_cost",
    "test_survey_analysis",
    "test_survey_safety",
    "test_surveys",
    "test_survey_preview",
    "test_takes_api",
    "test_takes_bulk_and_facets",
}
# Handler tests (tests/jobs) carry the mark one by one where they test database behaviour.


def pytest_collection_modifyitems(config, items):
    for item in items:
        package, _, name = getattr(item.module, "__name__", "").rpartition(".")
        if package == "tests.backend" and name in DATABASE_MODULES:
            item.add_marker(pytest.mark.database)
