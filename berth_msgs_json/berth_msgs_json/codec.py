"""JSON text <-> messages."""

from __future__ import annotations

import json
from typing import Any, TypeVar, overload

from ._spec import short
from .errors import MessageError
from .messages import MESSAGE_TYPES, Message, Record, check_expected, message_from_dict

__all__ = ["decode", "encode", "from_dict", "to_dict"]

M = TypeVar("M", bound=Message)
_MAX_REASON = 200


def to_dict(msg: Record) -> dict[str, Any]:
    """Plain JSON data of a message (with ``schema``) or of a message part."""
    if not isinstance(msg, Record):
        raise TypeError(f"to_dict() needs a message, got {type(msg).__name__}")
    return msg.to_dict()


@overload
def from_dict(data: Any, expected: None = None) -> Message: ...
@overload
def from_dict(data: Any, expected: type[M]) -> M: ...
def from_dict(data: Any, expected: type[Message] | None = None) -> Message:
    """Build a message from JSON data (``json.loads`` output), dispatching on ``schema``.

    With ``expected`` (a message class) any other message type is rejected. Raises only
    ``MessageError`` for bad data.
    """
    return message_from_dict(data, expected)


def encode(msg: Message, *, indent: int | None = None) -> str:
    """The message as JSON text (ASCII; compact unless ``indent`` is given).

    The message is validated again first, so content modified after construction (the dicts
    inside a frozen message are still mutable) cannot produce invalid JSON.
    """
    if not isinstance(msg, Message):
        names = ", ".join(cls.__name__ for cls in MESSAGE_TYPES.values())
        raise TypeError(f"encode() needs a message ({names}), got {type(msg).__name__}")
    try:
        data = msg.to_dict()
    except (TypeError, ValueError, AttributeError, RecursionError) as exc:
        if isinstance(exc, MessageError):
            raise
        raise MessageError(
            "$", f"message content was modified after construction: {short(exc)}"
        ) from None
    type(msg).from_dict(data)
    separators = (",", ":") if indent is None else None
    return json.dumps(data, allow_nan=False, indent=indent, separators=separators)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise MessageError("$", f"duplicate key {short(key)}")
        out[key] = value
    return out


@overload
def decode(data: str | bytes | bytearray, expected: None = None) -> Message: ...
@overload
def decode(data: str | bytes | bytearray, expected: type[M]) -> M: ...
def decode(data: str | bytes | bytearray, expected: type[Message] | None = None) -> Message:
    """Parse and validate JSON text (str, or UTF-8/16/32 bytes) into a message.

    Dispatches on the ``schema`` id; with ``expected`` (a message class) other types are
    rejected. Any bad input raises ``MessageError`` (field path + reason), nothing else.
    """
    check_expected(expected)
    if isinstance(data, (bytes, bytearray, memoryview)):
        data = bytes(data)
    elif not isinstance(data, str):
        raise MessageError("$", f"expected JSON text (str or bytes), got {type(data).__name__}")
    try:
        obj = json.loads(data, object_pairs_hook=_unique_keys)
    except MessageError:
        raise
    except RecursionError:
        raise MessageError("$", "not valid JSON: nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError, integer digit limit
        raise MessageError("$", f"not valid JSON: {str(exc)[:_MAX_REASON]}") from None
    return message_from_dict(obj, expected)
