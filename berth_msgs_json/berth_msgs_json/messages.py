# ruff: noqa: RUF009  (`_field` returns a dataclasses.Field, which ruff cannot see)
"""Message definitions.

Every message is a frozen, keyword-only dataclass. Each field carries its ``Spec`` and a short
description in its metadata; that single definition drives construction-time validation,
``from_dict``/``to_dict`` and the generated JSON Schema.

Conventions (all messages): SI units and radians. Positions are in the MMG earth frame
``"mmg_earth"``: x0 forward ("north"), y0 to starboard ("east"), heading psi clockwise from
the x0 axis. Ship-fixed velocities: u forward, v to starboard, r clockwise. Wind direction is
where the wind comes FROM, clockwise from x0.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

from ._spec import (
    Array,
    Boolean,
    FreeObject,
    Integer,
    Map,
    Nullable,
    Number,
    ScalarOrObject,
    Spec,
    String,
    join,
    json_type,
    short,
    where,
)
from .errors import MessageError

__all__ = [
    "FRAME_MMG_EARTH",
    "MESSAGE_TYPES",
    "PLAN_STATUSES",
    "PROBLEM_KEYS",
    "REPLY_STATUSES",
    "SCHEMA_PREFIX",
    "Checks",
    "Current",
    "Message",
    "Plan",
    "PlanStatus",
    "Record",
    "Signature",
    "SolverInfo",
    "States",
    "Wind",
    "message_from_dict",
]

SCHEMA_PREFIX = "berth_msgs_json"
FRAME_MMG_EARTH = "mmg_earth"
#: Outcomes a Plan can carry.
PLAN_STATUSES = ("optimal", "feasible", "infeasible", "failed")
#: Outcomes a PlanStatus (the ``replan`` answer) can carry: a request may also be rejected.
REPLY_STATUSES = (*PLAN_STATUSES, "rejected")
#: Top-level keys every Plan's ``problem`` block must have (each a JSON object).
PROBLEM_KEYS = (
    "ship",
    "port",
    "start",
    "goal",
    "goal_tolerance",
    "wind",
    "speed_band",
    "ship_domain",
    "options",
)
#: Allowed mismatch between ``Plan.tf`` and ``Plan.t[-1]``, relative to max(1, |tf|).
TF_TOLERANCE = 1e-6

R = TypeVar("R", bound="Record")


# --------------------------------------------------------------------------- helpers


class Struct(Spec):
    """A nested record, given as an instance or as a JSON object (without ``schema``)."""

    def __init__(self, cls: type[Record]) -> None:
        self.cls = cls

    def check(self, value: Any, path: str) -> Any:
        if isinstance(value, self.cls):
            return value
        return self.cls._parse(value, path, top=False)

    def to_json(self, value: Any) -> dict[str, Any]:
        return value._to_json(include_schema=False)

    def schema(self) -> dict[str, Any]:
        return self.cls._object_schema(top=False)


def _field(
    spec: Spec,
    doc: str,
    *,
    optional: bool = False,
    extras: bool = False,
    default: Any = dataclasses.MISSING,
) -> Any:
    """A dataclass field described by ``spec``.

    ``optional``: the JSON key may be absent (``None`` in Python, omitted when encoding).
    ``extras``: the field collects unknown JSON keys of the object (flattened when encoding).
    ``default``: Python convenience only; the JSON key stays required.
    """
    metadata = {"spec": spec, "doc": doc, "optional": optional, "extras": extras}
    kwargs: dict[str, Any] = {"metadata": metadata}
    if not spec.hashable:
        kwargs["hash"] = False
    if extras:
        kwargs["default_factory"] = dict
    elif optional:
        kwargs["default"] = None
    elif default is not dataclasses.MISSING:
        kwargs["default"] = default
    return field(**kwargs)


@functools.cache
def _layout(cls: type) -> tuple[tuple[dataclasses.Field[Any], ...], frozenset[str], Any]:
    fields = dataclasses.fields(cls)
    names = frozenset(f.name for f in fields if not f.metadata["extras"])
    extras = next((f for f in fields if f.metadata["extras"]), None)
    return fields, names, extras


# --------------------------------------------------------------------------- base classes


class Record:
    """Base of every message and message part (a frozen dataclass validated on creation)."""

    #: Schema id of a top-level message (``berth_msgs_json/<Type>/<version>``); None for parts.
    SCHEMA_ID: ClassVar[str | None] = None
    #: Rules beyond the per-field specs, stated in the JSON Schema description.
    RULES: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        fields, names, _ = _layout(type(self))
        values: dict[str, Any] = {}
        for f in fields:
            value = getattr(self, f.name)
            if f.metadata["optional"] and value is None:
                values[f.name] = None
                continue
            values[f.name] = f.metadata["spec"].check(value, f.name)
            if f.metadata["extras"]:
                for key in values[f.name]:
                    if key in names:
                        raise MessageError(join(f.name, key), "collides with a named field")
        type(self)._cross_check(values, "")
        for name, value in values.items():
            object.__setattr__(self, name, value)

    # -- hooks ---------------------------------------------------------------------------

    @classmethod
    def _cross_check(cls, values: dict[str, Any], path: str) -> None:
        """Rules that involve several fields; ``values`` are already normalised."""

    # -- JSON data -----------------------------------------------------------------------

    @classmethod
    def _parse(cls: type[R], data: Any, path: str, *, top: bool) -> R:
        if not isinstance(data, dict):
            raise MessageError(where(path), f"expected an object, got {json_type(data)}")
        fields, names, extras = _layout(cls)
        extra: dict[Any, Any] = {}
        for key, value in data.items():
            if key in names or (top and key == "schema"):
                continue
            if extras is None:
                raise MessageError(join(path, key), "unknown field")
            extra[key] = value
        values: dict[str, Any] = {}
        for f in fields:
            spec: Spec = f.metadata["spec"]
            if f.metadata["extras"]:
                values[f.name] = spec.check(extra, path)
            elif f.name in data:
                values[f.name] = spec.check(data[f.name], join(path, f.name))
            elif f.metadata["optional"]:
                values[f.name] = None
            else:
                raise MessageError(join(path, f.name), "missing field")
        cls._cross_check(values, path)
        return cls(**values)

    def _to_json(self, *, include_schema: bool) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if include_schema and self.SCHEMA_ID is not None:
            out["schema"] = self.SCHEMA_ID
        for f in _layout(type(self))[0]:
            value = getattr(self, f.name)
            spec: Spec = f.metadata["spec"]
            if f.metadata["extras"]:
                out.update(spec.to_json(value))
            elif not (f.metadata["optional"] and value is None):
                out[f.name] = spec.to_json(value)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (dicts, lists, floats); includes ``schema`` for messages."""
        return self._to_json(include_schema=True)

    @classmethod
    def from_dict(cls: type[R], data: Any) -> R:
        """Validate JSON data (as from ``json.loads``) and build the record.

        Raises ``MessageError`` naming the offending field.
        """
        return cls._parse(data, "", top=False)

    # -- JSON Schema -----------------------------------------------------------------------

    @classmethod
    def _object_schema(cls, *, top: bool) -> dict[str, Any]:
        properties: dict[str, Any] = {}
        required: list[str] = []
        additional: Any = False
        if top:
            properties["schema"] = {
                "description": "schema id of this message type and version",
                "const": cls.SCHEMA_ID,
            }
            required.append("schema")
        for f in _layout(cls)[0]:
            spec: Spec = f.metadata["spec"]
            if f.metadata["extras"]:
                assert isinstance(spec, Map)
                additional = spec.value.schema()
                continue
            sub = spec.schema()
            sub.pop("description", None)
            properties[f.name] = {"description": f.metadata["doc"], **sub}
            if not f.metadata["optional"]:
                required.append(f.name)
        description = inspect.cleandoc(cls.__doc__ or cls.__name__)
        if cls.RULES:
            description += "\n\nAlso checked by the decoder (not expressible here):\n" + "\n".join(
                f"- {rule}" for rule in cls.RULES
            )
        out: dict[str, Any] = {
            "description": description,
            "type": "object",
            "properties": properties,
        }
        if required:
            out["required"] = required
        out["additionalProperties"] = additional
        return out


