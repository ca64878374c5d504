"""The surrogate QP (39): the paper's example, a second solver, recovery of known sleighs."""

import math

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from swimopt.errors import InvalidParameterError
from swimopt.identify import fit_limit_cycle, identify_surrogate
from swimopt.identify.surrogate import _qp
from swimopt.periodic import HarmonicLayout, LimitCycle, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip

PAPER_Z = dict(u_c=0.434879, A_x=0.001779, B_x=-0.000932, A_w=0.115531, B_w=0.699560)
PAPER_TORQUE = CosineTorque(A=12.0, Omega=2 * math.pi)
PAPER_RESULT = dict(m=401.2119, b=0.0959, c=22.3925, alpha=0.4450)


def _paper_limit_cycle():
    p = PAPER_Z
    z = HarmonicLayout(1).join(p["u_c"], [p["A_x"]], [p["B_x"]], [p["A_w"]], [p["B_w"]])
    return LimitCycle(coefficients=z, harmonics=1, torque=PAPER_TORQUE, slip=Slip())


def _printed_39():
    """C and d of (39) exactly as printed (independent of balance_matrix)."""
    Ax, Bx, Aw, Bw, uc = (PAPER_Z[k] for k in ("A_x", "B_x", "A_w", "B_w", "u_c"))
    W, A = PAPER_TORQUE.Omega, PAPER_TORQUE.A
    C = np.array(
        [
            [Aw**2 + Bw**2, 0, -2 * uc, 0],
            [Bw**2 - Aw**2, -4 * W * Ax, -2 * Bx, 0],
            [Aw * Bw, 2 * Bx * W, -Ax, 0],
            [Ax * Aw + Bx * Bw + 2 * uc * Bw, 0, 0, 2 * W * Aw],
            [Bx * Aw - Ax * Bw - 2 * uc * Aw, 0, 0, 2 * W * Bw],
        ]
    )
    d = np.array([0, 0, 0, 2 * A, 0])
    return C, d


def test_paper_example_matches_printed_values():
    fit = identify_surrogate(_paper_limit_cycle(), PAPER_TORQUE)
    assert fit.status == "optimal"
    assert fit.b == pytest.approx(PAPER_RESULT["b"], rel=5e-3)
    assert fit.alpha == pytest.approx(PAPER_RESULT["alpha"], rel=5e-3)
    assert fit.m == pytest.approx(PAPER_RESULT["m"], rel=2e-2)
    assert fit.c == pytest.approx(PAPER_RESULT["c"], rel=2e-2)
    assert fit.I < 0  # alpha < m b^2: reported, not rejected
    assert fit.params.I == pytest.approx(fit.I)


def test_paper_example_matches_second_solver_on_printed_matrix():
    fit = identify_surrogate(_paper_limit_cycle(), PAPER_TORQUE)
    C, d = _printed_39()
    ref = lsq_linear(C, d, bounds=(0, np.inf), method="trf", tol=1e-15, max_iter=10000).x
    np.testing.assert_allclose(fit.x, ref, rtol=1e-6)
    assert fit.stats["second_solver_difference"] < 1e-6


def test_weighted_rows_equal_printed_rows_up_to_sign():
    fit = identify_surrogate(_paper_limit_cycle(), PAPER_TORQUE)
    C, d = _printed_39()
    WC, Wd = fit.weights[:, None] * fit.C, fit.weights * fit.d
    # printed order: (15a), (15c), (15b)/2, (15e), (15d)
    order = [0, 2, 1, 4, 3]
    for printed, ours in enumerate(order):
        row, rhs = WC[ours], Wd[ours]
        sign = np.sign(np.dot(row, C[printed]) + rhs * d[printed])
        np.testing.assert_allclose(sign * row, C[printed], atol=1e-15)
        assert sign * rhs == pytest.approx(d[printed], abs=1e-12)


def test_conditioning_and_residuals_are_reported():
    fit = identify_surrogate(_paper_limit_cycle(), PAPER_TORQUE)
    assert fit.singular_values.shape == (4,)
    assert 1 <= fit.condition_number < 1e3
    assert fit.residuals.shape == (5,) and len(fit.equation_names) == 5
    np.testing.assert_allclose(fit.residuals, fit.C @ fit.x - fit.d)
    assert 0 < fit.relative_residual < 1
    assert fit.sensitivity.shape == (4, 5) and np.all(np.isfinite(fit.sensitivity))
    d = fit.to_dict()
    assert d["m"] == fit.m and "residuals" in d


