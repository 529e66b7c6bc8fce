# Fresh-machine entry points: `make demo` (main job) and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SRC := berth_planner_py/pyproject.toml berth_msgs_json/pyproject.toml requirements-dev.txt

# DDS stays on loopback for everything started from here.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

.PHONY: venv demo test lint bench fuzz soak clean

$(STAMP): $(SRC)
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -r requirements-dev.txt
	$(BIN)/python -m pip install -q -e berth_msgs_json -e berth_planner_py -e ros2_ws/src/berth_planner_ros
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/berth-planner demo --out out/demo

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q tests

bench: $(STAMP)
	$(BIN)/berth-planner bench --out out/bench.json

# the property and fuzz tests with 2000 inputs per test (docs/studies.md, "Fuzzing")
fuzz: $(STAMP)
	BERTH_HYPOTHESIS_PROFILE=fuzz $(BIN)/python -m pytest -q tests/property --hypothesis-show-statistics

# 1000 consecutive replans through the planner node (docs/studies.md, "Soak")
soak: $(STAMP)
	$(BIN)/berth-planner soak --replans 1000 --out out/soak

clean:
	rm -rf $(VENV) out
