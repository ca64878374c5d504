"""The integral heading law (19)-(20) in closed loop: the Fig. 3 maneuver."""

import math

import numpy as np
import pytest

from swimopt import InvalidParameterError
from swimopt.controllers import HeadingSchedule, IntegralHeading, OpenLoop, PlantState
from swimopt.periodic.tracking import amplitude_for_speed
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)


def test_fig3_maneuver_settles_on_target():
    lc = amplitude_for_speed(P, 0.2, slip=SLIP, Omega=1.0)
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (150.0, 90.0)])
    ctrl = IntegralHeading(CosineTorque(A=lc.torque.A, Omega=1.0), K_I=0.0016, schedule=schedule)
    traj = simulate(P, ctrl, 450.0, slip=SLIP)
    pa = traj.period_averages()
    tail = pa.t_end > 450.0 - 5 * traj.period
    assert abs(np.degrees(pa.mean_heading[tail]).mean() - 90.0) < 1.0
    assert abs(pa.mean_speed[tail].mean() - 0.2) / 0.2 < 0.01
    # before the turn the heading was held at 0
    before = (pa.t_end > 120) & (pa.t_end < 150)
    assert np.all(np.abs(np.degrees(pa.mean_heading[before])) < 1.0)
    # the feedback torque stays much smaller than A, as the paper notes
    assert np.max(np.abs(traj.tau_feedback)) < 0.2 * lc.torque.A


def test_window_integral_is_exact_for_a_periodic_signal():
    ctrl = IntegralHeading(CosineTorque(A=0.0, Omega=2.0), K_I=1.0, samples_per_period=16)
    ctrl.reset()
    for k in range(40):
        t = k * ctrl.sample_time
        cmd = ctrl.command(PlantState(t, 0, 0, 0, 0, 0.3 + 0.5 * math.sin(2.0 * t)))
    # integral over one period of 0.3 + 0.5 sin = 0.3 T
    assert cmd.offset == pytest.approx(-0.3 * ctrl.period, rel=1e-12)


def test_schedule_lookup_and_validation():
    s = HeadingSchedule.from_degrees([(0, 0), (10, 90), (20, -45)])
    assert np.allclose(s([0, 9.99, 10, 25]), np.radians([0, 0, 90, -45]))
    with pytest.raises(InvalidParameterError, match="times"):
        HeadingSchedule(times=(0.0, 5.0, 5.0), headings=(0.0, 1.0, 2.0))
    with pytest.raises(InvalidParameterError, match=r"times\[0\]"):
        HeadingSchedule(times=(1.0,), headings=(0.0,))
    with pytest.raises(InvalidParameterError, match="headings"):
        HeadingSchedule(times=(0.0, 1.0), headings=(0.0,))
    with pytest.raises(InvalidParameterError, match=r"headings\[0\]"):
        HeadingSchedule(times=(0.0,), headings=(math.nan,))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"K_I": -1.0}, "K_I"),
        ({"K_I": math.nan}, "K_I"),
        ({"torque": 1.0}, "torque"),
        ({"samples_per_period": 2}, "samples_per_period"),
        ({"samples_per_period": 8.5}, "samples_per_period"),
    ],
)
def test_integral_heading_rejects_bad_settings(kwargs, name):
    base = {"torque": CosineTorque(A=1.0, Omega=1.0), "K_I": 0.01}
    with pytest.raises(InvalidParameterError, match=name):
        IntegralHeading(**(base | kwargs))


def test_integral_heading_takes_the_forcing_as_a_cosine_torque():
    law = IntegralHeading(CosineTorque(A=0.7, Omega=2.0), K_I=0.01)
    assert (law.A, law.Omega, law.torque) == (0.7, 2.0, CosineTorque(A=0.7, Omega=2.0))
    with pytest.raises(TypeError):  # separate floats are no longer accepted
        IntegralHeading(A=1.0, Omega=1.0, K_I=0.01)


def test_open_loop_validation():
    with pytest.raises(InvalidParameterError, match="Omega"):
        OpenLoop(A=1.0, Omega=-1.0)


def test_batch_and_scalar_paths_command_the_same_torques():
    """One law (19): the batch simulator's vectorized step (IntegralFeedback.held_torque,
    the call of simulate_batch's march) and IntegralHeading.command give the same held
    torques to 1e-12 on the same samples, through a heading switch and for several gains;
    and on a heading ramp both match the closed form of the window integral (the
    trapezoid is exact on a linear integrand)."""
    from swimopt.sleigh import IntegralFeedback

    N, Omega = 16, 1.3
    T = 2 * math.pi / Omega
    gains = np.array([0.0, 0.3, 1.7, 4.0])
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (3.3 * T, 60.0), (7.0 * T, -20.0)])
    law = IntegralFeedback(
        K_I=gains, times=schedule.times, headings=schedule.headings, samples_per_period=N
    )
    scalars = [
        IntegralHeading(
            CosineTorque(A=0.5, Omega=Omega), K_I=k, schedule=schedule, samples_per_period=N
        )
        for k in gains
    ]
    window = law.window(gains.size, T / N)
    rng = np.random.default_rng(7)
    theta = np.cumsum(rng.normal(scale=0.05, size=(12 * N, gains.size)), axis=0)
    worst = 0.0
    for j, th in enumerate(theta):
        t = j * T / N
        batch = law.held_torque(window, t, th, gains)
        scalar = [
            c.command(PlantState(t, 0.0, 0.0, 0.0, 0.0, float(x))).offset
            for c, x in zip(scalars, th, strict=True)
        ]
        worst = max(worst, float(np.max(np.abs(batch - scalar))))
    assert worst <= 1e-12
    # the ramp theta = r t against 0: int_{t-T}^{t} r s ds = r T (t - T / 2)
    r, k = 0.02, 0.9
    ramp = IntegralFeedback(K_I=k, samples_per_period=N)
    w = ramp.window(1, T / N)
    ctrl = IntegralHeading(CosineTorque(A=0.0, Omega=Omega), K_I=k, samples_per_period=N)
    for j in range(3 * N):
        t = j * T / N
        b = ramp.held_torque(w, t, np.array([r * t]), np.array([k]))[0]
        c = ctrl.command(PlantState(t, 0.0, 0.0, 0.0, 0.0, r * t)).offset
    exact = -k * r * T * (t - T / 2)
    assert b == pytest.approx(exact, rel=1e-12) and c == pytest.approx(exact, rel=1e-12)
