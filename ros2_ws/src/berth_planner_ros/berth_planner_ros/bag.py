"""MCAP recording of ROS 2 messages, readable by ros2 bag (storage plugin mcap), rosbags and
mcap-ros2-support: CDR payloads (rclpy's own serialisation) with ``ros2msg`` schemas built
from the interface files the message packages install (``share/<pkg>/msg/<Type>.msg``).
"""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

from mcap.writer import Writer
from rclpy.serialization import serialize_message

BUILTIN = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
SEPARATOR = "=" * 80


def _prefixes() -> list[Path]:
    env = os.environ.get("AMENT_PREFIX_PATH", "")
    return [Path(p) for p in env.split(os.pathsep) if p] + [Path(sys.prefix)]


def _msg_file(pkg: str, name: str) -> Path:
    for prefix in _prefixes():
        f = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if f.exists():
            return f
    raise FileNotFoundError(
        f"interface file {pkg}/msg/{name}.msg not found under {[str(p) for p in _prefixes()]}"
    )


def _dependencies(pkg: str, text: str) -> list[tuple[str, str]]:
    """(package, type) of every non-builtin field type of a .msg text."""
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        ftype = line.split()[0]
        if re.match(r"^[A-Z][A-Z0-9_]*\s*=", line[len(ftype) :].strip()):
            continue  # a constant
        base = re.sub(r"\[.*\]$", "", ftype)
        base = re.sub(r"<=\d+$", "", base)
        if base in BUILTIN:
            continue
        if "/" in base:
            parts = base.split("/")
            deps.append((parts[0], parts[-1]))
        else:
            deps.append((pkg, base))
    return deps


def message_definition(datatype: str) -> str:
    """The ros2msg schema text of ``pkg/msg/Type`` with all its dependencies."""
    pkg, _, name = datatype.split("/")
    main = _msg_file(pkg, name).read_text()
    out, seen, todo = [main.rstrip()], set(), _dependencies(pkg, main)
    while todo:
        dep = todo.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        text = _msg_file(*dep).read_text()
        out += [SEPARATOR, f"MSG: {dep[0]}/{dep[1]}", text.rstrip()]
        todo += _dependencies(dep[0], text)
    return "\n".join(out) + "\n"


class BagWriter:
    """Write messages of a few topics to one MCAP file (``with BagWriter(path) as bag``)."""

    def __init__(self, path: str | Path) -> None:
        self._f = open(path, "wb")
        self._w = Writer(self._f)
        self._w.start(profile="ros2", library="berth_planner_ros")
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self.count = 0

    def add_topic(self, topic: str, datatype: str) -> None:
        """Register ``topic`` with type ``pkg/msg/Type``."""
        if datatype not in self._schemas:
            self._schemas[datatype] = self._w.register_schema(
                name=datatype, encoding="ros2msg", data=message_definition(datatype).encode()
            )
        self._channels[topic] = self._w.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schemas[datatype]
        )

    def write(self, topic: str, msg, stamp_ns: int | None = None) -> None:
        t = time.time_ns() if stamp_ns is None else stamp_ns
        self._w.add_message(
            channel_id=self._channels[topic],
            log_time=t,
            publish_time=t,
            data=serialize_message(msg),
            sequence=self.count,
        )
        self.count += 1

    def close(self) -> None:
        if self._f.closed:
            return
        self._w.finish()
        self._f.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