class Message(Record):
    """Base of the top-level messages: they carry ``"schema": SCHEMA_ID`` in JSON."""

    SCHEMA_ID: ClassVar[str]

    @classmethod
    def from_dict(cls: type[R], data: Any) -> R:
        """Validate JSON data of this message type (``schema`` must match) and build it."""
        return message_from_dict(data, cls)  # type: ignore[arg-type,return-value]


# --------------------------------------------------------------------------- shared specs

_NUM = Number()
_NONNEG = Number(minimum=0.0)
_NUMS = Array(_NUM)
_FRAME = String(enum=(FRAME_MMG_EARTH,))
_NAME = String(nonempty=True)


# --------------------------------------------------------------------------- parts and messages


@dataclass(frozen=True, kw_only=True)
class Wind(Message):
    """Steady true wind (paper convention), as a message and inside Plan.

    speed: U_T in m/s (>= 0). direction: where the wind comes FROM, clockwise from the
    MMG earth x0 axis, rad (direction == psi is a head wind).
    """

    SCHEMA_ID: ClassVar[str] = "berth_msgs_json/Wind/1"

    speed: float = _field(_NONNEG, "true wind speed U_T, m/s, >= 0")
    direction: float = _field(
        _NUM, "direction the wind comes FROM, clockwise from x0 (mmg_earth), rad"
    )


