"""The integral-gain design on the averaged heading model, design_turn, and TorqueLimit.

References: closed-loop CVODES simulations of the full sleigh (turn rate under a torque
bias, overshoot and settling of the designed law), the unwrapped controller's run.
"""

import math

import numpy as np
import pytest

from swimopt.controllers.design import (
    TurnDesign,
    averaged_heading_damping,
    averaged_heading_loop,
    design_turn,
    integral_gain,
)
from swimopt.controllers.heading import IntegralHeading
from swimopt.controllers.mpc import MPCController
from swimopt.controllers.saturation import TorqueLimit
from swimopt.errors import InfeasibleTargetError, InvalidParameterError
from swimopt.sleigh import simulate
from swimopt.torque import CosineTorque, TorqueCommand


def _heading_metrics(traj, target_deg, t_turn, band_deg=2.0):
    pa = traj.period_averages()
    h = np.degrees(pa.mean_heading)
    after = pa.t_start >= t_turn - 1e-9
    bad = np.nonzero(after & (np.abs(h - target_deg) > band_deg))[0]
    settle = (pa.t_end[bad[-1]] if bad.size else t_turn) - t_turn
    return (h[after].max() - target_deg) / target_deg, settle


def test_turn_rate_under_a_torque_bias_matches_the_averaged_model(fig3):
    # a small constant bias on the speed-tracking torque turns the mean heading at tau_0/D
    A, tau0 = fig3["A"], 0.003

    class Biased:
        Omega, sample_time = 1.0, 2 * math.pi / 8

        def reset(self):
            pass

        def command(self, state):
            return TorqueCommand(A, 1.0, tau0 if state.t >= 60.0 else 0.0)

    traj = simulate(fig3["params"], Biased(), 200.0, slip=fig3["slip"])
    pa = traj.period_averages()
    late = pa.t_start > 150.0
    rate = np.polyfit(pa.t_start[late], pa.mean_heading[late], 1)[0]
    D = averaged_heading_damping(fig3["lc"])
    # first-order averaging: within 5% (measured 4%)
    assert rate == pytest.approx(tau0 / D, rel=0.05)
    # the obvious m b u_c alone would be 37% off
    assert abs(rate - tau0 / (fig3["params"].mb * fig3["lc"].u_c)) > 0.2 * rate


@pytest.mark.parametrize(("criterion", "pm"), [("phase_margin", 60.0), ("settling", 60.0)])
def test_designed_gain_predicts_the_closed_loop(fig3, criterion, pm):
    design = integral_gain(fig3["lc"], criterion=criterion, phase_margin=pm)
    if criterion == "phase_margin":
        assert design.phase_margin_deg == pytest.approx(pm, abs=0.05)
    assert design.spectral_radius < 1
    ctrl = IntegralHeading(
        CosineTorque(A=fig3["A"], Omega=1.0), K_I=design.K_I, schedule=fig3["schedule"]
    )
    traj = simulate(fig3["params"], ctrl, 200.0, slip=fig3["slip"], points_per_period=32)
    overshoot, settle = _heading_metrics(traj, 90.0, fig3["t_turn"])
    # the averaged linear model against the nonlinear closed loop: overshoot within 2
    # points, settling (measured on whole periods) within 2 periods
    assert overshoot == pytest.approx(design.predicted_overshoot, abs=0.02)
    assert settle == pytest.approx(design.predicted_settling_time, abs=2 * fig3["T"])


def test_loop_is_python_control_discrete(fig3):
    import control

    L, G = averaged_heading_loop(fig3["lc"], 0.002, samples_per_period=16)
    assert L.dt == pytest.approx(2 * math.pi / 16)
    # the plant has a pole at z = 1 (the heading integrates the turn rate)
    assert np.min(np.abs(control.poles(G) - 1.0)) < 1e-9
    # the window at DC: gain K_I T (the integral of a constant error over one period)
    z = 1.0 + 1e-7  # next to the pole of G, the ratio is the window's gain
    assert float(np.real(L(z) / G(z))) == pytest.approx(0.002 * 2 * math.pi, rel=1e-5)


