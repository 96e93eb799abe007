# graspflow: every target installs what it needs into .venv first.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
CONFIG ?= configs/default.yaml
# Robot hand models: a Menagerie checkout beside the repository when there is one (machines without
# internet), else the mujoco-menagerie package downloads them.
SHARED_MENAGERIE := $(abspath $(or $(GRASPFLOW_SHARED),..)/$(if $(GRASPFLOW_SHARED),,shared/)models/menagerie)
ifeq ($(MENAGERIE_ROOT),)
ifneq ($(wildcard $(SHARED_MENAGERIE)),)
export MENAGERIE_ROOT := $(SHARED_MENAGERIE)
endif
endif

.PHONY: install test test-slow lint bench reproduce-paper clean

$(STAMP): pyproject.toml requirements.lock
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

install: $(STAMP)

# Test files run on every core (a file's tests stay together, so its module fixtures are built once);
# one BLAS thread per process, since busy-waiting BLAS threads of parallel processes slow each other.
TEST_WORKERS ?= auto
test: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 \
	  $(BIN)/python -m pytest -q -m "not slow" -n $(TEST_WORKERS) --dist loadfile

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

lint: $(STAMP)
	$(BIN)/ruff check graspflow stages tests bench
	$(BIN)/ruff format --check graspflow stages tests bench

bench: $(STAMP)
	$(BIN)/python -m bench --out bench-results

# The real recordings beside the project, when they are there, get their own run; the report shows them.
REAL_RECORDINGS := $(wildcard ../shared/data/contactpose)

reproduce-paper: $(STAMP)
ifneq ($(REAL_RECORDINGS),)
	$(BIN)/graspflow run configs/real_recordings.yaml
endif
	$(BIN)/graspflow run $(CONFIG)
	@echo "report: runs/$(basename $(notdir $(CONFIG)))/reports/index.html"

clean:
	rm -rf runs bench-results .pytest_cache
