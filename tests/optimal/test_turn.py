"""Optimal turns on the Fig. 3 sleigh (affine slip, v = 0.2, 90 degrees), checked by direct
simulation (swimopt.simulate, CVODES) and against the integral law and the MPC."""

import math

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError
from swimopt.optimal.turn import TurnSettings, optimal_turn
from swimopt.optimal.turn_comparison import TurnComparisonSettings, compare_turn
from swimopt.sleigh import SleighParams, Slip, simulate

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
AFFINE = Slip(A_y=0.03, B_y=0.03)


@pytest.fixture(scope="module")
def fastest_turn(fig2_fastest_turn):
    return fig2_fastest_turn


def test_turn_confirmed_by_simulation(fastest_turn):
    turn = fastest_turn
    T = turn.period
    traj = simulate(FIG2, turn.controller(2 * T), 12 * T, slip=AFFINE, x0=turn.cruise_state)
    pa = traj.period_averages()
    # before: straight at heading 0; after: straight at 90 degrees, at the cruise speed
    assert abs(pa.mean_heading[1]) < 1e-6
    assert pa.mean_heading[-1] == pytest.approx(math.pi / 2, abs=1e-6)
    assert pa.mean_speed[-1] == pytest.approx(0.2, rel=1e-4)
    assert np.max(np.abs(traj.tau)) <= 1.0 + 1e-9
    # the collocated heading at the end of the maneuver is the simulated one
    k = round((2 * T + turn.duration) / traj.t[1])
    assert traj.theta[k] == pytest.approx(turn.mesh_states[-1, 2], abs=1e-6)
    # the bisection found M feasible and M - 1 not
    trials = dict(turn.stats["trials"])
    assert trials[turn.intervals] and not trials[turn.intervals - 1]


@pytest.mark.slow
def test_min_time_turn_settles_faster_than_integral_law_and_mpc(fastest_turn):
    cmp = compare_turn(fastest_turn, after_periods=20)
    m = cmp.metrics
    for other in ("integral", "mpc"):
        assert m["optimal"]["settling_time"] < m[other]["settling_time"]
        assert m[other]["torque_violation"] == 0.0
    assert m["optimal"]["final_mean_heading_deg"] == pytest.approx(90.0, abs=1e-4)
    assert m["optimal"]["peak_torque"] <= 1.0 + 1e-9


def test_min_energy_turn_uses_less_energy():
    settings = TurnSettings(angle=math.pi / 4, v_ref=0.2, tau_max=1.0, samples_per_period=8)
    fast = optimal_turn(FIG2, 1.0, settings)
    cheap = optimal_turn(FIG2, 1.0, settings, objective="min_energy")
    assert cheap.duration >= fast.duration
    T = fast.period
    energies = []
    for turn in (fast, cheap):
        t_end = 2 * T + cheap.duration
        traj = simulate(
            FIG2, turn.controller(2 * T), t_end, x0=turn.cruise_state, points_per_period=512
        )
        keep = traj.t >= 2 * T - 1e-9
        energies.append(np.trapezoid((traj.tau * traj.omega)[keep], traj.t[keep]))
    # over the same window (the cheap maneuver's length), the cheap one spends no more
    assert energies[1] <= energies[0] + 1e-3 * abs(energies[0])


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"angle": 0.0}, "angle"),
        ({"angle": 4.0}, "angle"),
        ({"tau_max": 0.1}, "tau_max"),
        ({"objective": "fast"}, "objective"),
        ({"samples_per_period": 7}, "samples_per_period"),
        ({"rotor_speed_max": 1.0}, "rotor_speed_max"),
    ],
)
def test_invalid_turn_arguments(kw, name):
    args = {"angle": 1.0, "v_ref": 0.2, "Omega": 1.0, "tau_max": 1.0} | kw
    with pytest.raises(InvalidParameterError, match=name):
        optimal_turn(FIG2, **args)


