"""Optimal gaits on the Fig. 2 sleigh, checked against independent references:
direct simulation of the waveform (CVODES via swimopt.simulate and scipy), finite
differences of the simulated period map, Liouville's formula, the energy balance, a
finer mesh and a second start."""

import math

import numpy as np
import pytest

from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.optimal import cosine_baseline, optimize_gait, simulate_gait
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
AFFINE = Slip(A_y=0.03, B_y=0.03)
SLIPS = {"homogeneous": None, "affine": AFFINE}


@pytest.fixture(scope="module", params=list(SLIPS))
def fastest(request):
    slip = SLIPS[request.param]
    return slip, optimize_gait(FIG2, Omega=1.0, tau_max=1.0, slip=slip)


def _displacement_speed(traj, T):
    """Distance over the last period of a simulated trajectory over T."""
    n = traj.points_per_period
    return math.hypot(traj.x[-1] - traj.x[-1 - n], traj.y[-1] - traj.y[-1 - n]) / T


def test_max_speed_beats_best_cosine_by_half(fastest):
    slip, g = fastest
    # the best cosine, measured independently: a long simulation from rest at A = tau_max
    T = 2 * math.pi
    traj = simulate(FIG2, CosineTorque(A=1.0, Omega=1.0), 80 * T, slip=slip)
    v_cos = _displacement_speed(traj, T)
    assert g.baseline.mean_speed == pytest.approx(v_cos, rel=1e-6)
    # stated margin: the bang-bang (square) wave swims >= 50 % faster (measured 57 %)
    assert g.mean_speed > 1.5 * v_cos
    assert g.peak_torque <= 1.0 + 1e-9
    # the optimum is bang-bang: |tau| = tau_max except at most two switching intervals
    assert np.sum(np.abs(np.abs(g.controls) - 1.0) > 1e-3) <= 2


def test_optimized_orbit_confirmed_by_simulation(fastest):
    slip, g = fastest
    # swimopt.simulate (CVODES) plays the zero-order hold at T/N: exact for a piecewise gait
    traj = simulate(FIG2, g.controller(), 3 * g.period, slip=slip, x0=g.initial_state())
    assert _displacement_speed(traj, g.period) == pytest.approx(g.mean_speed, rel=1e-6)
    # and from rest, the swimmer settles on it (a stable limit cycle)
    traj = simulate(FIG2, g.controller(), 60 * g.period, slip=slip)
    assert _displacement_speed(traj, g.period) == pytest.approx(g.mean_speed, rel=1e-6)
    rep = simulate_gait(g)  # scipy DOP853, interval by interval
    assert rep.mean_speed == pytest.approx(g.mean_speed, rel=1e-6)
    assert rep.periodicity_error < 1e-7


def test_floquet_multipliers_against_finite_differences(fastest):
    _, g = fastest
    s0 = g.initial_state()

    def period_map(v):
        x0 = s0.copy()
        x0[:2] = v
        return simulate_gait(g, x0=x0, rtol=1e-12).final_state[:2]

    h = 1e-6
    M = np.column_stack(
        [(period_map(s0[:2] + h * e) - period_map(s0[:2] - h * e)) / (2 * h) for e in np.eye(2)]
    )
    mu_fd = np.sort(np.abs(np.linalg.eigvals(M)))
    assert np.sort(np.abs(g.multipliers)) == pytest.approx(mu_fd, abs=1e-6)
    assert g.is_stable and g.status == "stable"
    # Liouville: det M = exp(-T (c/m + m b u_c / alpha))
    u_c = np.mean(g.state(np.linspace(0, g.period, 4001)[:-1])[:, 0])
    det = math.exp(-g.period * (FIG2.c / FIG2.m + FIG2.mb * u_c / FIG2.alpha))
    assert np.linalg.det(g.monodromy) == pytest.approx(det, rel=1e-5)


def test_finer_mesh_and_second_start_agree(fastest):
    slip, g = fastest
    fine = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, slip=slip, intervals=64, compare=False)
    assert fine.mean_speed == pytest.approx(g.mean_speed, rel=2e-3)
    assert fine.mean_speed >= g.mean_speed - 1e-9  # a finer control mesh can only help
    four = optimize_gait(
        FIG2, Omega=1.0, tau_max=1.0, slip=slip, control="fourier", harmonics=9, compare=False
    )
    # a smooth Fourier waveform approaches the square wave from below
    assert g.baseline.mean_speed < four.mean_speed <= fine.mean_speed * (1 + 1e-6)
    assert simulate_gait(four).mean_speed == pytest.approx(four.mean_speed, rel=1e-6)


def test_mean_power_is_the_dissipation():
    """Energy balance of (7)-(8) with u_y = 0: mean(tau omega) = c mean(u_x^2)."""
    g = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, objective="min_cost_of_transport", v_ref=0.2)
    t = np.linspace(0, g.period, 20001)
    rep = simulate_gait(g, periods=1)
    u = g.state(t)[:, 0]
    dissipation = FIG2.c * np.trapezoid(u**2, t) / g.period
    assert rep.mean_power == pytest.approx(dissipation, rel=1e-6)
    assert g.mean_power == pytest.approx(rep.mean_power, rel=1e-6)
    assert g.mean_speed == pytest.approx(0.2, rel=1e-9)
    assert rep.mean_speed == pytest.approx(0.2, rel=1e-6)


