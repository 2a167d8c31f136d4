#!/usr/bin/env bash
# The README's test command (`make test`) runs this. Four stages:
#  1. sqlite:   backend, API, handler and browser tests on the embedded default (SQLite);
#  2. postgres: the backend tests of database behaviour (marker `database`: transactions,
#               races, constraints, JSON queries, vendor SQL, aggregates) and the integration
#               tests, on PostgreSQL with a real Redis broker and a real Celery worker process;
#  3. engine:   the pure engine's tests (no database), after stage 2 in the same lane;
#  4. frontend: the vitest unit suite of frontend/test.
# Two lanes run side by side, 1 and 2+3 (each pytest process keeps about one core busy, and
# this machine has two), with 4 beside them; each stage's output is printed whole when it
# ends, with its wall time. TEST_SERIAL=1 runs them one after the other instead.
# On a user's machine a missing server or browser skips its tests with the reason; with CI=true
# the same absence fails the run. Arguments are passed to both pytest stages.
set -uo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
export PYTHONHASHSEED=0
export TEST_POSTGRES_URL="${TEST_POSTGRES_URL:-postgres://postgres@127.0.0.1:5432/test}"
export TEST_REDIS_URL="${TEST_REDIS_URL:-redis://127.0.0.1:6379/15}"
# Each pytest stage keeps one core busy; BLAS threads beyond that only fight over the cores.
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}" MKL_NUM_THREADS="${MKL_NUM_THREADS:-1}"

logs=$(mktemp -d "${TMPDIR:-/tmp}/ems-tests.XXXXXX")
trap 'rm -rf "$logs"' EXIT
started=$(date +%s)

# stage NAME COMMAND...: run it, keep its output, exit status and seconds under $logs.
stage() {
  local name=$1 t0 rc
  shift
  t0=$(date +%s)
  "$@" >"$logs/$name.out" 2>&1
  rc=$?
  echo "$rc $(($(date +%s) - t0))" >"$logs/$name.rc"
}

sqlite_stage() {
  env -u DATABASE_URL -u REDIS_URL -u CELERY_BROKER_URL \
    "$PY" -m pytest tests/backend tests/jobs tests/e2e -q -p no:cacheprovider "$@"
}

engine_stage() {
  env -u DATABASE_URL -u REDIS_URL -u CELERY_BROKER_URL \
    "$PY" -m pytest tests/engine -q -p no:cacheprovider "$@"
}

postgres_stage() {
  if "$PY" scripts/check_services.py postgres; then
    DATABASE_URL="$TEST_POSTGRES_URL" CELERY_BROKER_URL="$TEST_REDIS_URL" \
      "$PY" -m pytest tests/backend tests/jobs tests/integration -m "database or integration" \
      -q -p no:cacheprovider "$@"
  elif [ "${CI:-}" = "true" ]; then
    echo "PostgreSQL is not reachable at $TEST_POSTGRES_URL and CI=true: failing." >&2
    return 1
  else
    echo "SKIPPED: PostgreSQL not reachable at $TEST_POSTGRES_URL (set TEST_POSTGRES_URL)."
  fi
}

frontend_stage() {
  (cd frontend && npm test --silent)
}

if [ "${TEST_SERIAL:-}" = "1" ]; then
  stage sqlite sqlite_stage "$@"
  stage postgres postgres_stage "$@"
  stage engine engine_stage "$@"
  stage frontend frontend_stage
else
  stage sqlite sqlite_stage "$@" &
  (stage postgres postgres_stage "$@"; stage engine engine_stage "$@") &
  stage frontend frontend_stage
  wait
fi

status=0
for name in frontend postgres engine sqlite; do
  case $name in
    sqlite) title="tests on SQLite (backend, API, handlers, browser)" ;;
    postgres) title="tests on PostgreSQL + Redis + a real worker (database behaviour, integration)" ;;
    engine) title="engine tests (motionlab, no database)" ;;
    frontend) title="frontend unit tests (vitest)" ;;
  esac
  read -r rc seconds <"$logs/$name.rc"
  echo "== $title"
  cat "$logs/$name.out"
  echo "== stage $name: $( [ "$rc" = 0 ] && echo passed || echo "FAILED (exit $rc)" ) in ${seconds} s"
  [ "$rc" = 0 ] || status=1
done
echo "== all test stages: $(($(date +%s) - started)) s wall"
exit $status
