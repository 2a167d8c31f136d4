"""schemathesis against our own OpenAPI schema: no 5xx and no response that breaks the schema.

The requests go straight into the Django WSGI application (no socket), authenticated as an
admin so every operation is reachable; hypothesis generates the inputs.
"""

from __future__ import annotations

import pytest
import schemathesis
from django.core.wsgi import get_wsgi_application
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import negative_data_rejection, positive_data_acceptance

pytestmark = pytest.mark.django_db

schema = schemathesis.openapi.from_wsgi("/api/schema/", get_wsgi_application())


@pytest.fixture(autouse=True)
def keep_the_test_connection():
    """Calling the WSGI app directly fires request_started/finished, whose handlers close the
    database connection; inside a test transaction on PostgreSQL that breaks the next query.
    Django's own test client disconnects them the same way."""
    from django.core.signals import request_finished, request_started
    from django.db import close_old_connections

    request_started.disconnect(close_old_connections)
    request_finished.disconnect(close_old_connections)
    yield
    request_started.connect(close_old_connections)
    request_finished.connect(close_old_connections)


@pytest.fixture
def admin_token(db) -> str:
    from django.contrib.auth.models import User
    from rest_framework.authtoken.models import Token

    user = User.objects.create_superuser("fuzz-admin", password="x-Fuzz-pw-1")
    return Token.objects.create(user=user).key


@schema.parametrize()
@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[
        HealthCheck.function_scoped_fixture,
        HealthCheck.too_slow,
        HealthCheck.filter_too_much,
    ],
)
def test_the_api_never_answers_5xx_and_keeps_to_its_schema(case, admin_token):
    # Excluded: "valid by the schema yet refused" is expected for ids that do not exist, and
    # lenient query parameters (an unparsable page_size falls back to the default) are fine.
    case.call_and_validate(
        headers={"Authorization": f"Token {admin_token}"},
        excluded_checks=[positive_data_acceptance, negative_data_rejection],
    )
