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

from .._validation import check_accuracy, check_array, check_bool, check_int, enforce_accuracy
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .balance import (
    HarmonicLayout,
    balance_jacobian_batch,
    balance_residual_batch,
    mean_speed_equation,
)
from .harmonic_balance import HB_MAX_RESIDUAL, harmonic_balance, initial_guess_batch

__all__ = ["harmonic_balance_grid", "newton_batch", "ode_residual_batch"]


def ode_residual_batch(params: SleighParams, slip: Slip, K: int, z, A, Omega, n: int = 512):
    """:meth:`LimitCycle.ode_residual <swimopt.periodic.LimitCycle.ode_residual>` of many
    limit cycles at once: the RMS over one period of ``d(u_x, omega)/dt - f``, relative to
    the RMS of ``d/dt`` (the accuracy estimate of each ``K``-term ansatz).

    ``z`` is ``(n_points, 4K+1)``, ``A`` and ``Omega`` ``(n_points,)``; returns
    ``(n_points,)`` (NaN where ``z`` is not finite, ``inf`` for a constant cycle that is
    not an equilibrium)."""
    L = HarmonicLayout(K)
    z = np.asarray(z, dtype=float)
    A, W = np.asarray(A, dtype=float)[:, None], np.asarray(Omega, dtype=float)[:, None]
    ph = 2 * np.pi * np.arange(n) / n
    Ux, dUx, Wb, dWb = L.basis(ph)
    zx, zw = z[:, : 2 * K + 1], z[:, 2 * K + 1 :]
    u, w = zx @ Ux.T, zw @ Wb.T
    du, dw = W * (zx @ dUx.T), W * (zw @ dWb.T)
    # in phase: u_y = A_y sin(ph) + B_y cos(ph), tau = A cos(ph) (eq. (12), the forcing)
    u_y = slip.A_y * np.sin(ph) + slip.B_y * np.cos(ph)
    du_y = W * (slip.A_y * np.cos(ph) - slip.B_y * np.sin(ph))
    P = params
    f_u = P.b * w**2 + w * u_y - P.c / P.m * u
    f_w = (A * np.cos(ph) - P.mb * w * u - P.mb * du_y) / P.alpha
    with np.errstate(invalid="ignore", divide="ignore"):
        num = np.sqrt(np.mean((du - f_u) ** 2 + (dw - f_w) ** 2, axis=1))
        den = np.sqrt(np.mean(du**2 + dw**2, axis=1))
        out = num / den
    out[den == 0.0] = np.where(num[den == 0.0] == 0.0, 0.0, np.inf)
    return out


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
    accuracy: str = "warn",
    max_residual: float = HB_MAX_RESIDUAL,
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
    accuracy, max_residual
        The accuracy contract of :func:`~swimopt.periodic.harmonic_balance`, applied once
        to the whole grid: when a converged point's ``ode_residual`` exceeds
        ``max_residual``, ``"raise"`` (:class:`~swimopt.errors.AccuracyError`), ``"warn"``
        (default, one :class:`~swimopt.errors.AccuracyWarning` with the count) or
        ``"ignore"``. The points themselves are always returned and flagged.

    Returns
    -------
    xarray.Dataset
        Dimensions ``(A, Omega, coefficient)``; variables ``coefficients``, ``u_c``,
        ``A_x``, ``B_x``, ``A_w``, ``B_w`` (first harmonics), ``mean_speed`` (18),
        ``residual`` (max-norm of (15)), ``converged``, ``ode_residual`` (each point's
        accuracy estimate, :func:`ode_residual_batch`) and ``accurate`` (converged and
        ``ode_residual <= max_residual``); ``attrs`` hold the sleigh, the slip, the
        tolerance ``max_residual`` and the wall time. ``.to_netcdf(path)`` saves it.

    Raises
    ------
    AccuracyError
        With ``accuracy="raise"``, when a converged point exceeds ``max_residual``.
    """
    import xarray as xr

    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    K = check_int("harmonics", harmonics, low=1, high=40)
    mean_speed = check_bool("mean_speed", mean_speed)
    mode, max_residual = check_accuracy(accuracy, max_residual)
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
    ode = ode_residual_batch(params, slip, K, Z.reshape(-1, L.size), f[:, 0], f[:, 1])
    ode = np.where(OK.ravel(), ode, np.nan).reshape(nA, nW)
    accurate = OK & (ode <= max_residual)
    wall = time.perf_counter() - wall
    if OK.any():
        n_bad = int(OK.sum() - accurate.sum())
        enforce_accuracy(
            f"harmonic balance grid (K={K}: {n_bad} of {int(OK.sum())} converged points)",
            float(np.nanmax(np.where(OK, ode, -np.inf))),
            max_residual,
            mode,
            hint="more harmonics (K) approximate the orbits better; see the 'accurate' flag",
        )
    dims = ("A", "Omega")
    first = {"u_c": 0, "A_x": 1, "B_x": 2, "A_w": 2 * K + 1, "B_w": 2 * K + 2}
    return xr.Dataset(
        {
            "coefficients": (("A", "Omega", "coefficient"), Z),
            **{name: (dims, Z[..., k]) for name, k in first.items()},
            "mean_speed": (dims, speed),
            "residual": (dims, R),
            "converged": (dims, OK),
            "ode_residual": (dims, ode),
            "accurate": (dims, accurate),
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
            "max_residual": max_residual,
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