def test_settings_object_and_keywords_are_one_call():
    """The settings object, the keyword shorthand and the deprecated ``v_mean`` solve the
    same problem: the same maneuver to the bit (an eighth-period grid, a 45 degree turn)."""
    settings = TurnSettings(angle=math.pi / 4, v_ref=0.2, tau_max=1.0, samples_per_period=8)
    by_object = optimal_turn(FIG2, 1.0, settings)
    by_keywords = optimal_turn(
        FIG2, Omega=1.0, angle=math.pi / 4, v_ref=0.2, tau_max=1.0, samples_per_period=8
    )
    with pytest.warns(DeprecationWarning, match="v_ref"):
        by_old_name = optimal_turn(
            FIG2, Omega=1.0, angle=math.pi / 4, v_mean=0.2, tau_max=1.0, samples_per_period=8
        )
    for other in (by_keywords, by_old_name):
        assert other.settings == settings
        np.testing.assert_array_equal(other.amplitudes, by_object.amplitudes)
        np.testing.assert_array_equal(other.offsets, by_object.offsets)
    with pytest.warns(DeprecationWarning, match="v_ref"):
        assert by_object.v_mean == by_object.v_ref == 0.2


def test_keyword_errors_name_the_field():
    with pytest.raises(TypeError, match="v_target"):  # not a field: listed with the fields
        optimal_turn(FIG2, 1.0, angle=1.0, v_target=0.2, tau_max=1.0)
    with pytest.raises(TypeError, match="v_mean"):
        optimal_turn(FIG2, 1.0, angle=1.0, v_ref=0.2, v_mean=0.2, tau_max=1.0)
    with pytest.raises(InvalidParameterError, match="Omega"):
        optimal_turn(FIG2, -1.0, angle=1.0, v_ref=0.2, tau_max=1.0)
    with pytest.raises(InvalidParameterError, match="settings"):
        optimal_turn(FIG2, 1.0, TurnComparisonSettings())


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"switch_periods": 1}, "switch_periods"),
        ({"after_periods": 3}, "after_periods"),
        ({"band_deg": 0.0}, "band_deg"),
        ({"controllers": ("integral", "pid")}, "controllers"),
        ({"controllers": "mpc"}, "controllers"),
        ({"points_per_period": 4}, "points_per_period"),
    ],
)
def test_invalid_comparison_settings(kw, name):
    with pytest.raises(InvalidParameterError, match=name):
        TurnComparisonSettings(**kw)
    assert TurnComparisonSettings(controllers=["mpc"]).controllers == ("mpc",)  # a TOML list


def test_turn_problem_file_maps_onto_the_settings(tmp_path):
    """The kind's table is TurnSettings itself; [comparison] and [foil_check] are the other
    methods' settings; the quick run is a transform of the comparison's settings only."""
    from swimopt.app.kinds import runner_for
    from swimopt.app.problems import load_problem
    from swimopt.optimal.turn_tracking import FoilTurnCheck

    p = load_problem("problems/turn_optimal.toml")
    runner = runner_for(p.kind)
    assert runner.Settings is TurnSettings
    assert p.settings == TurnSettings(angle=math.radians(90.0), v_ref=0.2, tau_max=1.0)
    assert p.tables["comparison"] == TurnComparisonSettings(controllers=("integral", "mpc"))
    assert p.tables["foil_check"] == FoilTurnCheck(
        cruise_periods=10, after_periods=20, steering_offset=0.5
    )
    quick = runner.quick_tables(p.tables)
    assert quick["comparison"].after_periods == 20 and p.tables["comparison"].after_periods == 40
    assert quick["foil_check"] is p.tables["foil_check"]
    assert runner.quick(p.settings) is p.settings  # the turn itself is the full one
    # a file without [comparison]: the defaults, shortened the same way
    text = open("problems/turn_optimal.toml").read()
    bare = tmp_path / "bare.toml"
    bare.write_text(text[: text.index("[comparison]")])
    q = load_problem(bare)
    assert q.tables["comparison"] is None
    assert runner.quick_tables(q.tables)["comparison"].after_periods == 20
