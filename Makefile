# affsim: `make demo` and `make test` set up .venv on first use (scripts/setup.sh
# is idempotent: a second run does nothing) and then run.
VENV := .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl
export HF_HUB_OFFLINE := 1
export PYTHONHASHSEED := 0

.PHONY: setup demo test test-fast lint bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(PY) -m affsim.benchmarks.demo --out reports/demo

test: setup
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

# The fast tier for the edit-test loop (a couple of minutes): no test marked slow.
test-fast: setup
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q -m "not slow"

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	$(PY) -m affsim.benchmarks.objects

clean:
	rm -rf $(VENV) reports .pytest_cache
