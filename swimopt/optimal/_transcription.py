"""Direct collocation of the periodic gait problem (the NLP behind :func:`optimize_gait`).

Time is scaled to ``s = t / T`` in ``[0, 1]`` (so a free period is one more unknown).
The period is cut into ``N`` equal intervals with ``d`` Gauss-Legendre or Radau points
each: the mesh, ``C`` and ``D`` of :func:`swimopt.periodic.collocation.collocation_mesh`
(the same scheme as the periodic-orbit collocation). On interval ``k``

* collocation: ``sum_r C[r, j] P_r = (T / N) f(t_kj, Z_kj, tau_kj)``,
* continuity:  ``X_{k+1} = sum_r D[r] P_r``; periodicity ``X_N = X_0`` except the
  heading, ``theta_N = theta_0 + r T`` (``r`` the prescribed mean turning rate).

Period means (displacement, power, torque squared) use the collocation's own quadrature
(the weights ``b`` of its Runge-Kutta tableau at the collocation points), i.e. they are
the collocation solution of the integral states: superconvergent like the mesh values.

The mean speed is the distance covered over a period divided by the period (the
rigorous form of (18)): the initial heading ``theta_0`` is an unknown and the
displacement is constrained to the ``x`` axis, ``Y(T) = 0``, so ``v = X(T) / T``. For a
circling gait (``r != 0``) the chord is converted to the arc of the mean path,
``v = X(T) / T * (r T / 2) / sin(r T / 2)``.

The torque is one of

* ``"piecewise"``: constant on each mesh interval (``N`` values). The bound
  ``|tau| <= tau_max`` is a simple bound, exact everywhere, and the waveform is
  exactly reproducible by a zero-order-hold controller sampled at ``T / N``;
* ``"fourier"``: ``sum_{i=1..K} a_i cos(2 pi i s) + b_i sin(2 pi i s)``, bounded at
  every mesh and collocation point; for the homogeneous constraint the time shift is
  fixed by ``b_1 = 0``;
* ``"cosine"``: ``A cos(2 pi s)``, the paper's torque (the baseline's local solve).

The mean torque is zero (the reaction wheel's speed must be periodic: with a rotor
model that is the rotor's periodicity, without it an explicit constraint).

With the phase *anchored* the waveform's fundamental is ``a_1 cos(2 pi s)`` with
``a_1 >= 0`` (its ``sin`` coefficient ``b_1 = 2 int_0^1 tau sin(2 pi s) ds`` is zero): the
phase of the cosine at which a prescribed slip (12) was identified. A prescribed slip is a
fixed function of time while the slip of a real swimmer follows its own motion, so without
the anchor the optimizer can shift the waveform against the slip, a gain the swimmer
(whose converged gait does not depend on a time shift) cannot have.
With a stability margin (``Structure.stability``) the variational equations of the
velocities, ``dPhi/dt = J Phi``, ``Phi(0) = I`` (4 more unknowns per point, the same mesh
and scheme), make the monodromy ``M = Phi(T)`` an expression of the NLP, and the Jury
conditions keep its eigenvalues in ``|mu| <= rho^(T / T0)``, ``rho = 1 - margin`` and
``T0 = 2 pi / Omega`` (see :func:`_stability_constraints`): a bound on the Floquet exponent
per unit time, ``log|mu| / T <= log(rho) / T0``, the same as ``|mu| <= rho`` at a fixed
period ``T = T0``; with a free period a gait played twice per period (``|mu|^2`` at ``2 T``)
meets it only if the gait itself does. ``theta`` and the rotor's speed do not feed back on
(7)-(8): their multipliers are exactly 1 and not constrained, so a rotor model is
allowed. By Liouville's formula ``|mu_1 mu_2| = det M = exp(-T (c/m + m b u_c/alpha))``:
at a fixed period a radius with ``rho^2`` under ``det M`` of every reachable mean speed
``u_c`` is infeasible (a :class:`~swimopt.errors.ConvergenceError`). On the Fig. 2
sleigh at ``T = 2 pi`` IPOPT found no gait with a radius below the optimum's (max speed,
0.1955, infeasible at 0.193; min torque rms at ``v_target = 0.2``, 0.413, at 0.41): there
the fastest gait is also the most stable one, and a free period is what lets the margin
trade against speed. The NLP's own ``M`` is reported as ``stats["nlp_monodromy"]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from .._symbolic import (
    GAIT_PARAMETERS,
    Expr,
    NLPSolver,
    ParameterFields,
    ParameterLayout,
    slip_velocity,
)
from ..periodic.collocation import collocation_mesh
from ._nlp import PHYSICAL_RHS, _nlpsol, _pose_rate, _sleigh_rhs, cached_functions
from .gait import CONTROLS, OBJECTIVES

__all__ = ["CONTROLS", "OBJECTIVES", "Structure", "Transcription", "transcribe"]

#: relative back-off of the radius in the NLP: at a double eigenvalue on the circle the
#: eigenvalues move as the square root of the Jury rows' residual (IPOPT's 1e-10 gives
#: 1e-5 relative), so the NLP aims at ``rho (1 - 1e-4)`` to meet ``rho`` itself
RHO_BACKOFF = 1e-4


@dataclass(frozen=True)
class Structure:
    """What decides the NLP's shape (the cache key of its CasADi solver)."""

    N: int
    d: int
    scheme: str
    control: str
    K: int
    objective: str
    free_period: bool
    rotor: bool
    rotor_bound: bool
    lost: bool
    homogeneous: bool
    anchored: bool = False
    stability: bool = False  # the Jury conditions on the collocated monodromy

    @property
    def n(self) -> int:
        return 4 if self.rotor else 3

    @property
    def n_control(self) -> int:
        return {"piecewise": self.N, "fourier": 2 * self.K, "cosine": 1}[self.control]


