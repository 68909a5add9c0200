# tiago_routine — the commands users run. Every target sets up what is missing first.
SHELL := /bin/bash
.DEFAULT_GOAL := help
ENV := source tools/env.sh &&
# The stack's commands run in a private network namespace (only loopback): tools/private_net.sh
NET := tools/private_net.sh
PYTEST_ARGS ?=
# make test runs on JOBS workers (pytest-xdist), each taking the next test as it finishes one.
# Two by default: one rostest's stack keeps about one and a half cores busy, so a second worker
# fills the rest of a two-core machine (docs/testing.md); JOBS=N on a machine with more cores
JOBS ?= 2
PARALLEL := -n $(JOBS) --dist load --maxschedchunk 1

.PHONY: help setup test test-routines unit rostest lint run bench clean

help:  ## list the targets
	@grep -E '^[a-z]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 12

setup:  ## install apt + pip packages and build the catkin workspace (idempotent)
	@tools/setup.sh

test: setup  ## run every test: pytest unit tests and every rostest (test/*.test)
	@$(NET) python -m pytest -m "not routine" $(PARALLEL) $(PYTEST_ARGS)

test-routines: setup  ## the full routine on more scenes (test/routine/*.test, ~7-15 min each)
	@$(NET) python -m pytest -m routine $(PYTEST_ARGS)

unit: setup  ## run only the tests that need no ROS master
	@$(NET) python -m pytest -m "not ros" $(PYTEST_ARGS)

rostest: setup  ## run only the rostest integration tests
	@$(NET) python -m pytest -m "ros and not routine" $(PARALLEL) $(PYTEST_ARGS)

lint: setup  ## ruff
	@$(ENV) ruff check . && ruff format --check .

run: setup  ## the whole routine headless, then its report (SEED= EXTRA= ORDER= RTF=)
	@$(NET) tools/run.sh

bench: setup  ## every benchmark on fixed seeds -> bench/results/latest.{json,md} (ONLY= ROUTINE_SEEDS=)
	@$(NET) python bench/run_all.py $(if $(ONLY),--only $(ONLY)) $(if $(ROUTINE_SEEDS),--routine-seeds $(ROUTINE_SEEDS))

clean:  ## remove the catkin workspace (the venv stays)
	@source tools/paths.sh && echo "removing $$TR_WS" && rm -rf "$$TR_WS"
