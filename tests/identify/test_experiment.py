"""The marker pipeline end to end on synthetic films, and the ``swimopt identify`` report."""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from swimopt.app.reports.identify import write_identify_report
from swimopt.identify import fit_limit_cycle, identify_from_markers, synthetic_marker_track
from swimopt.sleigh import CosineTorque, SleighParams, simulate

ROBOT = SleighParams(m=2.0, b=0.08, c=8.0, I=0.03)
TORQUE = CosineTorque(A=0.67, Omega=2 * math.pi)


@pytest.fixture(scope="module")
def filmed():
    traj = simulate(ROBOT, TORQUE, 105.0, points_per_period=60)  # 60 fps
    ref = fit_limit_cycle(
        traj.t[-60 * 4 - 1 :],
        traj.u_x[-60 * 4 - 1 :],
        traj.omega[-60 * 4 - 1 :],
        TORQUE.Omega,
        periods=4,
    )
    return traj, ref


def test_noisy_film_recovers_harmonics_and_speed(filmed, tmp_path):
    traj, ref = filmed
    track = synthetic_marker_track(
        traj.t, traj.x, traj.y, traj.theta, separation=0.2, noise=1e-3, rng=11
    )
    res = identify_from_markers(track, TORQUE.A, TORQUE.Omega, periods=60)
    lc = res.limit_cycle
    assert lc.stats["drift"] < 0.01 or lc.stats["drift"] < 3 * lc.stats["drift_stderr"]
    z, zr = lc.coefficients, ref.coefficients
    assert z[0] == pytest.approx(zr[0], rel=5e-3)
    assert np.hypot(*(z[3:5] - zr[3:5])) < 5e-3 * np.hypot(*zr[3:5])
    assert np.hypot(*(z[1:3] - zr[1:3])) < 0.06 * np.hypot(*zr[1:3])
    # independent reference: the original sleigh's simulated mean speed (18)
    v_ref = traj.mean_speed(4)
    assert res.surrogate_mean_speed == pytest.approx(v_ref, rel=1e-2)
    assert res.measured_mean_speed == pytest.approx(v_ref, rel=1e-2)
    res.save(tmp_path)
    assert (tmp_path / "identification.json").is_file() and res.plot().axes


def test_report(filmed, tmp_path):
    traj, _ = filmed
    track = synthetic_marker_track(
        traj.t, traj.x, traj.y, traj.theta, separation=0.2, noise=1e-3, rng=5
    )
    csv = track.save_csv(tmp_path / "film.csv")
    report = write_identify_report(csv, TORQUE.A, TORQUE.Omega, tmp_path / "out", periods=50)
    text = report.read_text()
    assert "Surrogate sleigh" in text and "| m | b | c | alpha" in text
    for name in (
        "fig7_velocity.png",
        "fit_time.png",
        "surrogate_cycle.png",
        "summary.json",
        "surrogate.json",
        "body_velocities.csv",
    ):
        assert (tmp_path / "out" / name).is_file(), name
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "optimal"
    assert summary["surrogate"]["alpha"] == pytest.approx(ROBOT.alpha, rel=2e-2)


def test_report_on_a_transient_record_is_refused(tmp_path):
    from swimopt.errors import ConvergenceError

    slow = SleighParams(m=1.0, b=1.0, c=0.1, alpha=2.0)  # c/m = 0.1: a long transient
    tq = CosineTorque(A=1.0, Omega=1.0)
    traj = simulate(slow, tq, 5 * tq.period, points_per_period=64)
    track = synthetic_marker_track(traj.t, traj.x, traj.y, traj.theta, separation=0.5)
    csv = track.save_csv(tmp_path / "short.csv")
    with pytest.raises(ConvergenceError) as err:
        write_identify_report(csv, tq.A, tq.Omega, tmp_path / "o", periods=3)
    assert err.value.status == "not_converged"


@pytest.mark.slow
def test_study_quick(tmp_path):
    path = Path(__file__).resolve().parents[2] / "studies" / "synthetic_experiment.py"
    spec = importlib.util.spec_from_file_location("synthetic_experiment", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.main(quick=True, out=tmp_path, progress=False)
    assert res["harmonics_within_2pct"] and res["mean_speed_within_1pct"]
    assert (tmp_path / "report" / "report.md").is_file()