@dataclass(frozen=True)
class Transcription:
    """The built NLP and how to read its unknown vector."""

    S: Structure
    solver: NLPSolver
    metrics: ca.Function  # (w, p) -> (v, mean P, mean P+, mean tau^2, X_T, Y_T)
    lbg: np.ndarray
    ubg: np.ndarray
    size: int
    i_T: int | None
    i_u: np.ndarray
    Xi: np.ndarray  # (N, n)
    Zi: np.ndarray  # (N, d, n)
    PXi: np.ndarray | None = None  # (N - 1, 4): vec(Phi) at mesh points 1..N-1 (Phi_0 = I)
    PZi: np.ndarray | None = None  # (N, d, 4): vec(Phi) at the collocation points
    monodromy: ca.Function | None = None  # (w, p) -> vec(M) (column-major), the NLP's own M


def decision_layout(S: Structure) -> ParameterLayout:
    """The named blocks of the unknown vector, in order: the period ``T`` (free period
    only), the controls ``u``, then per interval ``k`` the mesh state ``X{k}`` and the
    collocation states ``Z{k}`` (``d`` points of ``n``); with a stability margin then the
    variational unknowns ``Phi_X`` (``vec(Phi)`` at mesh points 1..N-1) and ``Phi_Z`` (at
    the collocation points), column-major."""
    blocks: list[tuple[str, int]] = [("T", 1)] if S.free_period else []
    blocks.append(("u", S.n_control))
    for k in range(S.N):
        blocks += [(f"X{k}", S.n), (f"Z{k}", S.d * S.n)]
    if S.stability:
        blocks += [("Phi_X", (S.N - 1) * 4), ("Phi_Z", S.N * S.d * 4)]
    return ParameterLayout(tuple(blocks))


def layout(S: Structure) -> tuple[int | None, np.ndarray, np.ndarray, np.ndarray, int]:
    """Index arrays of the unknowns (:func:`decision_layout`): ``(i_T, i_u, Xi (N, n),
    Zi (N, d, n), size)``, ``i_T`` None at a fixed period."""
    L = decision_layout(S)
    Xi = np.array([L.indices(f"X{k}") for k in range(S.N)])
    Zi = np.array([L.indices(f"Z{k}").reshape(S.d, S.n) for k in range(S.N)])
    i_T = int(L.indices("T")[0]) if S.free_period else None
    return i_T, L.indices("u"), Xi, Zi, L.size


def variational_layout(S: Structure) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays of the variational unknowns ``vec(Phi)`` (4 each, column-major):
    ``(PXi (N-1, 4), PZi (N, d, 4))`` (:func:`decision_layout` with a margin)."""
    L = decision_layout(S)
    return L.indices("Phi_X").reshape(S.N - 1, 4), L.indices("Phi_Z").reshape(S.N, S.d, 4)


def torque_expr(S: Structure, U: Any, k: int, s: Any) -> Any:
    """The torque at scaled time ``s`` in interval ``k`` (symbols or numbers)."""
    if S.control == "piecewise":
        return U[k]
    if S.control == "cosine":
        return U[0] * ca.cos(2 * ca.pi * s)
    return sum(
        U[i] * ca.cos(2 * ca.pi * (i + 1) * s) + U[S.K + i] * ca.sin(2 * ca.pi * (i + 1) * s)
        for i in range(S.K)
    )


def fundamental_rows(N: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(r_a, r_b)`` with ``a_1 = r_a @ U``, ``b_1 = r_b @ U``: the fundamental's
    coefficients ``2 int_0^1 tau (cos, sin)(2 pi s) ds`` of a piecewise-constant torque ``U``
    on ``N`` equal intervals (exact integrals)."""
    e = 2 * np.pi * np.arange(N + 1) / N
    return np.diff(np.sin(e)) / np.pi, -np.diff(np.cos(e)) / np.pi


