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
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._settings import resolve_settings
from .._symbolic import physical_fields
from .._validation import (
    check_accuracy,
    check_array,
    check_bool,
    check_int,
    check_positive,
    check_real,
    enforce_accuracy,
)
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from ._hb_kernel import mean_speed_rows, newton_batch
from .balance import HarmonicLayout
from .harmonic_balance import HB_MAX_ERROR, MAX_HARMONICS, harmonic_balance, initial_guess_batch
from .hb_error import hb_error_batch, ode_residual_exact

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "ForcingGrid",
    "HarmonicBalanceGridSettings",
    "harmonic_balance_grid",
    "newton_batch",
    "ode_residual_batch",
]


@dataclass(frozen=True, kw_only=True)
class HarmonicBalanceGridSettings:
    """Settings of :func:`harmonic_balance_grid` (validated on creation).

    Parameters
    ----------
    harmonics
        ``K`` of the balance (13)-(15), in [1, 40].
    mean_speed
        Also evaluate the mean speed (18) of every limit cycle (else NaN).
    accuracy
        The accuracy contract of :func:`~swimopt.periodic.harmonic_balance`, applied once
        to the whole grid: when a converged point's ``error_estimate`` exceeds
        ``max_residual``, ``"raise"`` (:class:`~swimopt.errors.AccuracyError`), ``"warn"``
        (default, one :class:`~swimopt.errors.AccuracyWarning` with the count) or
        ``"ignore"``. The points themselves are always returned and flagged.
    max_residual
        The tolerance of that contract (a relative error, dimensionless), > 0; default
        0.05 (:data:`~swimopt.periodic.harmonic_balance.HB_MAX_ERROR`).
    """

    harmonics: int = 1
    mean_speed: bool = True
    accuracy: str = "warn"
    max_residual: float = HB_MAX_ERROR

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: the validated values replace the given ones
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=MAX_HARMONICS))
        set_(self, "mean_speed", check_bool("mean_speed", self.mean_speed))
        mode, max_residual = check_accuracy(self.accuracy, self.max_residual)
        set_(self, "accuracy", mode)
        set_(self, "max_residual", max_residual)


@dataclass(frozen=True, kw_only=True)
class ForcingGrid:
    """An evenly spaced grid of forcings ``A cos(Omega t)`` (the ``hb_map`` problem kind's
    ``[grid]`` table; :func:`harmonic_balance_grid` takes the values themselves).

    Parameters
    ----------
    A_range
        ``[low, high]`` torque amplitudes [torque], ``low < high``.
    Omega_range
        ``[low, high]`` forcing frequencies [rad/time], ``0 < low < high``.
    points
        Grid points along each axis, in [2, 2000].
    """

    A_range: tuple[float, float] = (0.1, 5.0)
    Omega_range: tuple[float, float] = (0.2, 5.0)
    points: int = 100

    def __post_init__(self) -> None:
        for name in ("A_range", "Omega_range"):
            value = tuple(getattr(self, name))
            if len(value) != 2:
                raise InvalidParameterError(name, value, "[low, high]")
            low, high = (check_real(f"{name}[{i}]", v) for i, v in enumerate(value))
            if not low < high:
                raise InvalidParameterError(name, value, "low < high")
            object.__setattr__(self, name, (low, high))
        check_positive("Omega_range[0]", self.Omega_range[0])
        object.__setattr__(self, "points", check_int("points", self.points, low=2, high=2000))

    @property
    def A_values(self) -> np.ndarray:
        """The ``points`` amplitudes [torque], evenly spaced over ``A_range``."""
        return np.linspace(*self.A_range, self.points)

    @property
    def Omega_values(self) -> np.ndarray:
        """The ``points`` frequencies [rad/time], evenly spaced over ``Omega_range``."""
        return np.linspace(*self.Omega_range, self.points)


