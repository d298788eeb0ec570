# One-command set-up: every target creates .venv (python3 only needed) and installs pinned deps.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
RESULTS ?= results

.PHONY: demo lint test test-fast bench soak clean

$(STAMP): requirements.txt setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	$(BIN)/python -m sit_controller.core.warmup
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/sit-experiment config/experiments/joint_space.yaml --out $(RESULTS)/joint_space
	$(BIN)/sit-experiment config/experiments/joint_space_payload.yaml --out $(RESULTS)/joint_space_payload
	@echo "Results: $(RESULTS)/joint_space/ and $(RESULTS)/joint_space_payload/ (summary.json, *.png)"

lint: $(STAMP)
	$(BIN)/ruff check .

# ruff first (ruff.toml), then every test
test: lint
	$(BIN)/python -m pytest -q || { rc=$$?; [ $$rc -ne 5 ] || echo "pytest collected no tests: failing" >&2; exit $$rc; }

# the tests that start no ROS process or context (not marked `ros`): the core, plant, bag format, ...
test-fast: lint
	$(BIN)/python -m pytest -q -m 'not ros' || { rc=$$?; [ $$rc -ne 5 ] || echo "pytest collected no tests: failing" >&2; exit $$rc; }

# 10-minute real-time soak (bridge realtime + controller logging): memory, rate, deadline misses,
# log completeness -> $(RESULTS)/soak.json (docs/safety.md has the last run's figures). Not in `make test`.
soak: $(STAMP)
	$(BIN)/python -m sit_controller.bench.soak --minutes 10 --out $(RESULTS)/soak.json

# sit-bench: law step, the middleware floor, the 60 s real-time loop (fast, beside a CPU-bound process
# per core, stock), lockstep RTF, logging cost (~6 min)
# (docs/realtime.md has the figures measured on the development machine)
bench: $(STAMP)
	$(BIN)/sit-bench --out $(RESULTS)/bench.json

clean:
	rm -rf $(VENV) $(RESULTS) build *.egg-info
