# forcedist: two commands set everything up on a fresh machine.
#   make study   creates .venv, installs, runs the project's main job
#   make test    creates .venv, installs, runs ruff, mypy and the whole test suite

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test lint typecheck pytest study clean chromium pypoman

install: $(STAMP)

# Installs into .venv only (pip inside the venv, forcedist editable with its dev extra);
# redone when pyproject.toml, setup.py or the compiled kernel's source changes.
$(STAMP): pyproject.toml setup.py forcedist/_kernel.c forcedist/_lp.c forcedist/_lp.h
	@echo "==> install: $(VENV) (python -m venv, then pip install -e '.[dev,peers]' into it)"
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,peers]"
	touch $(STAMP)

lint: install
	@echo "==> lint: ruff check forcedist tests"
	$(BIN)/ruff check forcedist tests

typecheck: install
	@echo "==> types: mypy forcedist (about a minute from a cold cache)"
	$(BIN)/mypy forcedist

# The suite on PYTEST_WORKERS processes (pytest-xdist): 6 min 48 s on two against 10 min
# in one, 1,900 tests, on the 2-core development machine (2026-12-22).
PYTEST_WORKERS ?= 2

pytest: install
	@echo "==> tests: pytest -rs -n $(PYTEST_WORKERS) (the whole suite; skips are listed at the end)"
	$(BIN)/python -m pytest -rs -n $(PYTEST_WORKERS)

test: install chromium pypoman lint typecheck pytest
	@echo "==> make test: lint, types and tests passed"

# pypoman, a peer of the region cross-checks (pyproject's `pypoman` extra): its pycddlib
# builds against Debian's libcdd-dev, installed only when its header is missing (no
# recommends, no upgrade of what is installed).  Where it cannot be installed the tests
# that need it say so and skip.
PYPOMAN := $(VENV)/.pypoman
pypoman: $(PYPOMAN)

$(PYPOMAN): $(STAMP)
	@echo "==> pypoman: for tests/regions (GPL-3.0, never imported by forcedist)"
	@test -f /usr/include/cddlib/cdd.h && echo "    libcdd-dev is there: nothing to install" || { \
	  echo "    installing Debian's libcdd-dev (apt-get install --no-install-recommends)"; \
	  SUDO=$$(test "$$(id -u)" -eq 0 || echo sudo); \
	  $$SUDO apt-get update -qq && $$SUDO env DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq --no-install-recommends --no-upgrade libcdd-dev libgmp-dev; } \
	  || echo "    libcdd-dev could not be installed: pypoman will not build"
	$(BIN)/python -m pip install --quiet -e ".[dev,peers,pypoman]" && touch $(PYPOMAN) \
	  || echo "    pypoman did not install: the region cross-checks with pypoman skip"

# The report's browser test needs headless Chromium (Debian's package). Installed only
# when /usr/bin/chromium is missing: chromium and the packages it depends on, nothing
# else (no recommends, no upgrade of what is installed).
chromium:
	@echo "==> chromium: for the report's browser test"
	@test -x /usr/bin/chromium && echo "    /usr/bin/chromium is there: nothing to install" || { \
	  echo "    installing Debian's chromium (apt-get install --no-install-recommends)"; \
	  SUDO=$$(test "$$(id -u)" -eq 0 || echo sudo); \
	  $$SUDO apt-get update -qq && $$SUDO env DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq --no-install-recommends --no-upgrade chromium; }

study: install
	$(BIN)/forcedist study kumar-waldron-1990 --workers 2   # renders the report at the end
	@echo "results: reports/kumar-waldron-1990/results.parquet (and results.csv, meta.json)"
	@echo "report:  reports/kumar-waldron-1990/index.html (and summary.md)"

clean:
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache .hypothesis
