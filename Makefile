PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
# the versions the test suite was last checked with (pip constraints; users of the package
# get the ranges of pyproject.toml).  `make test-latest` runs the suite against the newest
# versions in .venv-latest; `make lock` then writes what it resolved here.
LOCK   := requirements/test-lock.txt
LATEST := .venv-latest
# both cores: pytest-xdist, one worker per core; whole test files per worker (--dist
# loadfile), so a file's module fixtures and kernels are built once, not once per worker:
# on six kernel-heavy files from an empty cache, 378 s of CPU instead of 732 s
PYTEST_WORKERS ?= auto
PYTEST_DIST ?= loadfile

.PHONY: run test test-latest lock install install-test install-docs docs bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

install: $(BIN)/python
	$(BIN)/python -m pip install -e .

install-test: $(BIN)/python
	$(BIN)/python -m pip install -e ".[test]" -c $(LOCK)

run: install
	$(BIN)/agclab reproduce --quick

# --durations: the 25 slowest tests (setup included) at the end of every run, so that a CI
# log shows where the suite's time goes (issue 22: under 10 minutes on a fresh clone)
test: install-test
	$(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist $(PYTEST_DIST) --durations=25

# the suite against the newest versions the ranges allow (run it before `make lock`);
# prints which versions differ from the lock
test-latest:
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install -q --upgrade pip
	$(LATEST)/bin/python -m pip install --upgrade -e ".[test]"
	$(LATEST)/bin/python tools/lock.py diff $(LOCK) $(LATEST)/bin/python
	$(LATEST)/bin/python -m pytest -n $(PYTEST_WORKERS) --dist $(PYTEST_DIST)

# write the versions of .venv-latest (after `make test-latest` passed) to the lock
lock:
	$(LATEST)/bin/python tools/lock.py write $(LOCK) $(LATEST)/bin/python

install-docs: $(BIN)/python
	$(BIN)/python -m pip install -e ".[docs]"

# the documentation site (site/), strict: a broken link, reference or docstring fails
docs: install-docs
	NO_MKDOCS_2_WARNING=1 $(BIN)/python -m mkdocs build --strict --site-dir site

bench: install-test
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) $(LATEST) build src/*.egg-info .pytest_cache site
