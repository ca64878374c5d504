"""Issue 11, constructors and options that checked nothing."""

from __future__ import annotations

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError
from swimopt.periodic import LimitCycle, harmonic_balance_grid
from swimopt.sleigh import CosineTorque, SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
T = CosineTorque(A=1.0, Omega=1.0)


@pytest.mark.parametrize(
    "kw",
    [
        {"b": 1e300},
        {"m": 1e-300},
        {"c": 1e300},
        {"I": -1e300},
    ],
)
def test_sleigh_params_are_bounded(kw):
    args = {"m": 1.0, "b": 1.0, "c": 0.5, "I": 1.0} | kw
    with pytest.raises(InvalidParameterError, match=next(iter(kw))):
        SleighParams(**args)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"coefficients": np.zeros(4)}, "coefficients"),
        ({"coefficients": [np.nan] * 5}, "coefficients"),
        ({"coefficients": "abc"}, "coefficients"),
        ({"harmonics": 1.5}, "harmonics"),
        ({"harmonics": 0}, "harmonics"),
        ({"torque": "1 cos t"}, "torque"),
        ({"slip": None}, "slip"),
        ({"params": {"m": 1}}, "params"),
        ({"stats": None}, "stats"),
    ],
)
def test_limit_cycle_checks_its_fields(kw, name):
    args = {"coefficients": np.zeros(5), "harmonics": 1, "torque": T, "slip": Slip()} | kw
    with pytest.raises(InvalidParameterError, match=name):
        LimitCycle(**args)


@pytest.mark.parametrize("bad", ["false", None, 1, "yes"])
def test_boolean_options_reject_non_bools(bad):
    with pytest.raises(InvalidParameterError, match="mean_speed"):
        harmonic_balance_grid(P, [1.0], [1.0], mean_speed=bad)


def test_boolean_options_of_identification_and_foil():
    from swimopt.foil import naca4
    from swimopt.foil.simulate import solve_steady
    from swimopt.identify import identify_surrogate
    from swimopt.periodic import harmonic_balance

    lc = harmonic_balance(P, T)
    for name in ("verify", "use_slip"):
        with pytest.raises(InvalidParameterError, match=name):
            identify_surrogate(lc, **{name: "no"})
    with pytest.raises(InvalidParameterError, match="kutta"):
        solve_steady(naca4("0012", n_panels=40), alpha=0.05, kutta="no")


# ---------------------------------------------------------------- unbounded work
def test_simulate_bounds_tolerance_and_horizon():
    import time

    from swimopt.sleigh import simulate

    t0 = time.perf_counter()
    with pytest.raises(InvalidParameterError, match=r"atol.*MIN_TOLERANCE"):
        simulate(P, T, 1.0, atol=1e-300)
    with pytest.raises(InvalidParameterError, match=r"t_final.*MAX_SAMPLES"):
        simulate(P, T, 1e300)
    with pytest.raises(InvalidParameterError, match=r"t_final.*MAX_SAMPLES"):
        simulate(P, T, 2 * np.pi * 10**12)
    assert time.perf_counter() - t0 < 5.0
