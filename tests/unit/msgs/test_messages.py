"""Unit tests of berth_msgs_json: round trips, every rejection rule, JSON Schema files."""

from __future__ import annotations

import json
import math
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

import berth_msgs_json as bmj
from berth_msgs_json import (
    Checks,
    MessageError,
    Plan,
    PlanStatus,
    SolverInfo,
    States,
    Wind,
    decode,
    encode,
    examples,
    from_dict,
    generate,
    json_schema,
    render_schema,
    to_dict,
)
from berth_msgs_json import schema as schema_module

SCHEMA_DIR = schema_module.SCHEMA_DIR
schema_filename = schema_module.schema_filename
generate_main = generate.main

EXAMPLES = {
    Plan: examples.example_plan,
    PlanStatus: examples.example_plan_status,
    Wind: examples.example_wind,
}


def _fresh(cls: type) -> dict:
    """A valid message of ``cls`` as JSON data (deep copy, free to mutate)."""
    return json.loads(encode(EXAMPLES[cls]()))


def _reject(data: object, field: str, reason_part: str, expected: type | None = None) -> None:
    """``data`` (dict -> dumped with NaN allowed, or raw text) must be rejected as stated."""
    text = data if isinstance(data, (str, bytes)) else json.dumps(data)
    with pytest.raises(MessageError) as info:
        decode(text, expected)
    err = info.value
    assert err.field == field, str(err)
    assert reason_part in err.reason, str(err)
    assert str(err) == f"{field}: {err.reason}"


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("cls", list(EXAMPLES), ids=lambda c: c.__name__)
def test_roundtrip_examples(cls: type) -> None:
    msg = EXAMPLES[cls]()
    text = encode(msg)
    assert decode(text) == msg
    assert decode(text.encode("utf-8"), cls) == msg
    assert cls.from_dict(to_dict(msg)) == msg
    assert from_dict(json.loads(text)) == msg
    assert json.loads(text)["schema"] == cls.SCHEMA_ID == f"berth_msgs_json/{cls.__name__}/1"
    assert next(iter(json.loads(text))) == "schema"
    hash(msg)  # frozen messages are hashable (dict-valued fields excluded from the hash)


def test_plan_layout_matches_interfaces() -> None:
    data = json.loads(encode(examples.example_plan(3)))
    assert list(data) == [
        "schema", "plan_id", "stamp", "frame", "ship", "status", "message", "wind", "t",
        "states", "commands", "actuators", "tf", "solver", "checks", "problem",
    ]  # fmt: skip
    assert data["frame"] == "mmg_earth"
    assert list(data["states"]) == ["x", "y", "psi", "u", "v", "r"]
    assert set(data["wind"]) == {"speed", "direction"}
    assert set(data["solver"]) == {"name", "iterations", "solve_time", "max_violation", "init"}
    assert len(data["t"]) == 4
    assert all(len(v) == 3 for v in data["commands"].values())
    assert all(len(v) == 4 for v in data["actuators"].values())
    assert data["checks"]["terminal_error"]["position"] == 0.1


def test_encode_is_plain_strict_json() -> None:
    text = encode(examples.example_plan(2))
    assert "NaN" not in text and "Infinity" not in text
    assert text.isascii()
    assert "\n" not in text
    pretty = encode(examples.example_plan(2), indent=2)
    assert "\n" in pretty and decode(pretty) == examples.example_plan(2)


def test_construction_normalises_and_validates() -> None:
    plan = examples.example_plan(2)
    assert isinstance(plan.t, tuple) and isinstance(plan.states.x, tuple)
    assert all(isinstance(v, tuple) for v in plan.commands.values())
    wind = Wind(speed=1, direction=0)
    assert wind == Wind(speed=1.0, direction=0.0) and type(wind.speed) is float
    assert Plan(**{**plan.__dict__, "wind": {"speed": 1, "direction": 0}}).wind == wind
    with pytest.raises(MessageError, match=r"^speed: must be >= 0"):
        Wind(speed=-0.1, direction=0.0)
    with pytest.raises(MessageError, match=r"^t\[1\]: not a finite number"):
        Plan(**{**plan.__dict__, "t": [0.0, math.nan, 2.0]})
    with pytest.raises(MessageError, match=r"^commands\.n_bt: length 1, expected 2 \(len\(t\)-1\)"):
        Plan(**{**plan.__dict__, "commands": {**plan.commands, "n_bt": [0.0]}})
    with pytest.raises(MessageError, match=r"^extra\.speed_band: collides"):
        Checks(speed_band=True, inside_port=True, min_clearance=0.0, extra={"speed_band": 1})
    with pytest.raises(AttributeError):
        plan.tf = 3.0  # type: ignore[misc]


