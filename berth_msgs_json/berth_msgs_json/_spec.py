"""Value specifications.

Each message field is described once by a ``Spec``. The same object validates and normalises
a value (``check``), turns a normalised value back into plain JSON data (``to_json``) and
describes itself as a JSON Schema fragment (``schema``). Nothing here knows about messages.
"""

from __future__ import annotations

import json
import math
from typing import Any

from .errors import MessageError

INT_MIN = -(2**63)
INT_MAX = 2**63 - 1
#: Deepest nesting accepted inside free-form JSON content (``problem``, extra checks).
MAX_DEPTH = 64
#: Integers in free-form content must have at most this many bits (JSON-printable, sane).
MAX_FREE_INT_BITS = 1024
_SHORT = 60


def where(path: str) -> str:
    """The field name used in errors: ``"$"`` for the document itself."""
    return path or "$"


def join(path: str, key: object) -> str:
    """Path of ``key`` below ``path``: ``a.b``, ``a[3]``, ``a["odd key"]``."""
    if isinstance(key, int) and not isinstance(key, bool):
        return f"{path}[{key}]"
    if isinstance(key, str) and key.isidentifier() and key.isascii():
        return f"{path}.{key}" if path else key
    text = json.dumps(key) if isinstance(key, str) else f"<{type(key).__name__}>"
    if len(text) > _SHORT:
        text = text[: _SHORT - 4] + '..."'
    return f"{path}[{text}]"


def short(value: object) -> str:
    """A bounded, never-failing repr for error messages."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return "a very large integer"
    try:
        text = repr(value)
    except Exception:  # a hostile __repr__ must not change the exception type
        text = f"<{type(value).__name__}>"
    return text if len(text) <= _SHORT else text[: _SHORT - 3] + "..."


def json_type(value: object) -> str:
    """JSON name of a value's type, for error messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, (list, tuple)):
        return "array"
    if isinstance(value, dict):
        return "object"
    return f"a non-JSON value ({type(value).__name__})"


class Spec:
    """Base class: validate/normalise, serialise, describe."""

    def check(self, value: Any, path: str) -> Any:
        raise NotImplementedError

    def to_json(self, value: Any) -> Any:
        return value

    def schema(self) -> dict[str, Any]:
        raise NotImplementedError

    #: Whether normalised values are hashable (dicts are not).
    hashable = True


