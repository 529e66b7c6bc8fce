"""Property tests of berth_msgs_json.

- decode(encode(m)) == m for generated valid messages of every type, and encoded messages
  validate against the checked-in JSON Schema;
- garbage (random JSON values, text, bytes, Python objects, mutated valid messages) raises
  nothing but MessageError; whatever is accepted re-encodes, round-trips and is schema-valid.
"""

from __future__ import annotations

import copy
import json
import math
import random
from itertools import accumulate
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from berth_msgs_json import (
    MESSAGE_TYPES,
    PLAN_STATUSES,
    PROBLEM_KEYS,
    REPLY_STATUSES,
    Checks,
    MessageError,
    Plan,
    PlanStatus,
    SolverInfo,
    States,
    Wind,
    decode,
    encode,
    from_dict,
    load_schema,
    to_dict,
)

jsonschema = pytest.importorskip("jsonschema")

VALIDATORS = {
    cls: jsonschema.Draft202012Validator(load_schema(cls)) for cls in MESSAGE_TYPES.values()
}

# --------------------------------------------------------------------------- strategies

finite = st.floats(allow_nan=False, allow_infinity=False)
nonneg = st.floats(min_value=0.0, allow_nan=False, allow_infinity=False)
names = st.text(min_size=1, max_size=10)
texts = st.text(max_size=20)
json_scalars = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**63), max_value=2**63 - 1)
    | finite
    | texts
)
json_values = st.recursive(
    json_scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(texts, inner, max_size=4),
    max_leaves=12,
)
json_objects = st.dictionaries(texts, json_values, max_size=4)


def floats_list(n: int) -> st.SearchStrategy[list[float]]:
    return st.lists(finite, min_size=n, max_size=n)


winds = st.builds(Wind, speed=nonneg, direction=finite)


@st.composite
def plan_statuses(draw: st.DrawFn) -> PlanStatus:
    status = draw(st.sampled_from(REPLY_STATUSES))
    tf = draw(nonneg if status in ("optimal", "feasible") else st.none() | nonneg)
    return PlanStatus(
        plan_id=draw(texts),
        status=status,
        solve_time=draw(nonneg),
        tf=tf,
        reason=draw(texts),
        iterations=draw(st.none() | st.integers(min_value=0, max_value=10**9)),
        init=draw(st.none() | texts),
    )


CHECK_NAMES = {"speed_band", "inside_port", "min_clearance", "max_defect", "terminal_error"}
check_extras = st.dictionaries(
    names.filter(lambda k: k not in CHECK_NAMES),
    json_scalars | json_objects,
    max_size=3,
)


@st.composite
def plans(draw: st.DrawFn) -> Plan:
    n = draw(st.integers(min_value=1, max_value=12))
    steps = draw(st.lists(st.floats(min_value=0.0, max_value=1e4), min_size=n, max_size=n))
    t = [0.0, *accumulate(steps)]
    actuator_names = draw(st.lists(names, min_size=1, max_size=4, unique=True))
    problem = {key: draw(json_objects) for key in PROBLEM_KEYS}
    # extra keys may be anything but must not overwrite a required block with a non-object
    extra = texts.filter(lambda k: k not in PROBLEM_KEYS)
    problem.update(draw(st.dictionaries(extra, json_values, max_size=2)))
    return Plan(
        plan_id=draw(names),
        stamp=draw(finite),
        ship=draw(names),
        status=draw(st.sampled_from(PLAN_STATUSES)),
        message=draw(texts),
        wind=draw(winds),
        t=t,
        states=States(**{k: draw(floats_list(n + 1)) for k in ("x", "y", "psi", "u", "v", "r")}),
        commands={name: draw(floats_list(n)) for name in actuator_names},
        actuators={name: draw(floats_list(n + 1)) for name in actuator_names},
        tf=t[-1],
        solver=SolverInfo(
            name=draw(names),
            iterations=draw(st.integers(min_value=0, max_value=10**6)),
            solve_time=draw(nonneg),
            max_violation=draw(nonneg),
            init=draw(names),
        ),
        checks=Checks(
            speed_band=draw(st.booleans()),
            inside_port=draw(st.booleans()),
            min_clearance=draw(finite),
            max_defect=draw(st.none() | nonneg),
            terminal_error=draw(st.none() | st.dictionaries(names, finite, max_size=3)),
            extra=draw(check_extras),
        ),
        problem=problem,
    )


MESSAGES = {
    Plan: plans(),
    PlanStatus: plan_statuses(),
    Wind: winds,
}
any_message = st.one_of(*MESSAGES.values())


# --------------------------------------------------------------------------- helpers


