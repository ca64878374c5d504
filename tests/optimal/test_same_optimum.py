"""The globalized optimizers find the same optimum from any start (issue 19).

IPOPT's path depends on the last bits of its start, and those differ between machines (the
BLAS kernel that computes the cosine-orbit guess): 1e-14 apart, the margin gait used to land
on 0.4615 or 0.4925 and the lost-power gait on three optima or the iteration cap. Here every
start vector IPOPT receives is perturbed by seeded relative noise of 1e-12 (the machine
difference, magnified), for each shipped optimization problem and the margin case, and the
optimum's level must agree with the unperturbed one to 1e-6 (also for the lost-power gait of
issue 19). The default run perturbs with one seed per problem; the slow run with ten.

Independent levels: the square wave (the max-speed gait of the homogeneous sleigh) on a
fine mesh by direct simulation, and the replay of every optimum.
"""

import math
from functools import cache

import numpy as np
import pytest

import swimopt.optimal.optimize as optimize_module
import swimopt.optimal.turn as turn_module
from swimopt.app.problems import load_problem
from swimopt.errors import InvalidParameterError
from swimopt.optimal import PlayedWaveform, optimal_turn, optimize_gait, simulate_gait
from swimopt.sleigh import SleighParams, simulate

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
REL = 1e-6  # the agreement asked of the optimum's level


def _gait_problem(name):
    p = load_problem(f"problems/{name}.toml")
    return lambda: optimize_gait(p.sleigh, p.forcing.Omega, p.settings, slip=p.slip)


def _turn_problem():
    p = load_problem("problems/turn_optimal.toml")
    return lambda: optimal_turn(p.sleigh, p.forcing.Omega, p.settings, slip=p.slip)


def _margin_problem():
    return lambda: optimize_gait(
        FIG2, Omega=1.0, tau_max=1.0, free_period=True, stability_margin=0.933, compare=False
    )


def _lost_power_problem():
    """The issue's worst case (min cost of transport, negative power lost, rotor): 2/11
    perturbed starts hit the iteration cap and the rest landed on 0.809426, 0.809530 or
    0.817774 (mirror and symmetric variants of one pulse shape on the mesh)."""
    return lambda: optimize_gait(
        FIG2, Omega=1.0, tau_max=1.0, objective="min_cost_of_transport", v_ref=0.2,
        negative_power="lost", rotor_inertia=1.0, compare=False,
    )  # fmt: skip


PROBLEMS = {
    "gait_max_speed": lambda: _gait_problem("gait_max_speed"),
    "gait_cost_of_transport": lambda: _gait_problem("gait_cost_of_transport"),
    "turn_optimal": _turn_problem,
    "margin": _margin_problem,
    "lost_power": _lost_power_problem,
}


def _levels(result) -> dict:
    """What must not depend on the start: the optimum's level and its defining numbers."""
    if hasattr(result, "mean_speed"):  # a Gait
        return {"objective": result.objective_value, "mean_speed": result.mean_speed,
                "period": result.period}  # fmt: skip
    return {"duration": result.duration, "objective": result.stats["objective"],
            "energy": result.energy}  # fmt: skip


@cache
def _reference(name):
    return _levels(PROBLEMS[name]()())


def _perturbed(monkeypatch, seed):
    """Every x0 handed to IPOPT (gaits, their baselines, turns) times 1 + 1e-12 N(0, 1)."""
    rng = np.random.default_rng(seed)
    for module in (optimize_module, turn_module):
        real = module._solve

        def solve(solver, *, _real=real, **args):
            x0 = np.asarray(args["x0"], float)
            args["x0"] = x0 * (1.0 + 1e-12 * rng.standard_normal(x0.shape))
            return _real(solver, **args)

        monkeypatch.setattr(module, "_solve", solve)


