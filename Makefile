# The two commands of the README: `make report` (the main job) and `make test`.
# Each creates its own virtual environment in .venv on first use, from the lock
# (requirements.lock: every package at an exact version), so a fresh machine gets
# the very packages the committed reports and CI were made with.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# pip and uv themselves are pinned too: a newer pip or resolver is drift as well.
PIP_VERSION := 26.3.1
UV_VERSION := 0.13.15
LOCK := requirements.lock
# pytest worker processes (pytest-xdist), one per core of the 2-core reference machine;
# 0 runs the tests in pytest's own process.
# Measured there, a fresh clone's `make test` with an empty compile cache (gcc builds
# every model's engine once): 583 s in one process, 384 s in two; warm, 324 s and 221 s.
TEST_WORKERS ?= 2

.PHONY: report test lint bench lock test-latest clean

# --no-deps: the lock already holds every transitive package; nothing is resolved here.
# --no-build-isolation: symhop is built with the locked setuptools, not the newest one.
$(STAMP): pyproject.toml $(LOCK)
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet pip==$(PIP_VERSION)
	$(BIN)/pip install --quiet --no-deps -r $(LOCK)
	$(BIN)/pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/symhop report

lint: $(STAMP)
	$(BIN)/ruff check symhop certify tests bench
	$(BIN)/mypy

test: lint
	$(BIN)/pytest -q -n $(TEST_WORKERS)

bench: $(STAMP)
	$(BIN)/python bench/run_all.py

# Re-resolve the lock from pyproject.toml's ranges (uv: a pinned static binary, so the
# resolver does not drift with the pip it would otherwise run inside).
lock:
	$(PYTHON) -m venv .venv-tools
	.venv-tools/bin/pip install --quiet pip==$(PIP_VERSION) uv==$(UV_VERSION)
	.venv-tools/bin/uv pip compile pyproject.toml --extra test --extra bench \
	    --python-version 3.11 --python-platform x86_64-manylinux_2_28 \
	    --custom-compile-command "make lock" --quiet -o $(LOCK)

# The same lint and tests on the newest versions the ranges allow: drift seen here
# before a user sees it. Not part of .ci/run.
test-latest:
	rm -rf .venv-latest
	$(PYTHON) -m venv .venv-latest
	.venv-latest/bin/pip install --quiet --upgrade pip
	.venv-latest/bin/pip install --quiet --upgrade -e '.[test,bench]'
	.venv-latest/bin/pip freeze --exclude-editable > .venv-latest/resolved.txt
	.venv-latest/bin/ruff check symhop certify tests bench
	.venv-latest/bin/mypy
	.venv-latest/bin/pytest -q -n $(TEST_WORKERS)

clean:
	rm -rf $(VENV) .venv-latest .venv-tools build .pytest_cache .mypy_cache .ruff_cache