def test_design_turn_returns_ready_controllers(fig3):
    p, sl, sch, A = fig3["params"], fig3["slip"], fig3["schedule"], fig3["A"]
    turn = design_turn(p, 0.2, sch, Omega=1.0, slip=sl)
    assert isinstance(turn, TurnDesign) and turn.method == "integral"
    c = turn.controller
    assert isinstance(c, IntegralHeading)
    assert c.A == pytest.approx(A, rel=1e-9) and turn.A == c.A
    assert c.K_I == turn.gain.K_I == turn.K_I
    assert not hasattr(c, "design") and not hasattr(c, "limit_cycle")  # nothing attached
    with pytest.raises(AttributeError):
        turn.controller = None  # frozen
    c = design_turn(p, 0.2, sch, Omega=1.0, slip=sl, tau_max=1.1 * A).controller
    assert isinstance(c, TorqueLimit)
    assert c.tau_max == pytest.approx(1.1 * A)
    turn = design_turn(
        p, 0.2, sch, Omega=1.0, slip=sl, method="mpc", tau_max=1.1 * A, horizon_periods=3
    )
    assert turn.gain is None and turn.K_I is None
    assert turn.A == pytest.approx(A, rel=1e-9)
    m = turn.controller
    assert isinstance(m, MPCController)
    assert m.horizon_periods == 3
    assert m.sample_time * 8 == pytest.approx(2 * math.pi)


def test_design_turn_errors(fig3):
    p, sl, sch, A = fig3["params"], fig3["slip"], fig3["schedule"], fig3["A"]
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, 0.2, sch, Omega=1.0, method="pid")
    assert info.value.name == "method"
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, 0.2, sch, Omega=1.0, slip=sl, tau_max=0.9 * A)
    assert info.value.name == "tau_max"
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, 0.2, sch, Omega=1.0, horizon_periods=3)
    assert info.value.name == "mpc_options"
    with pytest.raises(InfeasibleTargetError):
        design_turn(p, 5.0, sch, Omega=1.0)
    with pytest.raises(InvalidParameterError) as info:
        design_turn(p, -0.2, sch, Omega=1.0)
    assert info.value.name == "v_ref"
    with pytest.raises(InvalidParameterError) as info:
        integral_gain(fig3["lc"], criterion="fast")
    assert info.value.name == "criterion"
    with pytest.raises(InvalidParameterError) as info:
        integral_gain(fig3["lc"], phase_margin=95.0)
    assert info.value.name == "phase_margin"
    with pytest.raises(InvalidParameterError) as info:
        integral_gain("cycle")
    assert info.value.name == "limit_cycle"


def test_torque_limit_clips_and_is_transparent_below_the_limit(fig3):
    A = fig3["A"]
    law = IntegralHeading(CosineTorque(A=A, Omega=1.0), K_I=0.01, schedule=fig3["schedule"])
    free = simulate(fig3["params"], law, 90.0, slip=fig3["slip"], points_per_period=128)
    loose = TorqueLimit(
        IntegralHeading(CosineTorque(A=A, Omega=1.0), K_I=0.01, schedule=fig3["schedule"]), 10 * A
    )
    same = simulate(fig3["params"], loose, 90.0, slip=fig3["slip"], points_per_period=128)
    n = min(same.t.size, free.t.size)  # same grid; the runs may end one sample apart
    assert np.allclose(same.t[:n], free.t[:n])
    # identical law; only the integrator restarts differ (rtol 1e-10 over 90 time units)
    assert np.max(np.abs(same.theta[:n] - free.theta[:n])) < 1e-6
    tau_max = 1.02 * A
    tight = TorqueLimit(
        IntegralHeading(CosineTorque(A=A, Omega=1.0), K_I=0.01, schedule=fig3["schedule"]), tau_max
    )
    clipped = simulate(fig3["params"], tight, 90.0, slip=fig3["slip"], points_per_period=128)
    assert np.max(np.abs(free.tau)) > tau_max
    assert np.max(np.abs(clipped.tau)) <= tau_max
    assert tight.clipped_steps > 0
    assert tight.K_I == 0.01  # settings read through


def test_torque_limit_errors(fig3):
    from swimopt.controllers.open_loop import OpenLoop

    with pytest.raises(InvalidParameterError) as info:
        TorqueLimit(OpenLoop(A=1.0, Omega=1.0), 2.0)
    assert info.value.name == "controller.sample_time"
    with pytest.raises(InvalidParameterError) as info:
        TorqueLimit(IntegralHeading(CosineTorque(A=1.0, Omega=1.0), K_I=0.0), 0.0)
    assert info.value.name == "tau_max"
    with pytest.raises(InvalidParameterError) as info:
        TorqueLimit("law", 1.0)
    assert info.value.name == "controller"


def test_design_result_outputs(fig3, tmp_path):
    import json

    import matplotlib

    matplotlib.use("Agg")
    d = integral_gain(fig3["lc"], criterion="phase_margin", phase_margin=50.0)
    data = d.to_dict()
    assert data["K_I"] == d.K_I and data["criterion"] == "phase_margin"
    json.dumps(data)
    fig = d.plot()
    assert fig.axes
    d.save(tmp_path)
    assert json.loads((tmp_path / "integral_gain.json").read_text())["K_I"] == d.K_I
    # a lower margin is a higher gain
    assert d.K_I > integral_gain(fig3["lc"], criterion="phase_margin", phase_margin=60.0).K_I
