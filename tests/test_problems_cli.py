"""Problem files, their errors, and the command line."""

import json

import pytest
from problem_texts import GOOD

from swimopt import ProblemFileError
from swimopt.app.cli import main
from swimopt.app.problems import load_problem, problem_paths


def test_every_shipped_problem_loads():
    paths = problem_paths()
    assert len(paths) >= 3
    for path in paths:
        p = load_problem(path)
        assert p.name == path.stem


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (("m = 1.0", "m = -1.0"), "sleigh.m"),
        (("m = 1.0", "mass = 1.0"), "sleigh.mass"),
        (("periods = 20", "periods = 2"), "limit_cycle.periods"),
        (("periods = 20", "period = 20"), "limit_cycle.period"),
        (('kind = "limit_cycle"', 'kind = "nope"'), "kind"),
        (("Omega = 1.0", 'Omega = "fast"'), "forcing.Omega"),
        (('description = "test"', 'description = "test"\ncolour = 1'), "colour"),
    ],
)
def test_bad_problem_files_name_file_and_key(tmp_path, edit, key):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*edit))
    with pytest.raises(ProblemFileError) as err:
        load_problem(path)
    assert err.value.key == key
    assert str(path) in str(err.value)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ProblemFileError, match="no such file"):
        load_problem(tmp_path / "absent.toml")
    bad = tmp_path / "broken.toml"
    bad.write_text("name = [")
    with pytest.raises(ProblemFileError, match="invalid TOML"):
        load_problem(bad)


def test_cli_list_and_run(tmp_path, capsys):
    assert main(["list"]) == 0
    assert "fig2_homogeneous" in capsys.readouterr().out
    path = tmp_path / "p.toml"
    path.write_text(GOOD)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["periods"] == 20
    assert (out / "report.md").is_file()
    assert (out / "fig2a_velocity.png").stat().st_size > 1000
    # resume reuses the record instead of recomputing
    before = (out / "result.json").stat().st_mtime_ns
    assert main(["run", str(path), "--out", str(out), "--no-progress", "--resume"]) == 0
    assert (out / "result.json").stat().st_mtime_ns == before


def test_cli_reports_errors_without_traceback(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace("c = 0.5", "c = 0"))
    assert main(["run", str(path), "--no-progress"]) == 2
    assert "sleigh.c" in capsys.readouterr().err


def test_hb_map_problem_writes_grid(tmp_path):
    import numpy as np
    import xarray as xr

    from swimopt import CosineTorque, harmonic_balance
    from swimopt.app.run import run_problem

    problem = load_problem("hb_map_fig2")
    out = run_problem(problem, tmp_path, quick=True, progress=False)
    assert out.summary["converged"] == out.summary["points"]
    ds = xr.open_dataset(tmp_path / "hb_map.nc")
    A, W = float(ds.A[-1]), float(ds.Omega[0])
    lc = harmonic_balance(
        problem.sleigh, CosineTorque(A=A, Omega=W), harmonics=problem.settings.harmonics
    )
    assert np.isclose(float(ds.mean_speed[-1, 0]), lc.mean_speed, rtol=1e-8)
    ds.close()


def test_cli_identify_from_a_marker_csv(tmp_path, capsys):
    import math

    from swimopt.identify import synthetic_marker_track
    from swimopt.sleigh import CosineTorque, SleighParams, simulate

    robot = SleighParams(m=2.0, b=0.08, c=8.0, I=0.03)
    traj = simulate(robot, CosineTorque(A=0.67, Omega=2 * math.pi), 90.0, points_per_period=60)
    track = synthetic_marker_track(
        traj.t, traj.x, traj.y, traj.theta, separation=0.2, noise=1e-3, rng=3
    )
    csv = track.save_csv(tmp_path / "film.csv")
    out = tmp_path / "out"
    code = main(
        [
            "identify",
            str(csv),
            "--A",
            "0.67",
            "--Omega",
            str(2 * math.pi),
            "--periods",
            "40",
            "--drift-tol",
            "0.02",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert abs(summary["surrogate"]["alpha"] - robot.alpha) / robot.alpha < 0.02
    # a bad argument is a named error, not a traceback
    assert main(["identify", str(csv), "--A", "0.67", "--Omega", "-1", "--out", str(out)]) == 2
    assert "Omega" in capsys.readouterr().err
