# trajmatch: the commands a fresh machine needs are `make example`, `make lint` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: example test lint fmu benchmark clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev,hosts,dask,macos,parquet,hdf5]'
	touch $(STAMP)

fmu: $(STAMP)
	$(BIN)/trajmatch build
	@# the checkout's bytecode, once: an editable install is not compiled by pip, and with
	@# PYTHONDONTWRITEBYTECODE set every command would compile the package again (0.1-0.2 s)
	$(BIN)/python -m compileall -q orchestrator fmu_src trajmatch

example: fmu
	$(BIN)/trajmatch optimize models/scenarios/example.yaml -o runs/example --force

test: fmu
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check orchestrator fmu_src scripts tests trajmatch setup.py
	$(BIN)/mypy
	$(BIN)/lint-imports

benchmark: fmu
	$(BIN)/python -m scripts.benchmarks fmu

clean:
	rm -rf build/*.fmu build/trajmatch_stepper.so runs
