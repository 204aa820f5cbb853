# Build and test the book and the library from the pinned environment in .venv.
#
#   make book    set up .venv and node_modules if needed, execute every chapter (nbmake, two at
#                a time) and build the book from those executions (-W -n)
#   make test    import contracts (lint-imports), unit/property tests, then `make book` (its nbmake run is the notebook test),
#                then the built book in headless Chromium (tests/book/test_browser.py)
#   make pdf     the whole book as one PDF ($(BUILD)/html/book.pdf), from the executions of `make book`
#   make check-reproducible   build the book twice, compare every page
#   make test-reproducible    the report with and without the results cache, byte for byte (.ci/run runs it)
#   make lab     JupyterLab on book/, the MyST .md chapters open as notebooks
#   make mutation  the case data of paper.py under mutation (make mutation-cases), then mutmut over planning/
#                and maps/ (hours on a shared machine); each with its dated report in benchmarks/
#   make clean   remove _build and .nbmake
#
# Needs Python 3.11, 3.12 or 3.13, make and npm (and the package registries for the first
# set-up); the browser test needs Chromium. tools/setup-system.sh finds them (and, as root with
# apt-get, installs npm and Chromium); `make test` checks all of them before any test runs.
# `make -k test` runs every part of the test even when one fails.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

VENV      := .venv
PY        := $(VENV)/bin/python
PIP       := $(PY) -m pip
STAMP     := $(VENV)/.stamp
# npm ci installs MathJax (package-lock.json) into node_modules/; the book
# serves it from its own static files (book/_ext/offline_assets.py).
NPM_STAMP := node_modules/.stamp
LAB_STAMP := $(VENV)/.stamp-lab
BUILD     := _build
# nbmake ignores every notebook with `_build` in its path: so not under $(BUILD).
NBDIR     := .nbmake
PDF_BUILD := $(BUILD)/pdf
REPORTS   := $(BUILD)/test-reports
JB_BUILD  := $(VENV)/bin/jupyter-book build -W -n --keep-going
# Which chapters to execute, and the build's config that reads their executions from the cache.
BOOK_CACHE := $(PY) tools/book_cache.py --root $(CURDIR) --build $(CURDIR)/$(BUILD)
# Programs from outside the venv: found, or installed, or one line naming the command to run.
SETUP     := tools/setup-system.sh
PY_SUPPORTED := import sys; sys.exit(not ((3, 11) <= sys.version_info[:2] <= (3, 13)))

# Parallel workers for pytest (pytest-xdist); `make test XDIST=` runs serially.
XDIST        ?= -n 2
PYTEST_ARGS  ?=
NB_TIMEOUT   ?= 900
LAB_ARGS     ?=

# Expensive deterministic studies (Monte Carlo, optimisation) are computed once and shared by
# the tests, the chapters and the report, keyed by a hash of the library's sources
# (src/passive_last_joint/_cache.py). `make clean` removes it; unset it to recompute always.
export PASSIVE_LAST_JOINT_CACHE ?= $(CURDIR)/$(BUILD)/results-cache

# No MPLBACKEND here: under Agg, glued figures lose their PNG in the book. Silence the
# debugger's frozen-modules notice in kernels.
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: help venv book pdf test test-unit test-notebooks test-browser test-pdf test-reproducible check-reproducible lab clean

help:
	@echo "make book   build the book into $(BUILD)/html (sets up $(VENV) first)"
	@echo "make test   unit + property tests, every chapter under nbmake, -W book build, browser test"
	@echo "make pdf    the book as one PDF, $(BUILD)/html/book.pdf (TeX from tools/setup-system.sh tex)"
	@echo "make check-reproducible   two clean builds of the book, every page compared"
	@echo "make test-reproducible    the report recomputed without the cache, compared byte for byte (CI runs it)"
	@echo "make lab    JupyterLab on book/ (chapters open as notebooks)"
	@echo "make bench  timing benchmarks -> benchmarks/results.json (BENCH_ARGS=\"--book --test\" adds the slow ones)"
	@echo "make mutation  the case data of paper.py, then mutmut over planning/ and maps/ -> benchmarks/"
	@echo "make clean  remove $(BUILD) and $(NBDIR)"

# ---------------------------------------------------------------- environment

venv: $(STAMP)

