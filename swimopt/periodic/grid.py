"""Harmonic balance over a grid of forcings, vectorized.

One IPOPT call per point costs milliseconds of overhead, so a grid is solved instead
by Newton's method on the same balance equations (15) at all points at once: the
residuals are evaluated by :func:`~swimopt.periodic.balance.balance_equations` (the
code the CasADi model is built from) on numpy arrays batched over the grid, the exact
Jacobians by the complex step, and numpy solves the stacked linear systems. Every
point starts from the vectorized fixed-point estimate; a point where Newton does not
converge is continued from its converged neighbour at the next smaller amplitude with
IPOPT (:func:`harmonic_balance`). A point where that fails too is reported with
``converged = False``, never as a silent NaN.
"""

from __future__ import annotations

import time

import numpy as np

from .._validation import check_array, check_bool, check_int
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .balance import (
    HarmonicLayout,
    balance_jacobian_batch,
    balance_residual_batch,
    mean_speed_equation,
)
from .harmonic_balance import harmonic_balance, initial_guess_batch

__all__ = ["harmonic_balance_grid", "newton_batch"]


def newton_batch(z, x, f, K: int, *, tol: float = 1e-13, max_iter: int = 25):
    """Newton's method on ``n`` independent balance systems at once.

    Parameters
    ----------
    z
        Starting coefficients, ``(n, 4K+1)``.
    x
        ``(m b, m, c, alpha)``.
    f
        ``(n, 4)``: ``(A, Omega, A_y, B_y)`` per point.
    K
        Number of harmonics.
    tol
        Max-norm of the equations accepted as converged.
    max_iter
        Newton iterations at most.

    Returns
    -------
    z, residual, converged
        ``(n, 4K+1)``, ``(n,)``, ``(n,)`` boolean.
    """
    z = np.array(z, dtype=float)
    f = np.asarray(f, dtype=float)
    res = np.full(z.shape[0], np.inf)
    active = np.arange(z.shape[0])
    for _ in range(max_iter + 1):
        za, fa = z[active], f[active]
        e = balance_residual_batch(za, x, fa, K)
        r = np.max(np.abs(e), axis=1)
        res[active] = r
        keep = np.isfinite(r) & (r >= tol)
        active, za, fa, e = active[keep], za[keep], fa[keep], e[keep]
        if active.size == 0 or _ == max_iter:
            break
        J = balance_jacobian_batch(za, x, fa, K)
        try:
            step = np.linalg.solve(J, e[..., None])[..., 0]
        except np.linalg.LinAlgError:
            # a singular point: leave it to the fallback, keep the others going
            step = np.full_like(za, np.nan)
            for k in range(active.size):
                try:
                    step[k] = np.linalg.solve(J[k], e[k])
                except np.linalg.LinAlgError:
                    pass
        z[active] = za - step
    converged = np.isfinite(res) & (res < tol) & np.all(np.isfinite(z), axis=1)
    return z, res, converged


def harmonic_balance_grid(
    params: SleighParams,
    A_values,
    Omega_values,
    *,
    slip: Slip | None = None,
    harmonics: int = 1,
    mean_speed: bool = True,
):
    """Limit cycles by harmonic balance over the grid ``A_values x Omega_values``.

    Parameters
    ----------
    params
        The sleigh.
    A_values
        Torque amplitudes [torque], finite, at least one.
    Omega_values
        Forcing frequencies [rad/time], > 0.
    slip
        The prescribed slip (12), or ``None``.
    harmonics
        ``K`` of the balance, in [1, 40].
    mean_speed
        Also evaluate the mean speed (18) of every limit cycle (else NaN).

    Returns
    -------
    xarray.Dataset
        Dimensions ``(A, Omega, coefficient)``; variables ``coefficients``, ``u_c``,
        ``A_x``, ``B_x``, ``A_w``, ``B_w`` (first harmonics), ``mean_speed`` (18),
        ``residual`` (max-norm of (15)) and ``converged``; ``attrs`` hold the sleigh,
        the slip and the wall time. ``.to_netcdf(path)`` saves it.
    """
    import xarray as xr

    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    K = check_int("harmonics", harmonics, low=1, high=40)
    mean_speed = check_bool("mean_speed", mean_speed)
    A_arr = check_array("A_values", A_values, ndim=1, min_length=1)
    W_arr = check_array("Omega_values", Omega_values, ndim=1, min_length=1)
    if np.any(W_arr <= 0):
        raise InvalidParameterError("Omega_values", W_arr[W_arr <= 0][0], "> 0 everywhere")
    L = HarmonicLayout(K)
    nA, nW = A_arr.size, W_arr.size
    x = params.as_vector()
    wall = time.perf_counter()
    AA, WW = np.meshgrid(A_arr, W_arr, indexing="ij")
    f = np.column_stack(
        [AA.ravel(), WW.ravel(), np.full(AA.size, slip.A_y), np.full(AA.size, slip.B_y)]
    )
    z0 = initial_guess_batch(params, f[:, 0], f[:, 1], slip)
    if K > 1:
        z0 = np.array([HarmonicLayout(1).resize(g, K) for g in z0])
    z, res, ok = newton_batch(z0, x, f, K)
    Z, R, OK = z.reshape(nA, nW, L.size), res.reshape(nA, nW), ok.reshape(nA, nW)
    _continue_failed(params, slip, K, A_arr, W_arr, Z, R, OK)
    speed = np.full((nA, nW), np.nan)
    if mean_speed:
        zs = np.nan_to_num(Z.reshape(-1, L.size)).T
        speed = mean_speed_equation(zs, params.b, f[:, 1:].T, K).reshape(nA, nW)
    speed[~OK] = np.nan
    Z[~OK] = np.nan
    wall = time.perf_counter() - wall
    dims = ("A", "Omega")
    first = {"u_c": 0, "A_x": 1, "B_x": 2, "A_w": 2 * K + 1, "B_w": 2 * K + 2}
    return xr.Dataset(
        {
            "coefficients": (("A", "Omega", "coefficient"), Z),
            **{name: (dims, Z[..., k]) for name, k in first.items()},
            "mean_speed": (dims, speed),
            "residual": (dims, R),
            "converged": (dims, OK),
        },
        coords={"A": A_arr, "Omega": W_arr, "coefficient": np.arange(L.size)},
        attrs={
            "harmonics": K,
            "m": params.m,
            "b": params.b,
            "c": params.c,
            "alpha": params.alpha,
            "A_y": slip.A_y,
            "B_y": slip.B_y,
            "wall_time_s": wall,
        },
    )


def _continue_failed(params, slip, K, A_arr, W_arr, Z, R, OK) -> None:
    """Continuation in ``|A|`` with IPOPT for the points Newton left unconverged."""
    order = np.argsort(np.abs(A_arr), kind="stable")
    for j in range(W_arr.size):
        last = None
        for i in order:
            if OK[i, j]:
                last = Z[i, j]
                continue
            torque = CosineTorque(A=float(A_arr[i]), Omega=float(W_arr[j]))
            try:
                lc = harmonic_balance(
                    params, torque, slip=slip, harmonics=K, guess=last, accuracy="ignore"
                )
            except ConvergenceError:
                continue
            Z[i, j], R[i, j], OK[i, j] = lc.coefficients, lc.stats["balance_residual"], True
            last = Z[i, j]
