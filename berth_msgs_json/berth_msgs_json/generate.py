"""Write (or check) the JSON Schema files: ``python -m berth_msgs_json.generate [--check]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .messages import MESSAGE_TYPES
from .schema import SCHEMA_DIR, render_schema, schema_filename


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m berth_msgs_json.generate",
        description="Generate the JSON Schema files of the berth_msgs_json messages.",
    )
    parser.add_argument(
        "--out", type=Path, default=SCHEMA_DIR, help=f"output directory (default: {SCHEMA_DIR})"
    )
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if any file is out of date"
    )
    args = parser.parse_args(argv)
    stale = []
    for cls in MESSAGE_TYPES.values():
        path = args.out / schema_filename(cls)
        text = render_schema(cls)
        current = path.read_text("utf-8") if path.is_file() else None
        if current == text:
            continue
        stale.append(path)
        if not args.check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, "utf-8", newline="\n")
    for path in stale:
        print(f"{'out of date' if args.check else 'wrote'}: {path}")
    return 1 if (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