def test_parts_from_dict() -> None:
    plan = examples.example_plan(2)
    assert States.from_dict(to_dict(plan.states)).x[0] == 24.0
    assert SolverInfo.from_dict(to_dict(plan.solver)) == plan.solver
    assert Checks.from_dict(to_dict(plan.checks)) == plan.checks


def test_checks_extra_keys_kept() -> None:
    data = _fresh(Plan)
    data["checks"]["solver_note"] = "ok"
    data["checks"]["defects"] = {"max": 0.1, "per_state": {"x": 0.05}}
    data["checks"]["flag"] = None
    plan = decode(json.dumps(data), Plan)
    assert plan.checks.extra == {
        "solver_note": "ok",
        "defects": {"max": 0.1, "per_state": {"x": 0.05}},
        "flag": None,
    }
    assert json.loads(encode(plan))["checks"] == data["checks"]


def test_plan_status_variants() -> None:
    rejected = PlanStatus(plan_id="", status="rejected", solve_time=0.0, tf=None, reason="no odom")
    data = json.loads(encode(rejected))
    assert data["tf"] is None and "iterations" not in data and "init" not in data
    assert decode(encode(rejected)) == rejected
    data["iterations"] = None
    assert decode(json.dumps(data)) == rejected


def test_t_may_repeat_and_integral_floats_are_integers() -> None:
    data = _fresh(Plan)
    data["t"][2] = data["t"][1]
    data["solver"]["iterations"] = 41.0
    plan = decode(json.dumps(data), Plan)
    assert plan.solver.iterations == 41 and type(plan.solver.iterations) is int


# --------------------------------------------------------------------------- rejection rules


def _set(path: str, value: object):
    """Mutator setting ``data[a][b]...`` (path 'a.b.2') to ``value``."""

    def mutate(data: dict) -> None:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value

    return mutate


def _delete(path: str):
    def mutate(data: dict) -> None:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node[part]
        del node[last]

    return mutate


def _pop(path: str):
    def mutate(data: dict) -> None:
        node = data
        for part in path.split("."):
            node = node[part]
        node.pop()

    return mutate


NAN, INF = math.nan, math.inf

