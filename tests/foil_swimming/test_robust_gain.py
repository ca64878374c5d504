"""The steering response's slow mode and the one gain for two plants (swimopt.robust_gain).

References: a synthetic heading record built from the closed form of the two-time model (the
fit must recover its parameters); scipy.signal's continuous step response (python-control's
ZOH loop must match it at the samples); the single-plant optimal gains of
``integral_gain(criterion="settling")`` (the minimax gain may not be worse than either in the
worst case); the averaged model of the Fig. 3 sleigh against its direct simulation.
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import control
import numpy as np
import pytest
import scipy.signal

from swimopt.controllers.design import (
    averaged_heading_loop,
    integral_gain,
    predicted_step_response,
)
from swimopt.errors import InvalidParameterError
from swimopt.periodic.tracking import amplitude_for_speed
from swimopt.robust_gain import robust_integral_gain, sleigh_step_settling
from swimopt.sleigh import SleighParams, simulate
from swimopt.steering import fit_steering, identify_steering
from swimopt.torque import CosineTorque

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)  # the sleigh of Figs. 2-3
TORQUE = CosineTorque(A=1.0, Omega=2 * math.pi)  # period 1
T = TORQUE.period


def _two_time_heading(t, t_on, off, g, g0, lag, slow):
    """Closed form: turning rate g (1 - e^{-s/lag}) + (g0 - g) e^{-s/slow} per unit bias."""
    s = np.maximum(t - t_on, 0.0)
    ramp = s - lag * (1.0 - np.exp(-s / lag))
    relax = slow * (1.0 - np.exp(-s / slow))
    return off * (g * ramp + (g0 - g) * relax)


@pytest.fixture(scope="module")
def synthetic():
    """A sleigh record whose heading is replaced by the two-time model plus an oscillation."""
    tr = simulate(P, TORQUE, 24 * T, points_per_period=256)
    truth = {"g": 0.35, "g0": 0.66, "lag": 0.4, "slow": 4.0, "off": 0.5, "t_on": 8.0}
    theta = (
        0.3
        + 0.2 * np.sin(TORQUE.Omega * tr.t)
        + _two_time_heading(
            tr.t, truth["t_on"], truth["off"], truth["g"], truth["g0"], truth["lag"], truth["slow"]
        )
    )
    return replace(tr, theta=theta), truth


def test_slow_mode_fit_recovers_the_closed_form(synthetic):
    rec, k = synthetic
    r = fit_steering(rec, TORQUE, offset=k["off"], t_on=k["t_on"], fit_from=2.0, slow_mode=True)
    assert r.gain == pytest.approx(k["g"], rel=0.02)
    assert r.gain_initial == pytest.approx(k["g0"], rel=0.03)
    assert r.slow_time == pytest.approx(k["slow"], rel=0.05)
    assert r.lag == pytest.approx(k["lag"], rel=0.1)
    assert r.slow_mode == pytest.approx((k["g0"] / k["g"], k["slow"]), rel=0.05)
    # the one-time model cannot explain it: its residual is many times larger
    one = fit_steering(rec, TORQUE, offset=k["off"], t_on=k["t_on"], fit_from=2.0)
    assert one.slow_time is None and one.gain_initial == one.gain
    assert one.relative_residual > 5 * r.relative_residual


@pytest.mark.parametrize("slow_mode", [None, (1.9, 4.0), (0.6, 2.5)])
def test_loop_with_slow_mode_matches_the_continuous_step(slow_mode):
    D, alpha = 2.8, 1.2
    lc = SimpleNamespace(Omega=2 * math.pi)
    _, G = averaged_heading_loop(
        lc, 1.0, samples_per_period=16, damping=D, inertia=alpha, slow_mode=slow_mode
    )
    num, den = [1.0], [alpha, D, 0.0]
    if slow_mode is not None:
        r, tau = slow_mode
        num, den = np.polymul(num, [r * tau, 1.0]), np.polymul(den, [tau, 1.0])
    t = np.arange(0, 161) * (T / 16)
    _, y_ref = scipy.signal.step(scipy.signal.lti(num, den), T=t)
    y = np.asarray(control.step_response(G, t).outputs).ravel()
    assert np.max(np.abs(y - y_ref)) < 1e-6 * np.max(np.abs(y_ref))


def _response_like(base, *, gain, lag, gain_initial=None, slow_time=None):
    return replace(base, gain=gain, lag=lag, gain_initial=gain_initial or gain, slow_time=slow_time)


@pytest.fixture(scope="module")
def tracking_cycle():
    return amplitude_for_speed(P, 0.2, Omega=1.0)


@pytest.fixture(scope="module")
def base_response():
    x0 = simulate(P, CosineTorque(A=1.0, Omega=1.0), 60 * 2 * math.pi).state()[-1].copy()
    x0[2:] = 0.0
    return identify_steering(
        P,
        CosineTorque(A=1.0, Omega=1.0),
        offset=0.005,
        t_on=4 * 2 * math.pi,
        t_final=16 * 2 * math.pi,
        x0=x0,
    )


def test_robust_gain_is_no_worse_than_either_single_plant_design(tracking_cycle, base_response):
    lc = tracking_cycle
    fast = _response_like(base_response, gain=base_response.gain, lag=base_response.lag)
    slow = _response_like(
        base_response,
        gain=0.5 * base_response.gain,
        lag=0.2,
        gain_initial=base_response.gain,
        slow_time=6.0,
    )
    horizon = 120.0
    d = robust_integral_gain(lc, [fast, slow], names=("fast", "slow"), horizon=horizon)

    def worst(K):
        return max(
            predicted_step_response(
                lc,
                K,
                samples_per_period=16,
                t_end=horizon,
                damping=r.damping,
                inertia=r.inertia,
                slow_mode=r.slow_mode,
            )["settling_time"]
            for r in (fast, slow)
        )

    assert d.worst_settling_time == pytest.approx(worst(d.K_I), rel=1e-9)
    for r in (fast, slow):
        alone = integral_gain(
            lc, samples_per_period=16, damping=r.damping, inertia=r.inertia, slow_mode=r.slow_mode
        )
        # the grid's resolution (12% in K) costs at most a few samples against a free optimum
        assert d.worst_settling_time <= worst(alone.K_I) + 2 * lc.period / 16
    assert math.isfinite(d.worst_settling_time) and set(d.settling_times) == {"fast", "slow"}
    assert d.to_dict()["K_I"] == d.K_I


def test_sleigh_step_settling_agrees_with_its_averaged_model(tracking_cycle):
    """Fig. 3 sleigh: the directly simulated step settles about when the averaged model says."""
    lc = tracking_cycle
    K = integral_gain(lc, samples_per_period=16).K_I
    predicted = predicted_step_response(lc, K, samples_per_period=16)["settling_time"]
    simulated = sleigh_step_settling(P, lc, K, samples_per_period=16, horizon=30 * lc.period)
    assert math.isfinite(simulated)
    assert simulated == pytest.approx(predicted, rel=0.35, abs=2 * lc.period)


def test_robust_gain_validation(tracking_cycle, base_response):
    with pytest.raises(InvalidParameterError, match="responses"):
        robust_integral_gain(tracking_cycle, [])
    with pytest.raises(InvalidParameterError, match=r"responses\[0\]"):
        robust_integral_gain(tracking_cycle, ["x"])  # type: ignore[list-item]
    with pytest.raises(InvalidParameterError, match="names"):
        robust_integral_gain(tracking_cycle, [base_response], names=("a", "b"))
    with pytest.raises(InvalidParameterError, match="gains"):
        robust_integral_gain(tracking_cycle, [base_response], gains=[1.0, -1.0])
    with pytest.raises(InvalidParameterError, match="horizon"):  # nothing settles in a period
        robust_integral_gain(tracking_cycle, [base_response], horizon=1.0)


def test_settings_object_and_shorthand_are_one_design(tracking_cycle, base_response):
    """RobustGainSettings, its fields as keywords, and a mix: the same minimax design."""
    from swimopt.robust_gain import RobustGainSettings

    a = robust_integral_gain(tracking_cycle, [base_response], horizon=120.0)
    gains = [float(k) for k in a.gains[::4]]  # a list, as a problem file gives it
    b = robust_integral_gain(
        tracking_cycle, [base_response], RobustGainSettings(gains=tuple(gains), horizon=120.0)
    )
    c = robust_integral_gain(
        tracking_cycle, [base_response], RobustGainSettings(horizon=120.0), gains=gains
    )
    assert b.K_I == c.K_I and np.array_equal(b.grid_settling, c.grid_settling)
    np.testing.assert_array_equal(b.grid_settling, a.grid_settling[:, ::4])  # the same gains
    with pytest.raises(InvalidParameterError) as info:
        RobustGainSettings(samples_per_period=2)
    assert info.value.name == "samples_per_period"
    with pytest.raises(InvalidParameterError) as info:
        RobustGainSettings(gains=())
    assert info.value.name == "gains"
    with pytest.raises(TypeError, match="step"):
        robust_integral_gain(tracking_cycle, [base_response], step=45.0)
