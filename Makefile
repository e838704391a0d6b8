# habsom: `make run` runs the main job, `make test` the tests and linters (see README).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: run test install install-dev lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

install: $(BIN)/python
	$(BIN)/python -m pip install -q -e ".[cli]"

install-dev: $(BIN)/python
	$(BIN)/python -m pip install -q -e ".[dev]"

run: install
	$(BIN)/habsom reproduce --out results

test: install-dev
	$(BIN)/python -m pytest -n 2 -p no:cacheprovider
	$(MAKE) lint

lint:
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

bench: install-dev
	$(BIN)/python benchmarks/bench_filter.py

clean:
	rm -rf $(VENV) build src/*.egg-info
