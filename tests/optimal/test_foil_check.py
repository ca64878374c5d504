"""Do the surrogate's optima carry over to the panel-method foil? Each improvement is measured
against the foil's own baseline run (the cosine of the identification; the integral law on
the same foil and limit), never against the optimizer's numbers. Slow: minutes of foil."""

import math

import numpy as np
import pytest

from swimopt.controllers import HeadingSchedule, IntegralHeading
from swimopt.controllers.design import design_turn
from swimopt.controllers.saturation import TorqueLimit
from swimopt.foil.free_swimming import default_swimmer, simulate_free
from swimopt.optimal import optimize_gait
from swimopt.optimal.turn import optimal_turn
from swimopt.optimal.turn_tracking import settling_time, tracked_turn
from swimopt.pipeline import identify_foil
from swimopt.steering import identify_steering, steering_integral_gain
from swimopt.torque import CosineTorque

pytestmark = pytest.mark.slow

A, OMEGA = 8.1, 2 * math.pi  # problems/gait_max_speed.toml foil_A, 1 Hz
T = 2 * math.pi / OMEGA
PERIODS = 14


@pytest.fixture(scope="module")
def foil():
    swimmer = default_swimmer()
    ident = identify_foil(swimmer, CosineTorque(A=A, Omega=OMEGA), periods=PERIODS)
    return swimmer, ident


def _foil_gain(swimmer, ident, gait) -> float:
    run = simulate_free(swimmer, gait.controller(32), PERIODS * T)
    return run.mean_speed(1) / ident.foil_mean_speed - 1


def test_anchored_max_speed_gait_carries_over(foil):
    swimmer, ident = foil
    g = optimize_gait(ident.params, Omega=OMEGA, tau_max=A, slip=ident.fit.slip, anchor_phase=True)
    assert g.peak_torque <= A * (1 + 1e-9)
    gain = _foil_gain(swimmer, ident, g)
    # measured: predicted +45.1 %, foil +42.0 % (93 %); the aim is half the prediction
    assert gain > 0
    assert gain >= 0.5 * g.gain


def test_free_phase_gain_is_an_artifact_of_the_prescribed_slip(foil):
    """One harmonic of free phase is a shifted cosine: the surrogate predicts a gain from
    the shift against its prescribed slip, the foil (indifferent to a time shift once
    converged) shows none (measured +37.8 % predicted, +0.3 % on the foil)."""
    swimmer, ident = foil
    g = optimize_gait(ident.params, Omega=OMEGA, tau_max=A, slip=ident.fit.slip,
                      control="fourier", harmonics=1)  # fmt: skip
    assert g.gain > 0.2
    assert abs(_foil_gain(swimmer, ident, g)) < 0.03


def test_closed_loop_optimal_turn_settles_faster_on_the_foil(foil):
    swimmer, ident = foil
    P, slip = ident.params, ident.fit.slip
    turn = optimal_turn(
        P, OMEGA, angle=math.pi / 2, v_ref=0.8 * ident.sleigh_mean_speed, tau_max=A, slip=slip
    )
    steering = identify_steering(swimmer, CosineTorque(A=turn.A_c, Omega=OMEGA), offset=0.5,
                                 t_on=8 * T, t_final=14 * T)  # fmt: skip
    t0, tf = 10 * T, 30 * T
    sched = HeadingSchedule(times=(0.0, t0), headings=(0.0, math.pi / 2))
    lc = design_turn(P, turn.v_ref, sched, Omega=OMEGA, slip=slip, samples_per_period=16)
    K_I = steering_integral_gain(steering, lc.limit_cycle, samples_per_period=16,
                                 criterion="settling").K_I  # fmt: skip
    integral = TorqueLimit(IntegralHeading(lc.limit_cycle.torque, K_I=K_I, schedule=sched,
                                           samples_per_period=16), A, subdivisions=2)  # fmt: skip
    tracked = tracked_turn(turn, t_start=t0, t_final=tf, K_I=K_I)
    settle = {}
    for name, law in {"integral": integral, "tracked": tracked}.items():
        run = simulate_free(swimmer, law, tf)
        assert float(np.max(np.abs(run.tau))) <= A * (1 + 1e-9)
        settle[name] = settling_time(run.t, run.theta, samples_per_period=run.steps_per_period,
                                     t_switch=t0, target=math.pi / 2)  # fmt: skip
    # measured: 13.19 s for the integral law, 10.84 s closed loop around the plan
    assert math.isfinite(settle["integral"])
    assert settle["tracked"] < settle["integral"]
