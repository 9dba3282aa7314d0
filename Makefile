# Two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
OUT    ?= multibody-demo

.PHONY: demo test lint docs bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# Stamps re-run the install whenever pyproject.toml changes.
$(VENV)/.installed-demo: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $@

$(VENV)/.installed-bench: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test,bench]'
	touch $@

$(VENV)/.installed-docs: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test,docs]'
	touch $@

demo: $(VENV)/.installed-demo
	$(BIN)/multibody demo --out $(OUT)

# Lint and types (pyproject.toml holds the rules): ruff over all the Python in the repo,
# mypy over src/ (its `files`). `make test` runs it first, so a lint error fails fast.
# `ruff format` is not adopted. Both tools run (one failing does not hide the other's
# findings), then either fails it. Caches live in the venv, which `make clean` removes.
LINT_PATHS := src tests benchmarks scripts examples docs

lint: $(VENV)/.installed-test
	$(BIN)/ruff check --no-fix --cache-dir $(VENV)/.ruff_cache $(LINT_PATHS); ruff=$$?; \
	$(BIN)/mypy --cache-dir $(VENV)/.mypy_cache; mypy=$$?; \
	test $$ruff -eq 0 && test $$mypy -eq 0

test: lint
	scripts/install-system-deps.sh
	$(BIN)/python -m pytest

# The documentation site (docs/) into docs/_build/html/: Sphinx with warnings as errors and
# nitpicky references, the gallery's examples/plot_*.py run (sphinx-gallery reruns only the
# changed ones; `rm -rf docs/_build docs/gallery` for all), then the built site opened in
# headless Chromium (tests/docs_site/, which `make test` skips while no site is built).
docs: $(VENV)/.installed-docs
	scripts/install-system-deps.sh
	$(BIN)/sphinx-build -W --keep-going -n -q -b html docs docs/_build/html
	$(BIN)/python -m pytest -p no:cacheprovider -o addopts=-ra tests/docs_site

# Measures (never run by the tests): PyDy vs multibody vs hand-written C, written to
# benchmarks/RESULTS.md. About 10 minutes; BENCH_ARGS=--quick for the seed and n <= 4.
# Then big models formed by multibody (description to first integrate, n up to 100),
# written to benchmarks/BIGMODELS.md: about 5 minutes; e.g. BIGMODELS_ARGS="--ns 32 --repeats 1".
bench: $(VENV)/.installed-bench
	$(BIN)/python benchmarks/run.py --out benchmarks/RESULTS.md $(BENCH_ARGS)
	$(BIN)/python benchmarks/bigmodels.py --out benchmarks/BIGMODELS.md $(BIGMODELS_ARGS)
	$(BIN)/python benchmarks/single_run.py --out benchmarks/SINGLE_RUN.md
	$(BIN)/python benchmarks/sweep.py --out benchmarks/SWEEP.md
	$(BIN)/python benchmarks/pydy_rhs.py --out benchmarks/PYDY_RHS.md

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache .ruff_cache docs/_build docs/gallery
