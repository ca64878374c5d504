"""The vectorized HB grid against scipy's fsolve on an independent numpy transcription
of (15), and its Jacobian against CasADi's automatic differentiation."""

import numpy as np
import pytest
from scipy.optimize import fsolve

from swimopt import InvalidParameterError
from swimopt.periodic.balance import balance_jacobian_batch, balance_residual_batch
from swimopt.periodic.grid import harmonic_balance_grid
from swimopt.periodic.harmonic_balance import _residual_and_jacobian, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


def corrected_15(z, A, Om, m, mb, c, alpha, Ay, By):
    uc, Ax, Bx, Aw, Bw = z
    return [
        Aw**2 * mb + Bw**2 * mb - 2 * c * uc + Aw * Ay * m + Bw * By * m,
        2 * Aw * Bw * mb - 2 * Ax * c + 4 * m * Om * Bx + Aw * By * m + Ay * Bw * m,
        -(Aw**2) * mb + Bw**2 * mb - 2 * Bx * c - 4 * m * Om * Ax - Aw * Ay * m + Bw * By * m,
        -Ax * Bw * mb + Aw * Bx * mb - 2 * Aw * mb * uc + 2 * alpha * Om * Bw + 2 * By * Om * mb,
        -Ax * Aw * mb
        - Bx * Bw * mb
        - 2 * Bw * mb * uc
        - 2 * alpha * Om * Aw
        - 2 * Ay * Om * mb
        + 2 * A,
    ]


@pytest.mark.filterwarnings("ignore:.*(xtol|making good progress).*:RuntimeWarning")
@pytest.mark.parametrize("slip", [Slip(), Slip(A_y=0.03, B_y=-0.02)])
def test_grid_matches_fsolve(slip):
    A = np.linspace(0.1, 3.0, 12)
    W = np.linspace(0.4, 4.0, 9)
    ds = harmonic_balance_grid(P, A, W, slip=slip)
    assert bool(ds.converged.all())
    for i in range(A.size):
        for j in range(W.size):
            z = ds.coefficients.values[i, j]
            ref = fsolve(
                corrected_15,
                z + 1e-3,
                args=(A[i], W[j], P.m, P.mb, P.c, P.alpha, slip.A_y, slip.B_y),
                xtol=1e-14,
            )
            assert np.max(np.abs(ref - z)) < 1e-9


def test_grid_mean_speed_matches_limit_cycle():
    ds = harmonic_balance_grid(P, [0.5, 1.0], [1.0, 2.0])
    lc = harmonic_balance(P, CosineTorque(A=1.0, Omega=2.0))
    assert float(ds.mean_speed.sel(A=1.0, Omega=2.0)) == pytest.approx(lc.mean_speed, rel=1e-12)


@pytest.mark.parametrize("K", [1, 2, 4, 11, 16])  # 11, 16: the balance is built of MX
def test_batched_equations_and_jacobian_match_casadi(K):
    rng = np.random.default_rng(K)
    n = 20
    z = rng.normal(size=(n, 4 * K + 1))
    f = np.column_stack(
        [
            rng.normal(size=n),
            rng.uniform(0.2, 3, n),
            rng.normal(size=n) * 0.1,
            rng.normal(size=n) * 0.1,
        ]
    )
    x = P.as_vector()
    e, J = balance_residual_batch(z, x, f, K), balance_jacobian_batch(z, x, f, K)
    F = _residual_and_jacobian(K)
    for k in range(n):
        e_ref, J_ref = (np.asarray(v) for v in F(z[k], x, f[k]))
        assert np.allclose(e[k], e_ref.ravel(), atol=1e-12)
        assert np.allclose(J[k], J_ref, atol=1e-12)


def test_grid_rejects_bad_input():
    with pytest.raises(InvalidParameterError, match="Omega_values"):
        harmonic_balance_grid(P, [1.0], [0.0, 1.0])
    with pytest.raises(InvalidParameterError, match="A_values"):
        harmonic_balance_grid(P, [np.nan], [1.0])
    with pytest.raises(InvalidParameterError, match="A_values"):
        harmonic_balance_grid(P, [], [1.0])


def test_grid_saves_to_netcdf(tmp_path):
    import xarray as xr

    ds = harmonic_balance_grid(P, [0.5, 1.0], [1.0])
    ds.to_netcdf(tmp_path / "grid.nc")
    back = xr.open_dataset(tmp_path / "grid.nc")
    assert np.allclose(back.u_c.values, ds.u_c.values)
    back.close()


def test_balance_matrix_rejects_bad_input():
    from swimopt.periodic import balance_matrix

    with pytest.raises(InvalidParameterError, match="z"):
        balance_matrix([0.1, 0, 0, 0.5], K=1, A=1.0, Omega=1.0)
    with pytest.raises(InvalidParameterError, match="Omega"):
        balance_matrix([0.1, 0, 0, 0.5, 0], K=1, A=1.0, Omega=0.0)
    with pytest.raises(InvalidParameterError, match="K"):
        balance_matrix([0.1, 0, 0, 0.5, 0], K=0, A=1.0, Omega=1.0)


@pytest.mark.parametrize("K", [3, 11])
def test_the_balance_is_built_of_sx_up_to_ten_harmonics_and_of_mx_above(K):
    """SX's scalar graph of the balance and its derivatives grows like K^3 (a first
    harmonic_balance at K = 40 built for 72 s); above SX_MAX_HARMONICS it is MX. Both
    give the numpy equations, and the identification's linear form ``C x - d`` too."""
    from swimopt.periodic.balance import SX_MAX_HARMONICS, balance_function, balance_matrix

    kind = "SXFunction" if K <= SX_MAX_HARMONICS else "MXFunction"
    assert balance_function(K).class_name() == kind
    rng = np.random.default_rng(7)
    z = rng.normal(size=4 * K + 1)
    f = np.array([1.3, 0.8, 0.03, -0.02])
    x = P.as_vector()
    e = balance_residual_batch(z[None, :], x, f[None, :], K)[0]
    assert np.allclose(np.asarray(balance_function(K)(z, x, f)).ravel(), e, atol=1e-12)
    C, d = balance_matrix(z, K=K, A=f[0], Omega=f[1], A_y=f[2], B_y=f[3])
    assert np.allclose(np.asarray(C) @ x - np.asarray(d).ravel(), e, atol=1e-12)
