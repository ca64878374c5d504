"""The monte_carlo_turn problem kind: the problem file loads, the settings validate, and a
small run writes its report section and files."""

import dataclasses

import pytest
from problem_texts import sleigh_tables

from swimopt.app.kinds import KINDS
from swimopt.app.problems import load_problem
from swimopt.app.runners import monte_carlo_turn as runner
from swimopt.controllers import HeadingSchedule
from swimopt.controllers.robustness import RobustnessSettings
from swimopt.errors import InvalidParameterError, ProblemFileError


def test_kind_is_registered():
    assert KINDS[runner.KIND] is runner.MonteCarloTurnRunner


PROBLEM = f"""
name = "mc_small"
kind = "monte_carlo_turn"
description = "small"
{sleigh_tables(slip=True, amplitude=False)}
[monte_carlo_turn]
schedule = [[0.0, 0.0], [40.0, 90.0]]
t_final = 120.0
n = 60
n_mpc = 1
controllers = ["integral"]
"""


def test_the_shipped_problem_file_loads():
    problem = load_problem("problems/monte_carlo_turn.toml")
    assert isinstance(problem.settings, RobustnessSettings)  # the library's, field by field
    assert problem.settings.n == 1000 and problem.settings.spread == 0.2
    assert problem.settings.mpc_options == {
        "samples_per_period": 8,
        "horizon_periods": 2,
        "jit": False,
    }
    assert problem.settings.schedule == HeadingSchedule.from_degrees([(0.0, 0.0), (100.0, 90.0)])


def test_the_quick_run_is_a_transform_of_the_settings():
    """The first 50 sleighs of the same draw, the MPC on the first 2; a chunk stays a chunk
    (the quick sweep's), one beyond the quick draw is refused naming it."""
    kind = runner.MonteCarloTurnRunner()
    s = load_problem("problems/monte_carlo_turn.toml").settings
    q = kind.quick(s)
    assert (q.n, q.n_mpc, q.mpc_runs) == (50, 2, 2)
    assert dataclasses.replace(q, n=s.n, n_mpc=s.n_mpc) == s  # nothing else changes
    assert kind.quick(RobustnessSettings(n=10, controllers=("integral",))).n == 10
    assert kind.quick(dataclasses.replace(s, chunk=2)).sleighs == (40, 50)
    with pytest.raises(InvalidParameterError) as info:
        kind.quick(dataclasses.replace(s, chunk=3))
    assert info.value.name == "chunk"


def test_small_run_writes_the_report(tmp_path):
    path = tmp_path / "mc.toml"
    path.write_text(PROBLEM)
    problem = load_problem(path)
    out = runner.run(problem, tmp_path / "out", quick=True, progress=False)
    assert out.summary["integral"]["heading_error_deg"]["n"] == 50  # the quick draw
    assert "| integral | 50 | settling_time |" in out.markdown
    assert "The MPC ran on" not in out.markdown  # no MPC in this run, so no note on its count
    for name in ("monte_carlo.json", "monte_carlo.nc", "monte_carlo.png", "summary.json"):
        assert (tmp_path / "out" / name).exists()


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"schedule": [[0.0, 0.0]]}, "schedule"),
        ({"controllers": ["pid"]}, "controllers"),
        ({"n": 5, "n_mpc": 6}, "n_mpc"),
        ({"spread": 2.0}, "spread"),
        ({"mpc_options": [8, 2]}, "mpc_options"),
        ({"chunk": 50, "chunk_size": 20}, "chunk"),
        ({"chunk": -1}, "chunk"),
    ],
)
def test_settings_validation(change, name):
    with pytest.raises(InvalidParameterError) as info:
        runner.Settings(**change)
    assert info.value.name == name
    with pytest.raises(ProblemFileError, match=f"monte_carlo_turn.{name}"):
        runner.settings_from_table(change, "x.toml")


def test_resume_continues_the_stored_mpc_runs_and_a_fresh_run_forgets_them(tmp_path, monkeypatch):
    """The runner keeps finished MPC runs in OUT/checkpoints (a DirectoryStore): with resume a
    stored run is not recomputed (its stored numbers come back), without it the store is
    cleared and the run recomputed."""
    import json

    import swimopt.controllers.robustness as rob
    from swimopt._checkpoint import DirectoryStore

    path = tmp_path / "mc.toml"
    text = PROBLEM.replace('controllers = ["integral"]', 'controllers = ["mpc"]')
    path.write_text(text.replace("n = 60", "n = 2"))
    problem = load_problem(path)
    first = rob.draw_sleighs(problem.sleigh, 2, spread=0.2, seed=0)[0]
    row = {
        "index": 0,
        "params": [first.m, first.b, first.c, first.I],
        "peak_abs_tau": 1.0,
        "heading_error_deg": 0.125,
        "speed_error": -0.5,
        "settling_time": 7.0,
    }
    store = DirectoryStore(tmp_path / "out" / "checkpoints")
    store.append(rob.CHECKPOINT_KEY, json.dumps(row))

    def no_rerun(*args, **kw):
        raise AssertionError("recomputed")

    monkeypatch.setattr(rob, "simulate", no_rerun)
    out = runner.run(problem, tmp_path / "out", progress=False, resume=True)
    assert out.summary["mpc"]["heading_error_deg"]["mean"] == 0.125  # the stored run
    assert out.summary["mpc"]["speed_error"]["mean"] == -0.5
    with pytest.raises(AssertionError, match="recomputed"):
        runner.run(problem, tmp_path / "out", progress=False, resume=False)
    assert store.records(rob.CHECKPOINT_KEY) == []  # the fresh run forgot the stored one