# Re-run only when the pins or the package metadata change. --no-compile: pip would byte-compile
# every module of every package (170 MB of Python, about a minute of one core); Python compiles
# the modules that are imported, once, on first import (into __pycache__, as usual).
$(STAMP): requirements.txt pyproject.toml
	@py="$$($(SETUP) python)"; \
	if [ -x $(PY) ] && ! $(PY) -c '$(PY_SUPPORTED)' 2>/dev/null; then \
	  echo "$(VENV) is not a working Python 3.11-3.13 environment: recreating it"; rm -rf $(VENV); \
	fi; \
	if [ ! -x $(PY) ]; then echo "creating $(VENV) with $$py"; "$$py" -m venv $(VENV); fi
	$(PIP) install --quiet --no-compile -r requirements.txt
	$(PIP) install --quiet --no-compile -e . --no-deps
	@touch $@

# MathJax, pinned by package-lock.json; `npm ci` takes about a second.
$(NPM_STAMP): package.json package-lock.json
	@$(SETUP) npm
	npm ci --no-audit --no-fund --loglevel=error
	@touch $@

# ---------------------------------------------------------------- book

# A chapter is executed only when the cache holds no execution of its code for these inputs
# (the library, the pins, the configuration: tools/book_cache.py), two at a time, by nbmake
# (the notebook test, test-notebooks); the -W build then takes every chapter's outputs from
# the cache (jupyter-cache, as `execute_notebooks: cache`) instead of executing it a second
# time, serially. When nothing changed since the last build that passed, nothing runs; when
# pages only changed, Sphinx reads those again. A chapter that fails under nbmake is executed
# again by the build, which fails on it.
# (`jupyter-book build --all -W -n --keep-going .` alone builds the same book, serially.)
book: $(STAMP) $(NPM_STAMP)
	@if $(BOOK_CACHE) fresh; then exit 0; fi; \
	rc=0; $(MAKE) --no-print-directory test-notebooks || rc=$$?; \
	args="$$($(BOOK_CACHE) prime --executed $(NBDIR) --junit $(REPORTS)/notebooks.xml --junit $(REPORTS)/notebooks-last.xml)"; \
	$(JB_BUILD) $$args --config $(BUILD)/_config.cached.yml . || rc=$$?; \
	if [ $$rc -eq 0 ]; then $(BOOK_CACHE) built --executed $(NBDIR); \
	  echo; echo "The book is at: $(CURDIR)/$(BUILD)/html/index.html"; fi; \
	exit $$rc

# The whole book as one PDF: jupyter-book's LaTeX builder (XeLaTeX, _config.yml's latex:),
# offline, its outputs from the executions of `make book` (the same cache), every page read
# again (--all: its own Sphinx environment in $(PDF_BUILD)); the HTML book links it from the
# introduction, so it is copied beside the pages.
# Nothing runs when the PDF is of the sources of the book (tools/book_cache.py fresh --pdf).
pdf: book
	@if $(BOOK_CACHE) fresh --pdf $(PDF_BUILD); then exit 0; fi; \
	$(SETUP) tex; \
	$(BOOK_CACHE) pdf-begin --pdf $(PDF_BUILD); \
	$(VENV)/bin/jupyter-book build --builder pdflatex --all -W -n --keep-going --path-output $(PDF_BUILD) \
	  --config $(BUILD)/_config.cached.yml .; \
	cp $(PDF_BUILD)/_build/latex/book.pdf $(BUILD)/html/book.pdf; \
	$(BOOK_CACHE) pdf-built --pdf $(PDF_BUILD); \
	echo; echo "The PDF is at: $(CURDIR)/$(BUILD)/html/book.pdf"

# ---------------------------------------------------------------- tests

# pytest exit status 5 means "no test collected": report it plainly, fail anyway.
define run_pytest
	rc=0; $(1) || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "error: pytest collected no test in $(2)" >&2; fi; \
	exit $$rc
endef

# First the programs every stage needs (Python, npm, Chromium, TeX: found, installed, or one
# line and stop), then in this order: unit tests, the chapters under nbmake (those without an
# execution for these inputs) and the -W build from those executions (book), the PDF and its
# test, then the browser test on that build. (`make -k test` passes -k on.)
test:
	@$(SETUP) python npm chromium tex >/dev/null
	@$(MAKE) --no-print-directory test-unit book test-pdf test-browser

