"""The two CasADi seams of :mod:`swimopt.optimal`: the sleigh's right-hand side and the solve.

Everything symbolic in this package goes through two functions, so that moving to the
project's single CasADi boundary (``swimopt/_symbolic.py``) is a local change:

* :func:`_sleigh_rhs` -- eqs. (7)-(11) plus the rotor, on CasADi symbols, from the
  equations written once in :mod:`swimopt.sleigh.model`;
* :func:`_solve` -- one IPOPT call with the package's defaults and its failure policy
  (a failed solve raises :class:`~swimopt.errors.ConvergenceError`, never returns NaN).

The rotor model (documented once, here). The motor sits between the body and a
reaction wheel of spin inertia ``I_r`` mounted on its own centre (so its mass is part
of the sleigh's ``m`` and ``alpha``, and only its spin is extra). The torque ``tau`` of
the sleigh equations is the torque the motor applies to the body; by reaction it applies
``-tau`` to the rotor, whose absolute angular velocity ``Omega_r`` therefore obeys

    I_r dOmega_r/dt = -tau,    i.e.  I_r d(phi_dot_rel)/dt = -tau - I_r domega/dt,

with ``phi_dot_rel = Omega_r - omega`` the rotor's speed relative to the body (what a
motor's speed limit bounds). In a gait the rotor oscillates about rest relative to the
body, ``mean(phi_dot_rel) = 0`` (this fixes the otherwise free level of its speed).
The mechanical power the motor delivers is the torque it applies to the rotor times the
relative speed,

    P = (-tau) (Omega_r - omega) = tau (omega - Omega_r)               [torque rad/time]

(i.e. "torque times (rotor speed - body speed)" with the torque taken on the rotor).
Without a rotor model the rotor is taken as infinitely heavy and at rest, ``P = tau
omega``: the power delivered to the body. In a periodic gait ``mean(tau) = 0`` (the
rotor speed must be periodic too), so ``mean(tau Omega_r) = mean(I_r Omega_r
dOmega_r/dt) = 0`` and both models give the same mean power; they differ when
negative power is counted as lost.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import casadi as ca
import numpy as np

from .._symbolic import Expr, NLPSolver, nlp_solver
from ..errors import ConvergenceError
from ..sleigh.model import pose_rhs, velocity_rhs

__all__ = ["IPOPT_OPTIONS", "_nlpsol", "_sleigh_rhs", "_solve"]

#: The physical parameter layout of every NLP in this package.
PHYSICAL = ("m", "b", "c", "alpha", "A_y", "B_y")

#: This package's IPOPT settings on top of the defaults of :func:`swimopt._symbolic.nlp_solver`
#: (collocation NLPs of a few thousand unknowns: the adaptive barrier update converges in
#: fewer iterations than the monotone default).
IPOPT_OPTIONS = {"ipopt.mu_strategy": "adaptive"}


def _sleigh_rhs(
    x: ca.SX,
    tau: Expr,
    u_y: Expr,
    du_y: Expr,
    phys: Sequence[Expr] | ca.SX,
    *,
    rotor_inertia: Expr | None = None,
) -> list[Expr]:
    """``dx/dt`` of the state ``(u_x, omega, theta, [Omega_r])``, eqs. (7)-(8), (11) + rotor.

    Parameters
    ----------
    x
        ``(u_x, omega, theta)`` or, with a rotor, ``(u_x, omega, theta, Omega_r)``.
    tau
        The motor torque on the body [torque].
    u_y, du_y
        The prescribed slip (12) and its time derivative at this instant.
    phys
        ``(m, b, c, alpha, ...)`` (:data:`PHYSICAL`), symbols or numbers.
    rotor_inertia
        ``I_r`` (symbol or number) when the rotor's absolute speed is a state.

    Returns
    -------
    list
        The derivatives, in the state's order.
    """
    m, b, c, alpha = phys[0], phys[1], phys[2], phys[3]
    du_x, domega = velocity_rhs(x[0], x[1], tau, u_y, du_y, m, b, c, alpha)
    out = [du_x, domega, x[1]]  # eq. (11): theta' = omega
    if rotor_inertia is not None:
        out.append(-tau / rotor_inertia)  # I_r dOmega_r/dt = -tau (reaction on the rotor)
    return out


def _pose_rate(x: ca.SX, u_y: Expr, phys: Sequence[Expr] | ca.SX) -> tuple[Expr, Expr]:
    """``(dx/dt, dy/dt)`` of the centre of mass, eqs. (9)-(10)."""
    dx, dy, _ = pose_rhs(x[0], x[1], x[2], u_y, phys[1], cos=ca.cos, sin=ca.sin)
    return dx, dy


def _nlpsol(name: str, nlp: dict, options: dict | None = None) -> NLPSolver:
    """This package's NLP solver: the project's one constructor, with IPOPT at tolerance
    1e-10 and 400 iterations unless ``options`` override them."""
    return nlp_solver(
        name,
        nlp,
        tol=1e-10,
        constr_viol_tol=1e-10,
        max_iter=400,
        options=IPOPT_OPTIONS | (options or {}),
    )


def _solve(solver: NLPSolver, *, what: str, hint: str, **args) -> tuple[np.ndarray, dict]:
    """Run ``solver`` and apply the failure policy.

    Parameters
    ----------
    solver
        From :func:`_nlpsol`.
    what
        What is being solved (for the error message).
    hint
        What the user can try when it fails.
    **args
        ``x0, p, lbx, ubx, lbg, ubg`` of the CasADi call (internal use only).

    Returns
    -------
    (x, stats)
        The solution and ``{"status", "iterations", "wall_time_s", "objective"}``.

    Raises
    ------
    ConvergenceError
        When IPOPT does not report success or the solution is not finite.
    """
    wall = time.perf_counter()
    sol = solver.solve(**args)
    wall = time.perf_counter() - wall
    stats = {
        "status": sol.return_status,
        "iterations": sol.iterations,
        "wall_time_s": wall,
        "objective": sol.f,
    }
    if not sol.ok:
        raise ConvergenceError(
            f"{what}: {sol.status.message}",
            status=f"ipopt: {sol.return_status}",
            hint=hint,
            stats=stats,
        )
    return sol.x, stats
