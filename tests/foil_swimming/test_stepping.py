"""The pieces the faster free swimmer and the shared stepping loop rest on, against independent
references: the far-wake expansion against direct summation, a trial step plus its convection
against the full step, the period means against closed forms, and the shared loop's pieces."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from swimopt._periods import period_means, trapezoid_period_means
from swimopt.controllers import OpenLoop
from swimopt.foil import BodyKinematics, PanelSolver, joukowski_foil
from swimopt.foil.free_swimming import DEFAULT_TORQUE, default_swimmer, simulate_free
from swimopt.foil.influence import panel_velocity
from swimopt.foil.stepping import PanelExtrapolation, periodic_extrapolation, run_steps
from swimopt.foil.wake import FarWakeExpansion, direct_velocity


def test_far_wake_expansion_equals_direct_summation():
    rng = np.random.default_rng(3)
    sources = 1.0 * np.exp(2j * np.pi * rng.random(400)) * (1 + 3 * rng.random(400)) + 0.3
    gamma = rng.normal(size=400)
    z0 = 0.3 + 0.0j
    targets = z0 + 0.5 * np.exp(2j * np.pi * rng.random(60)) * rng.random(60)  # |z - z0| <= R/2
    got = FarWakeExpansion(z0, sources, gamma).velocity(targets)
    ref = direct_velocity(targets, sources, gamma, 0.01)  # cores far out of reach: point vortices
    assert np.max(np.abs(got - ref)) < 1e-13 * np.max(np.abs(ref))


def _state_with_far_wake(solver: PanelSolver):
    """A flow state with free vortices both near the body and beyond its far radius."""
    rng = np.random.default_rng(5)
    near = 0.25 * np.exp(2j * np.pi * rng.random(40)) - 0.3
    far = 3.0 * np.exp(2j * np.pi * rng.random(60)) * (1 + rng.random(60))
    z = np.concatenate([near, far])
    z = z[~solver.foil.contains(z)]
    g = 1e-3 * rng.normal(size=z.size)
    s0 = solver.initial_state(BodyKinematics(t=0.0))
    vel = 0.01 * np.exp(2j * np.pi * rng.random(z.size))
    return replace(s0, wake_z=z, wake_gamma=g, wake_velocity=vel, wake_panel=0.001 + 0.0005j)


def test_trial_step_plus_convection_equals_the_full_step():
    """advance(convect=False) (far wake by expansion, no convection velocities) followed by
    with_convection gives the loads and the state of the full step to round-off, and the
    convection velocity is the body's panels plus the vortices' mutual induction, evaluated here
    independently (panel_velocity + direct_velocity at the vortices)."""
    sw = default_swimmer(n_panels=48)
    solver = sw.solver()
    state = _state_with_far_wake(solver)
    kin = BodyKinematics(t=0.01, x=0.001, y=-0.0005, theta=0.02, u=0.1, v=0.02, omega=0.5)
    full, loads = solver.advance(state, kin, 0.01)
    trial, tloads = solver.advance(state, kin, 0.01, convect=False)
    assert np.all(np.isnan(trial.wake_velocity))
    assert solver._far_cache[2].size > 30  # the far expansion is really used
    assert tloads.force == pytest.approx(loads.force, rel=1e-12, abs=1e-12)
    assert tloads.moment == pytest.approx(loads.moment, rel=1e-12, abs=1e-12)
    np.testing.assert_allclose(trial.sigma, full.sigma, rtol=1e-11, atol=1e-13)
    done = solver.with_convection(trial)
    np.testing.assert_allclose(done.wake_velocity, full.wake_velocity, rtol=1e-10, atol=1e-14)
    zb = kin.to_body(full.wake_z)
    ref = panel_velocity(zb, solver.znodes, full.sigma, full.gamma)
    ref = ref + direct_velocity(zb, zb, full.wake_gamma, solver.core_radius)
    got = solver.convection_velocity(zb, full.wake_gamma, full.sigma, full.gamma)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(kin.rotate_to_inertial(ref), full.wake_velocity, rtol=1e-9,
                               atol=1e-14)  # fmt: skip


def test_strong_and_legacy_coupling_agree():
    """The faster strong coupling against the legacy path (every trial a full flow step). They
    iterate differently (predictor, Jacobian), so each is converged tightly: at the default
    ``tol`` (1e-8 of ``chord Omega``, 2e-8 m/s here) they may differ by twice that."""
    sw = default_swimmer(n_panels=32)
    ctrl = OpenLoop(A=DEFAULT_TORQUE, Omega=2 * math.pi)
    a = simulate_free(sw, ctrl, 1.0, steps_per_period=16, tol=1e-11)
    b = simulate_free(sw, ctrl, 1.0, steps_per_period=16, coupling="legacy", tol=1e-11)
    for name in ("u_x", "v", "omega", "x", "y", "theta"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-8)
    assert a.stats["coupling"] == "strong" and b.stats["coupling"] == "legacy"


def test_period_means_against_closed_forms():
    """x = V t + a sin(W t), theta = th0 + b cos(W t): the per-period mean velocity is V along
    x, the mean heading th0 (the trapezoidal rule is exact on a sampled harmonic)."""
    N, n, W = 16, 5, 2 * math.pi / 0.7
    t = np.arange(n * N + 3) * (2 * math.pi / W) / N
    x = 0.3 * t + 0.05 * np.sin(W * t)
    y = np.zeros_like(t)
    th0 = 0.2
    theta = th0 + 0.1 * np.cos(W * t)
    u = 0.4 + 0.1 * np.sin(2 * W * t)
    m = period_means(t, x, y, theta, u, samples_per_period=N, period=2 * math.pi / W)
    assert m.t_start.size == n
    np.testing.assert_allclose(m.mean_velocity[:, 0], 0.3, rtol=1e-12)
    np.testing.assert_allclose(m.mean_heading, th0, rtol=1e-12)
    np.testing.assert_allclose(m.mean_u_x, 0.4, rtol=1e-12)
    np.testing.assert_allclose(m.mean_speed, 0.3 * math.cos(th0), rtol=1e-12)
    np.testing.assert_allclose(trapezoid_period_means(t, N, n), 0.7 * (np.arange(n) + 0.5),
                               rtol=1e-12)  # fmt: skip


def test_shared_loop_pieces():
    seen = []
    assert run_steps(lambda k: seen.append(k) or k == 3, 10, start=1) == 4
    assert seen == [1, 2, 3]
    p = PanelExtrapolation()
    assert p.next(1j, 0) is None and p.next(2j, 1) is None
    assert p.next(3j, 2) == 4j and p.previous == 3j


def test_periodic_predictor_is_exact_for_a_cycle_with_a_quadratic_drift():
    """``x_k = sin(2 pi k / N) + c k^2``: the change over a period is linear in k, so the
    periodic predictor of degree 1 or 2 is exact (closed form), and the quadratic drift defeats
    a polynomial extrapolation of the cycle itself (error of the order of the cycle's own
    fifth difference)."""
    N = 32

    def x(k):
        return math.sin(2 * math.pi * k / N) + 1e-3 * k**2 + 0.5j * math.cos(2 * math.pi * k / N)

    k = 90
    hist = [x(k - j) for j in range(N + 3)]
    for order in (1, 2):
        assert abs(periodic_extrapolation(hist, N, order) - x(k + 1)) < 1e-12
    p = PanelExtrapolation(order=2, period=N, fallback_order=4)
    guesses = [p.next(x(j), j) for j in range(k + 1)]
    assert len(p.history) == N + 3
    assert abs(guesses[-1] - x(k + 1)) < 1e-12
    # before a period and three panels exist: the quartic extrapolation (fallback_order=4)
    quartic = 5 * x(9) - 10 * x(8) + 10 * x(7) - 5 * x(6) + x(5)
    assert abs(guesses[9] - quartic) < 1e-12 and abs(guesses[9] - x(10)) > 1e-6


def test_convection_velocity_of_a_single_vortex_far_from_the_body():
    """One free vortex far from the body: no self induction, so its convection velocity is the
    body's field alone, here the bound circulation's (no sources), which far away is that of a
    point vortex ``L gamma`` at the body (closed form, to the dipole-order correction)."""
    foil = joukowski_foil(epsilon=0.1, n_panels=200, chord=1.0)
    solver = PanelSolver(foil)
    z = np.array([10.0 + 6.0j])
    gamma = 0.1
    got = solver.convection_velocity(z, np.array([1.0]), np.zeros(200), gamma)
    # far from the body the bound vortex acts as a point vortex L gamma at the body
    Gamma = gamma * foil.perimeter
    # about the sheet's own centre (perimeter-weighted) the dipole term vanishes: the rest is
    # quadrupole, (chord / distance)^2 ~ 1e-2 times a small coefficient
    zc = np.sum(foil.panel_lengths * foil.midpoints) / foil.perimeter
    ref = 1j * Gamma * (z - zc) / (2 * math.pi * abs(z - zc) ** 2)
    assert abs(got[0] - ref[0]) < 5e-3 * abs(ref[0])
