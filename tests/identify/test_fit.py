"""fit_limit_cycle against closed forms (known trigonometric polynomials) and long simulations."""

import math

import numpy as np
import pytest

from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.identify import InsufficientDataError, fit_limit_cycle
from swimopt.periodic import HarmonicLayout
from swimopt.sleigh import CosineTorque, SleighParams, simulate


def _signal(z, K, Omega, t):
    Ux, _, W, _ = HarmonicLayout(K).basis(Omega * t)
    return Ux @ z[: 2 * K + 1], W @ z[2 * K + 1 :]


def test_exact_trigonometric_polynomial_nonuniform_samples():
    rng = np.random.default_rng(1)
    K, Omega = 3, 2.7
    z = rng.normal(size=4 * K + 1)
    T = 2 * math.pi / Omega
    t = np.sort(rng.uniform(0, 6 * T, 3000))
    u, w = _signal(z, K, Omega, t)
    lc = fit_limit_cycle(t, u, w, Omega, harmonics=K, periods=4)
    np.testing.assert_allclose(lc.coefficients, z, atol=1e-12)
    assert lc.params is None
    assert lc.stats["fit_residual"] < 1e-12
    assert lc.stats["drift"] < 1e-12
    assert lc.stats["periods"] == 4


def test_fitting_fewer_harmonics_gives_the_fourier_coefficients():
    # whole periods: least squares on the K=1 basis = truncated Fourier series
    Omega, K = 1.3, 4
    z = HarmonicLayout(K).join(
        0.3,
        [0.1, 0.02, 0.01, 0.003],
        [0.05, 0.01, 0, 0],
        [0.7, 0.05, 0.01, 0],
        [0.2, 0.02, 0, 0.001],
    )
    T = 2 * math.pi / Omega
    t = np.linspace(0, 5 * T, 5 * 200 + 1)
    u, w = _signal(z, K, Omega, t)
    lc = fit_limit_cycle(t, u, w, Omega, harmonics=1)
    np.testing.assert_allclose(lc.coefficients, [0.3, 0.1, 0.05, 0.7, 0.2], atol=1e-12)
    assert lc.stats["fit_residual"] > 1e-3  # what K=1 cannot represent


def test_long_simulation_matches_its_own_period_averages():
    P = SleighParams(m=1, b=1, c=0.5, alpha=2)
    tq = CosineTorque(A=1, Omega=1)
    tr = simulate(P, tq, 40 * tq.period, points_per_period=64)
    lc = fit_limit_cycle(tr.t, tr.u_x, tr.omega, 1.0, harmonics=5, A=1.0)
    # independent: the trapezoidal mean of u_x over the last period, and the verified value
    assert lc.u_c == pytest.approx(tr.period_averages().mean_u_x[-1], abs=1e-9)
    assert lc.u_c == pytest.approx(0.2532158, abs=1e-7)
    # DFT of the last period (Trajectory.harmonics) for the first harmonics
    h = tr.harmonics(2)
    assert lc.A_w == pytest.approx(h["omega"][1][0], abs=1e-9)
    assert lc.B_w == pytest.approx(h["omega"][2][0], abs=1e-9)
    assert lc.A_x == pytest.approx(h["u_x"][1][1], abs=1e-9)
    assert lc.B_x == pytest.approx(h["u_x"][2][1], abs=1e-9)
    assert lc.stats["drift"] < 1e-7
    assert lc.torque.A == 1.0 and lc.A == 1.0


def test_slip_is_fitted():
    Omega = 2.0
    t = np.linspace(0, 4 * math.pi, 801)
    z = HarmonicLayout(1).join(0.3, [0.01], [0.02], [0.5], [0.1])
    u, w = _signal(z, 1, Omega, t)
    u_y = 0.03 * np.sin(Omega * t) - 0.01 * np.cos(Omega * t)
    lc = fit_limit_cycle(t, u, w, Omega, u_y=u_y)
    assert lc.slip.A_y == pytest.approx(0.03, abs=1e-12)
    assert lc.slip.B_y == pytest.approx(-0.01, abs=1e-12)


def test_transient_record_is_rejected():
    P = SleighParams(m=1, b=1, c=0.1, alpha=2)  # slow decay c/m = 0.1
    tq = CosineTorque(A=1, Omega=1)
    tr = simulate(P, tq, 5 * tq.period, points_per_period=64)
    with pytest.raises(ConvergenceError) as err:
        fit_limit_cycle(tr.t, tr.u_x, tr.omega, 1.0, periods=3)
    assert err.value.status == "not_converged"
    lc = fit_limit_cycle(tr.t, tr.u_x, tr.omega, 1.0, periods=3, drift_tol=None)
    assert lc.stats["drift"] > 0.05


GOOD_T = np.linspace(0, 4 * math.pi, 401)


@pytest.mark.parametrize(
    ("kwargs", "name", "error"),
    [
        ({"u_x": np.r_[np.nan, np.ones(400)]}, "u_x", InvalidParameterError),
        ({"omega": np.ones(300)}, "omega", InvalidParameterError),
        ({"t": GOOD_T[::-1]}, "t", InvalidParameterError),
        ({"t": np.r_[GOOD_T[:10], GOOD_T[9:400]]}, "t", InvalidParameterError),
        ({"t": np.ones((401, 1))}, "t", InvalidParameterError),
        ({"Omega": -1.0}, "Omega", InvalidParameterError),
        ({"Omega": float("nan")}, "Omega", InvalidParameterError),
        ({"harmonics": 0}, "harmonics", InvalidParameterError),
        ({"periods": 3}, "periods", InsufficientDataError),
        ({"Omega": 0.2}, "t", InsufficientDataError),  # shorter than one period
        ({"drift_tol": 0.0}, "drift_tol", InvalidParameterError),
        ({"A": "big"}, "A", InvalidParameterError),
    ],
)
def test_named_errors(kwargs, name, error):
    args = {"t": GOOD_T, "u_x": np.ones(401), "omega": np.sin(GOOD_T), "Omega": 1.0}
    args.update(kwargs)
    t, u, w, Om = args.pop("t"), args.pop("u_x"), args.pop("omega"), args.pop("Omega")
    with pytest.raises(error) as err:
        fit_limit_cycle(t, u, w, Om, **args)
    assert err.value.name == name


def test_gap_and_too_few_samples():
    t = np.linspace(0, 4 * math.pi, 401)
    keep = (t < 2.5 * math.pi) | (t > 3.9 * math.pi)  # a gap covering most of a period
    with pytest.raises(InsufficientDataError, match="gap"):
        fit_limit_cycle(t[keep], np.ones(keep.sum()), np.sin(t[keep]), 1.0, periods=2)
    with pytest.raises(InsufficientDataError):
        fit_limit_cycle(t[:5], np.ones(5), np.ones(5), 1.0)
    # InsufficientDataError is an InvalidParameterError and a ValueError
    assert issubclass(InsufficientDataError, ValueError)
