"""The ``identify`` kind and its problem file (part of ``swimopt reproduce``)."""

from pathlib import Path

import pytest

from swimopt.app.problems import load_problem
from swimopt.app.runners import identify as runner
from swimopt.errors import ProblemFileError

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
        ({"periods": 5}, "identify.periods"),
        ({"tolerance": 1}, "identify.tolerance"),
    ],
)
def test_bad_settings_are_named(table, key):
    with pytest.raises(ProblemFileError) as err:
        runner.settings_from_table(table, "x.toml")
    assert err.value.key == key
