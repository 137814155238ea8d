# twor-sym: the front door. `make help` lists the targets.
# Every target that runs Python first makes the virtual environment (.venv) with everything installed.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
BASE   := $(VENV)/.base-stamp
OUT    ?= paper-out
comma  := ,

# Each front-door command installs what it needs and no more, once: one stamp per set of extras (the name after
# .extras- lists them, joined by +), remade only when pyproject.toml changes.
PAPER_DEPS  := $(VENV)/.extras-paper
TEST_DEPS   := $(VENV)/.extras-derive+test
DERIVE_DEPS := $(VENV)/.extras-derive
LINT_DEPS   := $(VENV)/.extras-derive+test+dev
DOCS_DEPS   := $(VENV)/.extras-docs
BENCH_DEPS  := $(VENV)/.extras-derive+test+bench
ALL_DEPS    := $(VENV)/.extras-derive+paper+verify+identify+plan+test+dev+docs
# The compiled extensions, built in place from generated/ (setup.py caches each object file by a hash of what it
# is made from, so the C is compiled once per change): the 2-R's alone for make paper, every model's for the rest.
EXT_TWOR := $(VENV)/.ext-twor
EXT_ALL  := $(VENV)/.ext-all
CROCODDYL := .venv-crocoddyl/.stamp
EAIK      := .venv-eaik/.stamp

.DEFAULT_GOAL := help
.PHONY: help setup tools derive check-generated test lint mutate paper verify identify bench wheel docs clean

## ---- setup ---------------------------------------------------------------------------------------------

help: ## List the targets.
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-16s %s\n", $$1, $$2}'

$(BASE):
	@echo "== twor-sym: creating the virtual environment $(VENV) (pip, setuptools, wheel, numpy)"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check --quiet --upgrade pip "setuptools>=77" wheel "numpy>=1.24"
	touch $@

# The editable install builds no extension (TWOR_SYM_MODELS empty): the targets below build them in place, once.
$(VENV)/.extras-%: pyproject.toml | $(BASE)
	@echo "== twor-sym: installing the runtime (numpy, casadi) and the extras: $(subst +,$(comma) ,$*)"
	TWOR_SYM_MODELS= $(PY) -m pip install --disable-pip-version-check --no-build-isolation -e ".[$(subst +,$(comma),$*)]"
	touch $@

$(EXT_TWOR): setup.py $(wildcard generated/twor_part*.c generated/twor_packed*.c) generated/twor.h generated/twor_glue.c | $(BASE)
	@echo "== twor-sym: compiling the 2-R's generated C (the other arms run on NumPy until make setup or make test)"
	TWOR_SYM_MODELS=twor $(PY) setup.py --quiet build_ext --inplace
	touch $@

