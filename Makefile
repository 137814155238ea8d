# twor-sym: the front door. `make help` lists the targets.
# Every target that runs Python first makes the virtual environment (.venv) with everything installed.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
OUT    ?= paper-out

.DEFAULT_GOAL := help
.PHONY: help setup derive check-generated latex test lint paper verify bench wheel clean

## ---- setup ---------------------------------------------------------------------------------------------

help: ## List the targets.
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-16s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[derive,paper,verify,test,dev]"
	touch $(STAMP)

setup: $(STAMP) ## Create .venv and install twor-sym with every extra (derive, paper, verify, test, dev).

## ---- derivation ----------------------------------------------------------------------------------------

derive: $(STAMP) ## Derive the equations and regenerate generated/ (NumPy, CasADi, C, LaTeX).
	$(PY) -m derive

check-generated: $(STAMP) ## Fail with a diff if generated/ is stale.
	$(PY) -m derive --check

latex: derive ## Write the derivation as LaTeX into generated/latex (made with the rest by make derive).
	@echo "LaTeX: generated/latex/twor_equations.tex (fragments), generated/latex/twor_document.tex (standalone)"

## ---- checks --------------------------------------------------------------------------------------------

test: $(STAMP) ## Run the test suite.
	$(PY) -m pytest

lint: $(STAMP) ## Lint and type-check (ruff, mypy).
	$(PY) -m ruff check derive twor_sym tests benchmarks setup.py
	$(PY) -m ruff format --check derive twor_sym tests benchmarks setup.py
	$(PY) -m mypy

## ---- the paper and the engines -------------------------------------------------------------------------

paper: $(STAMP) ## Reproduce the paper's study on its arm into $(OUT)/ (report.md, summary.json, figures).
	$(VENV)/bin/twor-sym paper --out $(OUT)

verify: $(STAMP) ## Check the model against Pinocchio and MuJoCo and print the table.
	$(VENV)/bin/twor-sym verify

bench: $(STAMP) ## Benchmark twor-sym against its peers (Pinocchio, SymPy, CasADi, NumPy, RTB) into bench-out/.
	$(PY) -m pip install --quiet roboticstoolbox-python || echo "Robotics Toolbox does not install here; benchmarking without it"
	$(PY) -m benchmarks.run

wheel: $(STAMP) ## Build the wheel into dist/.
	$(PY) -m pip wheel --no-deps -w dist .

clean: ## Remove build products and caches (keeps .venv).
	rm -rf build dist *.egg-info .pytest_cache .mypy_cache .ruff_cache $(OUT)
