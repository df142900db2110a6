# Set-up and everyday commands. Every target bootstraps .venv first (quick when nothing
# changed), so on a fresh machine `make sim` and `make test` are all the set-up there is.
#
#   make sim        run the sim node on config/default.yaml (Ctrl-C to stop); ARGS: the
#                   program's options (--duration 2), ROS_ARGS: after --ros-args (-p k:=v)
#   make test       run the whole test suite (pytest test/ and the examples' tests)
#   make validate   regenerate docs/validation.md (python -m tools.validate --write)
#   make bench      the benchmark scripts in bench/
#   make build      colcon build of this package into build/ install/ (ROS-native workflow)

VENV   ?= .venv
PY     := $(VENV)/bin/python
CONFIG ?= config/default.yaml
ARGS   ?=
ROS_ARGS ?=

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c

# DDS discovery stays on this machine's loopback (Fast DDS would otherwise multicast on the
# network); ament_index finds the ROS wheels' message definitions under the venv's share/.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export AMENT_PREFIX_PATH := $(abspath $(VENV))$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))
export VIBRO_VENV := $(abspath $(VENV))

.PHONY: help bootstrap sim test validate bench build clean

help:
	@sed -n 's/^#   //p' Makefile

bootstrap:
	@scripts/bootstrap.sh

sim: bootstrap
	$(VENV)/bin/vibro-sim $(ARGS) --ros-args --params-file $(CONFIG) $(ROS_ARGS)

test: bootstrap
	$(PY) -m pytest test examples/vibro_examples/test $(ARGS)

validate: bootstrap
	$(PY) -m tools.validate --write $(ARGS)

bench: bootstrap
	@shopt -s nullglob; scripts=(bench/*.py); \
	if [[ $${#scripts[@]} -eq 0 ]]; then echo "bench: no scripts in bench/" >&2; exit 1; fi; \
	for s in "$${scripts[@]}"; do echo "== $$s"; $(PY) "$$s" $(ARGS); done

build: bootstrap
	$(VENV)/bin/colcon build --base-paths . $(ARGS)

clean:
	rm -rf build install log .pytest_cache