# The layers of ARCHITECTURE.md (import-linter contracts in pyproject.toml), then the tests.
test-unit: $(STAMP) $(NPM_STAMP)
	@mkdir -p $(REPORTS)
	$(VENV)/bin/lint-imports --no-cache
	@$(call run_pytest,$(VENV)/bin/pytest tests -m "not browser and not pdf and not reproducible" $(XDIST) --junitxml=$(REPORTS)/unit.xml $(PYTEST_ARGS),tests/)

# nbmake collects only .ipynb: convert each chapter that is a jupytext notebook and has no
# execution for these inputs in the cache into $(NBDIR), keeping its place relative to the root
# (and record the inputs it runs on); none to run means every chapter is fresh (no pytest run).
# Two runs (tools/book_cache.py queue): the chapters, the slowest first, two at a time; then the
# report, which reads from the results cache every claim that they evaluated. What the report
# computes that no chapter does, the printed-form mutants (claims.printed_mutation, one process),
# runs beside the first run, into the results cache that the report then reads (log: warm-up.log).
NBMAKE := $(VENV)/bin/pytest --nbmake --overwrite --nbmake-timeout=$(NB_TIMEOUT)
REPORT_WARM_UP := from passive_last_joint.claims import printed_mutation; printed_mutation.all_results("forms")
test-notebooks: $(STAMP) $(NPM_STAMP)
	@mkdir -p $(REPORTS); rm -f $(REPORTS)/notebooks.xml $(REPORTS)/notebooks-last.xml
	@$(BOOK_CACHE) convert --out $(NBDIR)
	@set -- $(NBDIR)/book/*.ipynb; if [ ! -e "$$1" ]; then \
	  echo "notebooks: every chapter was executed before for these very inputs (not run again)"; exit 0; fi; \
	first="$$($(BOOK_CACHE) queue --executed $(NBDIR))"; last="$$($(BOOK_CACHE) queue --executed $(NBDIR) --last)"; \
	warm=; if [ -n "$$last" ] && [ -n "$${PASSIVE_LAST_JOINT_CACHE:-}" ]; then \
	  $(PY) -c '$(REPORT_WARM_UP)' >$(REPORTS)/warm-up.log 2>&1 & warm=$$!; fi; \
	rc=0; if [ -n "$$first" ]; then \
	  $(NBMAKE) $(XDIST) --junitxml=$(REPORTS)/notebooks.xml $(PYTEST_ARGS) $$first || rc=$$?; fi; \
	if [ -n "$$warm" ]; then wait $$warm || true; fi; \
	if [ -n "$$last" ]; then \
	  $(NBMAKE) -p no:xdist --junitxml=$(REPORTS)/notebooks-last.xml $(PYTEST_ARGS) $$last || rc=$$?; fi; \
	if [ $$rc -eq 5 ]; then echo "error: pytest collected no test in $(NBDIR)" >&2; fi; \
	exit $$rc

# The PDF: every chapter's title, every figure number of the HTML, no "??", the images, the fonts
# embedded (tests/book/test_pdf.py, marker pdf). Fails (never skips) without the PDF.
test-pdf: pdf
	@mkdir -p $(REPORTS)
	@$(call run_pytest,PDF_TESTS_REQUIRED=1 $(VENV)/bin/pytest tests/book/test_pdf.py -m pdf -p no:xdist --junitxml=$(REPORTS)/pdf.xml $(PYTEST_ARGS),tests/book/test_pdf.py)

# Every page of the fresh build in headless Chromium, offline, from disk (the introduction links
# the PDF: built first);
# screenshots in $(BUILD)/screenshots. Fails (never skips) without Chromium.
test-browser: pdf
	@mkdir -p $(REPORTS)
	@$(call run_pytest,BROWSER_TESTS_REQUIRED=1 $(VENV)/bin/pytest tests/book/test_browser.py -m browser -p no:xdist --junitxml=$(REPORTS)/browser.xml $(PYTEST_ARGS),tests/book/test_browser.py)

# The report twice in fresh processes, the second without the results cache (every study
# recomputed: minutes), byte for byte (tests/book/test_reproducible.py, marker reproducible).
# Not part of `make test` (issue 21: make test right after make book stays short); .ci/run runs it
# after make test, from the cache that make test filled.
test-reproducible: $(STAMP)
	@mkdir -p $(REPORTS)
	@$(call run_pytest,$(VENV)/bin/pytest tests/book/test_reproducible.py -m reproducible -p no:xdist --junitxml=$(REPORTS)/reproducible.xml $(PYTEST_ARGS),tests/book/test_reproducible.py)

# Two clean builds of a snapshot of the sources, side by side, into
# $(BUILD)/repro/{1,2}; every page compared after stripping what may change
# between builds (image hashes, animation ids, timings: tools/compare_builds.py).
check-reproducible: $(STAMP) $(NPM_STAMP)
	$(PY) tools/compare_builds.py --build $(BUILD)/repro

# ---------------------------------------------------------------- lab

# requirements-lab.txt pins JupyterLab under the constraints of requirements.txt.
# jupytext ships the JupyterLab extension; overrides.json makes it the default
# viewer for Markdown and MyST files of this environment only (not ~/.jupyter).
$(LAB_STAMP): requirements-lab.txt jupyterlab/overrides.json $(STAMP)
	$(PIP) install --quiet --no-compile -r requirements-lab.txt
	mkdir -p $(VENV)/share/jupyter/lab/settings
	cp jupyterlab/overrides.json $(VENV)/share/jupyter/lab/settings/overrides.json
	@touch $@

lab: $(LAB_STAMP)
	$(VENV)/bin/jupyter lab $$( [ "$$(id -u)" = 0 ] && echo --allow-root ) $(LAB_ARGS) book/

# ---------------------------------------------------------------- benchmarks

# Medians over repeats and ratios measured in one run (benchmarks/run.py --help);
# BENCH_ARGS="--book --test" also times `make book` and `make test` in a scratch copy.
BENCH_ARGS ?=
.PHONY: bench
bench: $(STAMP)
	$(PY) benchmarks/run.py $(BENCH_ARGS)

# ---------------------------------------------------------------- mutation

# mutmut 3 over planning/ and maps/ ([tool.mutmut] in pyproject.toml: the fast unit tests of
# tests/planning and tests/maps as the killing suite), one worker, in its own cache folder (a
# mutant never writes to the shared one); `mutmut run` resumes where a stopped run left off.
# Then benchmarks/mutation-<date>.md: the score and every surviving mutant (tools/mutation_report.py).
# The printed forms of paper.py under mutation are part of `make test` (tests/claims/test_printed_mutation.py);
# its case data are not (their readers are the whole report's simulations, without the disk cache): first
# `make mutation-cases` runs them (the baselines from the results cache of make test / make book) and
# stores the run, benchmarks/printed-mutation-cases.json (read by the book and the test) and a dated .md.
# MUTANTS= names (wildcards) runs only those, e.g. MUTANTS='passive_last_joint.planning.plan.*'.
# The report also writes benchmarks/mutation-score.md, the table that book/verification.md includes;
# equivalent mutants, each with its reason, are in benchmarks/mutation-equivalent.toml.
MUTATION_ARGS ?= --max-children 1
MUTANTS ?=
.PHONY: mutation mutation-cases
mutation: $(STAMP)
	@rc=0; $(MAKE) --no-print-directory mutation-cases || rc=$$?; \
	start=$$($(PY) -c 'import time; print(int(time.time()))'); \
	load=$$($(PY) -c 'import os; print(" ".join(f"{v:.1f}" for v in os.getloadavg()))'); \
	PASSIVE_LAST_JOINT_CACHE=$(CURDIR)/$(BUILD)/mutation-cache $(VENV)/bin/mutmut run $(MUTATION_ARGS) $(MUTANTS) || rc=$$?; \
	$(PY) tools/mutation_report.py --command "mutmut run $(MUTATION_ARGS) $(MUTANTS)" --load-start "$$load" \
	  --minutes $$(( ($$($(PY) -c 'import time; print(int(time.time()))') - start) / 60 )); exit $$rc

CASES_ARGS ?=
mutation-cases: $(STAMP)
	$(PY) tools/printed_mutation_report.py --part cases $(CASES_ARGS)

# ---------------------------------------------------------------- clean

clean:
	rm -rf $(BUILD) $(NBDIR) mutants
