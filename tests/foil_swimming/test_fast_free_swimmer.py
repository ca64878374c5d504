"""The pieces of the faster free swimmer (issue 14 item 5) against independent references: the
cluster expansions and the body's far-field series against direct summation, the held wake
induction against the full sum, the polynomial predictor on polynomials, and the whole strong
coupling against the legacy one on a maneuver with a turn (slow)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swimopt.controllers import HeadingSchedule, IntegralHeading
from swimopt.foil.free_swimming import STRONG_TOL, default_swimmer, simulate_free
from swimopt.foil.influence import panel_velocity
from swimopt.foil.stepping import PanelExtrapolation, extrapolation_weights
from swimopt.foil.wake import (
    HeldMutualInduction,
    at_cluster_velocity,
    cluster_velocity,
    direct_velocity,
    wake_velocity,
)
from swimopt.torque import CosineTorque, OpenLoop

DELTA = 0.018  # the default swimmer's core radius (m)


def _wake(n: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """A spread-out wake: an old part far downstream and a young, dense part near the origin."""
    rng = np.random.default_rng(seed)
    old = -3.0 + 2.0 * rng.normal(size=n - 120) + 1j * rng.normal(size=n - 120)
    young = 0.4 * rng.normal(size=120) + 0.2j * rng.normal(size=120)
    return np.concatenate([old, young]), 1e-2 * rng.normal(size=n)


def test_cluster_expansions_equal_direct_summation():
    z, g = _wake(900)
    src, tgt = z[-120:], z[:-120]
    ref = direct_velocity(tgt, src, g[-120:], DELTA)
    got = cluster_velocity(tgt, src, g[-120:], DELTA)
    assert np.max(np.abs(got - ref)) < 1e-13 * np.max(np.abs(ref))
    ref = direct_velocity(src, tgt, g[:-120], DELTA)
    got = at_cluster_velocity(src, tgt, g[:-120], DELTA)
    assert np.max(np.abs(got - ref)) < 1e-13 * np.max(np.abs(ref))


def test_body_far_field_series_equals_the_panel_sum():
    solver = default_swimmer().solver()
    rng = np.random.default_rng(2)
    z = 3.0 * (rng.random(600) - 0.3) + 1.5j * (rng.random(600) - 0.5)
    z = z[~solver.foil.contains(z)]
    sigma, gamma = rng.normal(size=solver.n_panels), 0.4
    far = np.abs(z) >= solver._mp_radius
    assert far.sum() > 300 and (~far).sum() > 20  # both paths are exercised
    ref = panel_velocity(z, solver.znodes, sigma, gamma)
    got = solver._panels_at_expanded(z, sigma, gamma)
    assert np.max(np.abs(got - ref)) < 1e-13 * np.max(np.abs(ref))


def test_held_mutual_induction_against_the_full_sum():
    z, g = _wake(1000)
    full = wake_velocity(np.zeros(0, complex), z, g, DELTA)[1]
    exact = HeldMutualInduction(DELTA, every=1)
    np.testing.assert_array_equal(exact.velocity(z, g), full)
    held = HeldMutualInduction(DELTA, every=4, active=200, min_vortices=400)
    np.testing.assert_allclose(held.velocity(z[:-3], g[:-3]), wake_velocity(
        np.zeros(0, complex), z[:-3], g[:-3], DELTA)[1], rtol=0, atol=1e-15)  # fmt: skip
    assert held.n_bulk == 997 - 200 and held.full_sums == 1
    # unmoved positions, three vortices shed since the refresh: held + exact parts = full sum
    got = held.velocity(z, g)
    assert held.full_sums == 1 and held.age == 1
    assert np.max(np.abs(got - full)) < 1e-10 * np.max(np.abs(full))  # FMM: about 1e-11
    # moved positions: the active vortices (and the active part at the bulk) stay exact
    rng = np.random.default_rng(1)
    z2 = z + 0.01 * (rng.normal(size=z.size) + 1j * rng.normal(size=z.size))
    got = held.velocity(z2, g)
    ref = wake_velocity(np.zeros(0, complex), z2, g, DELTA)[1]
    nb = held.n_bulk
    assert np.max(np.abs(got[nb:] - ref[nb:])) < 1e-10 * np.max(np.abs(ref))
    # a checkpointed copy continues identically, and the refresh comes after `every` steps
    copy = HeldMutualInduction(DELTA, every=4, active=200, min_vortices=400)
    copy.restore(held.state())
    np.testing.assert_array_equal(copy.velocity(z2, g), held.velocity(z2, g))
    assert held.age == 3
    np.testing.assert_array_equal(held.velocity(z2, g), ref)
    assert held.full_sums == 2 and held.age == 0


def test_polynomial_predictor_is_exact_on_polynomials():
    for n in range(1, 6):
        w = extrapolation_weights(n)
        assert sum(w) == 1
        t = np.arange(n + 1, dtype=float)
        poly = 0.3 - 1.1 * t + 0.7 * t**2 - 0.2 * t**3 + 0.05 * t**n  # degree <= max(3, n)
        if n >= 3:  # newest first: the value at t = -1 from t = 0, 1, ..., n
            ref = 0.3 + 1.1 + 0.7 + 0.2 + 0.05 * (-1.0) ** n
            assert sum(wj * p for wj, p in zip(w, poly, strict=True)) == pytest.approx(ref)
    p = PanelExtrapolation(order=4)
    vals = [complex(k**4 - 2 * k, k**2) for k in range(8)]
    guesses = [p.next(v, k) for k, v in enumerate(vals)]
    assert guesses[0] is None and guesses[1] is None
    assert guesses[6] == pytest.approx(vals[7], abs=1e-9)  # four past panels and the current


@pytest.mark.slow
def test_strong_coupling_matches_legacy_on_a_turning_maneuver():
    """The default (strong) coupling against the legacy one (every trial a full flow step, the
    full convection sum at every step, as before issue 14) on 14 s of the default swimmer under
    the integral heading law with a 90 degree turn at 7 s: the issue's tolerances, mean speed
    within 0.1% and final mean heading within 0.1 degree, with the held far wake in use (the
    wake passes 400 vortices) and fewer flow solves per step."""
    sw = default_swimmer()

    def run(coupling: str):
        schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (7.0, 90.0)])
        torque = CosineTorque(A=8.0, Omega=2 * math.pi)
        ctrl = IntegralHeading(torque, K_I=0.25, samples_per_period=16, schedule=schedule)
        return simulate_free(sw, ctrl, 14.0, coupling=coupling)

    fast, legacy = run("strong"), run("legacy")
    pf, pl = fast.period_averages(), legacy.period_averages()
    assert pf.mean_speed[-1] == pytest.approx(pl.mean_speed[-1], rel=1e-3)
    assert math.degrees(abs(pf.mean_heading[-1] - pl.mean_heading[-1])) < 0.1
    assert math.degrees(pl.mean_heading[-1]) > 45.0  # the turn is well under way
    steps = fast.t.size - 1
    assert fast.stats["full_wake_sums"] < steps - 20  # the held far wake was used
    assert fast.stats["solver_calls"] < 0.95 * legacy.stats["solver_calls"]


def test_run_accuracy_is_the_worst_accepted_correction():
    """FreeSwimRun.accuracy: within tol when no step was flagged, the recorded maximum."""
    sw = default_swimmer()
    run = simulate_free(sw, OpenLoop(A=8.1, Omega=2 * math.pi), 0.5, steps_per_period=16)
    assert run.stats["steps_inexact"] == 0
    assert run.stats["tol"] == STRONG_TOL == 1e-10  # the strong coupling's default (issue 22)
    assert 0 < run.accuracy <= run.stats["tol"]
    assert run.accuracy == float(np.max(run.correction[1:]))
