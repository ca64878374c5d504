"""Issue 22: the compiled harmonic-balance kernel (Newton, Jacobian, residual, mean speed) against
independent references: CasADi's automatic differentiation of the balance equations, the
numpy Newton iteration, and CasADi's mean speed (18) on all the nodes (the kernel uses
half of them by the half-period symmetry)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from swimopt.periodic import _hb_kernel, balance
from swimopt.periodic.harmonic_balance import initial_guess_batch
from swimopt.sleigh import SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
RNG = np.random.default_rng(22)

pytestmark = pytest.mark.skipif(_hb_kernel._kernel() is None, reason="no C compiler")


@pytest.mark.parametrize("K", [1, 3, 8])
def test_the_frequency_domain_jacobian_is_casadis(K):
    z = RNG.normal(size=(6, 4 * K + 1))
    x = [0.7, 1.3, 0.5, 2.1]
    f = np.column_stack([RNG.normal(size=6), RNG.uniform(0.1, 5, 6), RNG.normal(size=(6, 2))])
    zs = ca.SX.sym("z", 4 * K + 1)
    F = balance.balance_function(K)
    xs, fs = ca.SX.sym("x", 4), ca.SX.sym("f", 4)
    jac = ca.Function("j", [zs, xs, fs], [ca.jacobian(F(zs, xs, fs), zs)])
    J = _hb_kernel.jacobian_compiled(z, x, f, K)
    for i in range(6):
        ref = np.asarray(jac(z[i], x, f[i]))
        assert np.max(np.abs(J[i] - ref)) <= 1e-12 * (1 + np.max(np.abs(ref)))


@pytest.mark.parametrize("K", [1, 3, 8, 20])
def test_the_compiled_residual_is_the_sampled_equations(K):
    """The kernel evaluates (15) as c + (J(z) + J(0)) z / 2 (the equations are quadratic in
    z): the numpy balance_equations on the nodes, to round-off, at random points with slip
    (the forcing and slip terms of c, the quadratic and linear parts of J)."""
    z = 2.0 * RNG.normal(size=(7, 4 * K + 1))
    x = [0.7, 1.3, 0.5, 2.1]
    f = np.column_stack([RNG.normal(size=7), RNG.uniform(0.1, 5, 7), RNG.normal(size=(7, 2))])
    e, _ = _hb_kernel.residual_compiled(z, x, f, K)
    ref = balance.balance_residual_batch(z, x, f, K)
    assert np.max(np.abs(e - ref)) <= 1e-13 * np.max(np.abs(ref))
    assert np.max(np.abs(ref)) > 1.0  # not a trivially small residual


@pytest.mark.parametrize("slip", [Slip(), Slip(A_y=0.03, B_y=0.03)])
def test_the_compiled_newton_is_the_numpy_iteration(slip):
    A, W = np.meshgrid(np.linspace(0.1, 5, 20), np.linspace(0.2, 5, 20), indexing="ij")
    f = np.column_stack(
        [A.ravel(), W.ravel(), np.full(A.size, slip.A_y), np.full(A.size, slip.B_y)]
    )
    z0 = initial_guess_batch(P, f[:, 0], f[:, 1], slip)
    x = P.as_vector()
    zc, _, okc = _hb_kernel.newton_batch(z0, x, f, 1)
    zn, _, okn = balance.newton_batch(z0, x, f, 1)  # numpy
    assert okc.sum() >= 390 and np.array_equal(okc, okn)
    assert np.max(np.abs(zc[okc] - zn[okn])) <= 1e-12
    # a 3-term balance continued from the padded one-term answers, as the estimate does
    z3 = np.array([balance.HarmonicLayout(1).resize(g, 3) for g in zn])
    zc3, _, okc3 = _hb_kernel.newton_batch(z3, x, f, 3, tol=1e-8, max_iter=30)
    zn3, _, okn3 = balance.newton_batch(z3, x, f, 3, tol=1e-8, max_iter=30)
    assert np.array_equal(okc3, okn3) and np.max(np.abs(zc3[okc3] - zn3[okn3])) <= 1e-10


@pytest.mark.parametrize("K", [2, 3, 5, 8])
def test_one_compiled_newton_step_is_numpys(K):
    """One step from the same starts: the kernel's linear solve (K >= 3: the block
    elimination through the Schur complement of d e7 / d u_x; K = 2: the whole elimination)
    is LAPACK's in numpy, to round-off of the step; with slip, a weakly damped sleigh
    (c = 0.05: large multipliers of the block elimination) and the benchmark's."""
    for P_, slip in (
        (P, Slip(A_y=0.03, B_y=0.03)),
        (SleighParams(m=1.0, b=1.0, c=0.05, I=1.0), Slip()),
    ):
        A, W = np.meshgrid(np.linspace(0.1, 5, 6), np.linspace(0.2, 5, 6), indexing="ij")
        f = np.column_stack(
            [A.ravel(), W.ravel(), np.full(A.size, slip.A_y), np.full(A.size, slip.B_y)]
        )
        z1 = initial_guess_batch(P_, f[:, 0], f[:, 1], slip)
        z0 = np.array([balance.HarmonicLayout(1).resize(g, K) for g in z1])
        z0 += 0.05 * RNG.normal(size=z0.shape)  # every harmonic in play
        x = P_.as_vector()
        zc, _ = _hb_kernel.newton_compiled(z0, x, f, K, 0.0, 1)
        zn, _, _ = balance.newton_batch(z0, x, f, K, tol=0.0, max_iter=1)
        step = np.max(np.abs(zn - z0), axis=1)
        assert np.all(step > 1e-3)  # a real step
        assert np.all(np.max(np.abs(zc - zn), axis=1) <= 1e-11 * (1.0 + step))


