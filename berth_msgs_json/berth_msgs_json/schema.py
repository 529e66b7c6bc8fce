"""JSON Schema (draft 2020-12) generated from the message definitions."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

from .messages import MESSAGE_TYPES, Message

__all__ = ["DRAFT", "SCHEMA_DIR", "json_schema", "load_schema", "render_schema", "schema_filename"]

DRAFT = "https://json-schema.org/draft/2020-12/schema"
#: Where the checked-in schema files live (package data).
SCHEMA_DIR = Path(__file__).resolve().parent / "schemas"


def _message_class(msg_type: type[Message]) -> type[Message]:
    if msg_type not in MESSAGE_TYPES.values():
        raise TypeError(f"not a message class: {msg_type!r}")
    return msg_type


def json_schema(msg_type: type[Message]) -> dict[str, Any]:
    """The JSON Schema of one message type, built from its field definitions.

    It checks structure, types, enums and bounds. Cross-field rules (array lengths against
    ``t``, matching actuator names, ...) are listed in its description and enforced by
    ``decode``, which is therefore stricter than the schema.
    """
    cls = _message_class(msg_type)
    body = cls._object_schema(top=True)
    return {
        "$schema": DRAFT,
        "title": f"{cls.SCHEMA_ID}",
        **body,
    }


def schema_filename(msg_type: type[Message]) -> str:
    """``<Type>.schema.json``."""
    return f"{_message_class(msg_type).__name__}.schema.json"


def render_schema(msg_type: type[Message]) -> str:
    """The exact text of the checked-in schema file for ``msg_type``."""
    return json.dumps(json_schema(msg_type), indent=2) + "\n"


def load_schema(msg_type: type[Message]) -> dict[str, Any]:
    """The checked-in (installed) schema file for ``msg_type``, parsed."""
    name = schema_filename(msg_type)
    text = resources.files("berth_msgs_json").joinpath("schemas", name).read_text("utf-8")
    return json.loads(text)
