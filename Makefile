# gwogm developer targets. `make help` lists them.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: help install test demo bench suite lint validate clean

help:  ## list the targets with a one-line comment each
	@grep -E '^[a-z]+:.*## ' $(MAKEFILE_LIST) | sed -e 's/:.*## /\t/' | expand -t 12

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev]'
	$(BIN)/python -m eval.warmup
	touch $(STAMP)

install: $(STAMP)  ## create or update .venv from pyproject.toml (idempotent)

test: install  ## run the test suite (what CI runs)
	$(BIN)/python -m pytest

demo: install  ## simulate, map and score the paper scenarios end to end
	$(BIN)/python -m eval.demo

bench: install  ## benchmarks against peers; writes benchmarks/results.json
	$(BIN)/python -m benchmarks.run

suite: install  ## the benchmark suite's test split, cone and wall mappers (~8 min)
	$(BIN)/gwogm suite run gwogm-suite-v1 --split test --data suite-test --mapper cone --mapper wall --workers 2

validate: install  ## full-wave validation of the ray model (slow)
	$(BIN)/gwogm validate --all -o validation

lint: install  ## ruff and mypy
	$(BIN)/ruff check gwcore gwsim fullwave scenarios ogm gwslam eval explore gwogm tests benchmarks conftest.py
	$(BIN)/ruff format --check gwcore gwsim fullwave scenarios ogm gwslam eval explore gwogm tests benchmarks conftest.py
	$(BIN)/mypy gwcore gwsim fullwave scenarios ogm gwslam eval explore gwogm

clean:  ## remove the virtual environment and caches
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