def test_a_singular_point_comes_back_not_converged():
    # omega = 0 and no forcing at c = 0: the Jacobian's omega block is singular at Omega -> 0
    z = np.zeros((1, 5))
    zc, res = _hb_kernel.newton_compiled(
        z, [1.0, 1.0, 0.0, 1.0], np.array([[0.0, 1.0, 0, 0]]), 1, 1e-13, 5
    )
    assert res[0] == 0.0  # already a solution: no step is taken
    zc, res = _hb_kernel.newton_compiled(
        z, [0.0, 0.0, 0.0, 0.0], np.array([[1.0, 1.0, 0, 0]]), 1, 1e-13, 5
    )
    assert np.isnan(res[0]) and np.all(np.isnan(zc))


@pytest.mark.parametrize("K, nodes", [(1, None), (3, 64), (3, 160), (12, None)])  # 12: MX
def test_the_compiled_mean_speed_is_casadis(K, nodes):
    slip = Slip(A_y=0.03, B_y=0.03)
    z = 0.5 * RNG.normal(size=(5, 4 * K + 1))
    Om = RNG.uniform(0.5, 3, 5)
    v = _hb_kernel.mean_speed_compiled(z, P.b, Om, slip.A_y, slip.B_y, K, nodes=nodes)
    # CasADi's (18) on its full default nodes (64 + 32K): the integrand is smooth, so both
    # quadratures agree with the integral to round-off
    F = balance.mean_speed_function(K)
    ref = [float(F(z[i], P.b, [Om[i], slip.A_y, slip.B_y])) for i in range(5)]
    assert v == pytest.approx(ref, abs=1e-13)


def test_the_grid_without_a_compiler_is_the_same_grid(monkeypatch):
    """The numpy path (no cc) and the compiled one: the same flags, estimates to round-off."""
    from swimopt.periodic.grid import harmonic_balance_grid

    A, W = np.linspace(0.1, 5, 12), np.linspace(0.2, 5, 12)
    slip = Slip(A_y=0.03, B_y=0.03)
    fast = harmonic_balance_grid(P, A, W, slip=slip, accuracy="ignore")
    monkeypatch.setattr(_hb_kernel, "_kernel", lambda: None)
    slow = harmonic_balance_grid(P, A, W, slip=slip, accuracy="ignore")
    assert np.array_equal(fast.converged.values, slow.converged.values)
    assert np.array_equal(fast.accurate.values, slow.accurate.values)
    assert int((~fast.accurate).sum()) > 0  # both sides of the tolerance
    for name in ("coefficients", "mean_speed", "ode_residual", "error_estimate"):
        a, b = fast[name].values, slow[name].values
        assert np.array_equal(np.isfinite(a), np.isfinite(b))
        ok = np.isfinite(a)
        assert np.allclose(a[ok], b[ok], rtol=1e-8, atol=1e-13), name
