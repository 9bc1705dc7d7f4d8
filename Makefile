# helicoid_sim. `make test` and `make run` set everything up from PyPI into .venv if needed.
# They colcon-build the package into install/, then run every test or the node.
#
# Set-up is keyed on the content of requirements.txt. Once done, it costs a hash and a stat.

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
# What the venv installs, and where colcon builds. test-noble gives its own, under build/noble/.
REQUIREMENTS := requirements.txt
INSTALL := install
COLCON_BASES :=
REQ_HASH := $(shell sha256sum $(REQUIREMENTS) | cut -c1-16)
STAMP := $(VENV)/.installed-$(REQ_HASH)
PREFIX := $(INSTALL)/helicoid_sim
NODE := $(PREFIX)/lib/helicoid_sim/sim_node
# Expanded by the shell when the recipe runs. make expands a whole recipe before its first
# line, so a $(wildcard) would miss the install that colcon makes in it on a fresh clone.
INSTALL_CORE := $$(echo $(PREFIX)/lib/python3*/site-packages/helicoid_sim/core)
SOURCE_CACHE := helicoid_sim/core/__pycache__
# Compile (or load) the engine of the helicoid_sim first on sys.path, caching it beside it.
COMPILE_ENGINE := $(CURDIR)/$(VENV)/bin/python -c \
	'from helicoid_sim.core.engine import compile_engine; compile_engine()'