def ode_residual_batch(
    params: SleighParams,
    slip: Slip,
    K: int,
    z: np.ndarray,
    A: np.ndarray,
    Omega: np.ndarray,
    *,
    n: int = 512,
) -> np.ndarray:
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
    A_values: Any,
    Omega_values: Any,
    settings: HarmonicBalanceGridSettings | None = None,
    *,
    slip: Slip | None = None,
    **shorthand: Any,
) -> xr.Dataset:
    """Limit cycles by harmonic balance over the grid ``A_values x Omega_values``.

    Parameters
    ----------
    params
        The sleigh.
    A_values
        Torque amplitudes [torque], finite, at least one.
    Omega_values
        Forcing frequencies [rad/time], > 0.
    settings
        The method's settings (:class:`HarmonicBalanceGridSettings`: ``harmonics``,
        ``mean_speed``, ``accuracy``, ``max_residual``), or ``None`` for the defaults.
    slip
        The prescribed slip (12), or ``None``.
    **shorthand
        Fields of :class:`HarmonicBalanceGridSettings` as keywords (``harmonics=7``),
        replacing those of ``settings``.

    Returns
    -------
    xarray.Dataset
        Dimensions ``(A, Omega, coefficient)``; variables ``coefficients``, ``u_c``,
        ``A_x``, ``B_x``, ``A_w``, ``B_w`` (first harmonics), ``mean_speed`` (18),
        ``residual`` (max-norm of (15)), ``converged``, ``ode_residual`` (the residual of
        the ansatz in (7)-(8), :func:`ode_residual_batch`, a diagnostic),
        ``error_estimate`` (the accuracy estimate, a bound of the relative error of the
        point's mean speed, ``u_c`` and harmonics: :mod:`~swimopt.periodic.hb_error`; at a
        point already shown above ``max_residual`` the reference ladder stops, its bound
        then looser than a single balance's) and ``accurate`` (``error_estimate <=
        max_residual``); ``attrs`` hold the sleigh, the
        tolerance ``max_residual`` and the wall time. ``.to_netcdf(path)`` saves it.

    Raises
    ------
    AccuracyError
        With ``accuracy="raise"``, when a converged point exceeds ``max_residual``.
    """

    s = resolve_settings(
        HarmonicBalanceGridSettings, settings, shorthand, caller="harmonic_balance_grid"
    )
    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    K, mean_speed, mode, max_residual = s.harmonics, s.mean_speed, s.accuracy, s.max_residual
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
    _continue_failed(params, slip, K, A_arr, W_arr, grid=(Z, R, OK))
    speed = np.full((nA, nW), np.nan)
    if mean_speed:
        zs = np.nan_to_num(Z.reshape(-1, L.size))
        speed = mean_speed_rows(zs, params.b, f[:, 1], slip.A_y, slip.B_y, K).reshape(nA, nW)
    speed[~OK] = np.nan
    Z[~OK] = np.nan
    ode, err = _estimates(
        params,
        slip,
        K,
        Z,
        f,
        converged=OK,
        speed=speed if mean_speed else None,
        tolerance=max_residual,
    )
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
    return _dataset(
        params,
        slip,
        (A_arr, W_arr),
        {"Z": Z, "speed": speed, "R": R, "OK": OK, "ode": ode, "err": err, "accurate": accurate},
        attrs={"max_residual": max_residual, "wall_time_s": wall},
    )


def _dataset(
    params: SleighParams,
    slip: Slip,
    axes: tuple[np.ndarray, np.ndarray],
    v: dict[str, np.ndarray],
    *,
    attrs: dict[str, float],
) -> xr.Dataset:
    """The grid's answer as an xarray Dataset (the variables of
    :func:`harmonic_balance_grid`)."""
    import xarray as xr

    Z, (A_arr, W_arr) = v["Z"], axes
    K = (Z.shape[-1] - 1) // 4
    dims = ("A", "Omega")
    first = {"u_c": 0, "A_x": 1, "B_x": 2, "A_w": 2 * K + 1, "B_w": 2 * K + 2}
    return xr.Dataset(
        {
            "coefficients": (("A", "Omega", "coefficient"), Z),
            **{name: (dims, Z[..., k]) for name, k in first.items()},
            "mean_speed": (dims, v["speed"]),
            "residual": (dims, v["R"]),
            "converged": (dims, v["OK"]),
            "ode_residual": (dims, v["ode"]),
            "error_estimate": (dims, v["err"]),
            "accurate": (dims, v["accurate"]),
        },
        coords={"A": A_arr, "Omega": W_arr, "coefficient": np.arange(Z.shape[-1])},
        attrs={
            "harmonics": K,
            **physical_fields(params, slip),
            **attrs,
        },
    )


def _estimates(
    params: SleighParams,
    slip: Slip,
    K: int,
    Z: np.ndarray,
    f: np.ndarray,
    *,
    converged: np.ndarray,
    speed: np.ndarray | None,
    tolerance: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per point: the ODE residual (a diagnostic) and the accuracy estimate (NaN where
    not ``converged``), each ``(nA, nW)``; a point shown above ``tolerance`` is not
    refined (``hb_error_batch``'s ``settled_above``)."""
    OK = converged
    shape = OK.shape
    zf = Z.reshape(-1, Z.shape[-1])
    ode = ode_residual_exact(params, slip, K, zf, f[:, 0], f[:, 1])
    v = None if speed is None else speed.ravel()
    err = hb_error_batch(
        params,
        slip,
        K,
        zf,
        f[:, 0],
        f[:, 1],
        mean_speed=v,
        settled_above=tolerance,
        ode_residual=ode,
    )
    ok = OK.ravel()
    return np.where(ok, ode, np.nan).reshape(shape), np.where(ok, err, np.nan).reshape(shape)


def _continue_failed(
    params: SleighParams,
    slip: Slip,
    K: int,
    A_arr: np.ndarray,
    W_arr: np.ndarray,
    *,
    grid: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Continuation in ``|A|`` with IPOPT for the points Newton left unconverged; updates
    ``grid = (Z, R, OK)`` (coefficients, residuals, converged flags) in place."""
    Z, R, OK = grid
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
