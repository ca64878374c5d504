"""Issue 19: a limit-cycle fit of a record that is not yet periodic says so (a named
NotPeriodicWarning), with an estimate that bounds the error of the fitted u_c and first
harmonics against the true periodic state (independent scipy DOP853 shooting,
tests/data/hb_reference/make_reference.py)."""

from __future__ import annotations

import importlib.util
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from swimopt.errors import AccuracyError, NotPeriodicWarning
from swimopt.identify import fit_limit_cycle, identify_surrogate
from swimopt.sleigh import CosineTorque, SleighParams, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=1.0)
DATA = Path(__file__).resolve().parents[1] / "data" / "hb_reference"


@pytest.fixture(scope="module")
def truth():
    spec = importlib.util.spec_from_file_location("make_reference", DATA / "make_reference.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    # (make_reference's sleigh is this P)
    r = mod.steady_state(TORQUE.A, TORQUE.Omega, 0.0, 0.0)
    return np.array([r["u_c"], r["A_x"] + 1j * r["B_x"], r["A_w"] + 1j * r["B_w"]])


def _error(lc, truth) -> float:
    q = np.array([lc.u_c, lc.A_x + 1j * lc.B_x, lc.A_w + 1j * lc.B_w])
    return float(np.max(np.abs(q - truth) / np.abs(truth)))


def test_six_transient_periods_warn_not_periodic(truth):
    # the whole record from rest: the drift test (a linear trend) misses the decaying
    # transient, and the fit's u_c is 5 % low; the surrogate identification says optimal
    tr = simulate(P, TORQUE, 6 * TORQUE.period, points_per_period=60)
    with pytest.warns(NotPeriodicWarning, match="not yet periodic"):
        lc = fit_limit_cycle(tr.t, tr.u_x, tr.omega, TORQUE.Omega, A=TORQUE.A, periods=6)
    err = _error(lc, truth)
    assert abs(lc.u_c - truth[0].real) / truth[0].real > 0.04
    assert lc.stats["transient_error"] >= err > 0.01
    assert identify_surrogate(lc, accuracy="ignore").status == "optimal"  # blind to it
    with pytest.raises(AccuracyError, match="not yet periodic"):
        fit_limit_cycle(tr.t, tr.u_x, tr.omega, TORQUE.Omega, periods=6, accuracy="raise")


def test_the_periodic_end_of_a_record_passes(truth):
    tr = simulate(P, TORQUE, 12 * TORQUE.period, points_per_period=60)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lc = fit_limit_cycle(tr.t, tr.u_x, tr.omega, TORQUE.Omega, accuracy="raise")
    assert lc.stats["transient_error"] <= 0.01
    # what is left is the one-term truncation of the fit, not a transient
    assert _error(lc, truth) < 0.01


def test_noise_is_not_a_transient():
    robot = SleighParams(m=2.0, b=0.08, c=8.0, I=0.03)
    tq = CosineTorque(A=0.67, Omega=2 * math.pi)
    tr = simulate(robot, tq, 30.0, points_per_period=60)
    rng = np.random.default_rng(3)
    u = tr.u_x + 0.01 * np.std(tr.u_x) * rng.standard_normal(tr.t.size)
    w = tr.omega + 0.01 * np.std(tr.omega) * rng.standard_normal(tr.t.size)
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotPeriodicWarning)
        lc = fit_limit_cycle(tr.t, u, w, tq.Omega)
    assert lc.stats["transient_error"] <= 0.01


def test_max_transient_is_validated():
    tr = simulate(P, TORQUE, 6 * TORQUE.period, points_per_period=60)
    with pytest.raises(ValueError, match="max_transient"):
        fit_limit_cycle(tr.t, tr.u_x, tr.omega, TORQUE.Omega, max_transient=0.0)
