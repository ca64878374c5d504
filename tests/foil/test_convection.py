"""The velocity that convects the free vortices, against an independent evaluation.

After every step the solver stores, for each free vortex, the fluid velocity there (inertial
components); the next step moves the vortex with it. That velocity is the sum of

* the body's panels: constant source densities ``sigma_j`` and the uniform vortex density
  ``gamma`` on each straight panel, and
* the other free vortices, with the Gaussian (Lamb-Oseen) core of radius ``delta``.

Here both parts are evaluated from scratch: the panels by Gauss-Legendre quadrature of the point
source and point vortex along each panel (``u - i v = (sigma - i gamma) / (2 pi (z - zeta))``
integrated over the panel, refined near the target), not by the solver's closed-form logarithm;
the vortices by an explicit pairwise sum. Dropping either part, or flipping the sign of the
vortices' mutual induction, moves the stored velocity by far more than the tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from swimopt.foil import PanelSolver, PitchPlunge, naca4

TWO_PI = 2 * np.pi


def panel_velocity_quadrature(z, nodes, sigma, gamma, n_gauss=24):
    """Velocity ``u + i v`` at ``z`` of straight panels ``nodes[j] -> nodes[j+1]`` carrying the
    source density ``sigma[j]`` and the vortex density ``gamma`` (counter-clockwise positive), by
    Gauss-Legendre quadrature; a panel closer to a target than twice its length is split into
    halves recursively (down to 1/1024 of it), so the quadrature stays accurate near the body."""
    x, w = np.polynomial.legendre.leggauss(n_gauss)

    def segment(zt, a, b, s, depth):
        length = abs(b - a)
        mid = 0.5 * (a + b)
        if depth < 10 and abs(zt - mid) < 2 * length:
            return segment(zt, a, mid, s, depth + 1) + segment(zt, mid, b, s, depth + 1)
        zeta = mid + 0.5 * (b - a) * x
        conj_vel = np.sum(w * 0.5 * length * s / (TWO_PI * (zt - zeta)))  # u - i v
        return np.conj(conj_vel)

    out = np.zeros(len(z), dtype=complex)
    for i, zt in enumerate(z):
        for j in range(len(nodes) - 1):
            out[i] += segment(zt, nodes[j], nodes[j + 1], sigma[j] - 1j * gamma, 0)
    return out


def vortex_velocity_pairwise(z, gamma, delta):
    """Velocity at each vortex of all the others, Gaussian core ``delta``, by an explicit sum."""
    out = np.zeros(len(z), dtype=complex)
    for i in range(len(z)):
        for j in range(len(z)):
            if i == j:
                continue
            d = z[i] - z[j]
            r2 = abs(d) ** 2
            out[i] += 1j * gamma[j] * d * (1 - np.exp(-r2 / delta**2)) / (TWO_PI * r2)
    return out


@pytest.fixture(scope="module")
def shedding_state():
    """A NACA 0012 in strong combined pitch and plunge after 40 steps (40 free vortices)."""
    foil = naca4("0012", n_panels=40)
    solver = PanelSolver(foil, wake_method="direct")
    motion = PitchPlunge(plunge_amplitude=0.3, pitch_amplitude=0.3, frequency=0.5, pivot=0.3)
    dt = 0.05
    state = solver.initial_state(motion.kinematics(0.0))
    for k in range(1, 41):
        state, _ = solver.advance(state, motion.kinematics(k * dt), dt)
    return foil, solver, state


def test_convection_velocity_is_body_plus_wake(shedding_state):
    foil, solver, state = shedding_state
    kin = state.kinematics
    zb = kin.to_body(state.wake_z)
    assert zb.size == 40 and np.max(np.abs(state.wake_gamma)) > 1e-3
    body = panel_velocity_quadrature(zb, foil.z_nodes, state.sigma, state.gamma)
    wake = vortex_velocity_pairwise(zb, state.wake_gamma, solver.core_radius)
    expected = kin.rotate_to_inertial(body + wake)
    scale = np.max(np.abs(expected))
    err = np.abs(state.wake_velocity - expected)
    assert np.max(err) < 1e-6 * scale
    # the test has teeth: each part is far above the tolerance at the vortices
    assert np.max(np.abs(body)) > 0.1 * scale
    assert np.max(np.abs(wake)) > 0.1 * scale


def test_convection_velocity_moves_the_vortices(shedding_state):
    """The next step moves each free vortex by ``dt`` times the stored velocity (explicit Euler),
    whatever the trial kinematics of that step."""
    foil, solver, state = shedding_state
    motion = PitchPlunge(plunge_amplitude=0.3, pitch_amplitude=0.3, frequency=0.5, pivot=0.3)
    dt = 0.05
    kin = motion.kinematics(state.t + dt)
    new, _ = solver.advance(state, kin, dt)
    body = panel_velocity_quadrature(
        state.kinematics.to_body(state.wake_z), foil.z_nodes, state.sigma, state.gamma
    )
    wake = vortex_velocity_pairwise(
        state.kinematics.to_body(state.wake_z), state.wake_gamma, solver.core_radius
    )
    moved = state.wake_z + dt * state.kinematics.rotate_to_inertial(body + wake)
    assert np.max(np.abs(new.wake_z[:-1] - moved)) < 1e-7 * dt
