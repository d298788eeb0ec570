# One-command set-up: every target creates .venv (python3 only needed) and installs pinned deps.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
RESULTS ?= results

.PHONY: demo lint test test-fast bench soak ws clean

# interfaces/: franka_msgs and controller_manager_msgs (the robot's types), built from the wheels
# with CMake and installed into the venv (~1 min of compiling at -j1; build/interfaces/ keeps the build)
INTERFACE_SOURCES := $(shell find interfaces -type f)

$(STAMP): requirements.txt setup.py $(INTERFACE_SOURCES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	interfaces/build.sh $(VENV) build/interfaces
	$(BIN)/python -m pip install --quiet --no-deps -e .
	$(BIN)/python -m sit_controller.core.warmup
	$(BIN)/python -m sit_controller.ros.loop.warmup
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/sit-experiment config/experiments/joint_space.yaml --out $(RESULTS)/joint_space
	$(BIN)/sit-experiment config/experiments/joint_space_payload.yaml --out $(RESULTS)/joint_space_payload
	@echo "Results: $(RESULTS)/joint_space/ and $(RESULTS)/joint_space_payload/ (summary.json, *.png)"

# ruff (ruff.toml) on every file, then mypy (mypy.ini) on the typed layers it lists (the core, ros/decisions/, ...)
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m mypy

# Foxglove's own client libraries (test/js/package-lock.json) for the relay's test, under node
JS := test/js
$(JS)/node_modules/.installed: $(JS)/package.json $(JS)/package-lock.json
	cd $(JS) && npm ci --no-audit --no-fund --loglevel=error
	touch $@

# lint first (ruff, mypy), then every test
test: lint $(JS)/node_modules/.installed
	$(BIN)/python -m pytest -q || { rc=$$?; [ $$rc -ne 5 ] || echo "pytest collected no tests: failing" >&2; exit $$rc; }

# the tests that start no ROS process or context (not marked `ros`): the core, plant, bag format, ...
test-fast: lint
	$(BIN)/python -m pytest -q -m 'not ros' || { rc=$$?; [ $$rc -ne 5 ] || echo "pytest collected no tests: failing" >&2; exit $$rc; }

# 10-minute real-time soak (bridge realtime + controller logging): memory, rate, deadline misses,
# log completeness -> $(RESULTS)/soak.json (docs/safety.md has the last run's figures). Not in `make test`.
soak: $(STAMP)
	$(BIN)/python -m sit_controller.bench.soak --minutes 10 --out $(RESULTS)/soak.json

# sit-bench: law step, the middleware floor and the 60 s real-time loop idle, with the cores kept awake
# and beside a CPU-bound process per core, stock, polling, lockstep RTF, logging cost (~10 min)
# (docs/realtime.md has the figures measured on the development machine)
bench: $(STAMP)
	$(BIN)/sit-bench --out $(RESULTS)/bench.json

# `make ws`: the package built by colcon into ws/ as a ROS 2 workspace (`. ws/install/setup.sh`, then
# `ros2 launch sit_controller sim.launch.py` or `ros2 run sit_controller controller_node ...`). Its executables start the Python of a venv that has
# the project's dependencies (shebang), so MuJoCo, Pinocchio (a .pth file) and numba resolve.
# With a ROS 2 distribution sourced (ROS_DISTRO set) that venv is ws/venv: the pinned requirements but
# the ros-jazzy-* wheels, over the system Python, so rclpy and the messages come from the sourced
# workspace (PYTHONPATH); otherwise it is the project's .venv (rclpy from its PyPI wheels).
WS := ws
WS_VENV := $(if $(ROS_DISTRO),$(WS)/venv,$(VENV))

$(WS)/venv/.installed: requirements.txt
	test -x $(WS)/venv/bin/python || $(PYTHON) -m venv --system-site-packages $(WS)/venv
	touch $(WS)/venv/COLCON_IGNORE
	grep -v '^ros-jazzy-' requirements.txt > $(WS)/venv/requirements-without-ros.txt
	$(WS)/venv/bin/python -m pip install --quiet -r $(WS)/venv/requirements-without-ros.txt
	touch $@

ws: $(WS_VENV)/.installed
	mkdir -p $(WS)
	cd $(WS) && $(abspath $(WS_VENV))/bin/python -m colcon --log-base log build --paths $(CURDIR) \
		--build-base build --install-base install
	@echo "Workspace: . $(WS)/install/setup.sh && ros2 launch sit_controller sim.launch.py (or ros2 run sit_controller ...)"

clean:
	rm -rf $(VENV) $(RESULTS) $(WS) build *.egg-info $(JS)/node_modules