@pytest.mark.parametrize("K", [1, 3])
@pytest.mark.parametrize("slip", [Slip(), Slip(A_y=0.03, B_y=-0.02)])
def test_recovers_a_sleigh_from_its_own_balance(K, slip):
    P = SleighParams(m=1.3, b=0.7, c=0.4, I=0.5)
    tq = CosineTorque(A=1.5, Omega=1.2)
    lc = harmonic_balance(P, tq, slip=slip, harmonics=K)
    for weights in ("paper", "unit"):
        fit = identify_surrogate(lc, weights=weights)
        np.testing.assert_allclose(
            [fit.m, fit.b, fit.c, fit.alpha], [P.m, P.b, P.c, P.alpha], rtol=1e-8
        )
        assert fit.relative_residual < 1e-9


def test_fitted_limit_cycle_needs_torque_and_uses_it():
    lc = _paper_limit_cycle()
    t = np.linspace(0, 3.0, 601)
    fitted = fit_limit_cycle(t, lc.u_x(t), lc.omega(t), lc.Omega)
    with pytest.raises(InvalidParameterError) as err:
        identify_surrogate(fitted)
    assert err.value.name == "torque"
    fit = identify_surrogate(fitted, PAPER_TORQUE)
    assert fit.m == pytest.approx(identify_surrogate(lc).m, rel=1e-9)


def test_unidentifiable_without_second_harmonics():
    z = HarmonicLayout(1).join(0.4, [0.0], [0.0], [0.1], [0.7])
    lc = LimitCycle(coefficients=z, harmonics=1, torque=PAPER_TORQUE, slip=Slip())
    fit = identify_surrogate(lc)
    assert fit.status == "unidentifiable" and fit.params is None
    assert math.isinf(fit.condition_number)


def test_problem_is_built_once():
    _qp.cache_clear()
    for A in (1.0, 2.0, 3.0):
        identify_surrogate(_paper_limit_cycle(), CosineTorque(A=A, Omega=2 * math.pi))
    info = _qp.cache_info()
    assert info.misses == 1 and info.hits == 2


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        (("not a cycle",), {}, "limit_cycle"),
        ((None, CosineTorque(A=1, Omega=1)), {}, "torque.Omega"),
        ((None, CosineTorque(A=0, Omega=2 * math.pi)), {}, "torque.A"),
        ((None, 3.0), {}, "torque"),
        ((None,), {"weights": "best"}, "weights"),
        ((None,), {"weights": [1, 1, -1, 1, 1]}, "weights"),
        ((None,), {"harmonics": 2}, "harmonics"),
        ((None,), {"use_slip": 1}, "use_slip"),
    ],
)
def test_named_errors(args, kwargs, name):
    args = tuple(_paper_limit_cycle() if a is None and i == 0 else a for i, a in enumerate(args))
    with pytest.raises(InvalidParameterError) as err:
        identify_surrogate(*args, **kwargs)
    assert err.value.name == name


@pytest.mark.parametrize(
    ("z", "at_bound"),
    [
        ([0.434879, -0.001779, -0.000932, 0.115531, 0.699560], {"m"}),  # A_x of wrong sign
        ([-0.43, 0.001779, -0.000932, 0.115531, 0.699560], {"mb", "m", "c"}),  # swims back
    ],
)
def test_bounds_active_degenerate_and_second_solver(z, at_bound):
    lc = LimitCycle(coefficients=np.array(z), harmonics=1, torque=PAPER_TORQUE, slip=Slip())
    fit = identify_surrogate(lc)
    assert fit.status == "degenerate" and fit.params is None
    assert set(fit.stats["active_bounds"]) == at_bound
    # independent: BVLS on the same weighted, unscaled system
    ref = lsq_linear(
        fit.weights[:, None] * fit.C,
        fit.weights * fit.d,
        bounds=(0, np.inf),
        method="bvls",
        tol=1e-15,
    ).x
    np.testing.assert_allclose(fit.x, ref, atol=1e-6 * np.max(np.abs(ref)))
    assert np.all(fit.x >= 0)


def test_outputs(tmp_path):
    import json

    fit = identify_surrogate(_paper_limit_cycle())
    fig = fit.plot()
    assert fig.axes and len(fig.axes[0].lines) == 2  # fitted and surrogate's own orbit
    fit.save(tmp_path)
    data = json.loads((tmp_path / "surrogate.json").read_text())
    assert data["m"] == pytest.approx(fit.m) and data["status"] == "optimal"
    own = fit.surrogate_limit_cycle()
    assert own.params == fit.params and own.harmonics == 1
