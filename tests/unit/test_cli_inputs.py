"""Bad command-line input ends with exit code 2 and one line naming the field, before any
NLP is built."""

from __future__ import annotations

import pytest

from berth_planner_py.cli import main


@pytest.mark.parametrize(("args", "field"), [
    (["plan", "--case", "1", "--halfplanes", "5"], "options.halfplanes"),
    (["plan", "--case", "1", "--corridor-aspect", "0.5"], "options.corridor_aspect"),
    (["cases", "--corridor-aspect", "nan"], "options.corridor_aspect"),
    (["validate", "--wind-speed", "-1"], "wind_speed"),
    (["validate", "--wind-dir-deg", "nan"], "wind_dir_deg"),
])  # fmt: skip
def test_bad_option_exits_2_naming_the_field(tmp_path, capsys, args, field):
    code = main([*args, "--out", str(tmp_path / "out.json")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err
    assert not (tmp_path / "out.json").exists()