def _check(name, seeds, monkeypatch):
    ref = _reference(name)
    for seed in seeds:
        with monkeypatch.context() as m:
            _perturbed(m, seed)
            got = _levels(PROBLEMS[name]()())
        for key, value in ref.items():
            assert got[key] == pytest.approx(value, rel=REL), (name, seed, key)


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_a_perturbed_start_gives_the_same_optimum(name, monkeypatch):
    _check(name, [19], monkeypatch)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(PROBLEMS))
def test_ten_perturbed_starts_give_the_same_optimum(name, monkeypatch):
    _check(name, range(10), monkeypatch)


def _square_wave_speed(N: int, periods: int = 60, shift: float = 0.0, slip=None) -> float:
    """The square wave sign(cos(2 pi (s - shift))) sampled on N intervals, simulated from
    rest (CVODES)."""
    T = 2 * math.pi
    values = tuple(float(np.sign(np.cos(2 * math.pi * ((k + 0.5) / N - shift)))) for k in range(N))
    traj = simulate(FIG2, PlayedWaveform(values, 1.0), periods * T, slip=slip)
    n = traj.points_per_period
    return math.hypot(traj.x[-1] - traj.x[-1 - n], traj.y[-1] - traj.y[-1 - n]) / T


def test_max_speed_level_is_the_square_wave():
    """The max-speed gait of the homogeneous sleigh is the square wave: on N = 32 the
    optimum can only beat the sampled square wave, and it is within 1e-3 of the square
    wave on a fine mesh (N = 256), both simulated independently."""
    g = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False)
    assert g.mean_speed >= _square_wave_speed(32) * (1 - 1e-7)
    assert g.mean_speed == pytest.approx(_square_wave_speed(256), rel=1e-3)
    assert simulate_gait(g).mean_speed == pytest.approx(g.mean_speed, rel=1e-6)


def test_max_speed_under_slip_beats_every_square_phase():
    """With the shipped problem's affine slip the phase matters, and each phase of the
    bang-bang gait is a local optimum on the mesh (the baseline-cosine start alone ended at
    0.388415, below the square wave delayed by T / 8: 0.391864). The optimum must be at
    least as fast as the square wave at every phase k / 8, each simulated independently."""
    p = load_problem("problems/gait_max_speed.toml")
    g = optimize_gait(p.sleigh, Omega=1.0, tau_max=1.0, slip=p.slip, compare=False)
    best = max(_square_wave_speed(32, 30, k / 8, p.slip) for k in range(8))
    assert g.mean_speed >= best * (1 - 1e-7)
    assert g.mean_speed == pytest.approx(best, rel=1e-2)  # bang-bang: near a square wave
    assert simulate_gait(g).mean_speed == pytest.approx(g.mean_speed, rel=1e-6)


def test_result_records_its_starts():
    g = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False, starts=4)
    names = [s["start"] for s in g.stats["starts"]]
    assert names == ["first", "square", "cosine 1 tau_max", "cosine 0.5 tau_max"]
    assert g.stats["start"] in names and g.stats["effort"] == 4
    assert all(
        {"status", "objective", "iterations", "wall_time_s"} <= set(s) for s in g.stats["starts"]
    )
    ok = [s["objective"] for s in g.stats["starts"] if s["objective"] is not None]
    assert g.mean_speed == pytest.approx(max(ok), rel=1e-7)  # the best is kept
    assert g.stats["optima_spread"] == pytest.approx((max(ok) - min(ok)) / max(ok), abs=1e-12)
    assert g.stats["local_optima"][-1] == pytest.approx(max(ok), rel=1e-7)


@pytest.mark.parametrize("bad", ["many", 0, 65, True, 2.0])
def test_starts_validated(bad):
    with pytest.raises(InvalidParameterError, match="starts"):
        optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False, starts=bad)
    with pytest.raises(InvalidParameterError, match="starts"):
        optimal_turn(FIG2, 1.0, angle=1.0, v_ref=0.2, tau_max=1.0, starts=bad)
