"""The gait's accuracy contract: its estimate bounds the relative error of its mean speed.

The truth is independent of both the collocation and the estimate's replay (CasADi's
CVODES on the exact waveform, interval by interval, two periods): swimopt's simulation
(:func:`swimopt.sleigh.simulate`, its compiled fixed-step RK8) of the gait's zero-order-hold
controller from the orbit's state over at least 4 periods and 50 time units, the last period
measured. (From
rest is no truth for every gait: with affine slip at Omega = 8.4 a multiplier is 0.998, so
the swimmer needs thousands of time units to settle, and at Omega = 20 the gait is unstable,
which its ``status`` says; the accuracy estimate is about the orbit reported.) Issue 19's probe: at
Omega = 0.02 (T = 314, intervals 10 time units long against the sleigh's time scale
m / c = 2) the collocation reported a mean speed 9.7 % off with "Solve_Succeeded".
"""

import math
import warnings

import numpy as np
import pytest

from swimopt.errors import AccuracyError, AccuracyWarning, InvalidParameterError
from swimopt.optimal import optimize_gait
from swimopt.optimal.optimize import GAIT_MAX_ERROR
from swimopt.sleigh import SleighParams, Slip, simulate

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
SLIPS = {"homogeneous": None, "affine": Slip(A_y=0.03, B_y=0.03)}


def _true_relative_error(g, slip) -> float:
    """|v_gait - v| / v, v from CVODES from the orbit's state (>= 4 periods, >= 50 time)."""
    periods = max(4, math.ceil(50 / g.period))
    traj = simulate(FIG2, g.controller(), periods * g.period, slip=slip, x0=g.initial_state())
    n = traj.points_per_period
    v = math.hypot(traj.x[-1] - traj.x[-1 - n], traj.y[-1] - traj.y[-1 - n]) / g.period
    return abs(g.mean_speed - v) / v


def _gait(Omega, slip, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)  # the sweep reads the estimate
        return optimize_gait(FIG2, Omega=Omega, tau_max=1.0, slip=slip, compare=False, **kw)


def test_slow_forcing_is_flagged():
    with pytest.raises(AccuracyError):
        optimize_gait(FIG2, Omega=0.02, tau_max=1.0, compare=False, accuracy="raise")
    with pytest.warns(AccuracyWarning, match="Omega=0.02"):
        g = optimize_gait(FIG2, Omega=0.02, tau_max=1.0, compare=False)
    assert g.stats["status"] == "Solve_Succeeded"  # the solver is content ...
    true = _true_relative_error(g, None)
    assert true > 0.05  # ... the answer is not (measured 9.6 %)
    assert g.accuracy >= true * (1 - 1e-3)  # the estimate bounds it
    assert g.to_dict()["accuracy"] == g.accuracy


def test_ordinary_forcing_is_accurate():
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        g = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False)
    assert g.accuracy < 1e-8
    assert _true_relative_error(g, None) < GAIT_MAX_ERROR


@pytest.mark.parametrize(("kw", "name"), [({"accuracy": "maybe"}, "accuracy"),
                                          ({"max_error": 0.0}, "max_error")])  # fmt: skip
def test_contract_validated(kw, name):
    with pytest.raises(InvalidParameterError, match=name):
        optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False, **kw)


@pytest.mark.slow
@pytest.mark.parametrize("slip", list(SLIPS))
def test_no_inaccurate_gait_goes_unflagged(slip):
    """Max-speed gaits at 9 frequencies in [0.02, 20]: every gait whose true error exceeds
    the tolerance is flagged. Measured: flagged at Omega = 0.02 and 0.047 (true errors 9.6 %
    and 8.7e-4 homogeneous, 16.6 % and 3.8e-4 affine; estimates 10.0 %, 8.8e-4, 17.0 %,
    3.9e-4), none missed, no false alarm (0 of the 14 accurate gaits: true errors <= 1e-5)."""
    flagged_wrongly, missed = [], []
    for Omega in np.geomspace(0.02, 20, 9):
        g = _gait(float(Omega), SLIPS[slip])
        true = _true_relative_error(g, SLIPS[slip])
        flagged = g.accuracy > GAIT_MAX_ERROR
        if true > GAIT_MAX_ERROR and not flagged:
            missed.append((Omega, true, g.accuracy))
        if flagged and true <= GAIT_MAX_ERROR:
            flagged_wrongly.append((Omega, true, g.accuracy))
    assert not missed
    assert len(flagged_wrongly) <= 1, flagged_wrongly
