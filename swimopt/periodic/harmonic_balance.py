"""Harmonic balance of the forced sleigh, posed as an NLP and solved with IPOPT.

The balance equations (15) (see :mod:`~swimopt.periodic.balance`) form a square
nonlinear system; it is given to IPOPT as a feasibility NLP (zero objective, the
equations as equality constraints) with exact derivatives from CasADi, then
polished by Newton steps on the same exact Jacobian so that the answer is accurate
to round-off rather than to IPOPT's tolerance. The IPOPT solver is built once per
number of harmonics and reused: all parameters enter as NLP parameters.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from .._settings import resolve_settings
from .._symbolic import (
    SLEIGH,
    NLPSolver,
    balance_inputs,
    evaluate,
    nlp_solver,
    sleigh_parameters,
)
from .._validation import check_accuracy, check_array, check_int, check_real, enforce_accuracy
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .balance import HarmonicLayout, balance_function, symbol_type
from .limit_cycle import LimitCycle

__all__ = [
    "HB_MAX_ERROR",
    "HB_MAX_RESIDUAL",
    "HarmonicBalanceSettings",
    "harmonic_balance",
    "initial_guess",
    "start_cycle",
]

MAX_HARMONICS = 40

#: default tolerance of the accuracy contract: the largest accepted accuracy estimate,
#: ``stats["error_estimate"]``, a calibrated upper bound of the relative error of the
#: reported mean speed (18), ``u_c`` and first harmonics (:mod:`~swimopt.periodic.hb_error`).
#: (Until issue 19 the estimate was the ODE residual, with tolerance 1.5: the one-term
#: balance at A = 20, Omega = 1 passed it with a mean speed 52 % off.)
HB_MAX_ERROR = 0.05
#: the same tolerance under its former name (the keyword is still ``max_residual``)
HB_MAX_RESIDUAL = HB_MAX_ERROR


@dataclass(frozen=True, kw_only=True)
class HarmonicBalanceSettings:
    """Settings of :func:`harmonic_balance` (validated on creation).

    Parameters
    ----------
    harmonics
        ``K`` in [1, 40]: ``K = 1`` is the paper's one-term balance (13)-(15); larger
        ``K`` converges (exponentially fast) to the exact periodic orbit.
    tol
        Accepted max-norm of the balance equations (15) after the solve, in (0, 1e-3].
    accuracy
        The accuracy contract: what to do when the converged ansatz is far from the
        true orbit (its ``stats["error_estimate"]``, a calibrated bound of the relative
        error of the mean speed (18), ``u_c`` and the first harmonics, above
        ``max_residual``; the solver's status cannot tell): ``"raise"`` an
        :class:`~swimopt.errors.AccuracyError`, ``"warn"`` an
        :class:`~swimopt.errors.AccuracyWarning` (default), or ``"ignore"``.
    max_residual
        The tolerance of that contract (a relative error, dimensionless), > 0; default
        :data:`HB_MAX_ERROR` (0.05).
    """

    harmonics: int = 1
    tol: float = 1e-10
    accuracy: str = "warn"
    max_residual: float = HB_MAX_ERROR

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: the validated values replace the given ones
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=MAX_HARMONICS))
        set_(self, "tol", check_real("tol", self.tol, low=0.0, high=1e-3, low_open=True))
        mode, max_residual = check_accuracy(self.accuracy, self.max_residual)
        set_(self, "accuracy", mode)
        set_(self, "max_residual", max_residual)


@lru_cache(maxsize=16)
def _hb_solver(K: int) -> NLPSolver:
    L = HarmonicLayout(K)
    z = ca.MX.sym("z", L.size)
    p = SLEIGH.symbol("p", ca.MX)
    e = balance_function(K)(z, *balance_inputs(SLEIGH.unpack(p)))
    return nlp_solver(f"hb_K{K}", {"x": z, "p": p, "f": 0, "g": e})


@lru_cache(maxsize=16)
def _residual_and_jacobian(K: int) -> ca.Function:
    L, S = HarmonicLayout(K), symbol_type(K)
    z = S.sym("z", L.size)
    x = S.sym("x", 4)
    f = S.sym("f", 4)
    e = balance_function(K)(z, x, f)
    return ca.Function(f"hb_newton_K{K}", [z, x, f], [e, ca.jacobian(e, z)])


def newton_polish(z, K: int, x, f, *, iterations: int = 3) -> tuple[np.ndarray, float]:
    """A few Newton steps on the balance equations; returns ``(z, max|e|)``."""
    F = _residual_and_jacobian(K)
    z = np.asarray(z, dtype=float).copy()
    for _ in range(iterations):
        e, J = F(z, x, f)
        e, J = np.asarray(e).ravel(), np.asarray(J)
        try:
            z = z - np.linalg.solve(J, e)
        except np.linalg.LinAlgError:
            break
    e = np.asarray(F(z, x, f)[0]).ravel()
    return z, float(np.max(np.abs(e)))


def initial_guess(params: SleighParams, torque: CosineTorque, slip: Slip) -> np.ndarray:
    """A one-term starting point: :func:`initial_guess_batch` for one forcing.

    The same operations on Python floats (numpy's per-operation overhead on 1-element
    arrays made this 40-step iteration a fifth of a warm periodic orbit); where a float
    operation would raise (overflow, division by zero) the batch form answers instead.
    """
    m, mb, c, al = params.m, params.mb, params.c, params.alpha
    A, W, Ay, By = float(torque.A), float(torque.Omega), slip.A_y, slip.B_y
    try:
        u_c = 0.0
        for _ in range(40):
            r1, r2 = A - mb * W * Ay, mb * W * By
            det = -((al * W) * (al * W)) - (mb * u_c) * (mb * u_c)
            A_w = (-al * W * r1 - mb * u_c * r2) / det
            B_w = (al * W * r2 - mb * u_c * r1) / det
            u_new = (mb * (A_w * A_w + B_w * B_w) + m * (A_w * Ay + B_w * By)) / (2 * c)
            u_c = 0.5 * u_c + 0.5 * u_new
        q1 = -(2 * A_w * B_w * mb + m * (A_w * By + Ay * B_w))
        q2 = -(-(A_w * A_w) * mb + B_w * B_w * mb - m * A_w * Ay + m * B_w * By)
        det2 = 4 * c * c + 16 * (m * W) * (m * W)
        A_x = (-2 * c * q1 - 4 * m * W * q2) / det2
        B_x = (4 * m * W * q1 - 2 * c * q2) / det2
    except (OverflowError, ZeroDivisionError):
        return initial_guess_batch(params, np.array([A]), np.array([W]), slip)[0]
    return np.array([u_c, A_x, B_x, A_w, B_w])


def initial_guess_batch(
    params: SleighParams, A: np.ndarray, Omega: np.ndarray, slip: Slip
) -> np.ndarray:
    """One-term starting points ``(n, 5)`` from a damped fixed-point iteration of (15).

    ``omega`` solves the linear forced equation ``alpha omega' + m b u_c omega = tau
    - m b u_y'`` (the ``2 Omega`` part of ``u_x`` neglected); then ``u_x`` follows
    linearly from (15a)-(15c); repeated with the new ``u_c``. Vectorized over the
    forcings ``A``, ``Omega`` (arrays of equal shape).
    """
    # only a start: where it overflows (extreme but valid inputs) the solver reports
    # the failure by its status; numpy's RuntimeWarnings would only be noise
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        m, mb, c, al = params.m, params.mb, params.c, params.alpha
        A, W = np.asarray(A, dtype=float), np.asarray(Omega, dtype=float)
        Ay, By = slip.A_y, slip.B_y
        u_c = np.zeros_like(A)
        for _ in range(40):
            # cos: al W A_w + mb u_c B_w = A - mb W A_y ; sin: mb u_c A_w - al W B_w = mb W B_y
            r1, r2 = A - mb * W * Ay, mb * W * By
            det = -((al * W) ** 2) - (mb * u_c) ** 2
            A_w = (-al * W * r1 - mb * u_c * r2) / det
            B_w = (al * W * r2 - mb * u_c * r1) / det
            u_new = (mb * (A_w**2 + B_w**2) + m * (A_w * Ay + B_w * By)) / (2 * c)
            u_c = 0.5 * u_c + 0.5 * u_new
        # (15b), (15c) for (A_x, B_x): [-2c, 4mW; -4mW, -2c] (A_x, B_x) = (q1, q2)
        q1 = -(2 * A_w * B_w * mb + m * (A_w * By + Ay * B_w))
        q2 = -(-(A_w**2) * mb + B_w**2 * mb - m * A_w * Ay + m * B_w * By)
        det2 = 4 * c**2 + 16 * (m * W) ** 2
        A_x = (-2 * c * q1 - 4 * m * W * q2) / det2
        B_x = (4 * m * W * q1 - 2 * c * q2) / det2
        return np.stack([u_c, A_x, B_x, A_w, B_w], axis=-1)


def harmonic_balance(
    params: SleighParams,
    torque: CosineTorque,
    settings: HarmonicBalanceSettings | None = None,
    *,
    slip: Slip | None = None,
    guess: LimitCycle | np.ndarray | None = None,
    **shorthand: Any,
) -> LimitCycle:
    """The limit cycle of the forced sleigh by harmonic balance, eqs. (13)-(15).

    Parameters
    ----------
    params
        The sleigh.
    torque
        The forcing ``A cos(Omega t)``.
    settings
        The method's settings (:class:`HarmonicBalanceSettings`: ``harmonics``, ``tol``,
        ``accuracy``, ``max_residual``), or ``None`` for the defaults.
    slip
        The prescribed slip (12), or ``None`` for ``u_y = 0``.
    guess
        A starting point: a :class:`LimitCycle` (any ``K``) or a coefficient vector.
        By default a one-term fixed-point estimate, continued through ``K``.
    **shorthand
        Fields of :class:`HarmonicBalanceSettings` as keywords (``harmonics=3``), replacing
        those of ``settings``.

    Returns
    -------
    LimitCycle
        With ``stats``: IPOPT's ``status`` and ``iterations``, ``wall_time_s``,
        ``balance_residual``, ``ode_residual`` (the ansatz's residual in (7)-(8), a
        diagnostic) and ``error_estimate`` (the accuracy estimate, ``lc.accuracy``).

    Raises
    ------
    InvalidParameterError
        For bad arguments.
    ConvergenceError
        When IPOPT fails or the residual stays above ``tol`` (with IPOPT's status).
    AccuracyError
        With ``accuracy="raise"``, when the error estimate exceeds ``max_residual``.
    """
    s = resolve_settings(HarmonicBalanceSettings, settings, shorthand, caller="harmonic_balance")
    require("params", params, SleighParams)
    require("torque", torque, CosineTorque)
    slip = resolve_slip(slip)
    K = s.harmonics
    z0 = _start(guess, params, torque, slip, K)
    lc = with_error_estimate(_solve(params, torque, slip, K, z0, s.tol))
    enforce_accuracy(
        f"harmonic balance (K={K}) at A={torque.A:g}, Omega={torque.Omega:g}",
        lc.stats["error_estimate"],
        s.max_residual,
        s.accuracy,
        hint="more harmonics (K) approximate the orbit better; or simulate it directly",
    )
    return lc


def start_cycle(params: SleighParams, torque: CosineTorque, slip: Slip) -> LimitCycle:
    """The one-term limit cycle (15) as a starting point of another solver, unchecked.

    The coefficients of ``harmonic_balance(params, torque, slip=slip, harmonics=1,
    accuracy="ignore")`` (to round-off: on 1,000 forcings with A in [0.05, 10], Omega in
    [0.1, 6], with and without slip, Newton from :func:`initial_guess` reached IPOPT's
    root, within 9e-16) by Newton's method alone, IPOPT only where Newton does not
    converge; without the accuracy estimate and ODE residual. A start's own accuracy
    does not matter (the solver started from it checks its answer), and the estimate
    and IPOPT were two thirds of a warm
    :func:`~swimopt.periodic.collocation.periodic_orbit`.
    """
    z0 = initial_guess(params, torque, slip)
    x = params.as_vector()
    f = np.array([torque.A, torque.Omega, slip.A_y, slip.B_y])
    z, res = _newton_start(z0, x, f)
    if not res <= 1e-12:
        return _solve(params, torque, slip, 1, z0, 1e-10, diagnostics=False)
    stats = {"solver": "newton", "status": "converged", "balance_residual": res}
    return LimitCycle(
        coefficients=z, harmonics=1, torque=torque, slip=slip, params=params, stats=stats
    )


def _newton_start(z, x, f, max_iter: int = 12) -> tuple[np.ndarray, float]:
    """Undamped Newton on the one-term balance equations until the residual stops
    falling (round-off); ``(z, max|e|)``, ``inf`` on a singular or non-finite step."""
    F = _residual_and_jacobian(1)
    best, best_res = z, np.inf
    for _ in range(max_iter):
        e, J = evaluate(F, z, x, f)
        e = e.ravel()
        res = float(np.max(np.abs(e)))
        if not res < best_res:  # no longer decreasing: round-off reached (or diverging)
            break
        best, best_res = z, res
        if res <= 1e-14:  # round-off of the balance equations (their terms are O(1))
            break
        try:
            z = z - np.linalg.solve(J, e)
        except np.linalg.LinAlgError:
            break
    return best, best_res if np.all(np.isfinite(best)) else np.inf


def _start(guess, params, torque, slip, K) -> np.ndarray:
    if guess is None:
        z1 = initial_guess(params, torque, slip)
        if K == 1:
            return z1
        # continuation in K: the one-term answer, padded, is an excellent start
        lc1 = _solve(params, torque, slip, 1, z1, 1e-8)
        return HarmonicLayout(1).resize(lc1.coefficients, K)
    if isinstance(guess, LimitCycle):
        return guess.layout.resize(guess.coefficients, K)
    g = check_array("guess", guess)  # real and finite
    if g.shape != (4 * K + 1,):
        raise InvalidParameterError("guess", guess, f"a LimitCycle or {4 * K + 1} finite numbers")
    return g


def with_error_estimate(lc: LimitCycle) -> LimitCycle:
    """``lc`` with ``stats["error_estimate"]``: the calibrated bound of the relative
    error of its mean speed (18), ``u_c`` and first harmonics (a new frozen instance)."""
    return replace(lc, stats={**lc.stats, "error_estimate": lc.error_estimate()})


def _solve(
    params: SleighParams,
    torque: CosineTorque,
    slip: Slip,
    K: int,
    z0: np.ndarray,
    tol: float,
    *,
    diagnostics: bool = True,
) -> LimitCycle:
    x = params.as_vector()
    f = np.array([torque.A, torque.Omega, slip.A_y, slip.B_y])
    p = sleigh_parameters(params, slip, A=torque.A, Omega=torque.Omega)
    wall = time.perf_counter()
    sol = _hb_solver(K).solve(x0=z0, p=p, lbg=0, ubg=0)
    sol.require(
        f"harmonic balance (K={K}) failed for A={torque.A:g}, Omega={torque.Omega:g}",
        hint="pass a guess from a nearby solved point (continuation), or fewer harmonics",
    )
    status, z = sol.return_status, sol.x
    z, res = newton_polish(z, K, x, f)
    wall = time.perf_counter() - wall
    if not (np.all(np.isfinite(z)) and res <= tol):
        raise ConvergenceError(
            f"harmonic balance (K={K}) residual {res:.3g} above tol={tol:g}",
            status=status,
            hint="the balance equations may be ill-conditioned here; try another guess",
        )
    lc = LimitCycle(
        coefficients=z,
        harmonics=K,
        torque=torque,
        slip=slip,
        params=params,
        stats={
            "solver": "ipopt",
            "status": status,
            "iterations": sol.iterations,
            "wall_time_s": wall,
            "balance_residual": res,
        },
    )
    if not diagnostics:
        return lc
    # the accuracy estimate travels with the result (a new frozen instance, not a mutation)
    return replace(lc, stats={**lc.stats, "ode_residual": lc.ode_residual()})
