# twor-sym: the front door. `make help` lists the targets.
# Every target that runs Python first makes the virtual environment (.venv) with everything installed.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
EXT    := $(VENV)/.extensions-stamp
OUT    ?= paper-out

.DEFAULT_GOAL := help
.PHONY: help setup tex derive check-generated test lint mutate paper verify identify bench wheel clean

## ---- setup ---------------------------------------------------------------------------------------------

help: ## List the targets.
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-16s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip "setuptools>=77" wheel
	$(PY) -m pip install --quiet -e ".[derive,paper,verify,identify,plan,test,dev]"
	touch $(STAMP)

setup: $(EXT) ## Create .venv and install twor-sym with every extra (derive, paper, verify, identify, plan, test, dev).

# The compiled extensions are built from the generated C: rebuilt in place whenever make derive changed it.
$(EXT): $(STAMP) setup.py $(wildcard generated/*.c generated/*.h)
	$(PY) setup.py --quiet build_ext --inplace
	touch $(EXT)

## ---- derivation ----------------------------------------------------------------------------------------

derive: $(STAMP) ## Derive every shipped model and regenerate generated/ (NumPy, CasADi, C, LaTeX for each).
	$(PY) -m derive

check-generated: $(STAMP) ## Fail with a diff if generated/ is stale.
	$(PY) -m derive --check

## ---- checks --------------------------------------------------------------------------------------------

tex: ## Install pdflatex (TeX Live) with apt-get if it is missing and this runs as root; else say what skips.
	@if ! command -v pdflatex >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing TeX Live (texlive-latex-base, texlive-latex-recommended) for the LaTeX tests"; \
	    { DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
	      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
	        texlive-latex-base texlive-latex-recommended >/dev/null; } || \
	    echo "TeX Live could not be installed here; the LaTeX tests will skip (CI=true makes that a failure)"; \
	  else \
	    echo "pdflatex is missing (install TeX Live: texlive-latex-base texlive-latex-recommended); the LaTeX tests will skip"; \
	  fi; \
	fi

test: $(EXT) tex ## Run the test suite (installs pdflatex first when it can).
	$(PY) -m pytest

lint: $(STAMP) ## Lint and type-check (ruff, mypy).
	$(PY) -m ruff check derive twor_sym tests benchmarks setup.py
	$(PY) -m ruff format --check derive twor_sym tests benchmarks setup.py
	$(PY) -m mypy

mutate: $(EXT) ## Mutation testing (mutmut): a seeded sample of 180 mutants of derive/ and twor_sym/, under 30 min; not in CI.
	$(PY) tests/mutation.py

## ---- the paper and the engines -------------------------------------------------------------------------

paper: $(EXT) ## Reproduce the paper's study on its arm into $(OUT)/ (report.md, summary.json, figures).
	$(VENV)/bin/twor-sym paper --out $(OUT)

verify: $(EXT) ## Check the model against Pinocchio and MuJoCo and print the table.
	$(VENV)/bin/twor-sym verify

identify: $(EXT) ## The synthetic identification benchmark (ARM=twor, or another shipped arm) into identify-out/.
	$(VENV)/bin/twor-sym identify --synthetic --arm $(or $(ARM),twor) --out identify-out

bench: $(EXT) ## Benchmark twor-sym against its peers (Pinocchio, SymPy, CasADi, NumPy, RTB) into bench-out/.
	$(PY) -m benchmarks.run

wheel: $(STAMP) ## Build the wheel into dist/.
	$(PY) -m pip wheel --no-deps -w dist .

clean: ## Remove build products and caches (keeps .venv).
	rm -rf build dist *.egg-info .pytest_cache .mypy_cache .ruff_cache $(OUT) identify-out
