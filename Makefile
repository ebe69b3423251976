# The two commands a new user types: `make demo` and `make test`.
# Each creates .venv with the machine's python3 and installs the project when needed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ORACLE_STAMP := $(VENV)/.oracle-deps
LINT_STAMP := $(VENV)/.lint-deps
# numba's cache notices a change to the file of a jitted function but not to the files of
# the functions it calls, so the cache folder is keyed by a hash of every jitted source.
JIT_HASH := $(shell cat rcdevice_sim/*.py rcdevice_sim/units/*.py rcddk/kdtree/*.py 2>/dev/null | cksum | cut -d" " -f1)
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache/$(JIT_HASH)

.PHONY: demo test lint venv oracle-deps golden golden-streams clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

# Mesa's OpenGL ES 1.1 (the geometry oracle of the tests): Debian packages, as root.
$(ORACLE_STAMP): scripts/install_oracle_deps.sh | $(STAMP)
	bash scripts/install_oracle_deps.sh
	touch $(ORACLE_STAMP)

oracle-deps: $(ORACLE_STAMP)

demo: $(STAMP)
	$(PY) -m examples.demo

test: $(STAMP) $(ORACLE_STAMP)
	$(PY) -m pytest

# ruff over the repository, mypy over the host-side packages (settings in pyproject.toml).
$(LINT_STAMP): pyproject.toml | $(STAMP)
	$(PY) -m pip install -q -e '.[lint]'
	touch $(LINT_STAMP)

lint: $(LINT_STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy

# Regenerate the golden images of tests/golden/ (look at them before committing).
golden: $(STAMP)
	$(PY) -m examples.make_golden

# Regenerate the golden command streams of tests/streams/golden/ (diff them before committing).
golden-streams: $(STAMP)
	$(PY) tests/streams/golden_streams.py

clean:
	rm -rf $(VENV) .numba_cache out .pytest_cache .hypothesis
