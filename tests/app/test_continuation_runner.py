"""The problem kind ``continuation``: settings validation and a quick run of the shipped
problem file (the pitchfork against AUTO-07p's refined value, the turning branches, the
BP curve), resumed from its checkpoint."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from swimopt.app.problems import load_problem
from swimopt.app.runners import continuation as runner
from swimopt.errors import ProblemFileError

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "continuation_fig2.toml"


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ({"parameter": "Q"}, "continuation.parameter"),
        ({"second_parameter": "A"}, "continuation.second_parameter"),
        ({"bounds": [1.0]}, "continuation.bounds"),
        ({"bounds": [2.0, 1.0]}, "continuation.bounds"),
        ({"direction": 0}, "continuation.direction"),
        ({"max_points": 1}, "continuation.max_points"),
        ({"max_step": 1e-9}, "continuation.max_step"),
        ({"map_A": [0.0, 1.0]}, "continuation.map_A"),
        ({"switch": 1}, "continuation.switch"),
        ({"colour": "red"}, "continuation.colour"),
    ],
)
def test_settings_errors_name_the_key(table, key):
    with pytest.raises(ProblemFileError) as err:
        runner.settings_from_table(table, "x.toml")
    assert err.value.key == key


def test_shipped_problem_loads():
    problem = load_problem(PROBLEM)
    assert problem.kind == "continuation" and problem.settings.second_parameter == "Omega"


@pytest.mark.slow
def test_quick_run_and_resume(tmp_path):
    problem = load_problem(PROBLEM)
    out = runner.run(problem, tmp_path, quick=True, progress=False)
    (bp,) = out.summary["branch"]["special_points"]
    assert bp["kind"] == "BP" and abs(bp["value"] - 0.031828404045) < 1e-9  # AUTO-07p
    rates = sorted(t["turning_rate"] for t in out.summary["turning"])
    assert rates[0] == pytest.approx(-rates[1], rel=1e-8) and rates[1] > 1e-3
    assert out.summary["bp_curve"]["points"] > 5
    assert all(Path(p).exists() for p in out.figures.values())
    saved = json.loads((tmp_path / "branch.json").read_text())
    assert saved["special_points"][0]["value"] == bp["value"]
    again = runner.run(problem, tmp_path, quick=True, progress=False, resume=True)
    assert again.summary["branch"]["points"] == out.summary["branch"]["points"]
