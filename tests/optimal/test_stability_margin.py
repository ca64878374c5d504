"""The stability margin as a constraint of the gait NLP (Fig. 2 sleigh, |tau| <= 1).

References independent of the NLP's collocated variational equations: the multipliers
of the optimum by the post-check (implicit-function derivative of the discrete period
map), a scipy DOP853 integration of the variational equations of (7)-(8) with a
finite-difference Jacobian, and Liouville's formula (which makes a too-small radius
provably infeasible at a fixed period).

The margin bounds the Floquet exponent per unit time: ``|mu|max <= (1 - margin)^(T / T0)``,
``T0 = 2 pi / Omega`` (so a gait played twice per period gains nothing). Measured (this mesh,
N = 32, d = 4): unconstrained free-period max-speed gait |mu|max = 0.02544 at v = 0.495843,
T = 8.637, i.e. the radius exp(T0 log|mu| / T) = 0.06919 at T0 = 2 pi; with margin 0.933
(radius 0.067 at T0) |mu|max = 0.023193 at v = 0.495557, T = 8.749. Margins above about
0.934 leave this branch (Liouville: a near-double multiplier can only shrink through a larger
mean u_x); 0.98, the margin this file used when it bounded |mu| per period, is infeasible.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swimopt._symbolic import velocity_rhs
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.optimal import optimize_gait, simulate_gait
from swimopt.sleigh import SleighParams

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
KW = {"Omega": 1.0, "tau_max": 1.0, "compare": False}
MARGIN = 0.933  # radius 0.067 at T0 = 2 pi: active (the free optimum's is 0.0692)
T0 = 2 * math.pi


def _fd_radius(g, h=1e-6):
    """|mu|max of the replayed period map (scipy DOP853, central differences)."""
    s0 = g.initial_state()

    def period_map(v):
        x0 = s0.copy()
        x0[:2] = v
        return simulate_gait(g, x0=x0).final_state[:2]

    M = np.column_stack(
        [(period_map(s0[:2] + h * e) - period_map(s0[:2] - h * e)) / (2 * h) for e in np.eye(2)]
    )
    return float(np.max(np.abs(np.linalg.eigvals(M))))


@pytest.fixture(scope="module")
def free():
    """Max-speed gaits with a free period: without the constraint and with margin 0.933."""
    return (
        optimize_gait(FIG2, free_period=True, **KW),
        optimize_gait(FIG2, free_period=True, stability_margin=MARGIN, **KW),
    )


def test_active_margin_is_met_at_a_cost(free):
    g0, g = free
    rho = 1 - MARGIN
    # the unconstrained optimum violates the margin per unit time (radius 0.0692 at T0)
    assert math.exp(g0.floquet_exponent * T0) > rho * 1.02
    radius = rho ** (g.period / T0)
    assert g.margin_radius == pytest.approx(radius, rel=1e-12)
    # independent post-checks: the implicit-function monodromy and the replay's
    assert g.spectral_radius <= radius
    assert _fd_radius(g) <= radius * (1 + 1e-5)
    assert g.spectral_radius == pytest.approx(radius, rel=2e-4)  # active (NLP: back-off 1e-4)
    assert g.floquet_exponent <= math.log(rho) / T0 + 1e-12
    assert g.status == "stable"
    assert g.mean_speed <= g0.mean_speed  # a constraint can only cost
    assert g.mean_speed > 0.99 * g0.mean_speed  # measured 0.495557 vs 0.495843
    assert simulate_gait(g).mean_speed == pytest.approx(g.mean_speed, rel=1e-6)
    assert np.max(np.abs(g.controls)) <= 1.0 + 1e-9


def test_doubled_period_does_not_meet_a_margin_for_free(free):
    """The issue's example: the unconstrained gait played twice per period (T = 17.2732,
    |mu| = 0.0254^2 = 0.000647, the same speed 0.495843) met a per-period bound |mu| <=
    0.02 (margin 0.98) for free; per unit time it is exactly as stable as the gait itself."""
    g0, _ = free
    X, Z = g0.mesh_states, g0.collocation_states
    twice = replace(
        g0,
        settings=replace(g0.settings, intervals=2 * g0.intervals, stability_margin=0.98),
        period=2 * g0.period,
        controls=np.tile(g0.controls, 2),
        mesh_states=np.vstack([X[:-1], X]),
        collocation_states=np.concatenate([Z, Z]),
        monodromy=g0.monodromy @ g0.monodromy,
        margin_period=T0,
    )
    # independent: the replay swims at the same speed and its period map has |mu|^2
    assert simulate_gait(twice).mean_speed == pytest.approx(0.495843, abs=1e-6)
    assert _fd_radius(twice) == pytest.approx(g0.spectral_radius**2, rel=1e-4)
    assert twice.period == pytest.approx(17.2732, abs=1e-4)
    assert twice.spectral_radius == pytest.approx(0.000647, abs=1e-6)
    assert twice.spectral_radius < 0.02  # the per-period bound would be met ...
    assert twice.status == "below margin"  # ... the per-unit-time one is not
    assert twice.floquet_exponent == pytest.approx(g0.floquet_exponent, rel=1e-9)
    margin = replace(g0.settings, stability_margin=0.98)
    assert replace(g0, settings=margin, margin_period=T0).status == "below margin"


def test_nlp_monodromy_agrees_with_variational_integration(free):
    """The NLP's M against DOP853 on Phi' = J Phi (J by central differences of (7)-(8)),
    torque held on each interval exactly as the piecewise gait; agreement 1e-8 relative
    (the collocation's error at N = 32, d = 4; measured 7.3e-10)."""
    _, g = free
    P, T, N = FIG2, g.period, g.intervals
    M_nlp = np.array(g.stats["nlp_monodromy"])
    h = 1e-6

    def rhs(_t, y, tau):
        f = np.array(velocity_rhs(y[0], y[1], tau, 0.0, 0.0, m=P.m, b=P.b, c=P.c, alpha=P.alpha))
        J = np.column_stack(
            [
                (
                    np.array(
                        velocity_rhs(
                            *(y[:2] + h * e), tau, 0.0, 0.0, m=P.m, b=P.b, c=P.c, alpha=P.alpha
                        )
                    )
                    - np.array(
                        velocity_rhs(
                            *(y[:2] - h * e), tau, 0.0, 0.0, m=P.m, b=P.b, c=P.c, alpha=P.alpha
                        )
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
    gr = optimize_gait(FIG2, free_period=True, stability_margin=MARGIN, rotor_inertia=0.5, **KW)
    assert gr.spectral_radius <= gr.margin_radius and gr.status == "stable"
    assert gr.mean_speed == pytest.approx(g.mean_speed, rel=1e-7)