$(EXT_ALL): setup.py $(wildcard generated/*.c generated/*.h) | $(BASE)
	@echo "== twor-sym: compiling every shipped model's generated C (each object once per change, in parallel)"
	$(PY) setup.py --quiet build_ext --inplace
	touch $@ $(EXT_TWOR)

setup: $(ALL_DEPS) $(EXT_ALL) ## Create .venv with every extra (derive, paper, verify, identify, plan, test, dev, docs) and compile every model.

## ---- derivation ----------------------------------------------------------------------------------------

derive: $(DERIVE_DEPS) ## Derive every shipped model and regenerate generated/ (NumPy, CasADi, C, LaTeX for each).
	$(PY) -m derive

check-generated: $(DERIVE_DEPS) ## Fail with a diff if generated/ is stale.
	$(PY) -m derive --check

## ---- checks --------------------------------------------------------------------------------------------

# The system tools some tests need: pdflatex (the LaTeX documents compile) and Chromium (the 3-D view loads without
# a console error and shows the arm). Installed with apt-get when missing and this runs as root; else those tests
# skip saying how to get them (under CI=true a skip is a failure).
SYSTEM_TOOLS := pdflatex:texlive-latex-base+texlive-latex-recommended chromium:chromium

tools: ## Install pdflatex (TeX Live) and Chromium with apt-get if they are missing and this runs as root; else say what skips.
	@for entry in $(SYSTEM_TOOLS); do \
	  tool=$${entry%%:*}; packages=$$(echo $${entry#*:} | tr '+' ' '); \
	  if ! command -v $$tool >/dev/null 2>&1; then \
	    if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	      echo "== twor-sym: installing $$packages for the tests that need $$tool"; \
	      { DEBIAN_FRONTEND=noninteractive apt-get update -qq && \
	        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$packages >/dev/null; } || \
	      echo "$$packages could not be installed here; the tests that need $$tool will skip (CI=true makes that a failure)"; \
	    else \
	      echo "$$tool is missing (install $$packages); the tests that need it will skip"; \
	    fi; \
	  fi; \
	done

test: $(TEST_DEPS) $(EXT_ALL) tools ## Run the test suite (installs its dependencies, and pdflatex and Chromium when it can).
	$(PY) -m pytest

lint: $(LINT_DEPS) ## Lint and type-check (ruff, mypy).
	$(PY) -m ruff check derive twor_sym tests benchmarks setup.py docs
	$(PY) -m ruff format --check derive twor_sym tests benchmarks setup.py docs
	$(PY) -m mypy

mutate: $(LINT_DEPS) $(EXT_ALL) ## Mutation testing (mutmut): a seeded sample of 180 mutants of derive/ and twor_sym/, under 30 min; not in CI.
	$(PY) tests/mutation.py

## ---- the paper and the engines -------------------------------------------------------------------------

paper: $(PAPER_DEPS) $(EXT_TWOR) ## Reproduce the paper's study on its arm into $(OUT)/ (report.md, summary.json, figures).
	$(VENV)/bin/twor-sym paper --out $(OUT)

verify: $(VENV)/.extras-verify $(EXT_ALL) ## Check the model against Pinocchio and MuJoCo and print the table.
	$(VENV)/bin/twor-sym verify

identify: $(VENV)/.extras-identify $(EXT_ALL) ## The synthetic identification benchmark (ARM=twor, or another shipped arm) into identify-out/.
	$(VENV)/bin/twor-sym identify --synthetic --arm $(or $(ARM),twor) --out identify-out

bench: $(BENCH_DEPS) $(EXT_ALL) $(CROCODDYL) $(EAIK) ## Benchmark twor-sym against its peers (Pinocchio, SymPy, CasADi, NumPy, RTB, adam, Crocoddyl, EAIK) into bench-out/.
	$(PY) -m benchmarks.run

# Crocoddyl (the planner's anchor) in a virtual environment of its own: its wheel pins example-robot-data 5, which
# the test suite reads at 6, and the benchmark runs it as a separate process (benchmarks/crocoddyl_fddp.py).
$(CROCODDYL): .ci/constraints.txt
	@echo "== twor-sym: a virtual environment for Crocoddyl (make bench's planning anchor) in .venv-crocoddyl"
	$(PYTHON) -m venv .venv-crocoddyl
	PIP_CONSTRAINT= .venv-crocoddyl/bin/python -m pip install --disable-pip-version-check --quiet "crocoddyl==3.2.1" \
	  "pin==4.1.0" "numpy>=1.24"
	touch $@

# EAIK (the closed-form inverse kinematics' anchor) likewise: its wheel needs urchin and SciPy (benchmarks/eaik_ik.py).
$(EAIK): .ci/constraints.txt
	@echo "== twor-sym: a virtual environment for EAIK (make bench's inverse-kinematics anchor) in .venv-eaik"
	$(PYTHON) -m venv .venv-eaik
	PIP_CONSTRAINT= .venv-eaik/bin/python -m pip install --disable-pip-version-check --quiet "eaik==1.2.2" "numpy>=1.24"
	touch $@

docs: $(DOCS_DEPS) ## Build the documentation site into site/ (MkDocs, strict: a warning fails); its examples run in make test.
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --clean

wheel: $(BASE) ## Build the wheel into dist/.
	$(PY) -m pip wheel --no-deps -w dist .

clean: ## Remove build products and caches (keeps .venv).
	rm -rf build dist site *.egg-info .pytest_cache .mypy_cache .ruff_cache $(OUT) identify-out
