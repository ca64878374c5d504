"""The optimal turn closed loop (feedforward plan + the integral law about the planned
heading), checked by direct simulation (swimopt.simulate) on the plan's own sleigh and on a
mismatched one, and the settling time against a closed form."""

import math

import numpy as np
import pytest

from swimopt.controllers.design import design_turn
from swimopt.errors import InvalidParameterError
from swimopt.optimal.turn_tracking import (
    TrackedTurnSettings,
    planned_heading,
    settling_time,
    tracked_turn,
)
from swimopt.sleigh import SleighParams, Slip, simulate

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
AFFINE = Slip(A_y=0.03, B_y=0.03)
HEAVIER = SleighParams(m=1.3, b=1, c=0.5, I=1)  # a plant the plan was not made for


@pytest.fixture(scope="module")
def plan(fig2_fastest_turn):
    turn = fig2_fastest_turn
    K_I = design_turn(FIG2, 0.2, 0.0, Omega=1.0, slip=AFFINE, samples_per_period=16).gain.K_I
    return turn, K_I


def _final_mean_heading(plant, ctrl, turn, t_final):
    tr = simulate(plant, ctrl, t_final, slip=AFFINE, x0=turn.cruise_state, points_per_period=64)
    return tr, float(tr.period_averages().mean_heading[-1])


def test_planned_heading_is_the_models_heading(plan):
    turn, _ = plan
    T = turn.period
    sched = planned_heading(turn, 2 * T, 6 * T)
    # an independent run of the plan on a finer output grid
    tr = simulate(
        FIG2, turn.controller(2 * T), 6 * T, slip=AFFINE, x0=turn.cruise_state, points_per_period=64
    )
    tk = np.arange(0, 6 * 16 + 1) * T / 16
    np.testing.assert_allclose(sched(tk), np.interp(tk, tr.t, tr.theta), atol=1e-7)


def test_on_its_own_model_the_loop_is_the_plan(plan):
    turn, K_I = plan
    T = turn.period
    ctrl = tracked_turn(turn, t_start=2 * T, t_final=12 * T, K_I=K_I)
    _, h = _final_mean_heading(FIG2, ctrl, turn, 12 * T)
    assert h == pytest.approx(math.pi / 2, abs=1e-5)


def test_feedback_corrects_the_plan_on_a_mismatched_plant(plan):
    turn, K_I = plan
    T = turn.period
    t0, tf = 2 * T, 30 * T
    _, h_open = _final_mean_heading(HEAVIER, turn.controller(t0), turn, tf)
    assert abs(math.degrees(h_open) - 90) > 10  # measured 75.6 deg: open loop misses
    tracked = tracked_turn(turn, t_start=t0, t_final=tf, K_I=K_I)
    tr, h = _final_mean_heading(HEAVIER, tracked, turn, tf)
    assert math.degrees(h) == pytest.approx(90, abs=0.05)
    s = settling_time(tr.t, tr.theta, samples_per_period=64, t_switch=t0, target=math.pi / 2)
    assert math.isfinite(s)
    assert np.max(np.abs(tr.tau)) <= turn.tau_max * (1 + 1e-9)


def test_settling_time_against_closed_form():
    """A heading step at t1 (plus an oscillation of zero period mean): the sliding mean
    rises linearly over one period, so it enters a band of b degrees around the target
    at t1 + T (1 - b / target)."""
    T, n, t1, target = 2 * math.pi, 64, 10.0, math.radians(90.0)
    t = np.arange(0, 40 * n + 1) * T / n
    theta = np.where(t >= t1, target, 0.0) + 0.3 * np.sin(2 * math.pi * t / T)
    s = settling_time(t, theta, samples_per_period=n, t_switch=0.0, target=target)
    assert s == pytest.approx(t1 + T * (1 - 2.0 / 90.0), abs=1.5 * T / n)
    with pytest.raises(InvalidParameterError, match="samples_per_period"):
        settling_time(t, theta, samples_per_period=1, t_switch=0.0, target=target)
    assert math.isinf(settling_time(t, -theta, samples_per_period=n, t_switch=0, target=target))


def test_tracked_turn_settings_object_and_keywords_are_one_law(plan):
    turn, K_I = plan
    T = turn.period
    by_keywords = tracked_turn(turn, t_start=2 * T, t_final=8 * T, K_I=K_I, subdivisions=4)
    settings = TrackedTurnSettings(K_I=K_I, subdivisions=4)
    by_object = tracked_turn(turn, settings, t_start=2 * T, t_final=8 * T)
    assert by_object.subdivisions == by_keywords.subdivisions == 4
    runs = [
        simulate(HEAVIER, law, 8 * T, slip=AFFINE, x0=turn.cruise_state)
        for law in (by_keywords, by_object)
    ]
    np.testing.assert_array_equal(runs[0].theta, runs[1].theta)
    for kw, name in (
        ({"K_I": -1.0}, "K_I"),
        ({"K_I": 1.0, "subdivisions": 0}, "subdivisions"),
        ({"K_I": 1.0, "offset_scale": 0.0}, "offset_scale"),
    ):
        with pytest.raises(InvalidParameterError, match=name):
            TrackedTurnSettings(**kw)
    with pytest.raises(TypeError, match="gain"):
        tracked_turn(turn, t_start=2 * T, t_final=8 * T, K_I=K_I, gain=1.0)
