"""The batch simulator against independent integrations: scipy's adaptive DOP853 at tight
tolerance (open loop) and the CVODES feedback simulator with the IntegralHeading law."""

import math

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

from swimopt.controllers import HeadingSchedule, IntegralHeading
from swimopt.errors import InvalidParameterError
from swimopt.sleigh import (
    BatchResult,
    CosineTorque,
    IntegralFeedback,
    SleighParams,
    Slip,
    simulate,
    simulate_batch,
)
from swimopt.sleigh.model import SleighModel

N_PERIODS = 20


def _random_sets(n, seed):
    rng = np.random.default_rng(seed)
    f = lambda: 1.0 + 0.2 * rng.uniform(-1.0, 1.0)  # noqa: E731
    params = [SleighParams(m=f(), b=f(), c=0.5 * f(), I=f()) for _ in range(n)]
    torques = [CosineTorque(A=0.8 * f(), Omega=f()) for _ in range(n)]
    slips = [Slip(A_y=0.03 * f(), B_y=-0.02 * f()) for _ in range(n)]
    x0 = rng.normal(scale=0.1, size=(n, 5))
    return params, torques, slips, x0


def _dop853_mean_speed(p, torque, slip, x0, n_periods):
    """Eq. (18) per period by scipy's adaptive DOP853 at rtol 1e-12 (the reference)."""
    f = SleighModel(p, slip=slip, Omega=torque.Omega).numpy_rhs(torque)
    T = torque.period

    def g(t, s):
        return [*f(t, s[:5]), s[4]]  # + the quadrature of theta for the mean heading

    sol = solve_ivp(
        g,
        (0.0, n_periods * T),
        [*x0, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        t_eval=T * np.arange(n_periods + 1),
    )
    X = sol.y
    heading = np.diff(X[5]) / T
    return (np.diff(X[2]) * np.cos(heading) + np.diff(X[3]) * np.sin(heading)) / T, X[:5].T


def test_mean_speed_agrees_with_dop853_on_random_sets():
    params, torques, slips, x0 = _random_sets(10, seed=3)
    res = simulate_batch(params, torques, N_PERIODS, slip=slips, x0=x0)
    assert res.mean_speed.shape == (10, N_PERIODS)
    for i in range(10):
        ref, states = _dop853_mean_speed(params[i], torques[i], slips[i], x0[i], N_PERIODS)
        scale = abs(ref[-1])
        # stated tolerance: 1e-6 relative to the converged mean speed (measured 6e-8)
        assert np.max(np.abs(res.mean_speed[i] - ref)) < 1e-6 * scale
        err = np.abs(res.period_state[i] - states)
        assert np.max(err[:, [0, 1, 4]]) < 1e-7  # u_x, omega, theta
        # the position error accumulates along the path: the mean-speed tolerance, 1e-6 of it
        assert np.max(err[:, 2:4]) < 1e-6 * np.max(np.hypot(states[:, 2], states[:, 3]))


def test_rk4_is_fourth_order():
    params, torques, _, _ = _random_sets(3, seed=5)
    ref = np.array(
        [
            _dop853_mean_speed(p, t, Slip(), np.zeros(5), 10)[0]
            for p, t in zip(params, torques, strict=True)
        ]
    )
    errs = [
        np.max(
            np.abs(
                simulate_batch(params, torques, 10, steps_per_period=n, method="rk4").mean_speed
                - ref
            )
        )
        for n in (16, 32)
    ]
    assert 2**3.5 < errs[0] / errs[1] < 2**4.5


def test_shared_and_per_set_arguments_broadcast():
    P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    tq = CosineTorque(A=1.0, Omega=1.0)
    one = simulate_batch(P, tq, 5)
    many = simulate_batch([P, P, P], tq, 5)
    assert one.n_sets == 1 and many.n_sets == 3
    assert np.allclose(many.mean_speed, one.mean_speed)
    # initial states as the vectorized axis
    x0 = np.array([[0.0, 0, 0, 0, 0], [0.1, 0, 0, 0, 0.3]])
    two = simulate_batch(P, tq, 5, x0=x0)
    assert two.n_sets == 2
    assert np.allclose(two.mean_speed[0], one.mean_speed[0])
    assert not np.allclose(two.mean_speed[1], one.mean_speed[0])


def test_integral_feedback_matches_the_cvodes_simulator_with_integral_heading():
    P = [SleighParams(m=1.0, b=1.0, c=0.5, I=1.0), SleighParams(m=1.15, b=0.9, c=0.55, I=0.85)]
    slip = Slip(A_y=0.03, B_y=0.03)
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (20.0, 90.0)])
    law = IntegralHeading(A=1.2, Omega=1.0, K_I=0.05, schedule=schedule, samples_per_period=16)
    res = simulate_batch(
        P, CosineTorque(A=1.2, Omega=1.0), 15, slip=slip, feedback=IntegralFeedback.from_law(law)
    )
    for i, p in enumerate(P):
        traj = simulate(p, law, 15 * 2 * math.pi, slip=slip, points_per_period=16)
        idx = np.arange(16) * traj.points_per_period
        ref = traj.state()[np.arange(16) * traj.points_per_period]
        assert idx[-1] < traj.t.size
        assert np.allclose(res.period_state[i], ref, rtol=0, atol=1e-7)
        assert res.max_abs_tau_feedback[i] == pytest.approx(
            np.max(np.abs(traj.tau_feedback)), rel=1e-6
        )
    # the feedback turns the sleighs (dropping it would leave the heading near 0)
    assert np.all(np.degrees(res.period_state[:, -1, 4]) > 30.0)