def slip_at(s: Expr, T: Expr, A_y: Expr, B_y: Expr) -> tuple[Expr, Expr]:
    """The slip (12) at the gait's own frequency ``2 pi / T``, and its time derivative."""
    wt = 2 * ca.pi * s
    return slip_velocity(A_y, B_y, ca.sin(wt), ca.cos(wt), 2 * ca.pi / T)


def _arc_factor(x: ca.SX) -> ca.SX:
    """``x / sin(x)`` (chord to arc), 1 at ``x = 0``."""
    return ca.if_else(ca.fabs(x) < 1e-6, 1 + x**2 / 6, x / ca.sin(x))


def _name(S: Structure) -> str:
    tag = "_stable" if S.stability else ""
    return f"gait_{S.control}_{S.objective}_{S.N}_{S.d}{tag}"


@lru_cache(maxsize=64)
def transcribe(S: Structure) -> Transcription:
    """The NLP of the periodic gait problem, built once per :class:`Structure` (and kept on
    disk across processes: :func:`~swimopt.optimal._nlp.cached_functions`)."""
    built = cached_functions(_name(S), repr(S), lambda: _built(S))
    i_T, i_u, Xi, Zi, size = layout(S)
    PXi, PZi = variational_layout(S) if S.stability else (None, None)
    solver = built["solver"]
    metrics = built["metrics"]
    mono = built.get("monodromy")
    assert isinstance(solver, ca.Function) and isinstance(metrics, ca.Function)
    assert mono is None or isinstance(mono, ca.Function)
    lbg, ubg = (np.asarray(built[k], dtype=float).ravel() for k in ("lbg", "ubg"))
    return Transcription(
        S, NLPSolver(solver, "ipopt"), metrics, lbg, ubg, size, i_T, i_u, Xi, Zi, PXi, PZi, mono
    )


def _built(S: Structure) -> dict[str, ca.Function | ca.DM]:
    """:func:`_transcribe`'s CasADi objects (what :func:`transcribe` caches)."""
    tr = _transcribe(S)
    out: dict[str, ca.Function | ca.DM] = {
        "solver": tr.solver.function,
        "metrics": tr.metrics,
        "lbg": ca.DM(tr.lbg),
        "ubg": ca.DM(tr.ubg),
    }
    if tr.monodromy is not None:
        out["monodromy"] = tr.monodromy
    return out


