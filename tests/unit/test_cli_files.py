"""The bad-input catalogue of the files the CLI reads (docs/bad_inputs.md): a ship YAML, a
port GeoJSON and a Plan JSON (``--warm-start``) that are missing, not parseable or not what
they claim end ``berth-planner plan`` with exit code 2 and one line naming the option's
field, before anything is planned. (The fields inside a valid file: test_ship_params.py,
test_port_format.py; the flags: test_cli_inputs.py.)"""

from __future__ import annotations

import json

import pytest

from berth_msgs_json import encode
from berth_msgs_json.examples import SHIP_B_ACTUATORS, example_plan
from berth_planner_py.cli import main

#: kind -> (option, file content or None for a missing file, field, words of the reason)
BAD_FILES = {
    "ship file missing": ("--ship", None, "ship", "neither a built-in ship"),
    "ship file not YAML": ("--ship", "a: [\n", "ship", "not valid YAML (line"),
    "ship file a list": ("--ship", "[1, 2]\n", "ship", "expected a mapping"),
    "ship file without sections": ("--ship", "name: mine\n", "propeller", "missing"),
    "port file missing": ("--port", None, "port", "neither a built-in port"),
    "port file not JSON": ("--port", "{", "port", "not valid JSON"),
    "port file without features": (
        "--port",
        json.dumps({"type": "FeatureCollection", "features": []}),
        "features",
        "non-empty",
    ),
    "plan file missing": ("--warm-start", None, "warm_start", "cannot read"),
    "plan file not JSON": ("--warm-start", "{", "warm_start", "is not a Plan"),
    "plan file truncated": (
        "--warm-start",
        encode(example_plan())[:200],
        "warm_start",
        "is not a Plan",
    ),
    "plan file of another ship": (
        "--warm-start",
        encode(example_plan(actuators=SHIP_B_ACTUATORS)),
        "warm_start",
        "not a Plan of this ship",
    ),
    "plan file with other N": (
        "--warm-start",
        encode(example_plan(n_segments=7)),
        "warm_start",
        "same n_segments",
    ),
}


@pytest.mark.parametrize("kind", list(BAD_FILES))
def test_a_bad_file_exits_2_with_one_line_naming_the_field(tmp_path, capsys, kind):
    option, content, field, words = BAD_FILES[kind]
    path = tmp_path / ("input.json" if option != "--ship" else "input.yaml")
    if content is not None:
        path.write_text(content)
    else:
        path = tmp_path / "missing"  # no suffix: not taken for a built-in name either
    out = tmp_path / "plan.json"
    code = main(["plan", "--case", "1", "--n-segments", "20", option, str(path), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert f"error: {field}: " in err[0] and words in err[0], err
    assert not out.exists()


def test_the_catalogue_in_docs_lists_every_kind():
    """docs/bad_inputs.md lists this file's table, every kind under its name."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "bad_inputs.md").read_text()
    missing = [k for k in BAD_FILES if f"| {k} |" not in text]
    assert not missing, missing