class Number(Spec):
    """A finite JSON number (bool rejected); normalised to ``float``."""

    def __init__(self, *, minimum: float | None = None) -> None:
        self.minimum = minimum

    def check(self, value: Any, path: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageError(where(path), f"expected a number, got {json_type(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise MessageError(where(path), "not a finite number") from None
        if not math.isfinite(number):
            raise MessageError(where(path), "not a finite number")
        if self.minimum is not None and number < self.minimum:
            raise MessageError(where(path), f"must be >= {self.minimum:g}, got {number!r}")
        return number

    def schema(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "number"}
        if self.minimum is not None:
            out["minimum"] = self.minimum
        return out


class Integer(Spec):
    """A 64-bit signed integer (bool rejected; integral floats such as ``50.0`` accepted,
    as JSON Schema's ``integer`` does); normalised to ``int``."""

    def __init__(self, *, minimum: int | None = None) -> None:
        self.minimum = minimum

    def check(self, value: Any, path: str) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise MessageError(where(path), f"expected an integer, got {json_type(value)}")
        if isinstance(value, float):
            if not math.isfinite(value):
                raise MessageError(where(path), "not a finite number")
            if not value.is_integer():
                raise MessageError(where(path), f"expected an integer, got {value!r}")
        integer = int(value)
        if not INT_MIN <= integer <= INT_MAX:
            raise MessageError(where(path), "integer out of the 64-bit range")
        if self.minimum is not None and integer < self.minimum:
            raise MessageError(where(path), f"must be >= {self.minimum}, got {integer}")
        return integer

    def schema(self) -> dict[str, Any]:
        lower = INT_MIN if self.minimum is None else self.minimum
        return {"type": "integer", "minimum": lower, "maximum": INT_MAX}


class Boolean(Spec):
    """``true`` or ``false`` (numbers are not accepted)."""

    def check(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise MessageError(where(path), f"expected a boolean, got {json_type(value)}")
        return bool(value)

    def schema(self) -> dict[str, Any]:
        return {"type": "boolean"}


class String(Spec):
    """A string, optionally non-empty or one of a fixed set."""

    def __init__(self, *, enum: tuple[str, ...] | None = None, nonempty: bool = False) -> None:
        self.enum = enum
        self.nonempty = nonempty

    def check(self, value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise MessageError(where(path), f"expected a string, got {json_type(value)}")
        text = str(value)
        if self.enum is not None and text not in self.enum:
            choices = ", ".join(repr(e) for e in self.enum)
            raise MessageError(where(path), f"must be one of {choices}; got {short(text)}")
        if self.nonempty and not text:
            raise MessageError(where(path), "must not be empty")
        return text

    def schema(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "string"}
        if self.enum is not None:
            if len(self.enum) == 1:
                out["const"] = self.enum[0]
            else:
                out["enum"] = list(self.enum)
        if self.nonempty:
            out["minLength"] = 1
        return out


class Nullable(Spec):
    """``null`` or a value of ``inner``."""

    def __init__(self, inner: Spec) -> None:
        self.inner = inner
        self.hashable = inner.hashable

    def check(self, value: Any, path: str) -> Any:
        return None if value is None else self.inner.check(value, path)

    def to_json(self, value: Any) -> Any:
        return None if value is None else self.inner.to_json(value)

    def schema(self) -> dict[str, Any]:
        return {"anyOf": [self.inner.schema(), {"type": "null"}]}


class Array(Spec):
    """A JSON array (list or tuple in Python); normalised to a ``tuple``."""

    def __init__(self, item: Spec, *, min_items: int = 0, why: str = "") -> None:
        self.item = item
        self.min_items = min_items
        self.why = f" ({why})" if why else ""
        self.hashable = item.hashable

    def check(self, value: Any, path: str) -> tuple[Any, ...]:
        if not isinstance(value, (list, tuple)):
            raise MessageError(where(path), f"expected an array, got {json_type(value)}")
        if len(value) < self.min_items:
            raise MessageError(
                where(path), f"length {len(value)}, expected at least {self.min_items}{self.why}"
            )
        check = self.item.check
        return tuple(check(v, f"{path}[{i}]") for i, v in enumerate(value))

    def to_json(self, value: Any) -> list[Any]:
        return [self.item.to_json(v) for v in value]

    def schema(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "array", "items": self.item.schema()}
        if self.min_items:
            out["minItems"] = self.min_items
        return out


class Map(Spec):
    """A JSON object with free, non-empty string keys and values of one spec."""

    hashable = False

    def __init__(self, value: Spec, *, min_properties: int = 0) -> None:
        self.value = value
        self.min_properties = min_properties

    def check(self, value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise MessageError(where(path), f"expected an object, got {json_type(value)}")
        if len(value) < self.min_properties:
            raise MessageError(
                where(path), f"must have at least {self.min_properties} entry, got {len(value)}"
            )
        out: dict[str, Any] = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise MessageError(join(path, key), "keys must be strings")
            if not key:
                raise MessageError(join(path, key), "names must not be empty")
            out[str(key)] = self.value.check(item, join(path, key))
        return out

    def to_json(self, value: Any) -> dict[str, Any]:
        return {k: self.value.to_json(v) for k, v in value.items()}

    def schema(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "type": "object",
            "propertyNames": {"minLength": 1},
            "additionalProperties": self.value.schema(),
        }
        if self.min_properties:
            out["minProperties"] = self.min_properties
        return out


def check_free_json(value: Any, path: str, depth: int = 0) -> Any:
    """Validate arbitrary JSON content and return a deep, plain copy of it.

    Accepts ``None``, bool, int, finite float, str, list/tuple (copied as lists) and dicts
    with string keys, nested at most ``MAX_DEPTH`` levels.
    """
    if depth > MAX_DEPTH:
        raise MessageError(where(path), f"nested deeper than {MAX_DEPTH} levels")
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, int):
        if value.bit_length() > MAX_FREE_INT_BITS:
            raise MessageError(where(path), "integer too large")
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise MessageError(where(path), "not a finite number")
        return float(value)
    if isinstance(value, str):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [check_free_json(v, f"{path}[{i}]", depth + 1) for i, v in enumerate(value)]
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise MessageError(join(path, key), "keys must be strings")
            out[str(key)] = check_free_json(item, join(path, key), depth + 1)
        return out
    raise MessageError(where(path), f"not a JSON value ({type(value).__name__})")


def _copy_json(value: Any) -> Any:
    if isinstance(value, list):
        return [_copy_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _copy_json(v) for k, v in value.items()}
    return value


class FreeObject(Spec):
    """A JSON object with free content, optionally with required keys whose values must be
    objects themselves (their content stays free)."""

    hashable = False

    def __init__(self, required_objects: tuple[str, ...] = ()) -> None:
        self.required_objects = required_objects

    def check(self, value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise MessageError(where(path), f"expected an object, got {json_type(value)}")
        for key in self.required_objects:
            if key not in value:
                raise MessageError(join(path, key), "missing field")
            if not isinstance(value[key], dict):
                raise MessageError(
                    join(path, key), f"expected an object, got {json_type(value[key])}"
                )
        return check_free_json(value, path)

    def to_json(self, value: Any) -> Any:
        return _copy_json(value)

    def schema(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "object"}
        if self.required_objects:
            out["properties"] = {k: {"type": "object"} for k in self.required_objects}
            out["required"] = list(self.required_objects)
        return out


class ScalarOrObject(Spec):
    """A JSON scalar (string, finite number, boolean, null) or an object of free content."""

    hashable = False

    def check(self, value: Any, path: str) -> Any:
        if isinstance(value, (list, tuple)):
            raise MessageError(where(path), "expected a JSON scalar or object, got array")
        return check_free_json(value, path)

    def to_json(self, value: Any) -> Any:
        return _copy_json(value)

    def schema(self) -> dict[str, Any]:
        return {"type": ["string", "number", "boolean", "null", "object"]}