@dataclass(frozen=True, kw_only=True)
class Current(Record):
    """Uniform current inside Plan: the water's velocity over ground.

    x, y: its components along the MMG earth x0 and y0 axes, m/s (the direction it sets
    TOWARD, unlike the wind's).
    """

    x: float = _field(_NUM, "velocity over ground along x0 (mmg_earth), m/s")
    y: float = _field(_NUM, "velocity over ground along y0 (mmg_earth), m/s")


@dataclass(frozen=True, kw_only=True)
class PlanStatus(Message):
    """Outcome of one planning request (what the ``replan`` service answers).

    status: 'optimal', 'feasible', 'infeasible', 'failed' or 'rejected' (bad request, no solve).
    """

    SCHEMA_ID: ClassVar[str] = "berth_msgs_json/PlanStatus/1"
    RULES: ClassVar[tuple[str, ...]] = ("tf is a number when status is 'optimal' or 'feasible'",)

    plan_id: str = _field(String(), "id of the published Plan; '' when no plan was made")
    status: str = _field(String(enum=REPLY_STATUSES), "outcome")
    solve_time: float = _field(_NONNEG, "wall-clock solve time, s (>= 0)")
    tf: float | None = _field(Nullable(_NONNEG), "planned duration, s; null without a plan")
    reason: str = _field(String(), "human-readable explanation ('' when none)", default="")
    iterations: int | None = _field(
        Nullable(Integer(minimum=0)), "solver iterations", optional=True
    )
    init: str | None = _field(
        Nullable(String()), "initial guess used, e.g. 'linear' or 'previous'", optional=True
    )

    @classmethod
    def _cross_check(cls, values: dict[str, Any], path: str) -> None:
        if values["status"] in ("optimal", "feasible") and values["tf"] is None:
            raise MessageError(join(path, "tf"), f"required when status is {values['status']!r}")


@dataclass(frozen=True, kw_only=True)
class States(Record):
    """State trajectory at the knots t (each array has len(t) entries), MMG earth frame."""

    x: tuple[float, ...] = _field(_NUMS, "x0 position of midship, m")
    y: tuple[float, ...] = _field(_NUMS, "y0 position of midship, m")
    psi: tuple[float, ...] = _field(_NUMS, "heading, clockwise from x0, rad")
    u: tuple[float, ...] = _field(_NUMS, "surge speed, m/s")
    v: tuple[float, ...] = _field(_NUMS, "sway speed at midship, m/s")
    r: tuple[float, ...] = _field(_NUMS, "yaw rate, clockwise, rad/s")


@dataclass(frozen=True, kw_only=True)
class SolverInfo(Record):
    """How the plan was computed."""

    name: str = _field(_NAME, "solver, e.g. 'ipopt'")
    iterations: int = _field(Integer(minimum=0), "iterations taken")
    solve_time: float = _field(_NONNEG, "wall-clock solve time, s")
    max_violation: float = _field(_NONNEG, "largest constraint violation at the solution")
    init: str = _field(_NAME, "initial guess, e.g. 'linear' or 'previous'")


