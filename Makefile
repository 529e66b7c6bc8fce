# Fresh-machine entry points: `make demo` (main job) and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SRC := berth_planner_py/pyproject.toml berth_msgs_json/pyproject.toml requirements-dev.txt

# DDS stays on loopback for everything started from here.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export MPLBACKEND := Agg

.PHONY: venv demo test lint bench clean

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

clean:
	rm -rf $(VENV) out
