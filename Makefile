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

# One pytest-xdist worker per core (TEST_WORKERS=0 runs in this process); a test
# file stays on one worker so its module fixtures are built once, the heaviest
# files first (tests/conftest.py schedules and orders them).
TEST_WORKERS ?= auto
PYTEST := $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder

test: setup
	$(VENV)/bin/ruff check .
	$(PYTEST)

# The fast tier for the edit-test loop (<= 2 minutes on 2 cores): no test marked slow.
test-fast: setup
	$(VENV)/bin/ruff check .
	$(PYTEST) -m "not slow"

lint: setup
	$(VENV)/bin/ruff check .

bench: setup
	$(PY) -m affsim.benchmarks.objects

clean:
	rm -rf $(VENV) reports .pytest_cache
