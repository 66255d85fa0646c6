# chase_planner: every target sets up .venv first (tools/setup_venv.sh), idempotently.
#
#   make test                   run the whole test suite (pytest over test/)
#   make test PYTEST_ARGS='test/test_packaging.py -k colcon'   run a part of it
#   make demo                   the main job: one chase on the default scenario, bag + PNG under bags/
#   make demo DEMO_ARGS='--map enclosure --method iterative_recovery'
#   make bench                  the benchmarks, report in ./chase-bench.md (BENCH_ARGS=--quick)
#   make bench-docs             the benchmarks, rewriting the committed docs/benchmarks*.md
#                               and docs/bench_methods_*.png (= chase bench --update-docs)
#   make reliability            the reliability suite at full size (about 15 min), report in
#                               ./chase-reliability.md (RELIABILITY_ARGS=--quick; --update-docs
#                               rewrites the committed docs/reliability.md)
#                               (RELIABILITY_ARGS='--soak 30': the soak alone, 30 min, plot in
#                               ./chase-reliability-soak.png; RELIABILITY_ARGS=--signals: the
#                               start/signal loop alone, about two hours)
#   make setup                  only the set-up
#   make clean                  remove .venv and its set-up files
#
# Variables: PYTHON (interpreter for the venv, Python >= 3.10; default: found on PATH),
# VENV (default .venv), PYTEST_ARGS (default: test), DEMO_ARGS, BENCH_ARGS, RELIABILITY_ARGS
# (default: none).

SHELL := /bin/bash
.DEFAULT_GOAL := test
.DELETE_ON_ERROR:

VENV ?= .venv
PYTHON ?=
PYTEST_ARGS ?= test
DEMO_ARGS ?=
BENCH_ARGS ?=
RELIABILITY_ARGS ?=

venv_dir := $(abspath $(VENV))
stamp := $(VENV)/.chase-setup-stamp
# what the set-up was asked for; rewritten only when it changes, so that a different PYTHON
# (or sourcing / leaving a ROS 2 environment) re-runs the set-up
request := $(VENV).request
request_text := PYTHON=$(PYTHON) ROS_DISTRO=$(ROS_DISTRO)
setup_inputs := tools/setup_venv.sh requirements.txt requirements-ros.txt setup.py setup.cfg \
	package.xml

# environment for commands that run in the venv: its python first on PATH, ament_index_python
# finds the package index of the venv (and of a sourced ROS 2, if any); with the ROS 2 wheels,
# LD_LIBRARY_PATH and the wheels' guard variable as their bootstrapper would set them by
# re-executing every Python process (tools/setup_venv.sh writes them in $(ld_file); with a
# sourced ROS 2 there is no such file and neither is set): the interpreter starts once. Read
# when the recipe runs, after the set-up (a fresh clone has no venv when make starts).
ld_file := $(venv_dir)/.chase-ld-library-path
run = ld=$$(cat '$(ld_file)' 2>/dev/null); env VIRTUAL_ENV='$(venv_dir)' \
	PATH='$(venv_dir)/bin:$(PATH)' \
	AMENT_PREFIX_PATH='$(venv_dir)$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))' \
	$${ld:+LD_LIBRARY_PATH="$$ld$${LD_LIBRARY_PATH:+:$$LD_LIBRARY_PATH}" \
	_ROS_WHEELS_BOOTSTRAP_COMPLETE=1}

.PHONY: test demo bench bench-docs reliability setup clean FORCE

setup: $(stamp)

$(request): FORCE
	@printf '%s\n' '$(request_text)' | cmp -s - '$@' 2>/dev/null \
		|| printf '%s\n' '$(request_text)' > '$@'

$(stamp): $(setup_inputs) $(request)
	@rm -f '$@'
	@tools/setup_venv.sh '$(VENV)' '$(PYTHON)'
	@touch '$@'

test: $(stamp)
	@echo '+ $(VENV)/bin/python -m pytest $(PYTEST_ARGS)   (AMENT_PREFIX_PATH, PATH: $(VENV))'
	@$(run) '$(venv_dir)/bin/python' -m pytest $(PYTEST_ARGS)

demo: $(stamp)
	@echo '+ chase demo $(DEMO_ARGS)'
	@$(run) '$(venv_dir)/bin/chase' demo $(DEMO_ARGS)

bench: $(stamp)
	@echo '+ chase bench $(BENCH_ARGS)'
	@$(run) '$(venv_dir)/bin/chase' bench $(BENCH_ARGS)

bench-docs: $(stamp)
	@echo '+ chase bench --update-docs $(BENCH_ARGS)'
	@$(run) '$(venv_dir)/bin/chase' bench --update-docs $(BENCH_ARGS)

reliability: $(stamp)
	@echo '+ chase reliability $(RELIABILITY_ARGS)'
	@$(run) '$(venv_dir)/bin/chase' reliability $(RELIABILITY_ARGS)

clean:
	rm -rf -- '$(VENV)' '$(VENV)-setup.log' '$(VENV).lock' '$(request)'

FORCE:
