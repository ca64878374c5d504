"""The comparison metrics, the waypoint schedule, the turn_comparison runner's settings,
and the study (slow)."""

import math

import numpy as np
import pytest

from swimopt.controllers.comparison import turn_metrics, waypoint_schedule
from swimopt.controllers.heading import HeadingSchedule
from swimopt.errors import InvalidParameterError, ProblemFileError


class _FakeTraj:
    """Per-period averages given directly (a trajectory stand-in for the metrics)."""

    def __init__(self, heading_deg, speed, tau, T=1.0):
        n = len(heading_deg)
        self.period = T
        self.tau = np.asarray(tau)
        self._pa = type(
            "PA",
            (),
            {
                "t_start": T * np.arange(n),
                "t_end": T * np.arange(1, n + 1),
                "mean_heading": np.radians(heading_deg),
                "mean_speed": np.asarray(speed),
            },
        )()

    def period_averages(self):
        return self._pa


def test_turn_metrics_on_a_known_response():
    # switch at t = 10 to 90 deg; period means 0 ... then 45, 95, 91, 90 ...
    h = [0.0] * 10 + [45.0, 95.0, 91.0] + [90.0] * 10
    v = [0.2] * 23
    v[11] = 0.1
    traj = _FakeTraj(h, v, tau=[0.5, -1.2, 0.8])
    sch = HeadingSchedule.from_degrees([(0.0, 0.0), (10.0, 90.0)])
    m = turn_metrics(traj, sch, v_ref=0.2, tau_max=1.0, skip_periods=0)
    # the last window outside 2 deg ends at t = 12 (95 deg), the first one inside for good
    # at t = 13 (91 deg): settled 3 after the switch (swimopt.metrics.settling_time)
    assert m.settling_time_max == pytest.approx(3.0)
    assert m.overshoot_max == pytest.approx(5.0 / 90.0)
    assert m.speed_error_max == pytest.approx(0.1)
    assert m.speed_error_rms == pytest.approx(math.sqrt(0.01 / 23))
    assert m.peak_abs_tau == pytest.approx(1.2)
    assert m.torque_violation == pytest.approx(0.2)
    assert m.lead_time_max == 0.0


def test_turn_metrics_never_settling_is_inf():
    traj = _FakeTraj([0.0] * 5 + [30.0] * 5, [0.2] * 10, tau=[0.1])
    sch = HeadingSchedule.from_degrees([(0.0, 0.0), (5.0, 90.0)])
    assert math.isinf(turn_metrics(traj, sch, v_ref=0.2).settling_time_max)


def test_waypoint_schedule():
    sch, switches = waypoint_schedule([(0, 0), (4, 0), (4, 3), (0, 0)], 0.5, t_first=10.0)
    assert np.allclose(switches, [10 + 8, 10 + 8 + 6])
    assert np.allclose(np.degrees(sch.headings), [0.0, 90.0, 180 + math.degrees(math.atan2(3, 4))])
    with pytest.raises(InvalidParameterError) as info:
        waypoint_schedule([(0, 0), (1, 1)], 0.2)
    assert info.value.name == "waypoints"
    with pytest.raises(InvalidParameterError):
        waypoint_schedule([(0, 0), (0, 0), (1, 1)], 0.2)


def test_runner_settings_errors():
    from swimopt.app.runners.turn_comparison import settings_from_table

    s = settings_from_table({"v_ref": 0.2, "limits": [0, 1.1]}, "x.toml")
    assert s.limits == (0.0, 1.1)
    for table, key in [
        ({"bogus": 1}, "turn_comparison.bogus"),
        ({"limits": [0.5]}, "turn_comparison.limits"),
        ({"controllers": ["pid"]}, "turn_comparison.controllers"),
        ({"band_deg": 0.0}, "turn_comparison.band_deg"),
        ({"mpc_horizon_periods": 2}, "turn_comparison.mpc_horizon_periods"),  # now [mpc]
        ({"v_ref": -1.0}, "turn_comparison.v_ref"),
        ({"schedule": [[5.0, 0.0]]}, "turn_comparison.times[0]"),
    ]:
        with pytest.raises(ProblemFileError) as info:
            settings_from_table(table, "x.toml")
        assert info.value.key == key, table


