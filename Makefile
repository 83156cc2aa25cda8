# trajmatch: the two commands a fresh machine needs are `make example` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: example test fmu benchmark clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,hosts]'
	touch $(STAMP)

fmu: $(STAMP)
	$(BIN)/trajmatch build

example: fmu
	$(BIN)/trajmatch optimize models/scenarios/example.yaml -o runs/example --force

test: fmu
	$(BIN)/python -m pytest -q

benchmark: fmu
	$(BIN)/python scripts/benchmark_fmu.py

clean:
	rm -rf build/*.fmu runs
