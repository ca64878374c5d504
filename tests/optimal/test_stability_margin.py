"""The stability margin as a constraint of the gait NLP (Fig. 2 sleigh, |tau| <= 1).

References independent of the NLP's collocated variational equations: the multipliers
of the optimum by the post-check (implicit-function derivative of the discrete period
map), a scipy DOP853 integration of the variational equations of (7)-(8) with a
finite-difference Jacobian, and Liouville's formula (which makes a too-small radius
provably infeasible at a fixed period).

Measured (this mesh, N = 32, d = 4): unconstrained free-period max-speed gait |mu|max =
0.02544 at v = 0.49584, T = 8.637; with margin 0.98 (rho = 0.02) |mu|max = 0.019998 at
v = 0.49248, T = 9.025. The constrained NLP is not convex: other starts can end in other
local optima (the speed bound below holds for every one).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swimopt._symbolic import velocity_rhs
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.optimal import optimize_gait
from swimopt.sleigh import SleighParams

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
KW = {"Omega": 1.0, "tau_max": 1.0, "compare": False}


@pytest.fixture(scope="module")
def free():
    """Max-speed gaits with a free period: without the constraint and with rho = 0.02."""
    return (
        optimize_gait(FIG2, free_period=True, **KW),
        optimize_gait(FIG2, free_period=True, stability_margin=0.98, **KW),
    )


def test_active_margin_is_met_at_a_cost(free):
    g0, g = free
    rho = 1 - 0.98
    assert g0.spectral_radius > rho * 1.2  # the unconstrained optimum violates it (0.0254)
    assert g.spectral_radius <= rho  # independent post-check of the optimum
    assert g.spectral_radius == pytest.approx(rho, rel=2e-4)  # active (NLP: rho (1 - 1e-4))
    assert g.status == "stable"
    assert g.mean_speed <= g0.mean_speed  # a constraint can only cost
    assert g.mean_speed > 0.95 * g0.mean_speed  # measured 0.49248 vs 0.49584
    assert np.max(np.abs(g.controls)) <= 1.0 + 1e-9


def test_active_margin_with_a_double_multiplier():
    """A Fourier waveform (5 harmonics) ends with a double real multiplier on the circle,
    where the eigenvalues move as the square root of the constraint residual: the
    back-off still meets the margin (measured |mu| = 0.0200002 / 0.0199998 without it)."""
    g0 = optimize_gait(FIG2, free_period=True, control="fourier", **KW)
    g = optimize_gait(FIG2, free_period=True, control="fourier", stability_margin=0.98, **KW)
    assert g0.spectral_radius > 0.02 * 1.1  # measured 0.0238
    assert g.spectral_radius <= 0.02 and g.status == "stable"
    assert g.mean_speed <= g0.mean_speed


def test_nlp_monodromy_agrees_with_variational_integration(free):
    """The NLP's M against DOP853 on Phi' = J Phi (J by central differences of (7)-(8)),
    torque held on each interval exactly as the piecewise gait; agreement 1e-8 relative
    (the collocation's error at N = 32, d = 4; measured 7.3e-10)."""
    _, g = free
    P, T, N = FIG2, g.period, g.intervals
    M_nlp = np.array(g.stats["nlp_monodromy"])
    h = 1e-6

    def rhs(_t, y, tau):
        f = np.array(velocity_rhs(y[0], y[1], tau, 0.0, 0.0, P.m, P.b, P.c, P.alpha))
        J = np.column_stack(
            [
                (
                    np.array(velocity_rhs(*(y[:2] + h * e), tau, 0.0, 0.0, P.m, P.b, P.c, P.alpha))
                    - np.array(
                        velocity_rhs(*(y[:2] - h * e), tau, 0.0, 0.0, P.m, P.b, P.c, P.alpha)
                    )
                )
                / (2 * h)
                for e in np.eye(2)
            ]
        )
        return np.concatenate([f, (J @ y[2:].reshape(2, 2)).ravel()])

    y = np.concatenate([g.initial_state()[:2], np.eye(2).ravel()])
    for k in range(N):
        sol = solve_ivp(
            rhs, (k * T / N, (k + 1) * T / N), y, method="DOP853", rtol=1e-12, atol=1e-13,
            args=(float(g.controls[k]),),
        )  # fmt: skip
        y = sol.y[:, -1]
    M_ref = y[2:].reshape(2, 2)
    assert np.max(np.abs(M_nlp - M_ref)) <= 1e-8 * np.max(np.abs(M_ref))
    assert np.max(np.abs(M_nlp - g.monodromy)) <= 1e-9 * np.max(np.abs(M_ref))


def test_inactive_margin_gives_the_same_optimum():
    g0 = optimize_gait(FIG2, **KW)
    g = optimize_gait(FIG2, stability_margin=0.1, **KW)  # rho = 0.9 > |mu|max = 0.195
    assert g.mean_speed == pytest.approx(g0.mean_speed, rel=1e-9)
    # the homogeneous problem is autonomous: the same waveform up to a shift of whole intervals
    shifts = [np.max(np.abs(np.roll(g.controls, s) - g0.controls)) for s in range(g.intervals)]
    assert min(shifts) < 1e-6
    assert g.spectral_radius == pytest.approx(g0.spectral_radius, rel=1e-7)


def test_too_small_radius_is_infeasible_at_a_fixed_period():
    """Liouville: |mu1 mu2| = det M = exp(-T (c/m + m b u_c/alpha)) >= 0.0117 at T = 2 pi
    for every reachable u_c (the fastest gait, u_c ~ 0.37), so rho = 0.1 (rho^2 = 0.01) cannot
    be met; the post-check alone would return a gait "below margin"."""
    with pytest.raises(ConvergenceError):
        optimize_gait(FIG2, stability_margin=0.9, **KW)


def test_margin_validated():
    for bad in (-0.1, 1.0, 1.5, math.nan):
        with pytest.raises(InvalidParameterError, match="stability_margin"):
            optimize_gait(FIG2, stability_margin=bad, **KW)


def test_rotor_model_keeps_the_constraint(free):
    """The rotor's speed does not enter (7)-(8) (its multiplier is exactly 1): with
    ``rotor_inertia`` the same constraint on the velocities, and for max speed (where the
    power does not matter) the same constrained optimum."""
    _, g = free
    gr = optimize_gait(FIG2, free_period=True, stability_margin=0.98, rotor_inertia=0.5, **KW)
    assert gr.spectral_radius <= 0.02 and gr.status == "stable"
    assert gr.mean_speed == pytest.approx(g.mean_speed, rel=1e-7)
