# Entry points of the suite. Every target sets up what it needs (a local .venv from
# requirements.txt, registries only) before it runs.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
SRC := src/hydraulic_plant_sim:src/vdc_controller:src/trajectory_gen:src/vdc_bringup
RUN := PYTHONPATH=$(SRC) $(PY)
DURATION ?= 120
OUT ?= results/offline

.PHONY: setup offline zn test lint bench clean

$(VENV)/.stamp: requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r requirements.txt
	touch $@

setup: $(VENV)/.stamp

## The thesis experiment offline: every controller on the thesis sine, table + plots.
offline: setup
	$(RUN) -m vdc_bringup.offline --duration $(DURATION) --out $(OUT)

## Ziegler-Nichols ultimate-gain experiment on the plant model.
zn: setup
	$(RUN) -m vdc_bringup.zn

## All tests, lint included.
test: setup
	$(RUN) -m pytest

lint: setup
	$(VENV)/bin/ruff check .

## Benchmarks: real-time factor of the offline run, integrator against solve_ivp.
bench: setup
	$(RUN) bench/bench_offline.py
	$(RUN) bench/bench_integrator.py

clean:
	rm -rf results .pytest_cache .ruff_cache
