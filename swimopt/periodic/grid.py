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
from ._hb_kernel import mean_speed_rows, newton_batch
from .balance import HarmonicLayout
from .harmonic_balance import HB_MAX_ERROR, harmonic_balance, initial_guess_batch
from .hb_error import hb_error_batch, ode_residual_exact

__all__ = ["harmonic_balance_grid", "newton_batch", "ode_residual_batch"]


def ode_residual_batch(params: SleighParams, slip: Slip, K: int, z, A, Omega, n: int = 512):
    """:meth:`LimitCycle.ode_residual <swimopt.periodic.LimitCycle.ode_residual>` of many
    limit cycles at once: the RMS over one period of ``d(u_x, omega)/dt - f``, relative to
    the RMS of ``d/dt`` (the truncation residual of each ``K``-term ansatz, a diagnostic).

    ``z`` is ``(n_points, 4K+1)``, ``A`` and ``Omega`` ``(n_points,)``; returns
    ``(n_points,)`` (NaN where ``z`` is not finite, ``inf`` for a constant cycle that is
    not an equilibrium). ``n`` is kept for compatibility: the mean is computed with the
    exact quadrature of :func:`~swimopt.periodic.hb_error.ode_residual_exact` (``8K + 4``
    samples; any ``n`` above that gives the same number to round-off).
    """
    n = check_int("n", n, low=1, high=10**6)
    return ode_residual_exact(params, slip, K, z, A, Omega)


def harmonic_balance_grid(
    params: SleighParams,
    A_values,
    Omega_values,
    *,
    slip: Slip | None = None,
    harmonics: int = 1,
    mean_speed: bool = True,
    accuracy: str = "warn",
    max_residual: float = HB_MAX_ERROR,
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
        to the whole grid: when a converged point's ``error_estimate`` exceeds
        ``max_residual``, ``"raise"`` (:class:`~swimopt.errors.AccuracyError`), ``"warn"``
        (default, one :class:`~swimopt.errors.AccuracyWarning` with the count) or
        ``"ignore"``. The points themselves are always returned and flagged.

    Returns
    -------
    xarray.Dataset
        Dimensions ``(A, Omega, coefficient)``; variables ``coefficients``, ``u_c``,
        ``A_x``, ``B_x``, ``A_w``, ``B_w`` (first harmonics), ``mean_speed`` (18),
        ``residual`` (max-norm of (15)), ``converged``, ``ode_residual`` (the residual of
        the ansatz in (7)-(8), :func:`ode_residual_batch`, a diagnostic),
        ``error_estimate`` (the accuracy estimate, a bound of the relative error of the
        point's mean speed, ``u_c`` and harmonics: :mod:`~swimopt.periodic.hb_error`) and
        ``accurate`` (``error_estimate <= max_residual``); ``attrs`` hold the sleigh, the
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
        zs = np.nan_to_num(Z.reshape(-1, L.size))
        speed = mean_speed_rows(zs, params.b, f[:, 1], slip.A_y, slip.B_y, K).reshape(nA, nW)
    speed[~OK] = np.nan
    Z[~OK] = np.nan
    ode, err = _estimates(params, slip, K, Z, f, OK, speed if mean_speed else None, max_residual)
    accurate = OK & (err <= max_residual)
    wall = time.perf_counter() - wall
    if OK.any():
        n_bad = int(OK.sum() - accurate.sum())
        enforce_accuracy(
            f"harmonic balance grid (K={K}: {n_bad} of {int(OK.sum())} converged points)",
            float(np.max(np.where(OK, np.where(np.isnan(err), np.inf, err), -np.inf))),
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
            "error_estimate": (dims, err),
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


def _estimates(params, slip, K, Z, f, OK, speed, tolerance=None):
    """Per point: the ODE residual (a diagnostic) and the accuracy estimate (NaN where
    not converged), each ``(nA, nW)``; a point shown above ``tolerance`` is not refined
    (``hb_error_batch``'s ``settled_above``)."""
    shape = OK.shape
    zf = Z.reshape(-1, Z.shape[-1])
    ode = ode_residual_exact(params, slip, K, zf, f[:, 0], f[:, 1])
    v = None if speed is None else speed.ravel()
    err = hb_error_batch(
        params, slip, K, zf, f[:, 0], f[:, 1], mean_speed=v, settled_above=tolerance
    )
    ok = OK.ravel()
    return np.where(ok, ode, np.nan).reshape(shape), np.where(ok, err, np.nan).reshape(shape)


def _continue_failed(params, slip, K, A_arr, W_arr, Z, R, OK) -> None:
    """Continuation in ``|A|`` with IPOPT for the points Newton left unconverged."""
    order = np.argsort(np.abs(A_arr), kind="stable")
    for j in range(W_arr.size):
        if OK[:, j].all():  # nothing to continue (10^4 Python steps otherwise)
            continue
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
