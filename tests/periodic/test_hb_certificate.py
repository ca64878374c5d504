"""Issue 22 item 3: the one-term balance's a-priori estimate (its ODE residual, where the
certificate of :func:`swimopt.periodic.hb_error._one_term_certified` holds) and the
grid's early stop for points already above the tolerance, against the second method they
replace: the reference ladder of issue 19 (more harmonics, continued by Newton)."""

from __future__ import annotations

import numpy as np
import pytest

from swimopt.periodic import hb_error
from swimopt.periodic.grid import harmonic_balance_grid
from swimopt.sleigh import SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
HEAVY = SleighParams(m=2.0, b=1.5, c=0.2, I=0.3)
A = np.linspace(0.1, 5.0, 30)
W = np.linspace(0.2, 5.0, 30)


def _ladder(params, slip, z, a, w, v):
    """The issue-19 estimate: every point climbs the reference ladder."""
    saved = hb_error.ONE_TERM_RESIDUAL
    hb_error.ONE_TERM_RESIDUAL = -1.0  # nothing is certified
    try:
        return hb_error.hb_error_batch(params, slip, 1, z, a, w, mean_speed=v)
    finally:
        hb_error.ONE_TERM_RESIDUAL = saved


def _points(params, slip):
    ds = harmonic_balance_grid(params, A, W, slip=slip, accuracy="ignore")
    AA, WW = np.meshgrid(A, W, indexing="ij")
    ok = ds.converged.values.ravel()
    z = ds.coefficients.values.reshape(-1, 5)[ok]
    return ds, z, AA.ravel()[ok], WW.ravel()[ok], ds.mean_speed.values.ravel()[ok], ok


@pytest.mark.parametrize(
    "params, slip",
    [(P, Slip()), (P, Slip(A_y=0.03, B_y=0.03)), (HEAVY, Slip(A_y=0.2, B_y=-0.1))],
)
def test_the_a_priori_estimate_bounds_the_ladder_where_it_is_certified(params, slip):
    ds, z, a, w, v, ok = _points(params, slip)
    rho = hb_error.ode_residual_exact(params, slip, 1, z, a, w)
    cert = hb_error._one_term_certified(params, slip, z, w, rho, v)
    ladder = _ladder(params, slip, z, a, w, v)
    assert cert.mean() >= 0.5  # most accurate points need no reference solve
    est = ds.error_estimate.values.ravel()[ok]
    # below 1e-6 the ladder reports its reference's margin (10 rho_R), not an error
    big = cert & (ladder > 1e-6)
    assert big.sum() >= 100
    # the ladder's estimate is 0.67-0.78 rho_1 there: the a-priori one (rho_1) is above it
    assert np.all(est[big] >= 1.2 * ladder[big]), np.min(est[big] / ladder[big])
    assert np.all(est[big] <= 3.0 * ladder[big])  # and not a useless bound
    # elsewhere the ladder runs as before
    settled = ~cert & (ladder <= ds.attrs["max_residual"])
    assert np.array_equal(est[settled], ladder[settled])


def test_a_big_heading_swing_is_not_certified():
    """Slow strong forcing: the heading swings by more than 1 rad, (18) cancels."""
    z = harmonic_balance_grid(P, [4.0], [0.4], accuracy="ignore").coefficients.values[0]
    w1 = np.hypot(z[0, 3], z[0, 4])
    assert w1 / 0.4 > 1.0
    rho = hb_error.ode_residual_exact(P, Slip(), 1, z, [4.0], [0.4])
    saved = hb_error.ONE_TERM_RESIDUAL
    try:
        hb_error.ONE_TERM_RESIDUAL = 10.0  # the residual alone would certify it
        assert not hb_error._one_term_certified(P, Slip(), z, np.array([0.4]), rho, None)[0]
    finally:
        hb_error.ONE_TERM_RESIDUAL = saved


@pytest.mark.parametrize("slip", [Slip(), Slip(A_y=0.03, B_y=0.03)])
def test_points_settled_above_the_tolerance_keep_their_flag(slip):
    """The grid stops the ladder where a reference already shows the error above the
    tolerance: the same points are flagged as with the full ladder."""
    ds, z, a, w, v, ok = _points(P, slip)
    tol = ds.attrs["max_residual"]
    full = hb_error.hb_error_batch(P, slip, 1, z, a, w, mean_speed=v)
    est = ds.error_estimate.values.ravel()[ok]
    assert (full > tol).sum() >= 50
    assert np.array_equal(est > tol, full > tol)
    moved = est != full
    assert moved.any() and np.all(est[moved] > tol)


def test_a_heading_swing_beyond_the_quadrature_cap_is_flagged_at_once():
    """A property case (``A = 253218, Omega = 1e-4``) swings the heading by ~5e5 rad a
    period: its reference mean speed would need ~10^6 quadrature nodes (70 s, gigabytes).
    Beyond MAX_SPEED_NODES no reference is computed and the estimate is ``inf``, as the
    ansatz's own ODE residual (far above 1) says it must be."""
    from swimopt.periodic import harmonic_balance
    from swimopt.sleigh import CosineTorque

    with pytest.warns(UserWarning, match="accuracy estimate inf"):
        lc = harmonic_balance(P, CosineTorque(A=253218.0, Omega=1e-4), harmonics=1)
    z = lc.coefficients
    swing = np.hypot(z[3], z[4]) / 1e-4
    assert 2 * swing > hb_error.MAX_SPEED_NODES
    assert lc.ode_residual() > 1.0
    assert lc.error_estimate() == np.inf


def test_the_callers_ode_residual_is_the_one_computed_here():
    """The grid passes its ODE residuals in (computed once for the dataset): the same
    estimates as hb_error_batch computing them, with non-finite rows among the points;
    and a wrong residual passed in moves the certified points' estimates (it is used)."""
    slip = Slip(A_y=0.03, B_y=0.03)
    _, z, a, w, v, _ = _points(P, slip)
    z = np.vstack([z, np.full((1, 5), np.nan), z[:5]])
    a, w, v = (np.concatenate([x, [1.0], x[:5]]) for x in (a, w, v))
    rho = hb_error.ode_residual_exact(P, slip, 1, z, a, w)
    own = hb_error.hb_error_batch(P, slip, 1, z, a, w, mean_speed=v, settled_above=0.05)
    given = hb_error.hb_error_batch(
        P, slip, 1, z, a, w, mean_speed=v, settled_above=0.05, ode_residual=rho
    )
    assert np.array_equal(own, given, equal_nan=True) and np.isnan(own[-6])
    halved = hb_error.hb_error_batch(P, slip, 1, z, a, w, mean_speed=v, ode_residual=rho / 2)
    certified = own == hb_error.ONE_TERM_FACTOR * rho
    assert certified.sum() > 100
    assert np.allclose(halved[certified], own[certified] / 2)
