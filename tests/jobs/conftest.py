"""Handler tests (mirroring ``workers/jobs/``) use the backend tests' users, clients and files."""

import pytest

from tests.backend.conftest import *  # noqa: F403

from .helpers import synthetic_take


@pytest.fixture
def intensity_takes(db):
    high = [synthetic_take("wave", "high", s) for s in range(3)]
    low = [synthetic_take("wave", "low", s) for s in range(3, 6)]
    return high, low