def _accepts_or_rejects(text: str | bytes) -> None:
    """Decoding ``text`` either raises MessageError or yields a fully consistent message."""
    try:
        msg = decode(text)
    except MessageError as err:
        assert str(err).startswith(f"{err.field}: ")
        assert err.field and err.reason
        return
    _check_consistent(msg)


def _check_consistent(msg: Any) -> None:
    again = encode(msg)
    assert decode(again) == msg
    VALIDATORS[type(msg)].validate(json.loads(again))


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys/indices) into a JSON tree, the root excluded."""
    out: list[tuple] = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, child in items:
        path = (*prefix, key)
        out.append(path)
        if isinstance(child, (dict, list)) and child:
            out.extend(_paths(child, path))
    return out


def _parent(root: Any, path: tuple) -> Any:
    node = root
    for key in path[:-1]:
        node = node[key]
    return node


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("cls", list(MESSAGES), ids=lambda c: c.__name__)
@given(data=st.data())
def test_roundtrip(cls: type, data: st.DataObject) -> None:
    msg = data.draw(MESSAGES[cls])
    text = encode(msg)
    assert decode(text) == msg
    assert decode(text, cls) == msg
    assert cls.from_dict(to_dict(msg)) == msg
    assert encode(decode(text)) == text
    VALIDATORS[cls].validate(json.loads(text))


# --------------------------------------------------------------------------- garbage


@given(json_values)
def test_random_json_values(value: Any) -> None:
    _accepts_or_rejects(json.dumps(value))


@given(st.sampled_from(list(MESSAGE_TYPES)), json_objects)
def test_random_objects_with_a_valid_schema_id(schema_id: str, value: dict) -> None:
    _accepts_or_rejects(json.dumps({"schema": schema_id, **value}))


@given(st.text(max_size=200))
def test_random_text(text: str) -> None:
    _accepts_or_rejects(text)


@given(st.binary(max_size=200))
def test_random_bytes(raw: bytes) -> None:
    _accepts_or_rejects(raw)


NASTY = [
    math.nan,
    math.inf,
    -math.inf,
    True,
    False,
    None,
    "",
    0,
    -1,
    1e308,
    2**64,
    -(2**63) - 1,
    10**400,
    [],
    {},
    [[[]]],
    "berth_msgs_json/Plan/1",
    "x",
    0.5,
    [1, 2],
]


def _nasty(rnd: random.Random) -> Any:
    """A fresh copy of a NASTY value: a shared list inserted twice and then mutated made a
    document that contains itself (infinite recursion in _paths), and leaked into NASTY."""
    return copy.deepcopy(rnd.choice(NASTY))


@given(any_message, st.integers(min_value=0, max_value=2**32 - 1))
def test_mutated_valid_messages(msg: Any, seed: int) -> None:
    # The mutations come from a seeded RNG, not from dynamic draws, so that every example
    # replays exactly (Hypothesis shrinks the message and the seed).
    rnd = random.Random(seed)
    doc = json.loads(encode(msg))
    for _ in range(rnd.randint(1, 3)):
        paths = _paths(doc)
        if not paths:
            break
        path = rnd.choice(paths)
        parent = _parent(doc, path)
        key = path[-1]
        action = rnd.choice(["replace", "delete", "wrap", "insert"])
        if action == "replace":
            parent[key] = _nasty(rnd)
        elif action == "delete":
            del parent[key]
        elif action == "wrap":
            parent[key] = [parent[key]]
        elif isinstance(parent, list):
            parent.insert(key, _nasty(rnd))
        else:
            parent[rnd.choice(["extra", "schema", "t", "", "states"])] = _nasty(rnd)
    try:
        text = json.dumps(doc)  # NaN/Infinity allowed on purpose: the decoder must reject them
    except ValueError:  # 10**400 cannot be printed as JSON text: go through from_dict instead
        try:
            from_dict(doc)
        except MessageError:
            pass
        return
    _accepts_or_rejects(text)


class _Weird:
    def __repr__(self) -> str:
        raise RuntimeError("hostile repr")


python_junk = st.recursive(
    json_scalars
    | st.sampled_from([math.nan, math.inf, 10**4000, 2**70, b"bytes", 1j])
    | st.builds(_Weird)
    | st.builds(object)
    | st.builds(set, st.lists(st.integers(), max_size=2)),
    lambda inner: (
        st.lists(inner, max_size=3)
        | st.tuples(inner, inner)
        | st.dictionaries(texts | st.integers() | st.none(), inner, max_size=3)
    ),
    max_leaves=8,
)


@given(st.data())
def test_from_dict_with_python_junk(data: st.DataObject) -> None:
    doc = to_dict(data.draw(any_message))
    path = data.draw(st.sampled_from(_paths(doc)))
    _parent(doc, path)[path[-1]] = data.draw(python_junk)
    try:
        msg = from_dict(doc)
    except MessageError:
        return
    _check_consistent(msg)
