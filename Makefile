# Expressive Motion Studio. `make demo` and `make test` work on a fresh machine with Python 3.11+,
# Node.js/npm and git: they create the virtualenv, install packages, build the frontend, migrate.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
FRONTEND_SRC := $(shell find frontend/src frontend/index.html frontend/vite.config.js -type f 2>/dev/null)

.PHONY: setup demo test test-fast lint format bench worker clean

BVH_TOKENIZER := workers/motionlab/io/_bvhrows.so

setup: $(VENV)/.installed $(BVH_TOKENIZER) frontend/dist/.built

# Optional: a C tokenizer that parses BVH frames ~3x faster than numpy. Without a compiler the
# reader uses numpy/pandas instead, with bit-identical results.
$(BVH_TOKENIZER): workers/motionlab/io/_bvhrows.c
	@if command -v $(CC) >/dev/null 2>&1; then \
	  $(CC) -O2 -shared -fPIC -o $@ $< && echo "built the optional BVH tokenizer ($@)"; \
	else echo "no C compiler ($(CC)): BVH files are parsed with numpy/pandas (same results, slower)"; fi

# Re-install when a top-level package appears: the editable install maps packages by name.
$(VENV)/.installed: pyproject.toml $(wildcard backend/*/__init__.py workers/*/__init__.py)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -e '.[dev,bench]'
	@touch $@

frontend/node_modules/.installed: frontend/package.json frontend/package-lock.json
	cd frontend && npm ci --no-audit --no-fund
	@touch $@

frontend/dist/.built: frontend/node_modules/.installed $(FRONTEND_SRC)
	cd frontend && npm run build
	@touch $@

demo: setup
	@bash scripts/demo.sh

test: setup
	@bash scripts/run_tests.sh

test-fast: setup
	$(PY) -m pytest tests/engine tests/backend -q -x

lint: setup
	$(VENV)/bin/ruff check backend workers tests
	$(VENV)/bin/ruff format --check backend workers tests
	$(VENV)/bin/mypy backend workers
	$(VENV)/bin/lint-imports --no-logo --no-cache pyproject.toml

format: setup
	$(VENV)/bin/ruff format backend workers tests
	$(VENV)/bin/ruff check --fix backend workers tests

bench: setup
	$(PY) tests/bench/run_all.py --output BENCHMARKS.md

worker: setup
	$(PY) -m celery -A config.celery_app worker --loglevel=INFO

clean:
	rm -rf var frontend/dist