PLAN_CASES = [
    # schema ids
    ("unknown id", _set("schema", "berth_msgs_json/Trajectory/1"), "schema", "unknown schema id"),
    ("not an id", _set("schema", "plan"), "schema", "unknown schema id"),
    ("future version", _set("schema", "berth_msgs_json/Plan/2"), "schema",
     "unsupported version 2 of Plan"),
    ("schema missing", _delete("schema"), "schema", "missing field"),
    ("schema not str", _set("schema", 1), "schema", "expected a string"),
    # missing / unknown fields
    ("missing tf", _delete("tf"), "tf", "missing field"),
    ("missing states.psi", _delete("states.psi"), "states.psi", "missing field"),
    ("missing wind.direction", _delete("wind.direction"), "wind.direction", "missing field"),
    ("missing solver.init", _delete("solver.init"), "solver.init", "missing field"),
    ("missing checks.inside_port", _delete("checks.inside_port"), "checks.inside_port",
     "missing field"),
    ("missing problem", _delete("problem"), "problem", "missing field"),
    ("missing frame", _delete("frame"), "frame", "missing field"),
    ("unknown field", _set("tff", 1.0), "tff", "unknown field"),
    ("unknown nested", _set("wind.gust", 1.0), "wind.gust", "unknown field"),
    ("unknown state", _set("states.z", [0.0] * 5), "states.z", "unknown field"),
    ("schema inside wind", _set("wind.schema", "berth_msgs_json/Wind/1"), "wind.schema",
     "unknown field"),
    # NaN / inf
    ("nan state", _set("states.x.3", NAN), "states.x[3]", "not a finite number"),
    ("inf t", _set("t.2", INF), "t[2]", "not a finite number"),
    ("-inf command", _set("commands.n_prop.0", -INF), "commands.n_prop[0]", "not a finite number"),
    ("nan actuator", _set("actuators.n_bt.4", NAN), "actuators.n_bt[4]", "not a finite number"),
    ("nan tf", _set("tf", NAN), "tf", "not a finite number"),
    ("nan wind", _set("wind.direction", NAN), "wind.direction", "not a finite number"),
    ("nan clearance", _set("checks.min_clearance", INF), "checks.min_clearance",
     "not a finite number"),
    ("nan in problem", _set("problem.speed_band.lower.1", NAN), "problem.speed_band.lower[1]",
     "not a finite number"),
    ("nan in extra check", _set("checks.extra_metric", NAN), "checks.extra_metric",
     "not a finite number"),
    # lengths
    ("short command", _pop("commands.delta_port"), "commands.delta_port",
     "length 3, expected 4 (len(t)-1)"),
    ("long command", _set("commands.n_bt", [0.0] * 5), "commands.n_bt",
     "length 5, expected 4 (len(t)-1)"),
    ("short state", _pop("states.r"), "states.r", "length 4, expected 5 (len(t))"),
    ("short actuator", _pop("actuators.delta_stbd"), "actuators.delta_stbd",
     "length 4, expected 5 (len(t))"),
    ("N = 0", _set("t", [0.0]), "t", "length 1, expected at least 2"),
    # names
    ("no commands", _set("commands", {}), "commands", "at least 1"),
    ("empty actuator name", _set("commands.", [0.0] * 4), 'commands[""]', "must not be empty"),
    ("actuator missing", _delete("actuators.n_bt"), "actuators.n_bt", "missing (commands has it"),
    ("actuator extra", _set("actuators.rudder", [0.0] * 5), "actuators.rudder", "not in commands"),
    # time grid
    ("t0 not 0", _set("t.0", 0.5), "t[0]", "must be 0"),
    ("t decreasing", _set("t.3", 1.0), "t[3]", "decreasing"),
    ("tf mismatch", _set("tf", 90.0), "tf", "differs from t[-1]"),
    # types, bool-as-number
    ("bool stamp", _set("stamp", True), "stamp", "expected a number, got boolean"),
    ("bool in array", _set("states.u.0", False), "states.u[0]", "expected a number, got boolean"),
    ("bool iterations", _set("solver.iterations", True), "solver.iterations",
     "expected an integer, got boolean"),
    ("string number", _set("tf", "95.2"), "tf", "expected a number, got string"),
    ("null number", _set("stamp", None), "stamp", "expected a number, got null"),
    ("number as bool", _set("checks.speed_band", 1), "checks.speed_band",
     "expected a boolean, got number"),
    ("states not object", _set("states", [1, 2]), "states", "expected an object, got array"),
    ("t not array", _set("t", 3.0), "t", "expected an array, got number"),
    ("fractional iterations", _set("solver.iterations", 2.5), "solver.iterations",
     "expected an integer"),
    ("huge iterations", _set("solver.iterations", 2**70), "solver.iterations", "64-bit range"),
    ("negative iterations", _set("solver.iterations", -1), "solver.iterations", "must be >= 0"),
    ("ship not str", _set("ship", 1), "ship", "expected a string"),
    ("empty plan_id", _set("plan_id", ""), "plan_id", "must not be empty"),
    # values
    ("negative wind speed", _set("wind.speed", -0.5), "wind.speed", "must be >= 0"),
    ("rejected not a plan status", _set("status", "rejected"), "status", "must be one of"),
    ("wrong frame", _set("frame", "map"), "frame", "must be one of 'mmg_earth'"),
    ("negative solve time", _set("solver.solve_time", -1.0), "solver.solve_time", "must be >= 0"),
    ("negative max_defect", _set("checks.max_defect", -1.0), "checks.max_defect", "must be >= 0"),
    ("terminal_error text", _set("checks.terminal_error.position", "small"),
     "checks.terminal_error.position", "expected a number"),
    ("extra check list", _set("checks.history", [1, 2]), "checks.history", "scalar or object"),
    ("problem missing port", _delete("problem.port"), "problem.port", "missing field"),
    ("problem.wind not object", _set("problem.wind", 0.5), "problem.wind", "expected an object"),
    ("problem deep", _set("problem.options.deep", json.loads("[" * 80 + "]" * 80)),
     "problem.options.deep" + "[0]" * 63, "nested deeper than 64"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("mutate", "field", "reason"),
    [case[1:] for case in PLAN_CASES],
    ids=[case[0] for case in PLAN_CASES],
)
def test_plan_rejections(mutate, field: str, reason: str) -> None:
    data = _fresh(Plan)
    mutate(data)
    _reject(data, field, reason)


STATUS_CASES = [
    ("status", _set("status", "done"), "status", "must be one of"),
    ("optimal without tf", _set("tf", None), "tf", "required when status is 'optimal'"),
    ("negative solve_time", _set("solve_time", -0.1), "solve_time", "must be >= 0"),
    ("negative tf", _set("tf", -1.0), "tf", "must be >= 0"),
    ("nan solve_time", _set("solve_time", NAN), "solve_time", "not a finite number"),
    ("bool tf", _set("tf", True), "tf", "expected a number, got boolean"),
    ("missing reason", _delete("reason"), "reason", "missing field"),
    ("iterations negative", _set("iterations", -3), "iterations", "must be >= 0"),
    ("unknown", _set("plan", {}), "plan", "unknown field"),
]  # fmt: skip

WIND_CASES = [
    ("negative speed", _set("speed", -1e-9), "speed", "must be >= 0"),
    ("inf direction", _set("direction", INF), "direction", "not a finite number"),
    ("bool speed", _set("speed", True), "speed", "expected a number, got boolean"),
    ("missing speed", _delete("speed"), "speed", "missing field"),
    ("degrees key", _set("direction_deg", 45), "direction_deg", "unknown field"),
    ("wrong schema", _set("schema", "berth_msgs_json/PlanStatus/1"), "schema", "expected"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("cls", "mutate", "field", "reason"),
    [(PlanStatus, *c[1:]) for c in STATUS_CASES] + [(Wind, *c[1:]) for c in WIND_CASES],
    ids=[f"PlanStatus-{c[0]}" for c in STATUS_CASES] + [f"Wind-{c[0]}" for c in WIND_CASES],
)
def test_other_rejections(cls: type, mutate, field: str, reason: str) -> None:
    data = _fresh(cls)
    mutate(data)
    _reject(data, field, reason, expected=cls)


@pytest.mark.parametrize(
    ("text", "field", "reason"),
    [
        ("", "$", "not valid JSON"),
        ("not json", "$", "not valid JSON"),
        ('{"schema": "berth_msgs_json/Wind/1", "speed": 1', "$", "not valid JSON"),
        (b"\xff\xfe\xfa", "$", "not valid JSON"),
        ("[]", "$", "expected a JSON object, got array"),
        ("null", "$", "expected a JSON object, got null"),
        ("3", "$", "expected a JSON object, got number"),
        ("{}", "schema", "missing field"),
        ("[" * 100_000 + "]" * 100_000, "$", "not valid JSON"),
        ('{"schema": "berth_msgs_json/Wind/1", "speed": ' + "9" * 5000 + ', "direction": 0}',
         "$", "not valid JSON"),
        ('{"schema": "berth_msgs_json/Wind/1", "speed": ' + "9" * 400 + ', "direction": 0}',
         "speed", "not a finite number"),
        ('{"schema": "berth_msgs_json/Wind/1", "speed": 1e999, "direction": 0}',
         "speed", "not a finite number"),
        ('{"schema": "berth_msgs_json/Wind/1", "speed": NaN, "direction": 0}',
         "speed", "not a finite number"),
        ('{"schema": "berth_msgs_json/Wind/1", "speed": 1, "speed": 2, "direction": 0}',
         "$", "duplicate key 'speed'"),
    ],
    ids=["empty", "text", "truncated", "bad utf8", "array", "null", "number", "no schema",
         "deep", "huge int", "big int", "1e999", "NaN literal", "duplicate key"],
)  # fmt: skip
def test_bad_documents(text: str | bytes, field: str, reason: str) -> None:
    _reject(text, field, reason)


def test_expected_type() -> None:
    wind_text = encode(examples.example_wind())
    _reject(wind_text, "schema", "expected 'berth_msgs_json/Plan/1', got", expected=Plan)
    with pytest.raises(MessageError, match=r"^schema: expected 'berth_msgs_json/PlanStatus/1'"):
        PlanStatus.from_dict(json.loads(wind_text))
    with pytest.raises(TypeError):
        decode(wind_text, dict)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        decode(wind_text, States)  # type: ignore[arg-type]


def test_non_text_input_is_a_message_error() -> None:
    for bad in (None, 3, 2.5, ["{}"], {"schema": "x"}):
        with pytest.raises(MessageError, match=r"^\$: expected JSON text"):
            decode(bad)  # type: ignore[arg-type]
    with pytest.raises(MessageError, match=r"^\$: expected a JSON object"):
        from_dict([1, 2])


def test_from_dict_rejects_non_json_python_values() -> None:
    data = _fresh(Plan)
    data["problem"]["options"]["seed"] = {1, 2}
    with pytest.raises(MessageError, match=r"^problem\.options\.seed: not a JSON value"):
        from_dict(data)
    data = _fresh(Plan)
    data["problem"][3] = "x"
    with pytest.raises(MessageError, match="keys must be strings"):
        from_dict(data)
    data = _fresh(Plan)
    data["commands"]["n_bt"] = (0.0, 0.0, 0.0, 10**400)
    with pytest.raises(MessageError, match=r"^commands\.n_bt\[3\]: not a finite number"):
        from_dict(data)
    loop: list = []
    loop.append(loop)
    data = _fresh(Plan)
    data["problem"]["port"]["loop"] = loop
    with pytest.raises(MessageError, match="nested deeper"):
        from_dict(data)


def test_encode_revalidates_mutated_content() -> None:
    plan = examples.example_plan(3)
    plan.commands["n_bt"] = (math.nan, 0.0, 0.0)
    with pytest.raises(MessageError, match=r"^commands\.n_bt\[0\]: not a finite number"):
        encode(plan)
    plan.commands["n_bt"] = 5  # type: ignore[assignment]
    with pytest.raises(MessageError, match=r"^\$: message content was modified"):
        encode(plan)
    with pytest.raises(TypeError):
        encode(examples.example_plan(2).states)  # type: ignore[arg-type]


def test_message_error() -> None:
    err = MessageError("states.x[3]", "not a finite number")
    assert isinstance(err, ValueError)
    assert str(err) == "states.x[3]: not a finite number"
    assert (err.field, err.reason) == ("states.x[3]", "not a finite number")
    copy = pickle.loads(pickle.dumps(err))
    assert (copy.field, copy.reason, str(copy)) == (err.field, err.reason, str(err))


def test_error_messages_stay_short() -> None:
    data = _fresh(Plan)
    data["status"] = "x" * 100_000
    with pytest.raises(MessageError) as info:
        decode(json.dumps(data))
    assert len(str(info.value)) < 300


# --------------------------------------------------------------------------- JSON Schema


jsonschema = pytest.importorskip("jsonschema")


@pytest.mark.parametrize("cls", list(EXAMPLES), ids=lambda c: c.__name__)
def test_checked_in_schema_is_current(cls: type) -> None:
    path = SCHEMA_DIR / schema_filename(cls)
    assert path.read_text("utf-8") == render_schema(cls), (
        f"{path.name} is stale: run `python -m berth_msgs_json.generate`"
    )
    assert bmj.load_schema(cls) == json_schema(cls)  # installed package data, same content


def test_no_stray_schema_files() -> None:
    expected = {schema_filename(cls) for cls in EXAMPLES}
    assert {p.name for p in SCHEMA_DIR.glob("*.json")} == expected


@pytest.mark.parametrize("cls", list(EXAMPLES), ids=lambda c: c.__name__)
def test_valid_messages_validate_against_schema(cls: type) -> None:
    schema = bmj.load_schema(cls)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    validator.validate(json.loads(encode(EXAMPLES[cls]())))
    assert schema["properties"]["schema"]["const"] == cls.SCHEMA_ID
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"


def test_schema_rejects_structural_errors_too() -> None:
    validator = jsonschema.Draft202012Validator(bmj.load_schema(Plan))
    for mutate in (
        _delete("tf"),
        _set("stamp", True),
        _set("wind.speed", -1.0),
        _set("status", "rejected"),
        _set("unknown", 1),
        _set("commands", {}),
        _delete("problem.port"),
        _set("checks.history", [1]),
        _set("solver.iterations", 1.5),
    ):
        data = _fresh(Plan)
        mutate(data)
        assert not validator.is_valid(data)
        with pytest.raises(MessageError):
            from_dict(data)


def test_generate_cli(tmp_path: Path) -> None:
    assert generate_main(["--out", str(tmp_path)]) == 0
    for cls in EXAMPLES:
        assert (tmp_path / schema_filename(cls)).read_text("utf-8") == render_schema(cls)
    assert generate_main(["--out", str(tmp_path), "--check"]) == 0
    (tmp_path / "Wind.schema.json").write_text("{}\n")
    assert generate_main(["--out", str(tmp_path), "--check"]) == 1
    done = subprocess.run(
        [sys.executable, "-m", "berth_msgs_json.generate", "--check"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_package_is_ros_free_and_stdlib_only() -> None:
    code = (
        "import sys, berth_msgs_json, berth_msgs_json.examples, berth_msgs_json.generate;"
        "bad = [m for m in sys.modules if m.split('.')[0] in "
        "('rclpy', 'numpy', 'jsonschema', 'berth_planner_py', 'std_msgs')];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