@dataclass(frozen=True, kw_only=True)
class Checks(Record):
    """Independent verification of the plan.

    Extra keys (JSON scalars or objects) are allowed and kept in ``extra``.
    """

    speed_band: bool = _field(Boolean(), "surge speed inside the speed-reduction band")
    inside_port: bool = _field(Boolean(), "ship domain inside the water area (exact test)")
    min_clearance: float = _field(_NUM, "smallest distance to the port boundary, m")
    max_defect: float | None = _field(
        _NONNEG, "largest re-simulation defect at the knots, m", optional=True
    )
    terminal_error: dict[str, float] | None = _field(
        Map(_NUM), "terminal errors by name (e.g. position m, heading rad)", optional=True
    )
    extra: dict[str, Any] = _field(
        Map(ScalarOrObject()), "further checks (flattened into this object)", extras=True
    )


@dataclass(frozen=True, kw_only=True)
class Signature(Record):
    """Who made a plan, and proof of it (docs/ros_interface.md, "Signed plans").

    value is the Ed25519 signature of the plan's canonical JSON (keys sorted, compact,
    ASCII) with this block's ``value`` left out, so key_id and sequence are signed too.
    """

    key_id: str = _field(_NAME, "id of the signing key: 16 hex digits of SHA-256 of its raw bytes")
    sequence: int = _field(
        Integer(minimum=0), "increases with every plan the key signs (replays repeat one)"
    )
    value: str = _field(_NAME, "the signature, base64 (RFC 4648)")


def _plan_statuses_doc() -> str:
    return " | ".join(PLAN_STATUSES)


@dataclass(frozen=True, kw_only=True)
class Plan(Message):
    """A planned berthing trajectory, columnar, MMG earth frame.

    t holds the N+1 knot times (s after stamp); states.* hold the state at each knot;
    commands.<actuator> hold the N piecewise-constant commands per segment and
    actuators.<actuator> the N+1 actual (rate-limited) actuator positions (rad, rps).
    problem restates what was solved so that the plan can be checked without our code.
    """

    SCHEMA_ID: ClassVar[str] = "berth_msgs_json/Plan/1"
    RULES: ClassVar[tuple[str, ...]] = (
        "t[0] == 0, t is non-decreasing, N = len(t) - 1 >= 1",
        "every states.* array has len(t) entries",
        "every commands.* array has len(t) - 1 entries",
        "actuators has exactly the names of commands, each with len(t) entries",
        "|tf - t[-1]| <= 1e-6 * max(1, |tf|)",
        "numbers are finite everywhere (no NaN or infinity)",
    )

    plan_id: str = _field(_NAME, "unique id of this plan")
    stamp: float = _field(_NUM, "time the plan starts (t = 0), s")
    frame: str = _field(
        _FRAME, "frame of positions, wind and current; always 'mmg_earth'", default=FRAME_MMG_EARTH
    )
    ship: str = _field(_NAME, "ship model name, e.g. 'A'")
    status: str = _field(String(enum=PLAN_STATUSES), f"outcome: {_plan_statuses_doc()}")
    message: str = _field(String(), "human-readable solver/verification message", default="")
    wind: Wind = _field(Struct(Wind), "true wind used for planning")
    current: Current | None = _field(
        Struct(Current), "current used for planning; absent: still water", optional=True
    )
    t: tuple[float, ...] = _field(
        Array(_NUM, min_items=2, why="N >= 1"),
        "knot times, s after stamp; t[0] = 0, non-decreasing",
    )
    states: States = _field(Struct(States), "state at each knot")
    commands: dict[str, tuple[float, ...]] = _field(
        Map(_NUMS, min_properties=1), "commands per segment by actuator name (rad, rps)"
    )
    actuators: dict[str, tuple[float, ...]] = _field(
        Map(_NUMS), "actual actuator positions at each knot by actuator name (rad, rps)"
    )
    tf: float = _field(_NONNEG, "planned duration, s (== t[-1])")
    solver: SolverInfo = _field(Struct(SolverInfo), "solver report")
    checks: Checks = _field(Struct(Checks), "verification results")
    problem: dict[str, Any] = _field(
        FreeObject(PROBLEM_KEYS), "the problem that was solved (free JSON content)"
    )
    signature: Signature | None = _field(
        Struct(Signature), "the planner's signature; absent on an unsigned plan", optional=True
    )

    @property
    def n_segments(self) -> int:
        """N, the number of segments (len(t) - 1)."""
        return len(self.t) - 1

    @classmethod
    def _cross_check(cls, values: dict[str, Any], path: str) -> None:
        t: tuple[float, ...] = values["t"]
        t_path = join(path, "t")
        n = len(t) - 1
        if t[0] != 0.0:
            raise MessageError(f"{t_path}[0]", f"must be 0, got {t[0]!r}")
        for i in range(1, len(t)):
            if t[i] < t[i - 1]:
                raise MessageError(
                    f"{t_path}[{i}]", f"decreasing: {t[i]!r} < t[{i - 1}] = {t[i - 1]!r}"
                )
        states: States = values["states"]
        for name in ("x", "y", "psi", "u", "v", "r"):
            column = getattr(states, name)
            if len(column) != n + 1:
                raise MessageError(
                    join(join(path, "states"), name),
                    f"length {len(column)}, expected {n + 1} (len(t))",
                )
        commands: dict[str, tuple[float, ...]] = values["commands"]
        actuators: dict[str, tuple[float, ...]] = values["actuators"]
        for name, column in commands.items():
            if len(column) != n:
                raise MessageError(
                    join(join(path, "commands"), name),
                    f"length {len(column)}, expected {n} (len(t)-1)",
                )
        for name in commands:
            if name not in actuators:
                raise MessageError(
                    join(join(path, "actuators"), name),
                    "missing (commands has it; actuators must have the same names)",
                )
        for name, column in actuators.items():
            if name not in commands:
                raise MessageError(
                    join(join(path, "actuators"), name),
                    "not in commands (actuators must have the same names)",
                )
            if len(column) != n + 1:
                raise MessageError(
                    join(join(path, "actuators"), name),
                    f"length {len(column)}, expected {n + 1} (len(t))",
                )
        tf: float = values["tf"]
        if abs(tf - t[-1]) > TF_TOLERANCE * max(1.0, abs(tf)):
            raise MessageError(join(path, "tf"), f"{tf!r} differs from t[-1] = {t[-1]!r}")


