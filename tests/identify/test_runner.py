"""The ``identify`` kind and its problem file (part of ``swimopt reproduce``)."""

from pathlib import Path

import pytest

from swimopt.app.problems import load_problem
from swimopt.app.runners import identify as runner
from swimopt.errors import ProblemFileError
from swimopt.identify import FromRestSettings, IdentifySettings

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "identify_paper_example.toml"


def test_paper_example_problem_reproduces_printed_parameters(tmp_path):
    problem = load_problem(PROBLEM)
    assert problem.reproduce and problem.kind == "identify"
    out = runner.run(problem, tmp_path, quick=True, progress=False)
    rows = {c.quantity.rsplit(" ", 1)[-1]: c for c in out.comparisons if "(39)" in c.quantity}
    assert set(rows) == {"m", "b", "c", "alpha"}
    assert rows["b"].rel_error < 5e-3 and rows["alpha"].rel_error < 5e-3
    assert rows["m"].rel_error < 2e-2 and rows["c"].rel_error < 2e-2
    assert out.summary["second_solver_difference"] < 1e-6
    assert out.summary["I_implied"] < 0
    # the surrogate's converged orbit has the printed mean u_x to 0.5 %
    assert out.summary["surrogate_mean_u_x_simulation"] == pytest.approx(0.434879, rel=5e-3)
    for fig in out.figures.values():
        assert fig.is_file()
    assert (tmp_path / "summary.json").is_file() and out.markdown


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ({"weights": "best"}, "identify.weights"),
        ({"weights": [1.0, -1.0]}, "identify.weights"),
        ({"max_residual": 0.0}, "identify.max_residual"),
        ({"periods": 400}, "identify.periods"),  # moved to [simulation]
        ({"tolerance": 1}, "identify.tolerance"),
    ],
)
def test_bad_settings_are_named(table, key):
    with pytest.raises(ProblemFileError) as err:
        runner.settings_from_table(table, "x.toml")
    assert err.value.key == key


def test_the_tables_are_the_library_settings_and_quick_shortens_the_simulation(tmp_path):
    problem = load_problem(PROBLEM)
    assert problem.settings == IdentifySettings(weights="paper")
    assert problem.tables["simulation"] == FromRestSettings(periods=400)
    quick = runner.IdentifyRunner().quick_tables(problem.tables)
    assert quick["simulation"].periods == 250
    text = PROBLEM.read_text()
    path = tmp_path / "p.toml"
    path.write_text(text.replace("periods = 400", "periods = 5"))
    with pytest.raises(ProblemFileError) as err:
        load_problem(path)
    assert err.value.key == "simulation.periods"
    # without a [simulation] table the surrogate is identified but not simulated
    path.write_text(text.split("[simulation]")[0])
    out = runner.run(load_problem(path), tmp_path / "out", quick=True, progress=False)
    assert "surrogate_mean_u_x_simulation" not in out.summary and not out.figures
    assert out.summary["b"] == pytest.approx(0.0959, rel=5e-3)  # the printed b
