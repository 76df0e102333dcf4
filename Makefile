# swarmsearch: every target bootstraps its own virtual environment.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed-test

.PHONY: run test lint bench bench-open3d clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test,view,rl,alloc]'
	touch $(STAMP)

run: $(STAMP)  ## the default mission: the paper's pair (two aircraft), laser, 20 ft/s, mckenna, seed 0
	MPLBACKEND=Agg $(BIN)/swarmsearch run

test: $(STAMP)  ## lint, import contracts, the test suite
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/lint-imports
	MPLBACKEND=Agg $(BIN)/python -m pytest -n auto

bench: $(STAMP)  ## speed figures (see benchmarks/README.md)
	MPLBACKEND=Agg $(BIN)/python benchmarks/run_all.py

bench-open3d: $(STAMP)  ## our ray caster against Open3D's (installs the bench extra)
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	$(BIN)/python benchmarks/bench_raycast.py --against-open3d --heightfield

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .ruff_cache out