def _transcribe(S: Structure) -> Transcription:
    """Build the NLP of the periodic gait problem."""
    mesh = collocation_mesh(S.scheme, S.d)
    _, bq = mesh.runge_kutta()
    i_T, i_u, Xi, Zi, size = layout(S)
    PXi = PZi = None
    if S.stability:
        PXi, PZi = variational_layout(S)
    w = ca.SX.sym("w", size)
    p = GAIT_PARAMETERS.symbol("p")
    P_ = GAIT_PARAMETERS.unpack(p)
    phys = P_
    T = w[i_T] if i_T is not None else P_["T"]  # i_T: the free period's unknown
    U = w[i_u.tolist()]
    I_r = P_["I_r"] if S.rotor else None
    g, lo, hi = [], [], []

    def add(expr: Expr, low: float, high: float) -> None:  # SX (sums started at 0: Expr)
        g.append(expr)
        lo.extend([low] * expr.numel())
        hi.extend([high] * expr.numel())

    DX = DY = meanP = meanPp = meanT2 = mean_rel = 0
    for k in range(S.N):
        Xk = w[Xi[k].tolist()]
        Pts = [Xk] + [w[Zi[k, j].tolist()] for j in range(S.d)]
        for j in range(S.d):
            s = (k + mesh.tau[j + 1]) / S.N
            tau = torque_expr(S, U, k, s)
            u_y, du_y = slip_at(s, T, P_["A_y"], P_["B_y"])
            Z = Pts[j + 1]
            f = ca.vertcat(*_sleigh_rhs(Z, tau, u_y, du_y, phys, rotor_inertia=I_r))
            dP = sum(mesh.C[r, j] * Pts[r] for r in range(S.d + 1))
            add(dP - (T / S.N) * f, 0.0, 0.0)
            wq = bq[j] / S.N  # the quadrature weight as a fraction of the period
            xdot, ydot = _pose_rate(Z, u_y, phys)
            DX, DY = DX + T * wq * xdot, DY + T * wq * ydot
            power = tau * (Z[1] - Z[3]) if S.rotor else tau * Z[1]
            meanP += wq * power
            meanPp += wq * 0.5 * (power + ca.sqrt(power**2 + P_["eps_lost"] ** 2))
            meanT2 += wq * tau**2
            if S.rotor:
                mean_rel += wq * (Z[3] - Z[1])
            if S.control == "fourier":
                add(tau / P_["tau_max"], -1.0, 1.0)
            if S.rotor_bound:
                add((Z[3] - Z[1]) / P_["rotor_speed_max"], -1.0, 1.0)
        end = mesh.D[0] * Pts[0]
        for r in range(1, S.d + 1):
            end = end + mesh.D[r] * Pts[r]
        if k < S.N - 1:
            add(w[Xi[k + 1].tolist()] - end, 0.0, 0.0)
        else:
            X0 = w[Xi[0].tolist()]
            if S.control == "cosine":
                # the cosine's orbit is half-wave symmetric, so its heading drift is zero
                # by itself: imposing it too would be a redundant (rank-deficient) equation
                add(ca.vertcat(X0[:2], X0[3:]) - ca.vertcat(end[:2], end[3:]), 0.0, 0.0)
            else:
                shift = ca.DM.zeros(S.n)
                shift[2] = 1.0
                add(X0 + shift * P_["turn_rate"] * T - end, 0.0, 0.0)
        if S.control == "fourier":
            add(torque_expr(S, U, k, k / S.N) / P_["tau_max"], -1.0, 1.0)
        if S.rotor_bound:
            add((Xk[3] - Xk[1]) / P_["rotor_speed_max"], -1.0, 1.0)
    if S.control == "piecewise" and not S.rotor:
        add(ca.sum1(U) / S.N, 0.0, 0.0)  # zero mean torque (a periodic rotor speed)
    if S.anchored and S.control == "piecewise":
        a1, b1 = fundamental_rows(S.N)
        add(ca.mtimes(ca.DM(b1).T, U) / P_["tau_max"], 0.0, 0.0)
        add(ca.mtimes(ca.DM(a1).T, U) / P_["tau_max"], 0.0, ca.inf)
    if S.rotor:  # the rotor oscillates about rest relative to the body (fixes its level)
        add(mean_rel, 0.0, 0.0)
    add(DY / T, 0.0, 0.0)  # the displacement along x fixes the rotation symmetry
    v = DX / T * _arc_factor(P_["turn_rate"] * T / 2)
    if S.objective != "max_speed":
        add(v - P_["v_ref"], 0.0, 0.0)
    if S.objective == "max_speed":
        f_obj: Expr = -v
    elif S.objective == "min_cost_of_transport":
        # divided by the target, not by v (equal at the solution): keeps the Hessian sparse
        f_obj = (meanPp if S.lost else meanP) / P_["v_ref"]
    else:
        f_obj = meanT2
    M = None
    if PXi is not None and PZi is not None:  # S.stability
        M = _stability_constraints(S, w, P_, T, (Zi, PXi, PZi), add)
    nlp = {"x": w, "p": p, "f": f_obj, "g": ca.vertcat(*g)}
    solver = _nlpsol(_name(S), nlp)
    metrics = ca.Function("gait_metrics", [w, p], [v, meanP, meanPp, meanT2, DX, DY])
    mono = None if M is None else ca.Function("gait_monodromy", [w, p], [ca.vec(M)])
    return Transcription(
        S, solver, metrics, np.array(lo), np.array(hi), size, i_T, i_u, Xi, Zi, PXi, PZi, mono
    )


