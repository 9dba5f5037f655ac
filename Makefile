# Two entry points (see README): `make run` (main job) and `make test` (test suite).
# Both create .venv on first use and install the package with the pinned constraints.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TRAIN_CONFIG ?= configs/train/ppo_v1_intensity.yaml
TRAIN_OUT ?= runs/ppo_v1_rw_de_W1

.PHONY: lint run test bench study reproduce train clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test]"
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/flexbase evaluate

study: $(STAMP)
	$(VENV)/bin/flexbase study

train: $(STAMP)
	$(VENV)/bin/flexbase-train --config $(TRAIN_CONFIG) --out $(TRAIN_OUT)

reproduce: $(STAMP)
	$(VENV)/bin/flexbase reproduce

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,bench]"
	$(PY) benchmarks/bench_env.py

clean:
	rm -rf $(VENV) results runs
