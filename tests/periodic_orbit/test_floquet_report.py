"""The Floquet report and the kind ``floquet``: produced from the problem file by the
CLI, readable Markdown whose figures exist, paper values, settings validation."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from swimopt.app.problems import load_problem
from swimopt.app.runners import floquet as runner
from swimopt.errors import InvalidParameterError, ProblemFileError

PROBLEM = Path(__file__).resolve().parents[2] / "problems" / "floquet_fig2.toml"


@pytest.fixture(scope="module")
def cli_report(tmp_path_factory):
    from swimopt.app.cli import main

    out = tmp_path_factory.mktemp("floquet_report")
    assert (
        main(["report", "floquet", str(PROBLEM), "--out", str(out), "--quick", "--no-progress"])
        == 0
    )
    return out


def test_report_from_cli_is_complete(cli_report):
    text = (cli_report / "report.md").read_text()
    for section in (
        "## The periodic orbit",
        "## Floquet multipliers",
        "## Stability map",
        "## Mesh refinement",
        "## Cross-check of the multipliers",
        "## Continuation and bifurcations",
    ):
        assert section in text
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert set(images) == {
        "orbit.png",
        "multipliers.png",
        "stability_map.png",
        "refinement.png",
        "bifurcations.png",
    }
    # the slip's pitchfork, against AUTO-07p's refined A = 0.031828404045 (tests/data/auto07p)
    (bp,) = re.findall(r"BP at A = ([0-9.]+) \(symmetry-breaking", text)
    assert abs(float(bp) - 0.031828404045) < 1e-9
    for name in images:
        assert (cli_report / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (cli_report / "stability_map.nc").exists()
    # the map's checkpoint lived in the store (checkpoints/) while it ran: gone when done
    assert not (cli_report / "checkpoints" / "stability_map.npz").exists()
    assert not list(cli_report.glob("*.npz"))


def test_report_numbers(cli_report):
    s = json.loads((cli_report / "summary.json").read_text())
    # long-simulation values of the Fig. 2 orbits (CVODES, verified)
    assert abs(s["u_c"] - 0.2532158) < 1e-7
    assert abs(s["u_c_slip"] - 0.2543917) < 1e-7
    assert s["is_stable"] and s["crosscheck_max_cvodes"] < 1e-6
    assert s["crosscheck_max_scipy"] < 1e-6
    assert abs(s["refinement_slopes"]["legendre"]["state_slope"] - 4) < 0.3
    assert abs(s["refinement_slopes"]["radau"]["state_slope"] - 3) < 0.3
    assert s["hb_errors"]["5"] < 1e-6
    assert s["trivial_multiplier_error"] < 1e-9
    assert s["map"]["converged"] == s["map"]["points"]


def test_runner_and_comparisons(tmp_path):
    problem = load_problem(PROBLEM)
    assert problem.kind == runner.KIND and isinstance(problem.settings, runner.Settings)
    out = runner.run(problem, tmp_path, quick=True, progress=False)
    assert {c.paper for c in out.comparisons} == {0.2533, 0.2545}
    for c in out.comparisons:
        assert c.rel_error < 1e-3
    assert all(Path(p).exists() for p in out.figures.values())
    assert "Stability map" in out.markdown and out.summary["is_stable"]


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ({"grid": 1}, "floquet.grid"),
        ({"colour": "red"}, "floquet.colour"),
        ({"A_range": [1.0]}, "floquet.A_range"),
        ({"Omega_range": [0.0, 1.0]}, "floquet.Omega_range"),
        ({"A_range": [2.0, 1.0]}, "floquet.A_range"),
        ({"scheme": "gauss"}, "floquet.scheme"),
        ({"refinement_intervals": [16, 8]}, "floquet.refinement_intervals"),
        ({"hb_harmonics": []}, "floquet.hb_harmonics"),
        ({"map_slip": 1}, "floquet.map_slip"),
        ({"crosscheck_sets": 1}, "floquet.crosscheck_sets"),
    ],
)
def test_settings_errors_name_the_key(table, key):
    with pytest.raises(ProblemFileError) as err:
        runner.settings_from_table(table, "x.toml")
    assert err.value.key == key


def test_quick_is_a_settings_transform():
    s = runner.settings_from_table({}, "x.toml")
    q = runner.FloquetRunner().quick(s)
    assert (q.grid, q.refinement_intervals, q.crosscheck_sets) == (12, (8, 16, 32, 64), 4)
    assert q.continuation_points == 80 and q.intervals == s.intervals
    # never larger than the full run
    small = runner.settings_from_table({"grid": 5, "crosscheck_sets": 3}, "x.toml")
    assert (runner.FloquetRunner().quick(small).grid, small.crosscheck_sets) == (5, 3)
    with pytest.raises(ProblemFileError) as err:  # no quick_* keys: the transform decides
        runner.settings_from_table({"quick_grid": 12}, "x.toml")
    assert err.value.key == "floquet.quick_grid"


def test_defaults_and_bad_problem(tmp_path):
    s = runner.settings_from_table({}, "x.toml")
    assert s.A_range == (0.1, 5.0) and s.grid == 50
    from swimopt.app.reports.floquet import write_floquet_report

    problem = load_problem(PROBLEM)

    class NoForcing:
        name, sleigh, forcing, slip, settings = "x", problem.sleigh, None, None, None

    with pytest.raises(InvalidParameterError) as err:
        write_floquet_report(NoForcing(), tmp_path)
    assert err.value.name == "problem"
    with pytest.raises(InvalidParameterError) as err:
        write_floquet_report(problem, tmp_path, quick="yes")
    assert err.value.name == "quick"
