#!/usr/bin/env bash
# The README's test command (`make test`) runs this:
#  1. engine, backend, API and browser tests on the embedded default (SQLite);
#  2. backend and integration tests again on PostgreSQL with a real Redis broker and a real
#     Celery worker process.
# On a user's machine a missing server or browser skips its tests with the reason; with CI=true
# the same absence fails the run.
set -uo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
export PYTHONHASHSEED=0
export TEST_POSTGRES_URL="${TEST_POSTGRES_URL:-postgres://postgres@127.0.0.1:5432/test}"
export TEST_REDIS_URL="${TEST_REDIS_URL:-redis://127.0.0.1:6379/15}"

status=0
echo "== tests on SQLite (engine, backend, API, browser)"
env -u DATABASE_URL -u REDIS_URL -u CELERY_BROKER_URL \
  "$PY" -m pytest tests/engine tests/backend tests/e2e -q -p no:cacheprovider "$@" || status=$?

echo "== tests on PostgreSQL + Redis + a real worker (backend, integration)"
if "$PY" scripts/check_services.py postgres; then
  DATABASE_URL="$TEST_POSTGRES_URL" CELERY_BROKER_URL="$TEST_REDIS_URL" \
    "$PY" -m pytest tests/backend tests/integration -q -p no:cacheprovider "$@" || status=$?
elif [ "${CI:-}" = "true" ]; then
  echo "PostgreSQL is not reachable at $TEST_POSTGRES_URL and CI=true: failing." >&2
  status=1
else
  echo "SKIPPED: PostgreSQL not reachable at $TEST_POSTGRES_URL (set TEST_POSTGRES_URL)."
fi
exit $status
