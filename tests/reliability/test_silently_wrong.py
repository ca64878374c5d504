"""Issue 11, silently wrong answers: each case raises a named error or warns a named
warning instead of returning a converged-looking but wrong result."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from swimopt.errors import (
    AccuracyError,
    AccuracyWarning,
    InfeasibleTargetError,
    InvalidParameterError,
)
from swimopt.periodic import amplitude_for_speed, harmonic_balance, peak_speed
from swimopt.periodic.harmonic_balance import HB_MAX_ERROR
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


def test_hb_at_very_low_frequency_raises_or_warns():
    # the one-term balance converges (Solve_Succeeded) but its u_c is 15% off the
    # orbit's true mean; the accuracy estimate (a bound of the relative error) tells
    torque = CosineTorque(A=1.0, Omega=1e-3)
    with pytest.raises(AccuracyError) as info:
        harmonic_balance(P, torque, accuracy="raise")
    assert info.value.estimate > 10 and info.value.tolerance == HB_MAX_ERROR == 0.05
    with pytest.warns(AccuracyWarning):
        lc = harmonic_balance(P, torque)  # default: warn
    assert lc.accuracy > 10
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        harmonic_balance(P, torque, accuracy="ignore")


def test_accuracy_estimate_tracks_the_true_error():
    # independent reference: the mean of u_x over one period of a long direct simulation
    torque = CosineTorque(A=1.0, Omega=1.0)
    lc = harmonic_balance(P, torque, accuracy="raise")  # the paper's regime passes
    assert lc.accuracy < 0.05
    T = 2 * np.pi
    tr = simulate(P, torque, 60 * T, rtol=1e-10, atol=1e-12)
    t = np.linspace(59 * T, 60 * T, 2001)[:-1]
    u_mean = float(np.mean(np.interp(t, tr.t, tr.u_x)))
    assert abs(lc.u_c - u_mean) / u_mean < 0.05


def test_paper_map_corner_is_flagged_and_its_estimate_bounds_the_error():
    # the one-term balance at the Fig. 2 map's corner passed the old estimate (ODE
    # residual < 1.5); the truth, a long direct simulation, is far from it
    torque = CosineTorque(A=5.0, Omega=0.2)
    with pytest.warns(AccuracyWarning):
        lc = harmonic_balance(P, torque)
    T = torque.period
    tr = simulate(P, torque, 40 * T, rtol=1e-10, atol=1e-12)
    t = np.linspace(39 * T, 40 * T, 4001)[:-1]
    u_mean = float(np.mean(np.interp(t, tr.t, tr.u_x)))
    true = abs(lc.u_c - u_mean) / abs(u_mean)
    assert true > 0.05 and lc.accuracy >= true


@pytest.mark.parametrize("bad", [("accuracy", "loud"), ("accuracy", None), ("max_residual", 0.0)])
def test_accuracy_keywords_are_validated(bad):
    with pytest.raises(InvalidParameterError, match=bad[0]):
        harmonic_balance(P, CosineTorque(A=1.0, Omega=1.0), **{bad[0]: bad[1]})


def test_peak_speed_respects_A_max():
    pk = peak_speed(P, Omega=1.0, A_max=1e-6)
    assert pk.A <= 1e-6


def test_reachable_range_with_slip_is_ordered_and_contains_the_unforced_speed():
    slip = Slip(A_y=-1.0)
    with pytest.raises(InfeasibleTargetError) as info:
        amplitude_for_speed(P, 5.0, Omega=1.0, slip=slip)
    lo, hi = info.value.reachable
    assert lo <= hi
    v0 = harmonic_balance(P, CosineTorque(A=0.0, Omega=1.0), slip=slip).mean_speed
    assert lo - 1e-9 <= v0 <= hi + 1e-9


def test_tiny_speed_target_is_rejected_with_its_bound():
    with pytest.raises(InvalidParameterError, match=r"v_ref.*MIN_SPEED_FRACTION"):
        amplitude_for_speed(P, 1e-300, Omega=1.0)
    lc = amplitude_for_speed(P, 1e-4, Omega=1.0)
    assert abs(lc.mean_speed - 1e-4) <= 1e-6 * 1e-4


# ---------------------------------------------------------------- identification
from swimopt.errors import IdentificationError  # noqa: E402
from swimopt.identify import identify_from_markers, synthetic_marker_track  # noqa: E402
from swimopt.identify.fit import InsufficientDataError  # noqa: E402

ROBOT = SleighParams(m=2.0, b=0.08, c=8.0, I=0.03)
TORQUE = CosineTorque(A=0.67, Omega=2 * np.pi)


def _film(t_final):
    traj = simulate(ROBOT, TORQUE, t_final, points_per_period=60)  # 60 fps
    return synthetic_marker_track(traj.t, traj.x, traj.y, traj.theta, separation=0.2)


@pytest.fixture(scope="module")
def track():
    return _film(30.0)


@pytest.mark.parametrize("A, Omega", [(0.67, 2 * np.pi * 2), (-0.67, 2 * np.pi)])
def test_wrong_forcing_raises_identification_error(track, A, Omega):
    with pytest.raises(IdentificationError, match="record's forcing"):
        identify_from_markers(track, A, Omega, simulate_surrogate=False)


def test_huge_Omega_names_Omega_not_the_window(track):
    with pytest.raises(InvalidParameterError, match="invalid Omega"):
        identify_from_markers(track, 0.67, 1e6)


def test_one_period_fit_with_drift_check_raises(track):
    short = _film(2.0)  # two periods: the default fits the second half, one period
    with pytest.raises(InsufficientDataError, match="periods"):
        identify_from_markers(short, 0.67, 2 * np.pi, simulate_surrogate=False)