def test_problem_file_loads():
    from pathlib import Path

    from swimopt.app.problems import load_problem

    p = load_problem(Path(__file__).parents[2] / "problems" / "turn_comparison.toml")
    assert p.kind == "turn_comparison"
    assert p.settings.schedule.times[-1] == 100.0
    assert p.settings.schedule.final == pytest.approx(math.pi / 2, abs=1e-15)
    assert p.slip.A_y == 0.03


@pytest.mark.slow
def test_runner_quick(tmp_path):
    from pathlib import Path

    from swimopt.app.problems import load_problem
    from swimopt.app.runners.turn_comparison import run

    p = load_problem(Path(__file__).parents[2] / "problems" / "turn_comparison.toml")
    out = run(p, tmp_path, quick=True, progress=False)
    for c in out.comparisons:
        if "speed" in c.quantity:
            assert abs(c.swimopt - 0.2) < 0.002, c
        else:
            assert abs(c.swimopt - 90.0) < 2.0, c
    mpc_rows = [r for r in out.summary["rows"] if r["controller"] == "mpc"]
    for r in mpc_rows:
        assert r["torque_violation"] == 0.0
    assert all(Path(f).exists() for f in out.figures.values())


@pytest.mark.slow
def test_study_quick(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[2] / "studies" / "mpc_vs_integral.py"
    spec = importlib.util.spec_from_file_location("mpc_vs_integral", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.main(quick=True, out_dir=tmp_path)
    rows = {(r["limit"], r["controller"]): r for r in res["rows"]}
    limited_mpc = rows[("1.1 A", "mpc")]
    assert limited_mpc["torque_violation"] == 0.0
    assert limited_mpc["peak_abs_tau"] <= res["tau_max_binding"]
    # both controllers complete the turn (the high-gain integral ablation need not)
    for r in res["rows"]:
        if r["controller"] in ("integral", "mpc", "mpc (no preview)"):
            assert math.isfinite(r["settling_time_max"]), r["controller"]
    # with the binding limit MPC settles faster than the integral law
    assert (
        rows[("1.1 A", "mpc")]["settling_time_max"]
        < rows[("1.1 A", "integral")]["settling_time_max"]
    )
    assert (tmp_path / "report.md").exists()
    assert (tmp_path / "metrics.csv").exists()


def test_turn_metrics_is_a_dataclass_with_the_former_dict():
    """turn_metrics returns TurnMetrics (one SwitchMetrics per switch); its to_dict is the
    former dict, and metrics["key"] still reads, deprecated, for one round."""
    from swimopt.controllers.comparison import SwitchMetrics, TurnMetrics

    h = [0.0] * 10 + [45.0, 95.0, 91.0] + [90.0] * 10
    traj = _FakeTraj(h, [0.2] * 23, tau=[0.5, -1.2, 0.8])
    sch = HeadingSchedule.from_degrees([(0.0, 0.0), (10.0, 90.0)])
    m = turn_metrics(traj, sch, v_ref=0.2, skip_periods=0, step_times=[1e-3, 3e-3])
    assert isinstance(m, TurnMetrics) and isinstance(m.turns[0], SwitchMetrics)
    assert m.turns[0].to_deg == pytest.approx(90.0) and m.step_time_median_ms == pytest.approx(2.0)
    d = m.to_dict()
    assert d["turns"][0]["settling_time"] == m.turns[0].settling_time == pytest.approx(3.0)
    assert (
        "step_time_p95_ms" in d
        and "step_time_p95_ms" not in turn_metrics(traj, sch, v_ref=0.2).to_dict()
    )
    with pytest.warns(DeprecationWarning, match=r"\.settling_time_max"):
        assert m["settling_time_max"] == m.settling_time_max
