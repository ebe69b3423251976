# The two commands a new user types: `make demo` and `make test`.
# Each creates .venv with the machine's python3 and installs the project when needed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ORACLE_STAMP := $(VENV)/.oracle-deps
LINT_STAMP := $(VENV)/.lint-deps
# The numba cache folder is the SDK's own choice (rcsdk/jitcache.py: keyed by a hash of the
# jitted sources, in ~/.cache/rcsdk/numba), shared by make, the tests, the benches and a
# user's scripts; NUMBA_CACHE_DIR in the environment overrides it.
FAST := not slow and not oracle and not e2e
# The suite runs on every core (pytest-xdist, in the test extra): each test file on one worker
# (a module's servers, cluster or captured stream start once), the files of the slow, e2e and
# oracle tests handed out first (conftest.py). Two workers per core: many tests wait on a
# link, a server or a timeout, and the others' work fills that time (2 cores: 4 workers
# 90-102 s, 2 workers 100-129 s, docs/performance.md). `make test TEST_WORKERS=0` runs it in
# one process.
TEST_WORKERS ?= $(shell expr $$(nproc 2>/dev/null || echo 1) \* 2)
XDIST := -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder
# Every variant's kernels, compiled ahead in parallel processes (2 at a time) for the
# targets whose tests use them all; about a second when the cache is warm. f24x first: its
# kernels take longest, and each texture set waits for its plain set (rcdevice_sim/warmup.py).
WARMUP_ALL := $(PY) -m rcdevice_sim warmup --precision f24x f24 f64

.PHONY: demo test check soak warmup lint venv oracle-deps golden golden-streams clean

# The installer is uv (PyPI's `uv`, the one package pip fetches into the venv): it resolves and
# installs the project and its extras in about 15 s where pip took about 37 s, on every fresh
# clone's `make demo` and `make test`; it compiles the installed modules' bytecode as pip
# does (without it every process compiled numba and the rest again: imports 1.8 s, not 0.8).
INSTALL := $(PY) -m uv pip install -q --compile-bytecode --python $(PY)
# Python writes the bytecode of the project's modules and pytest that of its rewritten test
# modules: with PYTHONDONTWRITEBYTECODE set (some machine images set it) every test worker
# and every process a test starts compiled them again (a worker's collection 7.0 s of CPU, 2.5 s
# with the bytecode kept);
# `make check` 91 -> 58 s (docs/performance.md). __pycache__ is in .gitignore.
unexport PYTHONDONTWRITEBYTECODE

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q uv
	$(INSTALL) -e '.[test,demo]'
	touch $(STAMP)

venv: $(STAMP)

# Mesa's OpenGL ES 1.1 (the geometry oracle of the tests): Debian packages, as root.
$(ORACLE_STAMP): scripts/install_oracle_deps.sh | $(STAMP)
	bash scripts/install_oracle_deps.sh
	touch $(ORACLE_STAMP)

oracle-deps: $(ORACLE_STAMP)

# The demo's kernels (f24 with and without the texture unit, the kd-tree builder) compile
# in parallel processes first; a warm cache skips that in about a second.
demo: $(STAMP)
	$(PY) -m rcdevice_sim warmup
	$(PY) -m examples.demo

test: $(STAMP) $(ORACLE_STAMP)
	$(WARMUP_ALL)
	$(PY) -m pytest $(XDIST)

# ruff over the repository, mypy over the host-side packages (settings in pyproject.toml).
$(LINT_STAMP): pyproject.toml | $(STAMP)
	$(INSTALL) -e '.[lint]'
	touch $(LINT_STAMP)

lint: $(LINT_STAMP)
	$(PY) -m ruff check .
	$(PY) -m mypy

# The fast subset (no cold compile, no oracle, no server processes), on every core.
check: $(STAMP)
	$(WARMUP_ALL)
	$(PY) -m pytest $(XDIST) -m "$(FAST)"


# Compile the kernels of every variant ahead, two processes at a time.
warmup: $(STAMP)
	$(WARMUP_ALL)
# The long runs: coverage-guided fuzzing (atheris, the `fuzz` extra) of the link decoder, the
# device's scene decoder and the command-stream decoder, SOAK_SECONDS each, seeded by
# tests/corpus/ (new inputs in out/corpus/); SOAK_PROGRAMS random device programs over two
# processes (fuzz/programs.py); then the long versions of the fuzz and stress tests
# (RCSDK_SOAK=1 makes the tests marked soak run long). `make soak SOAK_SECONDS=3600
# SOAK_PROGRAMS=1000000` is the issue-19 scale (about 4 hours on 2 cores).
SOAK_SECONDS ?= 200
SOAK_PROGRAMS ?= 20000
soak: $(STAMP)
	$(INSTALL) -e '.[fuzz]'
	$(PY) -m fuzz link --seconds $(SOAK_SECONDS)
	$(PY) -m fuzz scene --seconds $(SOAK_SECONDS)
	$(PY) -m fuzz stream --seconds $(SOAK_SECONDS)
	$(PY) -m fuzz.programs --frames $(SOAK_PROGRAMS) --workers 2
	RCSDK_SOAK=1 $(PY) -m pytest -m soak

# Regenerate the golden images of tests/golden/ (look at them before committing).
golden: $(STAMP)
	$(PY) -m examples.make_golden

# Regenerate the golden command streams of tests/streams/golden/ and the framebuffers each
# renders in every precision variant (NAME.npz; diff the streams before committing).
golden-streams: $(STAMP)
	$(PY) tests/streams/golden_streams.py

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
