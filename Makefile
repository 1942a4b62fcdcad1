# armkit — set-up and everyday targets. `make run` and `make test` are all a fresh machine needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUNTIME := $(VENV)/.installed-runtime
STAMP := $(VENV)/.installed

.PHONY: install runtime run test test-fast quick bench fuzz lint browser notebooks clean

# armkit and what it needs to run (about a minute): enough for `make run`
runtime: $(RUNTIME)

$(RUNTIME): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@echo "== installing armkit and its runtime dependencies into $(VENV) (about 1 minute)"
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e .
	touch $(RUNTIME)

# ... plus the test extras: Pinocchio, the Machine Vision Toolbox, pytest, ruff, mypy
install: $(STAMP)

$(STAMP): $(RUNTIME)
	@echo "== installing the test extras (Pinocchio, Machine Vision Toolbox, pytest, ruff, mypy: a few minutes)"
	$(BIN)/python -m pip install -e '.[test]'
	touch $(STAMP)

# Debian's Chromium for the report's browser test (needs root; skipped with a note elsewhere).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "== installing Debian's chromium for the browser test of the report (apt-get, a few minutes)"; \
	    apt-get update -qq && apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium missing and not root: the browser test will be skipped"; fi; }

run: runtime
	$(BIN)/armkit solve

quick: runtime
	$(BIN)/armkit solve --quick

test: install browser
	$(BIN)/python -m pytest -n auto

# the edit loop: everything but the slow tests (numba compiles, cross-library checks,
# the browser, whole-exam and example runs), in well under two minutes
test-fast: install
	$(BIN)/python -m pytest -n auto -m "not slow" -q

bench: install
	$(BIN)/armkit bench

# ruff on sources and tests, mypy on the sources, and the layer contract (pyproject.toml)
lint: install
	$(BIN)/ruff check src tests
	$(BIN)/mypy src
	$(BIN)/lint-imports

# execute every tutorial of docs/notebooks/ on a real Jupyter kernel (nbclient + ipykernel);
# fails on the first error; the executed copies go to armkit-out/notebooks/ (not committed)
notebooks: install
	$(BIN)/python -m armkit.notebook.run docs/notebooks armkit-out/notebooks

fuzz: install
	HYPOTHESIS_PROFILE=long $(BIN)/python -m pytest tests/fuzz -p no:cacheprovider

clean:
	rm -rf armkit-out .pytest_cache build src/*.egg-info
