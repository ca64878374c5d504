"""Issue 19: the surrogate's predicted u_c carries a calibrated bound: the mean u_x the
identified sleigh truly settles to (independent scipy DOP853 shooting of that sleigh,
tests/data/hb_reference/make_reference.py) is within ``stats["prediction_error"]`` of the
data's u_c, and a prediction that cannot be bounded to 5 % is flagged."""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import pytest

from swimopt.errors import AccuracyWarning
from swimopt.identify import fit_limit_cycle, identify_surrogate
from swimopt.identify.surrogate import SURROGATE_MAX_PREDICTION
from swimopt.sleigh import CosineTorque, SleighParams, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
DATA = Path(__file__).resolve().parents[1] / "data" / "hb_reference"


def _true_u_c(params: SleighParams, torque: CosineTorque) -> float:
    spec = importlib.util.spec_from_file_location("make_reference", DATA / "make_reference.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.M, mod.B, mod.C, mod.ALPHA = params.m, params.b, params.c, params.alpha  # this sleigh
    return mod.steady_state(torque.A, torque.Omega, 0.0, 0.0)["u_c"]


def _surrogate(torque: CosineTorque):
    tr = simulate(P, torque, 40 * torque.period, points_per_period=80, rtol=1e-10, atol=1e-12)
    lc = fit_limit_cycle(tr.t, tr.u_x, tr.omega, torque.Omega, A=torque.A, accuracy="ignore")
    return lc, identify_surrogate(lc, accuracy="ignore")


def test_an_accurate_prediction_is_bounded():
    torque = CosineTorque(A=1.0, Omega=2.0)
    lc, fit = _surrogate(torque)
    assert fit.status == "optimal"
    true = abs(_true_u_c(fit.params, torque) - lc.u_c) / abs(lc.u_c)
    assert true <= fit.stats["prediction_error"] <= SURROGATE_MAX_PREDICTION


def test_an_unbounded_prediction_is_flagged():
    """At A = 5, Omega = 0.3 the surrogate's one-term balance has no trustworthy
    reference (its estimate is inf), so the prediction is flagged; the true difference
    happens to be 1.4 % here (measured): a conservative false alarm, never a miss."""
    torque = CosineTorque(A=5.0, Omega=0.3)
    lc, fit = _surrogate(torque)
    assert fit.status == "optimal"
    true = abs(_true_u_c(fit.params, torque) - lc.u_c) / abs(lc.u_c)
    assert fit.stats["prediction_error"] >= true
    assert fit.stats["prediction_error"] > SURROGATE_MAX_PREDICTION
    with pytest.warns(AccuracyWarning, match="surrogate prediction of u_c"):
        identify_surrogate(lc)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        identify_surrogate(lc, accuracy="ignore")
