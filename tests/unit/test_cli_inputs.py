"""Bad command-line input ends with exit code 2 and one line naming the field, before any
NLP is built; and a demo input is run as what it names."""

from __future__ import annotations

import pytest

from berth_planner_py.cli import main


@pytest.mark.parametrize(("args", "field"), [
    (["plan", "--case", "1", "--halfplanes", "5"], "options.halfplanes"),
    (["plan", "--case", "1", "--sample-faces", "0"], "options.sample_faces"),
    (["closed-loop-study", "--n", "1", "--sample-faces", "0"], "options.sample_faces"),
    (["plan", "--case", "1", "--corridor-aspect", "0.5"], "options.corridor_aspect"),
    (["cases", "--corridor-aspect", "nan"], "options.corridor_aspect"),
    (["validate", "--wind-speed", "-1"], "wind_speed"),
    (["validate", "--wind-dir-deg", "nan"], "wind_dir_deg"),
    (["plan", "--case", "1", "--wind-dir-deg", "45"], "wind_speed"),  # not silently calm
    (["plan", "--case", "1", "--wind-speed", "inf"], "wind_speed"),
    (["simulate", "--start", "0,0,0,0,0,0", "--hold", "n_bt=0", "--duration", "1",
      "--wind-dir", "1.0"], "wind_speed"),
    (["demo", "--no-ros", "--kill-planner-after", "3"], "kill_planner_after"),  # not ignored
    (["demo", "--no-ros", "--hold-after", "60"], "hold_after"),
    (["demo", "--no-ros", "--current", "0.05"], "current"),
    (["demo", "--no-ros", "--current=-0.05,90"], "current"),
    (["demo", "--no-ros", "--model-errors", "keel=1.1"], "model_errors"),
    (["demo", "--no-ros", "--model-errors", "hull=0"], "model_errors.hull"),
    (["demo", "--no-ros", "--gusts", "2"], "gusts"),
    (["demo", "--no-ros", "--study-case", "2026"], "study_case"),
    (["demo", "--no-ros", "--study-case", "2026:1", "--gusts", "0.2"], "study_case"),
    (["deadlines", "--budgets", "0.1,0"], "budgets"),
    (["deadlines", "--budgets", "fast"], "budgets"),
    (["bench", "--settings", "baseline,fastest"], "settings"),
    (["bench", "--study", "-1"], "study"),
    (["feasibility", "--n", "2", "--settings", "fastest"], "settings"),
    (["plan", "--case", "1", "--warm-start", "p.json", "--cold-guess", "astern"], "cold_guess"),
])  # fmt: skip
def test_bad_option_exits_2_naming_the_field(tmp_path, capsys, args, field):
    code = main([*args, "--out", str(tmp_path / "out.json")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err
    assert not (tmp_path / "out.json").exists()


def test_input_errors_cross_process_boundaries():
    """A worker's InputError (e.g. bad study options) reaches the parent intact."""
    import pickle

    from berth_planner_py.errors import InputError
    from berth_planner_py.port import PortError

    for err in (InputError("options.max_iter", "too small"), PortError("water: empty")):
        back = pickle.loads(pickle.dumps(err))
        assert isinstance(back, InputError) and (back.field, back.reason) == (err.field, err.reason)


def test_the_demo_names_the_study_case_it_runs(tmp_path, capsys):
    """``demo --study-case`` runs that case's start, not a paper case's, and says so."""
    code = main(
        ["demo", "--no-ros", "--study-case", "2026:0", "--max-time", "1", "--out", str(tmp_path)]
    )
    assert code == 1  # not berthed after 1 s
    first = capsys.readouterr().out.splitlines()[0]
    assert "closed-loop study case 2026:0" in first and "paper case" not in first
