# habsom: `make run` runs the main job, `make test` the tests and linters, `make test-all` the
# slow tests too (see README).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: run test test-all install install-dev system-deps lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

install: $(BIN)/python
	$(BIN)/python -m pip install -e ".[cli]"   # its steps shown: make run is a first command

install-dev: $(BIN)/python
	$(BIN)/python -m pip install -q -e ".[dev]"

run: install
	$(BIN)/habsom reproduce --out results

# Debian's Chromium, for the browser view's test (installed once, as root, only if missing)
system-deps:
	@if [ ! -x /usr/bin/chromium ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    export DEBIAN_FRONTEND=noninteractive; \
    apt-get install -y -q chromium || (apt-get update -q && apt-get install -y -q chromium); \
	  else \
	    echo "the browser test needs /usr/bin/chromium: run 'sudo apt-get install chromium'" >&2; exit 1; \
	  fi; \
	fi

PYTEST := $(BIN)/python scripts/cputime.py pytest $(BIN)/python -m pytest -n 2 -p no:cacheprovider
# the kernels compiled into the cache once, before pytest's two workers start (else each
# compiles every one itself); its CPU time printed beside pytest's
WARM   := $(BIN)/python scripts/cputime.py warm-up $(BIN)/python scripts/warm_kernels.py

# numba's compiled kernels, kept between runs in the checkout (git-ignored)
test test-all: export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba-cache

# the tests marked slow (minutes of CPU each, for what faster tests also cover) left out
test: install-dev system-deps
	$(WARM)
	$(PYTEST) -m "not slow"
	$(MAKE) lint

# every test, the slow ones too
test-all: install-dev system-deps
	$(WARM)
	$(PYTEST)
	$(MAKE) lint

lint:
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

bench: install-dev
	$(BIN)/python benchmarks/bench_filter.py

clean:
	rm -rf $(VENV) build src/*.egg-info .numba-cache
