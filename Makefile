# wpsynth task runner: the single entry point for people and CI.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export OMP_NUM_THREADS ?= 1
export MPLBACKEND ?= Agg

.PHONY: install test database bench lint notebooks clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 tests

database: $(STAMP)
	$(BIN)/wpsynth build problems/tulip -o database/tulip.h5

bench: $(STAMP)
	$(BIN)/python -m wpsynth.bench

lint: $(STAMP)
	$(BIN)/ruff check wpsynth tests
	$(BIN)/ruff format --check wpsynth tests

notebooks: $(STAMP)
	@echo "notebooks: executed by the test suite once issue 5 (notebooks) lands; nothing to run yet"

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