def test_min_cost_of_transport_at_turn_speed_beats_cosine():
    for slip in SLIPS.values():
        g = optimize_gait(
            FIG2,
            Omega=1.0,
            tau_max=1.0,
            slip=slip,
            objective="min_cost_of_transport",
            v_ref=0.2,
        )
        rep, rep_cos = simulate_gait(g), simulate_gait(g.baseline)
        cot, cot_cos = rep.mean_power / rep.mean_speed, rep_cos.mean_power / 0.2
        assert rep_cos.mean_speed == pytest.approx(0.2, rel=1e-6)
        assert cot <= cot_cos * (1 + 1e-9)


def test_rotor_speed_bound_and_model():
    g = optimize_gait(
        FIG2, Omega=1.0, tau_max=1.0, rotor_inertia=0.5, rotor_speed_max=2.0, compare=False
    )
    rep = simulate_gait(g)
    # the bound holds at the mesh and collocation points; in between to 1e-4
    assert rep.max_rotor_relative_speed <= 2.0 * (1 + 1e-4)
    assert rep.mean_speed == pytest.approx(g.mean_speed, rel=1e-6)
    free = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False)
    # the bound is active (the free optimum spins the rotor faster) and costs speed
    assert simulate_gait(free).mean_speed > g.mean_speed
    Om_r = g.state(np.linspace(0, g.period, 400))[:, 3]
    assert np.ptp(Om_r) > 0  # the rotor does spin


def test_lost_negative_power_costs_more():
    kw = dict(Omega=1.0, tau_max=1.0, objective="min_cost_of_transport", v_ref=0.2)
    counts = optimize_gait(FIG2, **kw, compare=False)
    lost = optimize_gait(FIG2, **kw, negative_power="lost", rotor_inertia=1.0, compare=False)
    rep = simulate_gait(lost)
    assert rep.mean_positive_power >= rep.mean_power - 1e-12
    assert lost.cost_of_transport >= counts.cost_of_transport - 1e-6
    assert rep.mean_positive_power == pytest.approx(lost.mean_positive_power, rel=2e-2)


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"tau_max": -1.0}, "tau_max"),
        ({"objective": "fastest"}, "objective"),
        ({"control": "spline"}, "control"),
        ({"objective": "min_torque_rms"}, "v_ref"),
        ({"rotor_speed_max": 1.0}, "rotor_speed_max"),
        ({"turn_rate": 5.0}, "turn_rate"),
        ({"negative_power": "ignored"}, "negative_power"),
        ({"intervals": 3}, "intervals"),
        ({"slip": "affine"}, "slip"),
    ],
)
def test_invalid_arguments_are_named(kw, name):
    args = {"Omega": 1.0, "tau_max": 1.0} | kw
    with pytest.raises(InvalidParameterError, match=name):
        optimize_gait(FIG2, **args)


def test_unreachable_target_raises_convergence_error():
    with pytest.raises(ConvergenceError):
        optimize_gait(FIG2, Omega=1.0, tau_max=0.1, objective="min_torque_rms", v_ref=5.0)
    with pytest.raises(ConvergenceError):
        cosine_baseline(FIG2, Omega=1.0, tau_max=0.1, objective="min_torque_rms", v_ref=5.0)


def test_result_is_frozen_and_saves(tmp_path, fastest):
    _, g = fastest
    with pytest.raises(AttributeError):
        g.mean_speed = 0
    g.save(tmp_path)
    assert (tmp_path / "gait.json").exists() and (tmp_path / "gait.csv").exists()
    fig = g.plot()
    assert len(fig.axes) == 3


def test_stability_margin_post_check(fastest):
    from dataclasses import replace

    _, g = fastest

    def margin(m):
        return replace(g, settings=replace(g.settings, stability_margin=m))

    assert margin(0.5).status == "stable"  # |mu| ~ 0.19
    assert margin(0.9).status == "below margin"
    assert replace(g, monodromy=np.diag([1.2, 0.1])).status == "unstable"


def test_the_replay_is_a_dataclass_with_deprecated_dict_reads(fastest):
    """simulate_gait returns a GaitReplay; replay["mean_speed"] reads, warned, one round."""
    from swimopt.optimal import GaitReplay

    _, g = fastest
    rep = simulate_gait(g)
    assert isinstance(rep, GaitReplay) and rep.max_rotor_relative_speed is None
    assert rep.mean_speed == pytest.approx(g.mean_speed, rel=1e-6)
    with pytest.warns(DeprecationWarning, match=r"\.mean_speed"):
        assert rep["mean_speed"] == rep.mean_speed
    with pytest.raises(KeyError):
        rep["speed"]
    d = rep.to_dict()
    assert "states" not in d and len(d["final_state"]) == 5


def test_a_replay_from_a_far_off_state_ends_with_a_named_error(monkeypatch):
    """A property case replayed from ``u_x = 1e12``: the turning rate's dynamics became so
    fast that DOP853 stepped 1e-11 time units at a time without end. Each mesh interval now
    has a budget of right-hand-side evaluations; the gait's own replay needs about 200 at
    rtol 1e-16 (so a budget of 2,000 still passes it) and the far-off start overruns it."""
    import swimopt.optimal.optimize as optimize_module

    gait = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, intervals=8, compare=False)
    monkeypatch.setattr(optimize_module, "MAX_INTERVAL_EVALUATIONS", 2_000)
    replay = simulate_gait(gait, rtol=1e-16, atol=1e-16)
    assert replay.mean_speed == pytest.approx(gait.mean_speed, rel=1e-6)
    with pytest.raises(ConvergenceError, match="right-hand-side evaluations") as info:
        simulate_gait(gait, periods=6, rtol=1e-10, atol=1e-12, x0=[1e12, 0, 1e-12, 0, 0])
    assert info.value.status == "evaluation budget exceeded"
