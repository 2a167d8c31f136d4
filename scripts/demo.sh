#!/usr/bin/env bash
# The embedded demo: SQLite and media under var/, a filesystem broker and a real Celery worker
# process beside the web server. Ctrl-C stops both.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
PORT="${PORT:-8000}"
export DJANGO_SETTINGS_MODULE=config.settings.dev
unset DATABASE_URL_IGNORED 2>/dev/null || true
mkdir -p var/broker/queue var/broker/processed var/media

"$PY" backend/manage.py migrate --noinput -v 0
"$PY" backend/manage.py demo_setup

echo "Starting the Celery worker (log: var/worker.log)..."
("$PY" -m celery -A config.celery_app worker --loglevel=INFO \
    --concurrency="${WORKER_CONCURRENCY:-1}" --hostname="demo@%h") > var/worker.log 2>&1 &
WORKER=$!
cleanup() {
  trap - INT TERM EXIT
  echo "Stopping the worker..."
  kill -TERM "$WORKER" 2>/dev/null || true
  wait "$WORKER" 2>/dev/null || true
}
trap cleanup INT TERM EXIT

echo
echo "  Expressive Motion Studio is running at http://127.0.0.1:${PORT}/"
echo "  Log in with the admin account above. Ctrl-C stops the site and the worker."
echo
"$PY" backend/manage.py runserver "127.0.0.1:${PORT}" --noreload