PARAMS ?= config/closed.yaml
PYTEST_ARGS ?=
# No test may hang the run, on a lost DDS peer say. pytest-timeout ends it after this many
# seconds.
PYTEST_TIMEOUT ?= 600
# The number of pytest-xdist workers. The tests under test/ros run on one, in order, and
# test/package on the other. The other modules run whole on whichever worker is free, the
# longest first (test/scheduling.py). PYTEST_WORKERS=0 runs every test in pytest's own
# process, in order.
PYTEST_WORKERS ?= 2
SOURCES := package.xml setup.py setup.cfg resource/helicoid_sim $(wildcard scripts/*) \
	$(shell find helicoid_sim -name '*.py' 2>/dev/null) $(wildcard config/*.yaml) $(wildcard rviz/*.rviz)
# The venv's tools first.
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
# DDS discovery on this machine only, unless the caller says otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: help setup build test test-noble fuzz run bench docs clean

help:
	@echo 'make test   set up if needed, colcon build, run every test (pytest over test/)'
	@echo 'make test-noble  the same with Ubuntu 24.04'"'"'s numpy, scipy, numba, matplotlib'
	@echo 'make fuzz   the CLI fuzz harness on random cases for FUZZ_MINUTES (default 30)'
	@echo 'make run    set up if needed, colcon build, run the node with $(PARAMS)'
	@echo 'make bench  the benchmarks: core and batch against solve_ivp, the node, start times'
	@echo 'make docs   regenerate docs/parameters.md, docs/report/ (report.md, figures),'
	@echo '            docs/steady_lift.png, docs/tilt.png and docs/design.png'
	@echo 'make clean  remove build/, install/, log/ (keeps .venv)'

setup: $(STAMP)

$(STAMP): $(REQUIREMENTS)
	@if [ ! -x $(VENV)/bin/python ]; then $(PYTHON) -m venv $(VENV); fi
	rm -f $(VENV)/.installed-*
	$(VENV)/bin/python -m pip install --quiet -r $(REQUIREMENTS)
	@# colcon crawls the tree for packages. Keep it out of the venv's share/*/package.xml.
	touch $(VENV)/COLCON_IGNORE
	touch $@

build: $(NODE)

$(NODE): $(STAMP) $(SOURCES)
	colcon build --paths . $(COLCON_BASES) --event-handlers console_direct- 2>&1 | tail -n 3
	@test -x $@
	@# colcon's install step compiled the engine (numba) into the install's cache (setup.py).
	@# The in-process tests run the source tree's core, since python -m pytest puts it first
	@# on sys.path. That core has a cache of its own in helicoid_sim/core/__pycache__.
	@# numba keys the cache on the core's sources (core/jit.py), and colcon's copy keeps
	@# them. So when the core's files equal the install's, the install's cache serves the
	@# source tree too, and is copied rather than compiled again. It is the same code; only
	@# the file names it carries for error locations are the install's. Otherwise the
	@# source tree's cache is compiled, or loaded.
	if diff -rq -x __pycache__ helicoid_sim/core $(INSTALL_CORE) > /dev/null; then \
		mkdir -p $(SOURCE_CACHE) && cp -p $(INSTALL_CORE)/__pycache__/*.nb[ic] $(SOURCE_CACHE)/; \
	else \
		PYTHONPATH=$(CURDIR) $(COMPILE_ENGINE); \
	fi
	@# Python writes the modules' bytecode as it first imports them, unless
	@# PYTHONDONTWRITEBYTECODE is set, as it is on some CI runners. Then every start of the
	@# CLI and the node compiled the package again (0.35 s of 1.3). Write it once, here.
	$(VENV)/bin/python -m compileall -q helicoid_sim $(PREFIX)/lib
	@touch $@

# The tests see the build as a user does after `source install/setup.bash`, with the
# package's executables (sim_node, helicoid-sim) on PATH. `python -m pytest` puts the
# source tree first on sys.path, so in-process tests import the sources.
test: build
	set +u && source $(INSTALL)/setup.bash && set -u && \
	PATH=$(CURDIR)/$(PREFIX)/lib/helicoid_sim:$$PATH HELICOID_SIM_INSTALL=$(CURDIR)/$(INSTALL) \
	$(VENV)/bin/python -m pytest test/ --timeout=$(PYTEST_TIMEOUT) \
		-n $(PYTEST_WORKERS) --dist loadscope $(PYTEST_ARGS)

# Every test with the oldest versions supported, Ubuntu 24.04's. requirements-noble.txt
# replaces requirements.txt's pins of the same packages. The venv and the colcon build are
# their own, under build/noble/, on Python 3.11: numba 0.58.1's wheels end there, and Ubuntu
# builds it for its 3.12. The in-process tests keep one engine cache in the source tree for
# either numba, so a run of the one after the other compiles it again.
NOBLE := build/noble
test-noble: $(NOBLE)/requirements.txt
	$(MAKE) test VENV=$(NOBLE)/venv REQUIREMENTS=$(NOBLE)/requirements.txt \
		INSTALL=$(NOBLE)/install \
		COLCON_BASES='--build-base $(NOBLE)/build --install-base $(NOBLE)/install'

$(NOBLE)/requirements.txt: requirements.txt requirements-noble.txt
	@mkdir -p $(@D)
	names=$$(grep -E '^[A-Za-z]' requirements-noble.txt | sed 's/==.*//' | paste -sd '|'); \
	{ grep -v -i -E "^($$names)==" requirements.txt; grep -E '^[A-Za-z]' requirements-noble.txt; } \
		> $@.tmp
	mv $@.tmp $@

# The fuzz harness (test/cli/test_fuzz.py) on random cases. It runs rounds of FUZZ_EXAMPLES
# cases per test until FUZZ_MINUTES have passed, and lets the last round finish. It stops at
# the first failure. Then it prints the number of cases by test and exit code.
FUZZ_MINUTES ?= 30
FUZZ_EXAMPLES ?= 25
fuzz: build
	set +u && source $(INSTALL)/setup.bash && set -u && \
	counts=$$(mktemp) && end=$$(( $$(date +%s) + 60 * $(FUZZ_MINUTES) )) && status=0 && \
	while [ $$(date +%s) -lt $$end ]; do \
		HELICOID_SIM_FUZZ=$(FUZZ_EXAMPLES) HELICOID_SIM_FUZZ_COUNTS=$$counts \
		HELICOID_SIM_INSTALL=$(CURDIR)/$(INSTALL) $(VENV)/bin/python -m pytest \
			test/cli/test_fuzz.py -p no:cacheprovider -q -x --timeout=$(PYTEST_TIMEOUT) \
			$(PYTEST_ARGS) || { status=1; break; }; \
	done; \
	$(VENV)/bin/python test/cli/fuzz_cases.py $$counts; rm -f $$counts; exit $$status

run: build
	set +u && source install/setup.bash && set -u && exec $(NODE) --ros-args --params-file $(PARAMS)

bench: build
	$(VENV)/bin/python benchmarks/bench_core.py
	$(VENV)/bin/python benchmarks/bench_power.py
	set +u && source install/setup.bash && set -u && $(VENV)/bin/python benchmarks/bench_node.py
	set +u && source install/setup.bash && set -u && \
		$(VENV)/bin/python benchmarks/bench_node.py --rates 100 --particles 10000 -p end_time:=1.0
	set +u && source install/setup.bash && set -u && $(VENV)/bin/python benchmarks/bench_cloud.py
	set +u && source install/setup.bash && set -u && $(VENV)/bin/python benchmarks/bench_batch.py
	$(VENV)/bin/python benchmarks/bench_sweep.py
	set +u && source install/setup.bash && set -u && HELICOID_SIM_INSTALL=$(CURDIR)/install \
		PATH=$(CURDIR)/$(PREFIX)/lib/helicoid_sim:$$PATH $(VENV)/bin/python benchmarks/bench_start.py

# The generated pages and figures, from this checkout. test/viz/test_report.py checks that the
# committed report's numbers are the ones the core gives.
docs: $(STAMP)
	$(VENV)/bin/python -m helicoid_sim.cli params --markdown > docs/parameters.md.tmp
	mv docs/parameters.md.tmp docs/parameters.md
	$(VENV)/bin/python -m helicoid_sim.cli report --output docs/report
	$(VENV)/bin/python -m helicoid_sim.cli steady --params-file config/closed.yaml \
		--plot docs/steady_lift.png > /dev/null
	$(VENV)/bin/python -m helicoid_sim.cli steady --params-file config/closed.yaml \
		--omega 20 --tilt-plot docs/tilt.png > /dev/null
	$(VENV)/bin/python -m helicoid_sim.cli design --params-file config/closed.yaml \
		--throughput 5 --plot docs/design.png > /dev/null

clean:
	rm -rf build install log
