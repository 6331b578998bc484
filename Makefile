# wpsynth task runner: the single entry point for people and CI.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export OMP_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

.PHONY: install test test-fast database bench check-bench bench-peers compare lint notebooks clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The browser test needs Chromium (Debian's package; Playwright's own download is not used):
# installed here where the user may (root), never failing the target; skipped with a reason
# where it is absent. .ci/run installs it, so CI never skips it.
test: $(STAMP)
	-@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && \
		(apt-get install -y -qq chromium >/dev/null 2>&1 || \
		 (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq chromium >/dev/null 2>&1)); } \
		|| true
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup tests

# The inner loop: every test not marked slow (pyproject.toml's markers), on one process. It uses
# the compiled functions that `make database` (or an earlier run) left in the user's cache,
# instead of compiling them into a temporary folder (tests/conftest.py) at every run; the cache
# is keyed by the code and the robot, so a change of either compiles again.
FAST_COMPILED_CACHE ?= $(or $(WPSYNTH_COMPILED_CACHE),$(or $(WPSYNTH_CACHE),$(HOME)/.cache/wpsynth)/compiled)
test-fast: $(STAMP)
	WPSYNTH_COMPILED_CACHE=$(FAST_COMPILED_CACHE) $(BIN)/python -m pytest -q -m "not slow" tests

database: $(STAMP)
	$(BIN)/wpsynth build problems/tulip -o database/tulip.h5

bench: $(STAMP)
	$(BIN)/python -m wpsynth.bench

# re-solve a quick subset of the TULip library and diff it against bench/expected/tulip.json
# (written by make bench from database/tulip.h5): shows a change that moves optima
check-bench: $(STAMP)
	$(BIN)/python -m wpsynth.bench --check

# wpsynth against the report's inverse-kinematics method (TULip step and ZMP shift)
compare: $(STAMP)
	$(BIN)/python -m wpsynth.compare

# Crocoddyl lives in its own venv, never in wpsynth's dependencies. Options of the comparison:
# make bench-peers PEERS_ARGS="--lengths 0.2 --repeats 3 --wpsynth-repeats 1"
PEERS_VENV := .venv-peers
PEERS_STAMP := $(PEERS_VENV)/.installed
PEERS_ARGS ?=

$(PEERS_STAMP): bench/peers/requirements.txt
	$(PYTHON) -m venv $(PEERS_VENV)
	$(PEERS_VENV)/bin/pip install --quiet --upgrade pip
	$(PEERS_VENV)/bin/pip install --quiet -r bench/peers/requirements.txt
	touch $(PEERS_STAMP)

bench-peers: $(STAMP) $(PEERS_STAMP)
	$(BIN)/python bench/peers/run.py --python $(BIN)/python \
		--peers-python $(PEERS_VENV)/bin/python $(PEERS_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check wpsynth tests
	$(BIN)/ruff format --check wpsynth tests

notebooks: $(STAMP)
	$(BIN)/python -m pytest -q tests/test_notebooks.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