@lru_cache(maxsize=1)
def _velocity_jacobian() -> ca.Function:
    """``(v, tau, u_y, du_y, phys) -> J``: the Jacobian of (7)-(8) in ``v = (u_x, omega)``.

    ``theta`` and the rotor's speed do not enter (7)-(8), so this 2 x 2 block decides the
    stability of the gait; their own multipliers are exactly 1 (a rotation and a level).
    """
    v, phys = ca.SX.sym("v", 2), ca.SX.sym("phys", len(PHYSICAL_RHS))
    tau, u_y, du_y = ca.SX.sym("tau"), ca.SX.sym("u_y"), ca.SX.sym("du_y")
    named = dict(zip(PHYSICAL_RHS, ca.vertsplit(phys), strict=True))
    f = ca.vertcat(*_sleigh_rhs(ca.vertcat(v, 0), tau, u_y, du_y, named)[:2])
    return ca.Function("velocity_jacobian", [v, tau, u_y, du_y, phys], [ca.jacobian(f, v)])


def _stability_constraints(
    S: Structure,
    w: ca.SX,
    P_: ParameterFields,
    T: Expr,
    idx: tuple[np.ndarray, np.ndarray, np.ndarray],
    add: Callable[[Expr, float, float], None],
) -> Any:
    """Collocate the variational equations and bound the monodromy's eigenvalues.

    ``dPhi/dt = J(t) Phi``, ``Phi(0) = I`` (``J`` from :func:`_velocity_jacobian` at the
    collocation points) on the gait's own mesh and scheme, so ``M = Phi(T)`` is exactly
    the derivative of the discrete period map of the velocities (collocation commutes
    with linearization). Both eigenvalues of ``M`` lie in ``|z| <= rho`` iff those of
    ``M / rho`` lie in the unit disc, i.e. (Jury / Schur-Cohn for ``w^2 - (t/rho) w +
    D/rho^2``, ``t = tr M``, ``D = det M``)

        ``|D| <= rho^2``  and  ``|t| <= rho + D / rho``,

    written as the smooth ``-1 <= D / rho^2 <= 1`` and ``1 + D / rho^2 -+ t / rho >= 0``
    (the lower bound on ``D`` is implied by the other two; kept as a bound of the same
    row), with ``rho`` backed off by :data:`RHO_BACKOFF`. Returns ``M`` (2 x 2).
    """
    Zi, PXi, PZi = idx
    mesh = collocation_mesh(S.scheme, S.d)
    jac = _velocity_jacobian()
    phys = ca.vertcat(*(P_[k] for k in PHYSICAL_RHS))
    U = w[layout(S)[1].tolist()]
    Phi0 = ca.SX.eye(2)
    for k in range(S.N):
        pts = [Phi0] + [ca.reshape(w[PZi[k, j].tolist()], 2, 2) for j in range(S.d)]
        for j in range(S.d):
            s = (k + mesh.tau[j + 1]) / S.N
            u_y, du_y = slip_at(s, T, P_["A_y"], P_["B_y"])
            Z = w[Zi[k, j, :2].tolist()]
            J = jac(Z, torque_expr(S, U, k, s), u_y, du_y, phys)
            dPhi = sum(mesh.C[r, j] * pts[r] for r in range(S.d + 1))
            add(ca.vec(dPhi - (T / S.N) * ca.mtimes(J, pts[j + 1])), 0.0, 0.0)
        end = sum(mesh.D[r] * pts[r] for r in range(S.d + 1))
        if k < S.N - 1:
            Phi0 = ca.reshape(w[PXi[k].tolist()], 2, 2)
            add(ca.vec(Phi0 - end), 0.0, 0.0)
    # the margin bounds the Floquet exponent per unit time, log|mu| / T <= log(rho) / T0
    # (T0 = P_["T"], the period of Omega): the radius at the gait's own period T is
    # rho^(T / T0), so playing a gait k times per period (|mu|^k) gains nothing
    M, rho = end, P_["rho"] ** (T / P_["T"]) * (1 - RHO_BACKOFF)
    D, t = ca.det(M), ca.trace(M)
    add(D / rho**2, -1.0, 1.0)
    add(ca.vertcat(1 + D / rho**2 - t / rho, 1 + D / rho**2 + t / rho), 0.0, ca.inf)
    return M


