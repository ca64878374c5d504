"""Issue 19: speed tracking near the reachable edge is correct or flagged: its estimate
bounds the relative error of the amplitude and of the mean speed that amplitude reaches,
against the independent scipy reference (DOP853 shooting, tests/data/hb_reference)."""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import pytest
from scipy.optimize import brentq

from swimopt.errors import AccuracyError, AccuracyWarning
from swimopt.periodic import amplitude_for_speed, peak_speed
from swimopt.sleigh import SleighParams

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
DATA = Path(__file__).resolve().parents[1] / "data" / "hb_reference"


def _true_speed():
    spec = importlib.util.spec_from_file_location("make_reference", DATA / "make_reference.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return lambda A, Omega: mod.steady_state(A, Omega, 0.0, 0.0)["mean_speed"]


def test_one_term_tracking_at_the_edge_is_flagged():
    # at 0.999 of the one-term peak the balance's own speed error (11 %) exceeds the
    # distance to the peak: the true amplitude may be past the peak or out of reach
    pk = peak_speed(P, Omega=0.555, accuracy="ignore")
    with pytest.warns(AccuracyWarning, match="speed tracking"):
        lc = amplitude_for_speed(P, 0.999 * pk.speed, Omega=0.555)
    assert lc.stats["amplitude_error"] == float("inf") == lc.accuracy
    with pytest.raises(AccuracyError):
        amplitude_for_speed(P, 0.999 * pk.speed, Omega=0.555, accuracy="raise")


def test_mid_branch_tracking_bounds_the_speed_reached():
    true = _true_speed()
    pk = peak_speed(P, Omega=1.0, accuracy="ignore")
    v_ref = 0.5 * pk.speed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lc = amplitude_for_speed(P, v_ref, Omega=1.0, harmonics=3, accuracy="raise")
    v = true(lc.A, 1.0)
    assert abs(v - v_ref) / abs(v) <= lc.stats["speed_error"] + 1e-9
    assert lc.accuracy == max(lc.stats["speed_error"], lc.stats["amplitude_error"])


@pytest.mark.slow
@pytest.mark.parametrize("K, fraction", [(3, 0.999), (1, 0.5)])
def test_tracking_bounds_the_amplitude_error(K, fraction):
    """The true amplitude (a root of the simulated mean speed, scipy brentq) is within
    ``amplitude_error`` of the returned one (measured: K = 3 at 0.999 of the peak, bound
    2.1e-3; K = 1 at half the peak, bound 0.031)."""
    true = _true_speed()
    pk = peak_speed(P, Omega=1.0, harmonics=K, accuracy="ignore")
    v_ref = fraction * pk.speed
    lc = amplitude_for_speed(P, v_ref, Omega=1.0, harmonics=K, accuracy="ignore")
    bound = lc.stats["amplitude_error"]
    assert bound < 0.05
    lo, hi = lc.A * (1 - 1.5 * bound - 1e-6), lc.A * (1 + 1.5 * bound + 1e-6)
    A_true = brentq(lambda A: true(A, 1.0) - v_ref, lo, hi, xtol=1e-9 * lc.A)
    assert abs(lc.A - A_true) / A_true <= bound
    assert abs(true(lc.A, 1.0) - v_ref) / v_ref <= lc.stats["speed_error"]
