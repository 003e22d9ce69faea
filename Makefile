# adcskit: `make demo` runs the built-in default scenario, `make test` runs the test suite,
# `make test-fast` the tests without the slow ones (validation, campaigns).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/adcskit run compass1-detumble-ideal --out runs/demo

# the modules of the component and controller contract, type-checked ([tool.mypy])
MYPY_FILES := src/adcskit/component.py src/adcskit/controller.py src/adcskit/loop.py \
	src/adcskit/components.py src/adcskit/build.py src/adcskit/scenario/laws.py

# the suite in two processes, the unit tests and then the slow ones (validation, campaigns):
# each process's memory holds what its own modules left behind, not the whole suite's
test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy $(MYPY_FILES)
	$(BIN)/python -m pytest -q -m "not slow"
	$(BIN)/python -m pytest -q -m slow

# the edit-test loop: the unit tests, without the long validation and campaigns (marked slow)
test-fast: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -m "not slow"

BSK := benchmarks/.bsk-venv

$(BSK)/bin/python:
	$(PY) -m venv $(BSK)
	$(BSK)/bin/python -m pip install -q bsk==2.12.1

bench: $(STAMP) $(BSK)/bin/python
	$(BIN)/python benchmarks/bench_detumble.py
	$(BIN)/python benchmarks/bench_vs_basilisk.py --bsk-python $(BSK)/bin/python
	$(BIN)/python benchmarks/bench_pointing_vs_basilisk.py --bsk-python $(BSK)/bin/python

clean:
	rm -rf runs build src/*.egg-info .pytest_cache benchmarks/results