@lru_cache(maxsize=16)
def velocity_interval_jacobians(scheme: str, d: int) -> ca.Function:
    """``(X[2], Z[2d], s0, h, T, tau[d], p) -> (Gx, Gz, Ex, Ez)`` of one interval of the
    velocity system (7)-(8): the blocks of its discrete transition matrix."""
    mesh = collocation_mesh(scheme, d)
    X, Zv = ca.SX.sym("X", 2), ca.SX.sym("Z", 2 * d)
    s0, h, T = ca.SX.sym("s0"), ca.SX.sym("h"), ca.SX.sym("T")
    tau, p = ca.SX.sym("tau", d), GAIT_PARAMETERS.symbol("p")
    q = GAIT_PARAMETERS.unpack(p)
    pts = [X] + [Zv[2 * j : 2 * j + 2] for j in range(d)]
    rows = []
    for j in range(d):
        s = s0 + mesh.tau[j + 1] * h
        u_y, du_y = slip_at(s, T, q.A_y, q.B_y)
        x3 = ca.vertcat(pts[j + 1], 0)
        f = ca.vertcat(*_sleigh_rhs(x3, tau[j], u_y, du_y, q)[:2])
        rows.append(sum(mesh.C[r, j] * pts[r] for r in range(d + 1)) - h * T * f)
    G = ca.vertcat(*rows)
    E = sum(mesh.D[r] * pts[r] for r in range(d + 1))
    return ca.Function(
        "velocity_interval_jac",
        [X, Zv, s0, h, T, tau, p],
        [ca.jacobian(G, X), ca.jacobian(G, Zv), ca.jacobian(E, X), ca.jacobian(E, Zv)],
    )


def monodromy(
    scheme: str, d: int, X: np.ndarray, Z: np.ndarray, taus: np.ndarray, *, T: float, p: np.ndarray
) -> np.ndarray:
    """The derivative of the discrete period map of ``(u_x, omega)`` at the orbit.

    ``Phi_k = Ex + Ez dZ/dX`` with ``dZ/dX = -Gz^{-1} Gx`` (implicit function theorem on
    the collocation equations), ``M = Phi_{N-1} ... Phi_0``. ``theta`` (and the rotor)
    do not feed back on the velocities, so their multipliers are exactly 1 and left out.
    """
    return variational_points(scheme, d, X, Z, taus, T=T, p=p)[0][-1]


def variational_points(
    scheme: str, d: int, X: np.ndarray, Z: np.ndarray, taus: np.ndarray, *, T: float, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The sensitivities ``Phi`` of the discrete period map (see :func:`monodromy`) at every
    mesh point ``(N + 1, 2, 2)`` (``Phi_0 = I``, ``Phi_N = M``) and collocation point
    ``(N, d, 2, 2)`` (the start of the NLP's variational unknowns)."""
    N = X.shape[0]
    F = _mapped_jacobians(scheme, d, N)
    s0 = np.arange(N)[None, :] / N
    Gx, Gz, Ex, Ez = (
        np.asarray(v) for v in F(X[:N, :2].T, Z[:, :, :2].reshape(N, -1).T, s0, T, taus.T, p)
    )
    n, dn = 2, 2 * d
    Gx = Gx.reshape(dn, N, n).transpose(1, 0, 2)  # mapped outputs are horzcat'ed
    Gz = Gz.reshape(dn, N, dn).transpose(1, 0, 2)
    Ex = Ex.reshape(n, N, n).transpose(1, 0, 2)
    Ez = Ez.reshape(n, N, dn).transpose(1, 0, 2)
    dZ = -np.linalg.solve(Gz, Gx)  # (N, 2d, 2): the collocation points' dZ/dX_k
    Phi = Ex + Ez @ dZ
    PX, PZ = [np.eye(2)], []
    for k in range(N):
        PZ.append((dZ[k] @ PX[-1]).reshape(d, 2, 2))
        PX.append(Phi[k] @ PX[-1])
    return np.array(PX), np.array(PZ)


@lru_cache(maxsize=32)
def _mapped_jacobians(scheme: str, d: int, N: int) -> ca.Function:
    """:func:`velocity_interval_jacobians` over all ``N`` intervals in one call."""
    F = velocity_interval_jacobians(scheme, d)
    X, Z = ca.MX.sym("X", 2, N), ca.MX.sym("Z", 2 * d, N)
    s0, T = ca.MX.sym("s0", 1, N), ca.MX.sym("T")
    tau, p = ca.MX.sym("tau", d, N), GAIT_PARAMETERS.symbol("p", ca.MX)
    out = F.map(N)(X, Z, s0, ca.DM.ones(1, N) / N, ca.repmat(T, 1, N), tau, ca.repmat(p, 1, N))
    # the stubs type a multi-output call as one MX; it returns the list of outputs
    return ca.Function("velocity_jacobians_mapped", [X, Z, s0, T, tau, p], out)  # type: ignore[call-overload]


def arc_factor(x: float) -> float:
    """Numeric ``x / sin(x)``."""
    return 1.0 + x * x / 6 if abs(x) < 1e-6 else x / math.sin(x)
