# roll_monitor: `make demo` and `make test` set everything up in .venv on their own.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

# Never multicast discovery onto the ship's (or CI's) network.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export RMW_IMPLEMENTATION := rmw_fastrtps_cpp
# The ROS wheels do not set these: the venv is the ament prefix; logs go to a temp dir.
export AMENT_PREFIX_PATH := $(abspath $(VENV))
export ROS_LOG_DIR := $(or $(TMPDIR),/tmp)/roll_monitor_ros_log
export PYTHONUNBUFFERED := 1

.PHONY: all setup lint test demo bench bags clean colcon

all: test

setup: $(STAMP)

# cycles_batch.py and .pxd: pip compiles that module in place; an edit must compile it again
$(STAMP): setup.py setup.cfg pyproject.toml package.xml roll_monitor/core/estimation/cycles_batch.py roll_monitor/core/estimation/cycles_batch.pxd
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[ros,test]'
	touch $@

# What ament_flake8, ament_pep257 and ament_mypy check in a ROS 2 package: ruff lint and format
# check over the tree (ruff.toml), mypy on the pure core (setup.cfg [mypy]). A few seconds.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check --output-format concise .
	$(VENV)/bin/mypy roll_monitor/core

test: $(STAMP) lint
	ROS_PYTHON_CHECK_FIELDS=1 $(PY) -m pytest -q test

# The colcon route (docs/colcon.md) in a temporary workspace: colcon build, colcon test on a subset,
# the installed node on /diagnostics; fails if colcon is missing. `make test` runs it too.
colcon: $(STAMP)
	ROLL_MONITOR_REQUIRE_COLCON=1 $(PY) -m pytest -q test/test_colcon.py

# Real data first (KVLCC2 model decay test), then the head-sea voyage played into the live node
# at 15x simulated time; both write their report PNG and JSON under out/.
demo: $(STAMP)
	$(VENV)/bin/roll-monitor analyze bags/kvlcc2_decay_21337.mcap --params bags/kvlcc2_decay_21337.params.yaml \
	    --json out/kvlcc2_decay_21337.json --report out/kvlcc2_decay_21337.png
	$(VENV)/bin/roll-monitor demo bags/head_sea_parametric.mcap --params bags/head_sea_parametric.params.yaml \
	    --rate 15 --report out/head_sea_parametric.png

# Benchmarks, not tests (about 12 min; BENCH="--quick" for 2 min, see bench/run.py --help).
bench: $(STAMP)
	$(PY) bench/run.py $(BENCH)

clean:
	rm -rf $(VENV) build *.egg-info out
