"""Vortex and panel kernels: fast summation against direct summation, direct against loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swimopt.foil import PanelSolver, Pitch, naca4, simulate_prescribed
from swimopt.foil.influence import panel_velocity
from swimopt.foil.wake import direct_velocity, fmm_velocity, wake_velocity


def _wake(m, seed=0):
    rng = np.random.default_rng(seed)
    x = np.linspace(1.0, 1.0 + 0.01 * m, m)
    z = x + 0.2j * np.sin(3 * x) + 0.01 * (rng.standard_normal(m) + 1j * rng.standard_normal(m))
    return z, 0.02 * rng.standard_normal(m)


def test_direct_matches_python_loop():
    z, g = _wake(60)
    t = np.array([0.3 + 0.1j, 1.2 + 0.0j, z[5]])
    delta = 0.02
    ref = []
    for p in t:  # the naive double loop over the Gaussian-core kernel
        u = 0j
        for zj, gj in zip(z, g, strict=True):
            d = p - zj
            r2 = abs(d) ** 2
            if r2 > 0:
                u += 1j * gj * d * (1 - math.exp(-r2 / delta**2)) / (2 * math.pi * r2)
        ref.append(u)
    assert np.allclose(direct_velocity(t, z, g, delta), ref, rtol=1e-13, atol=1e-15)


def test_panel_velocity_matches_quadrature():
    """The closed-form panel velocity against a fine midpoint quadrature of point singularities."""
    nodes = np.array([0.0, 0.3 + 0.1j, 0.5 - 0.05j])
    sigma, gamma = np.array([0.7, -0.2]), 0.4
    t = np.array([0.2 + 0.4j, -0.3 - 0.2j, 1.0 + 0.0j])
    ref = np.zeros(t.size, complex)
    for a, b, s in zip(nodes[:-1], nodes[1:], sigma, strict=True):
        n = 20000
        pts = a + (b - a) * (np.arange(n) + 0.5) / n
        ds = abs(b - a) / n
        d = t[:, None] - pts[None, :]
        ref += ((s + 1j * gamma) * d / np.abs(d) ** 2).sum(axis=1) * ds / (2 * np.pi)
    assert np.allclose(panel_velocity(t, nodes, sigma, gamma), ref, rtol=1e-7)


@pytest.mark.parametrize("m", [200, 3000])
def test_fmm_accuracy(m):
    """The FMM (iprec 3) with the exact near-field correction: within 1e-10 of the largest
    velocity, at the vortices and at other targets."""
    z, g = _wake(m)
    t = np.linspace(0, 1, 50) + 0.05j
    delta = 0.02
    vt, vs = fmm_velocity(t, z, g, delta)
    dt_, ds_ = direct_velocity(t, z, g, delta), direct_velocity(z, z, g, delta)
    assert np.max(np.abs(vs - ds_)) < 1e-10 * np.max(np.abs(ds_))
    assert np.max(np.abs(vt - dt_)) < 1e-10 * np.max(np.abs(dt_))


def test_auto_switch(monkeypatch):
    import swimopt.foil.wake as wake_module

    z, g = _wake(100)
    # above both thresholds "auto" is the FMM (the compiled direct sum's threshold lowered)
    monkeypatch.setattr(wake_module, "COMPILED_FMM_THRESHOLD", 50)
    a = wake_velocity(np.array([0j]), z, g, 0.02, method="auto", fmm_threshold=50)
    b = wake_velocity(np.array([0j]), z, g, 0.02, method="direct")
    f = fmm_velocity(np.array([0j]), z, g, 0.02)
    assert np.array_equal(a[1], f[1])
    assert np.allclose(a[1], b[1], rtol=0, atol=1e-10 * np.max(np.abs(b[1])))
    # below the compiled threshold it stays direct where the kernel is built
    monkeypatch.setattr(wake_module, "COMPILED_FMM_THRESHOLD", 3000)
    c = wake_velocity(np.array([0j]), z, g, 0.02, method="auto", fmm_threshold=50)
    if wake_module.vortex_kernel() is not None:
        assert np.array_equal(c[1], b[1])


def test_run_with_fmm_equals_direct():
    """A whole run with the FMM wake agrees with the direct one to round-off-like levels."""
    f = naca4("0012", n_panels=60)
    motion = Pitch(amplitude=0.1, frequency=1.0, pivot=0.25)
    direct = simulate_prescribed(f, motion, 1.0, 0.01, solver=PanelSolver(f, wake_method="direct"))
    fast = simulate_prescribed(f, motion, 1.0, 0.01, solver=PanelSolver(f, wake_method="fmm"))
    assert np.max(np.abs(fast.cl - direct.cl)) < 1e-8
    assert np.max(np.abs(fast.wake_z - direct.wake_z)) < 1e-9