def test_result_is_frozen_and_saves(tmp_path):
    res = simulate_batch(SleighParams(m=1.0, b=1.0, c=0.5, I=1.0), CosineTorque(A=1, Omega=1), 4)
    assert isinstance(res, BatchResult)
    with pytest.raises(ValueError):
        res.mean_speed[0, 0] = 1.0
    with pytest.raises(AttributeError):
        res.stats = {}  # frozen dataclass
    ds = res.to_dataset()
    assert ds.mean_speed.dims == ("set", "period")
    res.save(tmp_path)
    back = xr.open_dataset(tmp_path / "batch.nc")
    assert np.allclose(back.mean_speed.values, res.mean_speed)
    assert res.plot().axes


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"params": "sleigh"}, "params"),
        ({"params": []}, "params"),
        ({"torque": 1.0}, "torque"),
        ({"n_periods": 0}, "n_periods"),
        ({"steps_per_period": 2}, "steps_per_period"),
        ({"method": "euler"}, "method"),
        ({"x0": np.zeros(4)}, "x0"),
        ({"x0": [np.nan, 0, 0, 0, 0]}, "x0"),
        ({"slip": "none"}, "slip"),
        ({"feedback": 0.1}, "feedback"),
        ({"feedback": IntegralFeedback(K_I=0.1), "steps_per_period": 40}, "steps_per_period"),
        ({"torque": [CosineTorque(A=1, Omega=1)] * 2, "slip": [Slip()] * 3}, "torque/slip"),
    ],
)
def test_input_validation(kwargs, name):
    args = {
        "params": SleighParams(m=1.0, b=1.0, c=0.5, I=1.0),
        "torque": CosineTorque(A=1.0, Omega=1.0),
        "n_periods": 3,
    }
    args.update(kwargs)
    with pytest.raises(InvalidParameterError) as info:
        simulate_batch(args.pop("params"), args.pop("torque"), args.pop("n_periods"), **args)
    assert info.value.name == name


def test_feedback_validation():
    with pytest.raises(InvalidParameterError, match="K_I"):
        IntegralFeedback(K_I=-1.0)
    with pytest.raises(InvalidParameterError, match="times"):
        IntegralFeedback(K_I=0.1, times=(1.0,), headings=(0.0,))
    with pytest.raises(InvalidParameterError, match="law"):
        IntegralFeedback.from_law(object())
    with pytest.raises(InvalidParameterError, match=r"feedback\.K_I"):
        simulate_batch(
            SleighParams(m=1.0, b=1.0, c=0.5, I=1.0),
            CosineTorque(A=1.0, Omega=1.0),
            2,
            feedback=IntegralFeedback(K_I=np.array([0.1, 0.2, 0.3]), samples_per_period=8),
            steps_per_period=8,
        )
