# Two entry points (see README): `make demo` sets up and runs the main job,
# `make test` sets up and runs the whole test suite. Both create .venv on demand.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

.PHONY: setup demo test bench paper
setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/braid-junctions sweep scenarios/demo.toml --conditions braid,SUMO-priority \
		--jobs 2 --resume --out out/demo
	$(BIN)/braid-junctions report out/demo

test: $(STAMP)
	$(BIN)/python -m ruff check .
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python tools/bench_braids.py
	$(BIN)/python tools/bench_runtime.py
	$(BIN)/python tools/bench_decision.py

paper: $(STAMP)
	$(BIN)/braid-junctions paper --out out/paper
