"""The monte_carlo_turn problem kind: the problem file loads, the settings validate, and a
small run writes its report section and files."""

import pytest
from problem_texts import sleigh_tables

from swimopt.app.kinds import KINDS
from swimopt.app.problems import load_problem
from swimopt.app.runners import monte_carlo_turn as runner
from swimopt.errors import InvalidParameterError, ProblemFileError


def test_kind_is_registered():
    assert KINDS[runner.KIND] is runner.MonteCarloTurnRunner


PROBLEM = f"""
name = "mc_small"
kind = "monte_carlo_turn"
description = "small"
{sleigh_tables(slip=True, amplitude=False)}
[monte_carlo_turn]
headings = [[0.0, 0.0], [40.0, 90.0]]
t_final = 120.0
n = 6
n_mpc = 1
controllers = ["integral"]
quick_n = 3
quick_n_mpc = 1
"""


def test_the_shipped_problem_file_loads():
    problem = load_problem("problems/monte_carlo_turn.toml")
    assert problem.settings.n == 1000 and problem.settings.spread == 0.2


def test_small_run_writes_the_report(tmp_path):
    path = tmp_path / "mc.toml"
    path.write_text(PROBLEM)
    problem = load_problem(path)
    out = runner.run(problem, tmp_path / "out", quick=True, progress=False)
    assert out.summary["integral"]["heading_error_deg"]["n"] == 3
    assert "| integral | 3 | settling_time |" in out.markdown
    assert "The MPC ran on" not in out.markdown  # no MPC in this run, so no note on its count
    for name in ("monte_carlo.json", "monte_carlo.nc", "monte_carlo.png", "summary.json"):
        assert (tmp_path / "out" / name).exists()


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"headings": [[0.0, 0.0]]}, "headings"),
        ({"controllers": ["pid"]}, "controllers"),
        ({"n": 5, "n_mpc": 6}, "n_mpc"),
        ({"spread": 2.0}, "spread"),
        ({"mpc_horizon_periods": 1}, "mpc_horizon_periods"),
        ({"mpc_jit": "yes"}, "mpc_jit"),
    ],
)
def test_settings_validation(change, name):
    with pytest.raises(InvalidParameterError) as info:
        runner.Settings(**change)
    assert info.value.name == name
    with pytest.raises(ProblemFileError, match=f"monte_carlo_turn.{name}"):
        runner.settings_from_table(change, "x.toml")