# --------------------------------------------------------------------------- registry

#: The top-level message types, by schema id.
MESSAGE_TYPES: dict[str, type[Message]] = {cls.SCHEMA_ID: cls for cls in (Plan, PlanStatus, Wind)}
_ID_PATTERN = re.compile(rf"{SCHEMA_PREFIX}/([A-Za-z][A-Za-z0-9]*)/([0-9]+)")
M = TypeVar("M", bound=Message)


def _unknown_schema(schema_id: str) -> MessageError:
    match = _ID_PATTERN.fullmatch(schema_id)
    if match:
        for known_id, cls in MESSAGE_TYPES.items():
            if cls.__name__ == match.group(1):
                return MessageError(
                    "schema",
                    f"unsupported version {match.group(2)} of {cls.__name__} "
                    f"(this package reads {known_id!r})",
                )
    known = ", ".join(repr(k) for k in MESSAGE_TYPES)
    return MessageError("schema", f"unknown schema id {short(schema_id)} (known: {known})")


def check_expected(expected: object) -> None:
    """Raise TypeError unless ``expected`` is None or one of the message classes."""
    if expected is not None and expected not in MESSAGE_TYPES.values():
        raise TypeError(f"expected must be a message class or None, got {short(expected)}")


def message_from_dict(data: Any, expected: type[M] | None = None) -> M:
    """Validate JSON data, dispatching on its ``schema``; see ``berth_msgs_json.from_dict``."""
    check_expected(expected)
    if not isinstance(data, dict):
        raise MessageError("$", f"expected a JSON object, got {json_type(data)}")
    if "schema" not in data:
        raise MessageError("schema", "missing field")
    schema_id = data["schema"]
    if not isinstance(schema_id, str):
        raise MessageError("schema", f"expected a string, got {json_type(schema_id)}")
    cls = MESSAGE_TYPES.get(schema_id)
    if cls is None:
        raise _unknown_schema(schema_id)
    if expected is not None and cls is not expected:
        raise MessageError("schema", f"expected {expected.SCHEMA_ID!r}, got {schema_id!r}")
    return cls._parse(data, "", top=True)  # type: ignore[return-value]
