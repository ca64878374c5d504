"""The model against independent references: an energy balance, the A -> -A mirror
symmetry, a scipy integration of the equations re-derived from (2)-(6), and the
python-control system."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swimopt import InvalidParameterError
from swimopt.sleigh import CosineTorque, SleighModel, SleighParams, Slip, simulate, to_iosystem

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


def newton_euler_rhs(t, s, m, b, c, inertia, A, Om, Ay, By):
    """Eqs. (4)-(6) solved for the accelerations as a linear system, independently of (7)-(8)."""
    u, w, _x, _y, th = s
    uy = Ay * np.sin(Om * t) + By * np.cos(Om * t)
    duy = Om * (Ay * np.cos(Om * t) - By * np.sin(Om * t))
    tau = A * np.cos(Om * t)
    # unknowns (du, dw, Fy):
    # m(du - b w^2 - w uy) = -c u ; m(duy + b dw + w u) = Fy ; I dw = tau - b Fy
    M = np.array([[m, 0, 0], [0, m * b, -1], [0, inertia, b]])
    rhs = np.array([m * b * w**2 + m * w * uy - c * u, -m * duy - m * w * u, tau])
    du, dw, _ = np.linalg.solve(M, rhs)
    vy = uy + b * w
    return [du, dw, u * np.cos(th) - vy * np.sin(th), u * np.sin(th) + vy * np.cos(th), w]


@pytest.mark.parametrize("slip", [None, Slip(A_y=0.03, B_y=0.03)])
def test_rhs_matches_newton_euler_equations(slip):
    rng = np.random.default_rng(0)
    s = slip or Slip()
    model = SleighModel(P, slip=slip, Omega=1.3)
    for _ in range(20):
        t, state, A = rng.uniform(0, 10), rng.normal(size=5), rng.normal()
        tau = A * np.cos(1.3 * t)
        ref = newton_euler_rhs(t, state, P.m, P.b, P.c, P.I, A, 1.3, s.A_y, s.B_y)
        assert np.allclose(model.rhs(t, state, tau), ref, rtol=1e-12, atol=1e-12)


def test_simulation_matches_scipy_on_newton_euler_equations():
    slip = Slip(A_y=0.03, B_y=0.03)
    traj = simulate(P, CosineTorque(A=1.0, Omega=1.0), 30.0, slip=slip)
    ref = solve_ivp(
        newton_euler_rhs,
        (0, traj.t[-1]),
        np.zeros(5),
        t_eval=traj.t,
        args=(1.0, 1.0, 0.5, 1.0, 1.0, 1.0, 0.03, 0.03),
        rtol=1e-11,
        atol=1e-12,
        method="DOP853",
    )
    assert np.max(np.abs(traj.state() - ref.y.T)) < 1e-7


def test_energy_balance_along_a_run():
    """d/dt (m u_x^2/2 + alpha omega^2/2) = tau omega - c u_x^2 for u_y = 0."""
    traj = simulate(P, CosineTorque(A=1.5, Omega=0.8), 40.0, points_per_period=2000)
    energy = 0.5 * P.m * traj.u_x**2 + 0.5 * P.alpha * traj.omega**2
    power = traj.tau * traj.omega - P.c * traj.u_x**2
    from scipy.integrate import cumulative_simpson

    work = cumulative_simpson(power, x=traj.t, initial=0.0)
    assert np.max(np.abs(energy - energy[0] - work)) < 1e-7


def test_mirror_symmetry_A_to_minus_A():
    a = simulate(P, CosineTorque(A=1.0, Omega=1.0), 25.0)
    b = simulate(P, CosineTorque(A=-1.0, Omega=1.0), 25.0)
    assert np.allclose(a.u_x, b.u_x, atol=1e-9)
    assert np.allclose(a.omega, -b.omega, atol=1e-9)
    assert np.allclose(a.y, -b.y, atol=1e-8)


def test_iosystem_response_matches_simulation():
    import control

    sys = to_iosystem(P)
    # python-control interpolates the input linearly: a fine grid keeps that error small
    traj = simulate(P, CosineTorque(A=1.0, Omega=1.0), 10.0, points_per_period=4000)
    resp = control.input_output_response(
        sys, traj.t, traj.tau, X0=np.zeros(5), solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12}
    )
    assert np.max(np.abs(resp.states.T - traj.state())) < 1e-5


def test_simulate_rejects_bad_arguments():
    tq = CosineTorque(A=1.0, Omega=1.0)
    for kwargs, name in [
        ({"t_final": 0.0}, "t_final"),
        ({"t_final": np.nan}, "t_final"),
        ({"t_final": 10.0, "x0": [0, 0]}, "x0"),
        ({"t_final": 10.0, "x0": [0, 0, 0, 0, np.nan]}, "x0"),
        ({"t_final": 10.0, "rtol": 0.5}, "rtol"),
        ({"t_final": 10.0, "points_per_period": 2}, "points_per_period"),
    ]:
        with pytest.raises(InvalidParameterError) as err:
            simulate(P, tq, **kwargs)
        assert name in str(err.value)
    with pytest.raises(InvalidParameterError, match="controller"):
        simulate(P, "not a controller", 10.0)
    with pytest.raises(InvalidParameterError, match="params"):
        simulate({"m": 1}, tq, 10.0)
    with pytest.raises(InvalidParameterError, match="slip"):
        simulate(P, tq, 10.0, slip=0.03)


def test_model_and_iosystem_validate_input():
    with pytest.raises(InvalidParameterError, match="params"):
        SleighModel({"m": 1.0})
    with pytest.raises(InvalidParameterError, match="Omega"):
        SleighModel(P, Omega=0.0)
    with pytest.raises(InvalidParameterError, match="slip"):
        to_iosystem(P, slip="slip")
    traj = simulate(P, CosineTorque(A=1.0, Omega=1.0), 3 * 2 * np.pi)
    with pytest.raises(InvalidParameterError, match="periods"):
        traj.mean_speed(periods=0)
    with pytest.raises(InvalidParameterError, match="periods"):
        traj.mean_speed(periods=10)
