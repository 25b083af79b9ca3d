# forcedist: two commands set everything up on a fresh machine.
#   make study   creates .venv, installs, runs the project's main job
#   make test    creates .venv, installs, runs ruff, mypy and the whole test suite

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test lint typecheck pytest study clean chromium peers

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

lint: install
	$(BIN)/ruff check forcedist tests

typecheck: install
	$(BIN)/mypy forcedist

pytest: install
	$(BIN)/python -m pytest -rs

test: install chromium peers lint typecheck pytest

# The peers of the region cross-checks (pyproject's `peers` extra): pycddlib builds
# against Debian's libcdd-dev.  Where they cannot be installed the tests say so and skip.
PEERS := $(VENV)/.peers
peers: $(PEERS)

$(PEERS): $(STAMP)
	@test -f /usr/include/cddlib/cdd.h || { \
	  echo "installing Debian's libcdd-dev (pycddlib, for pypoman)"; \
	  SUDO=$$(test "$$(id -u)" -eq 0 || echo sudo); \
	  $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libcdd-dev libgmp-dev \
	    || { $$SUDO apt-get update -qq && \
	         $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libcdd-dev libgmp-dev; }; }
	$(BIN)/python -m pip install --quiet -e ".[dev,peers]" && touch $(PEERS) \
	  || echo "the peers extra did not install: the region cross-checks with peers will skip"

# The report's browser test needs headless Chromium (Debian's package).
chromium:
	@test -x /usr/bin/chromium || { \
	  echo "installing Debian's chromium for the report's browser test"; \
	  SUDO=$$(test "$$(id -u)" -eq 0 || echo sudo); \
	  $$SUDO apt-get update -qq && $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; }

study: install
	$(BIN)/forcedist study kumar-waldron-1990 --workers 2   # renders the report at the end
	@echo "results: reports/kumar-waldron-1990/results.parquet (and results.csv, meta.json)"
	@echo "report:  reports/kumar-waldron-1990/index.html (and summary.md)"

clean:
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache .hypothesis
