# `make tour` runs the main job, `make test` the test suite; both create .venv on first use.
# `make bench` also installs the `bench` extra (JSBSim, the peer the benchmarks compare with).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: tour test bench clean

$(BIN)/activate: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(BIN)/activate

tour: $(BIN)/activate
	$(BIN)/beaver-cas tour

test: $(BIN)/activate
	$(BIN)/python -m pytest

$(VENV)/.bench: $(BIN)/activate
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	touch $(VENV)/.bench

bench: $(VENV)/.bench
	for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache beaver_tour.png
