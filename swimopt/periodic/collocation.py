"""Periodic orbits of the forced sleigh by direct collocation, with their monodromy matrix.

The ``T``-periodic boundary-value problem (``T = 2 pi / Omega``) of the forced velocity
system (7)-(8) (optionally extended by the heading, eq. (11)) is discretized by
orthogonal collocation on ``N`` equal intervals with ``d`` Gauss-Legendre or
Gauss-Radau (IIA) points per interval. On interval ``k`` the state is the degree-``d``
polynomial through the mesh value ``X_k`` and the collocation values ``Z_k1..Z_kd``:

* collocation:  ``sum_r C[r, j] P_r = h f(t_kj, Z_kj)``,  ``j = 1..d``
* continuity:   ``X_{k+1} = sum_r D[r] P_r``,  with ``X_N = X_0`` (periodicity)

where ``P_0 = X_k``, ``P_r = Z_kr``, ``C`` the derivatives of the Lagrange basis at the
collocation points and ``D`` its values at the end of the interval. The system is
square. Collocation is an implicit Runge-Kutta method, so the discrete flow over
one interval is a smooth map ``X_k -> X_{k+1}``; its Jacobian (the transition
matrix) follows from the implicit function theorem on the collocation equations,

    Phi_k = D_X + D_Z dZ/dX_k,   dZ/dX_k = -G_Z^{-1} G_X,

and the monodromy matrix is ``M = Phi_{N-1} ... Phi_0``: the exact derivative of the
discrete period map. Its accuracy is that of the method at mesh points:
order ``2d`` for Legendre, ``2d - 1`` for Radau.

The heading-extended system adds ``theta' = omega``. Nothing depends on ``theta``
(rotation symmetry), so it is not periodic by itself: ``theta_0 = 0`` fixes the
phase of the rotation and ``theta_N`` is a free unknown whose value, the heading
drift over one period, is zero on the symmetric limit cycle. Its monodromy has the
trivial multiplier 1.

One CasADi Function per ``(N, d, dimension, scheme)`` is built and cached, with all
physical parameters as inputs, so grids and sweeps reuse it. The fast path is a
Newton iteration on the square system with CasADi's exact sparse Jacobian, started
from the harmonic-balance limit cycle (or from a neighbouring orbit); the robust
path, used when Newton fails, is IPOPT on the same equations (a feasibility NLP).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from .._io import atomic_path, jsonable_items, write_json
from .._settings import resolve_settings
from .._symbolic import (
    SLEIGH,
    NLPSolver,
    evaluate,
    nlp_solver,
    sleigh_parameters,
    torque_expression,
)
from .._validation import (
    check_accuracy,
    check_array,
    check_bool,
    check_choice,
    check_int,
    check_real,
    check_times,
    enforce_accuracy,
    make_folder,
)
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.model import sleigh_functions
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .harmonic_balance import start_cycle
from .limit_cycle import LimitCycle
from .multipliers import floquet_multipliers, split_trivial

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "SCHEMES",
    "CollocationMesh",
    "CollocationSettings",
    "PeriodicOrbit",
    "periodic_orbit",
]

SCHEMES = ("legendre", "radau")
SOLVERS = ("newton", "ipopt")
MAX_DEGREE = 9
MAX_INTERVALS = 2000
#: default tolerance of the accuracy contract of :func:`periodic_orbit`: the largest
#: accepted relative defect, ``max |x' - f(t, x)|`` between the collocation points over
#: ``max |f(t, x)|`` (with the default mesh 6e-4 at the Fig. 2 map corner A = 5,
#: Omega = 0.2, 1e-7 at A = Omega = 1; 0.97 on a 6-interval degree-1 mesh at the
#: corner, whose orbit is off by 100 %)
COLLOCATION_MAX_DEFECT = 1e-2
#: the collocation system's parameters: the sleigh's named layout (the torque
#: ``A cos(Omega t) + offset``, the orbit's period ``2 pi / Omega``)
PARAMETERS = SLEIGH


# --------------------------------------------------------------------------- the mesh
@dataclass(frozen=True)
class CollocationMesh:
    """The collocation scheme on the unit interval: points, ``C`` and ``D``.

    Attributes
    ----------
    scheme
        ``"legendre"`` or ``"radau"``.
    degree
        ``d``, the number of collocation points per interval.
    tau
        ``(0, tau_1, ..., tau_d)``: the interval start and the collocation points.
    C
        ``C[r, j]``: derivative of the ``r``-th Lagrange basis polynomial at ``tau_j``
        (``j = 1..d``, stored as columns ``0..d-1``).
    D
        ``D[r]``: value of the ``r``-th basis polynomial at ``tau = 1``.
    """

    scheme: str
    degree: int
    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @property
    def order(self) -> int:
        """The order at mesh points: ``2d`` (Legendre, Gauss) or ``2d - 1`` (Radau IIA)."""
        return 2 * self.degree if self.scheme == "legendre" else 2 * self.degree - 1

    def runge_kutta(self) -> tuple[np.ndarray, np.ndarray]:
        """The Butcher tableau ``(a, b)`` of the collocation method.

        ``a[j, l] = int_0^{tau_j} l_l``, ``b[l] = int_0^1 l_l`` with ``l_l`` the Lagrange
        basis on the collocation points alone: a quantity ``q' = g`` integrated along
        the orbit by these weights is the collocation solution of the augmented system,
        superconvergent (order ``2d`` or ``2d - 1``) at mesh points.
        """
        c = self.tau[1:]
        d = self.degree
        a = np.zeros((d, d))
        b = np.zeros(d)
        for l_ in range(d):
            poly = np.poly1d([1.0])
            for q in range(d):
                if q != l_:
                    poly = poly * np.poly1d([1.0, -c[q]]) / (c[l_] - c[q])
            integral = np.polyint(poly)
            b[l_] = integral(1.0) - integral(0.0)
            a[:, l_] = integral(c) - integral(0.0)
        return a, b

    def basis(self, s: np.ndarray) -> np.ndarray:
        """Values ``L[i, r]`` of the Lagrange basis at local times ``s`` in ``[0, 1]``."""
        s = np.atleast_1d(np.asarray(s, float))
        L = np.ones((s.size, self.degree + 1))
        for r in range(self.degree + 1):
            for q in range(self.degree + 1):
                if q != r:
                    L[:, r] *= (s - self.tau[q]) / (self.tau[r] - self.tau[q])
        return L

    def basis_derivative(self, s: np.ndarray) -> np.ndarray:
        """``dL[i, r] / ds`` at local times ``s``."""
        s = np.atleast_1d(np.asarray(s, float))
        out = np.zeros((s.size, self.degree + 1))
        for r in range(self.degree + 1):
            coeffs = np.poly1d([1.0])
            for q in range(self.degree + 1):
                if q != r:
                    coeffs = coeffs * np.poly1d([1.0, -self.tau[q]]) / (self.tau[r] - self.tau[q])
            out[:, r] = np.polyder(coeffs)(s)
        return out


@lru_cache(maxsize=32)
def _tableau(scheme: str, degree: int) -> tuple[np.ndarray, np.ndarray]:
    return collocation_mesh(scheme, degree).runge_kutta()


@lru_cache(maxsize=32)
def collocation_mesh(scheme: str, degree: int) -> CollocationMesh:
    """The points and the matrices ``C``, ``D`` of a collocation scheme (cached)."""
    tau = np.concatenate([[0.0], ca.collocation_points(degree, scheme)])
    mesh = CollocationMesh(
        scheme, degree, tau, np.zeros((degree + 1, degree)), np.zeros(degree + 1)
    )
    dL = mesh.basis_derivative(tau[1:])  # (d, d+1)
    C = dL.T.copy()
    D = mesh.basis(np.array([1.0]))[0]
    return CollocationMesh(scheme, degree, tau, C, D)


# --------------------------------------------------------------------------- the system
@dataclass(frozen=True)
class _System:
    """The cached CasADi functions of one discretization."""

    N: int
    d: int
    n: int
    scheme: str
    size: int
    residual: ca.Function  # (w, p) -> g
    newton: ca.Function  # (w, p) -> (g, J)
    step: ca.Function  # (w, p) -> (g, J^-1 g): one Newton step, the sparse LU in CasADi
    blocks: ca.Function  # (w, p) -> (Gx, Gz, Ex, Ez) stacked over intervals
    ipopt: NLPSolver | None


def _rhs(t, x, p, heading: bool):
    """The right-hand side with ``p`` in the :data:`PARAMETERS` layout."""
    fns = sleigh_functions()
    tau = torque_expression(t, PARAMETERS.unpack(p))
    if not heading:
        return fns.velocity(t, x, tau, p)
    # eq. (11) from the full model: pose (x, y) do not feed back, pass zeros
    s = ca.vertcat(x[0], x[1], 0, 0, x[2])
    ds = fns.full(t, s, tau, p)
    return ca.vertcat(ds[0], ds[1], ds[4])


@dataclass(frozen=True)
class UnknownIndex:
    """The named blocks of the collocation unknowns ``w``: index arrays ``X[k, i]`` (the
    state at mesh point ``k``) and ``Z[k, j, i]`` (at its collocation point ``j``), the
    vector's ``size`` and, with the heading, the position of ``theta_N``. Unpacks as
    ``X, Z, size``."""

    X: np.ndarray
    Z: np.ndarray
    size: int
    heading: bool = False

    def __iter__(self) -> Iterator[Any]:
        return iter((self.X, self.Z, self.size))

    @property
    def theta_end(self) -> int:
        """Where ``theta_N`` (the heading after one period; heading only) sits in ``w``."""
        if not self.heading:
            raise InvalidParameterError("heading", False, "true (theta_N is a heading unknown)")
        return self.size - 1


def unknown_index(N: int, d: int, n: int, heading: bool) -> UnknownIndex:
    """The blocks of the unknown vector ``w`` (:class:`UnknownIndex`).

    ``w`` is ordered interval by interval, ``(X_k, Z_k1, ..., Z_kd)``, then (heading
    only) ``theta_N``, which keeps the Jacobian banded except for the periodic corner.
    Unpacks as ``X, Z, size``.
    """
    block = (d + 1) * n
    base = np.arange(N)[:, None] * block
    X = base + np.arange(n)[None, :]
    Z = base[:, :, None] + n + np.arange(d)[None, :, None] * n + np.arange(n)[None, None, :]
    size = N * block + (1 if heading else 0)
    return UnknownIndex(X, Z, size, heading)


@lru_cache(maxsize=48)
def _system(
    N: int, d: int, heading: bool, scheme: str, with_ipopt: bool = False, periods: int = 1
) -> _System:
    # ``periods`` > 1: the orbit closes after that many forcing periods (a period-doubled
    # orbit has 2); the mesh spans ``periods T``
    n = 3 if heading else 2
    mesh = collocation_mesh(scheme, d)
    unknowns = unknown_index(N, d, n, heading)
    Xi, Zi, size = unknowns
    w = ca.SX.sym("w", size)
    p = PARAMETERS.symbol()
    Omega = PARAMETERS.unpack(p).Omega
    h = periods * 2.0 * ca.pi / Omega / N  # interval length [time]

    # one interval as its own function: used to build the residual and the blocks
    Xk = ca.SX.sym("Xk", n)
    Zk = ca.SX.sym("Zk", n, d)
    tk = ca.SX.sym("tk")
    P = ca.horzcat(Xk, Zk)  # n x (d+1)
    G = []
    for j in range(d):
        dP = ca.mtimes(P, ca.DM(mesh.C[:, j]))
        G.append(dP - h * _rhs(tk + mesh.tau[j + 1] * h, Zk[:, j], p, heading))
    Gk = ca.vertcat(*G)
    Ek = ca.mtimes(P, ca.DM(mesh.D))
    Zvec = ca.vec(Zk)  # column-major: Z_k1, ..., Z_kd, matching the w layout
    interval = ca.Function("interval", [Xk, Zvec, tk, p], [Gk, Ek])
    jac = ca.Function(
        "interval_jac",
        [Xk, Zvec, tk, p],
        [ca.jacobian(Gk, Xk), ca.jacobian(Gk, Zvec), ca.jacobian(Ek, Xk), ca.jacobian(Ek, Zvec)],
    )

    eqs = []
    for k in range(N):
        X = w[Xi[k].tolist()]
        Z = w[Zi[k].reshape(-1).tolist()]
        g, e = interval(X, Z, k * h, p)
        if k < N - 1:
            X_next = w[Xi[k + 1].tolist()]
        elif heading:
            X_next = ca.vertcat(w[Xi[0, :2].tolist()], w[unknowns.theta_end])
        else:
            X_next = w[Xi[0].tolist()]
        eqs += [g, X_next - e]
    if heading:
        eqs.append(w[Xi[0, 2]])  # theta_0 = 0: the phase of the rotation symmetry
    g_all = ca.vertcat(*eqs)
    residual = ca.Function("colloc_residual", [w, p], [g_all])
    newton = ca.Function("colloc_newton", [w, p], [g_all, ca.jacobian(g_all, w)])
    step = _step_function(newton, size)

    # transition-matrix blocks for all intervals at once (map over intervals)
    Xall = ca.SX.sym("Xall", n, N)
    Zall = ca.SX.sym("Zall", n * d, N)
    t_all = ca.DM(np.arange(N)).T
    mapped = jac.map(N)
    hh = periods * 2.0 * ca.pi / Omega / N
    outs = mapped(Xall, Zall, t_all * hh, ca.repmat(p, 1, N))
    wX = ca.horzcat(*[w[Xi[k].tolist()] for k in range(N)])
    wZ = ca.horzcat(*[w[Zi[k].reshape(-1).tolist()] for k in range(N)])
    # the stubs type a multi-output call as one SX; it returns the list of outputs
    blocks_sx = ca.Function("blocks_inner", [Xall, Zall, p], outs)  # type: ignore[call-overload]
    # dense outputs: read straight into numpy arrays through evaluate()
    blocks = ca.Function("colloc_blocks", [w, p], [ca.densify(b) for b in blocks_sx(wX, wZ, p)])

    ipopt = None
    if with_ipopt:
        ipopt = nlp_solver(
            f"colloc_ipopt_{N}_{d}_{n}_{scheme}",
            {"x": w, "p": p, "f": 0, "g": g_all},
            max_iter=300,
        )
    return _System(N, d, n, scheme, size, residual, newton, step, blocks, ipopt)


def _step_function(newton: ca.Function, size: int) -> ca.Function:
    """``(w, p) -> (g, J^-1 g)`` with CasADi's sparse LU (CSparse): one call per Newton
    iterate, where assembling a scipy CSC matrix and its SuperLU cost three times as long
    (and importing scipy.sparse about 0.3 s of a cold start)."""
    w = ca.MX.sym("w", size)
    p = PARAMETERS.symbol("p", ca.MX)
    g, J = newton(w, p)
    return ca.Function("colloc_step", [w, p], [g, ca.solve(J, g, "csparse")])


@lru_cache(maxsize=16)
def continuation_function(N: int, d: int, scheme: str, periods: int = 1) -> ca.Function:
    """``(w, p, dp) -> (g, dg/dw, dg/dp dp)`` of the velocity system's collocation equations.

    The residual ``g``, its exact sparse Jacobian in the unknowns ``w`` and its
    derivative along the direction ``dp`` of the :data:`PARAMETERS` vector: the
    pseudo-arclength corrector of :mod:`swimopt.periodic.continuation` borders ``dg/dw``
    by ``dg/dp dp/dlambda``.
    """
    system = _system(N, d, False, scheme, False, periods)
    w = ca.SX.sym("w", system.size)
    p = PARAMETERS.symbol()
    dp = PARAMETERS.symbol("dp")
    g = system.residual(w, p)
    return ca.Function(
        "colloc_continuation",
        [w, p, dp],
        [g, ca.jacobian(g, w), ca.jtimes(g, p, dp)],
    )


@lru_cache(maxsize=8)
def fold_function(N: int, d: int, scheme: str, periods: int = 1) -> ca.Function:
    """``(w, v, p, dp) -> (g_w v, d(g_w v)/dw, d(g_w v)/dp dp)``: the fold condition
    ``g_w v = 0`` of the velocity system's collocation equations and its exact sparse
    Jacobians (second derivatives of ``g``), for continuing folds in two parameters."""
    system = _system(N, d, False, scheme, False, periods)
    w = ca.SX.sym("w", system.size)
    v = ca.SX.sym("v", system.size)
    p = PARAMETERS.symbol()
    dp = PARAMETERS.symbol("dp")
    jv = ca.jtimes(system.residual(w, p), w, v)
    return ca.Function("colloc_fold", [w, v, p, dp], [jv, ca.jacobian(jv, w), ca.jtimes(jv, p, dp)])


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class PeriodicOrbit:
    """A ``T``-periodic orbit of the forced sleigh from collocation, with its monodromy.

    Attributes
    ----------
    params, torque, slip
        The problem.
    heading
        ``True`` for the system extended by the heading ``theta`` (state
        ``(u_x, omega, theta)``), ``False`` for the velocity system ``(u_x, omega)``.
    scheme, intervals, degree
        The discretization: ``"legendre"`` or ``"radau"``, ``N`` intervals, ``d`` points.
    mesh_states
        ``(N + 1, n)`` states at the mesh times ``t_k = k T / N`` (the last row is the
        state after one period: equal to the first except ``theta``, which drifts by
        ``heading_drift``).
    collocation_states
        ``(N, d, n)`` states at the collocation points.
    unknowns
        The solution vector (for warm starts of other solves).
    monodromy
        ``(n, n)``: the derivative of the discrete period map at the orbit.
    stats
        ``solver`` (``"newton"`` or ``"ipopt"``), ``status``, ``iterations``,
        ``wall_time_s`` (solve and monodromy), ``residual`` (max-norm of the
        collocation equations), ``defect`` (max-norm of ``x' - f(t, x)`` of the
        collocation polynomial between the collocation points: the a-posteriori error
        indicator, in state units per time).
    """

    params: SleighParams
    torque: CosineTorque
    slip: Slip
    heading: bool
    scheme: str
    intervals: int
    degree: int
    mesh_states: np.ndarray
    collocation_states: np.ndarray
    unknowns: np.ndarray
    monodromy: np.ndarray
    stats: dict = field(default_factory=dict)

    def with_stats(self, **extra) -> PeriodicOrbit:
        """A copy whose ``stats`` also hold ``extra`` (the orbit itself is never changed)."""
        return dataclasses.replace(self, stats=self.stats | extra)

    @property
    def accuracy(self) -> float:
        """The orbit's own accuracy estimate: ``stats["relative_defect"]`` (see
        :func:`relative_defect`; computed when absent). Smaller is better."""
        if "relative_defect" in self.stats:
            return float(self.stats["relative_defect"])
        return relative_defect(self)

    # ------------------------------------------------------------ basic quantities
    @property
    def Omega(self) -> float:
        return self.torque.Omega

    @property
    def period(self) -> float:
        """``T = 2 pi / Omega`` [time]."""
        return 2.0 * math.pi / self.torque.Omega

    @property
    def dimension(self) -> int:
        return self.mesh_states.shape[1]

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("u_x", "omega", "theta") if self.heading else ("u_x", "omega")

    @property
    def mesh_times(self) -> np.ndarray:
        return np.linspace(0.0, self.period, self.intervals + 1)

    @property
    def order(self) -> int:
        """The method's order at mesh points (``2d`` Legendre, ``2d - 1`` Radau)."""
        return collocation_mesh(self.scheme, self.degree).order

    def state(self, t) -> np.ndarray:
        """The collocation polynomial at times ``t`` (any, taken modulo ``T``): ``(len(t), n)``.

        ``theta`` is continued periodically from ``[0, T)`` (it is periodic up to the
        drift ``heading_drift``).
        """
        mesh = collocation_mesh(self.scheme, self.degree)
        t = check_times("t", t)  # finite (t = nan gave an IndexError), real
        s = np.mod(t, self.period) / self.period * self.intervals
        k = np.minimum(np.floor(s).astype(int), self.intervals - 1)
        local = s - k
        L = mesh.basis(local)  # (m, d+1)
        P = np.concatenate(
            [self.mesh_states[k][:, None, :], self.collocation_states[k]], axis=1
        )  # (m, d+1, n)
        return np.einsum("mr,mrn->mn", L, P)

    def u_x(self, t) -> np.ndarray:
        """``u_x(t)`` [length/time]."""
        return self.state(t)[:, 0]

    def omega(self, t) -> np.ndarray:
        """``omega(t)`` [rad/time]."""
        return self.state(t)[:, 1]

    @property
    def u_c(self) -> float:
        """The mean of ``u_x`` over a period [length/time] (the collocation's quadrature)."""
        return float(self._quadrature_mean(0))

    @property
    def mean_omega(self) -> float:
        """The mean of ``omega``: zero on the symmetric limit cycle [rad/time]."""
        return float(self._quadrature_mean(1))

    def _quadrature_mean(self, i: int) -> float:
        # the collocation's own quadrature (weights b at the collocation points): the mean
        # as the collocation solution of q' = x_i, superconvergent like the mesh values
        _, b = _tableau(self.scheme, self.degree)
        return float(np.sum(self.collocation_states[:, :, i] @ b) / self.intervals)

    @property
    def heading_drift(self) -> float:
        """``theta(T) - theta(0)`` [rad] (heading system only; zero on the limit cycle)."""
        if not self.heading:
            raise AttributeError("heading_drift needs the heading-extended system (heading=True)")
        return float(self.mesh_states[-1, 2] - self.mesh_states[0, 2])

    @property
    def mean_speed(self) -> float:
        """The mean speed (18), ``mean(u_x cos(phi) - (u_y + b omega) sin(phi))`` with
        ``phi = theta - mean(theta)`` the heading oscillation [length/time].

        ``theta`` and the means are integrated along the orbit by the collocation's own
        Runge-Kutta tableau, i.e. as the collocation solution of the system augmented by
        ``theta' = omega`` and the integrands: superconvergent, order ``2d`` (Legendre)
        or ``2d - 1`` (Radau), like the mesh values.
        """
        a, b = _tableau(self.scheme, self.degree)
        N, h = self.intervals, self.period / self.intervals
        u, w = self.collocation_states[:, :, 0], self.collocation_states[:, :, 1]
        # theta at the mesh points and the collocation points (theta_0 = 0)
        theta_mesh = np.concatenate([[0.0], np.cumsum(h * (w @ b))])[:-1]
        theta = theta_mesh[:, None] + h * (w @ a.T)
        theta_bar = float(np.sum(theta @ b) / N)
        tau = collocation_mesh(self.scheme, self.degree).tau[1:]
        t = (np.arange(N)[:, None] + tau[None, :]) * h
        v = self.slip.u_y(t, self.Omega) + self.params.b * w  # transverse velocity of P's
        phi = theta - theta_bar
        integrand = u * np.cos(phi) - v * np.sin(phi)
        return float(np.sum(integrand @ b) / N)

    # ------------------------------------------------------------ Floquet
    @property
    def multipliers(self) -> np.ndarray:
        """The Floquet multipliers: eigenvalues of the monodromy, by decreasing modulus."""
        return floquet_multipliers(self.monodromy)

    @property
    def nontrivial_multipliers(self) -> np.ndarray:
        """The multipliers without the trivial one of the heading's rotation symmetry."""
        return split_trivial(self.multipliers, self.heading)[0]

    @property
    def trivial_multiplier_error(self) -> float:
        """``|mu_trivial - 1|`` for the heading system: an accuracy indicator."""
        if not self.heading:
            raise AttributeError("the trivial multiplier exists only with heading=True")
        trivial = split_trivial(self.multipliers, True)[1]
        assert trivial is not None  # heading=True always splits off the trivial multiplier
        return float(abs(trivial - 1.0))

    @property
    def spectral_radius(self) -> float:
        """The largest modulus of the nontrivial multipliers."""
        return float(np.max(np.abs(self.nontrivial_multipliers)))

    @property
    def floquet_exponents(self) -> np.ndarray:
        """``log(mu) / T`` of the nontrivial multipliers [1/time] (principal branch)."""
        return np.log(self.nontrivial_multipliers.astype(complex)) / self.period

    @property
    def is_stable(self) -> bool:
        """Asymptotically (orbitally, with heading) stable: all nontrivial ``|mu| < 1``."""
        return bool(self.spectral_radius < 1.0)

    # ------------------------------------------------------------ output
    def plot(self, ax=None, **style) -> Figure:
        """The orbit in the velocity plane ``(u_x, omega)``; returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5, 4))
        else:
            fig = ax.figure
        t = np.linspace(0.0, self.period, 16 * self.intervals + 1)
        st = self.state(t)
        style = {
            "color": "k",
            "lw": 1.5,
            "label": f"collocation ({self.scheme}, N={self.intervals}, d={self.degree})",
        } | style
        ax.plot(st[:, 0], st[:, 1], **style)
        ax.plot(self.mesh_states[:-1, 0], self.mesh_states[:-1, 1], ".", color=style["color"], ms=3)
        ax.set_xlabel(r"$u_x$")
        ax.set_ylabel(r"$\omega$")
        return fig

    def to_dict(self) -> dict:
        mu = self.multipliers
        out = {
            "scheme": self.scheme,
            "intervals": self.intervals,
            "degree": self.degree,
            "heading": self.heading,
            "order": self.order,
            "params": self.params.to_dict(),
            "torque": self.torque.to_dict(),
            "slip": self.slip.to_dict(),
            "period": self.period,
            "u_c": self.u_c,
            "mean_speed": self.mean_speed,
            "multipliers_real": [float(v) for v in mu.real],
            "multipliers_imag": [float(v) for v in mu.imag],
            "spectral_radius": self.spectral_radius,
            "is_stable": self.is_stable,
            "stats": jsonable_items(self.stats),
        }
        if self.heading:
            out["heading_drift"] = self.heading_drift
            out["trivial_multiplier_error"] = self.trivial_multiplier_error
        return out

    def save(self, directory: str | Path, name: str = "periodic_orbit") -> Path:
        """``<name>.json`` (scalars) and ``<name>.csv`` (mesh states) in ``directory``."""
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict())
        data = np.column_stack([self.mesh_times, self.mesh_states])
        with atomic_path(d / f"{name}.csv") as tmp:
            np.savetxt(
                tmp,
                data,
                delimiter=",",
                header=",".join(("t", *self.state_names)),
                comments="",
            )
        return d


# --------------------------------------------------------------------------- settings
@dataclass(frozen=True, kw_only=True)
class CollocationSettings:
    """The collocation mesh and solver of a periodic orbit (:func:`periodic_orbit`), of the
    Floquet analysis built on it and of the stability map's points.

    Parameters
    ----------
    intervals
        ``N`` in [4, 2000]: equal mesh intervals over one period.
    degree
        ``d`` in [1, 9]: collocation points per interval.
    scheme
        ``"legendre"`` (Gauss, order ``2d`` at mesh points) or ``"radau"`` (Radau
        IIA, order ``2d - 1``).
    heading
        Extend the state by the heading ``theta`` (eq. (11)).
    tol
        Accepted max-norm of the collocation equations, in (0, 1e-4].
    robust
        Fall back on IPOPT when Newton's method fails.
    solver
        ``"newton"`` (the fast path: Newton on the square system, milliseconds) or
        ``"ipopt"`` (IPOPT on the same equations as a feasibility NLP, then polished by
        Newton steps: slower, more forgiving of a poor start).
    accuracy
        The accuracy contract: what to do when the converged orbit's relative defect
        (:func:`relative_defect`, its accuracy estimate) exceeds ``max_defect`` (the
        mesh is too coarse for the orbit): ``"raise"``
        (:class:`~swimopt.errors.AccuracyError`), ``"warn"`` (default,
        :class:`~swimopt.errors.AccuracyWarning`) or ``"ignore"``.
    max_defect
        The tolerance of the contract, > 0 (default :data:`COLLOCATION_MAX_DEFECT`).
    """

    intervals: int = 40
    degree: int = 4
    scheme: str = "legendre"
    heading: bool = False
    tol: float = 1e-10
    robust: bool = True
    solver: str = "newton"
    accuracy: str = "warn"
    max_defect: float = COLLOCATION_MAX_DEFECT

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "intervals", check_int("intervals", self.intervals, low=4, high=MAX_INTERVALS))
        set_(self, "degree", check_int("degree", self.degree, low=1, high=MAX_DEGREE))
        check_choice("scheme", self.scheme, SCHEMES)
        check_bool("heading", self.heading)
        set_(self, "tol", check_real("tol", self.tol, low=0.0, high=1e-4, low_open=True))
        check_bool("robust", self.robust)
        check_choice("solver", self.solver, SOLVERS)
        _, max_defect = check_accuracy(self.accuracy, self.max_defect, name="max_defect")
        set_(self, "max_defect", max_defect)


# --------------------------------------------------------------------------- solving
def periodic_orbit(
    params: SleighParams,
    torque: CosineTorque,
    settings: CollocationSettings | None = None,
    *,
    slip: Slip | None = None,
    guess: PeriodicOrbit | LimitCycle | np.ndarray | None = None,
    **shorthand: Any,
) -> PeriodicOrbit:
    """The ``T``-periodic orbit of the forced sleigh (7)-(8) by direct collocation.

    Parameters
    ----------
    params
        The sleigh.
    torque
        The forcing ``A cos(Omega t)``; the orbit has its period ``T = 2 pi / Omega``.
    settings
        The mesh, the solver and the accuracy contract (:class:`CollocationSettings`;
        default its defaults).
    slip
        The prescribed slip (12), or ``None`` for the homogeneous constraint ``u_y = 0``.
    guess
        A starting point: a :class:`PeriodicOrbit` (any mesh or dimension, e.g. a
        neighbouring point of a sweep), a :class:`LimitCycle`, or an unknown vector of
        the right size. By default the one-term harmonic-balance limit cycle.
    **shorthand
        Fields of :class:`CollocationSettings` given as keywords (``intervals=80``),
        replacing those of ``settings``.

    Returns
    -------
    PeriodicOrbit
        The orbit with its monodromy matrix, multipliers and solver statistics
        (``stats["relative_defect"]`` is :attr:`PeriodicOrbit.accuracy`).

    Raises
    ------
    InvalidParameterError
        For bad arguments.
    ConvergenceError
        When neither Newton nor IPOPT reach ``tol`` (the status names the solver's).
    AccuracyError
        With ``accuracy="raise"``, when the relative defect exceeds ``max_defect``.
    """
    s = resolve_settings(CollocationSettings, settings, shorthand, caller="periodic_orbit")
    require("params", params, SleighParams)
    require("torque", torque, CosineTorque)
    slip = resolve_slip(slip)
    N, d, heading, scheme = s.intervals, s.degree, s.heading, s.scheme
    p = parameter_values(params, torque, slip)
    wall = time.perf_counter()
    w0 = _start(guess, params, torque, slip, s)
    system, w, solver, status, iters, res = _solve_system(
        (N, d, heading, scheme), w0, p, s.tol, solver=s.solver, robust=s.robust
    )
    if status != "converged" or not np.isfinite(res):
        raise ConvergenceError(
            f"collocation of the periodic orbit (N={N}, d={d}, {scheme}) failed for "
            f"A={torque.A:g}, Omega={torque.Omega:g} (residual {res:.3g}, tol {s.tol:g})",
            status=f"{solver}: {status}",
            hint="pass a guess from a nearby solved point (continuation), or more intervals",
        )
    M = _monodromy(system, w, p)
    wall = time.perf_counter() - wall
    X, Z = _unpack(system, w, heading)
    orbit = PeriodicOrbit(
        params=params,
        torque=torque,
        slip=slip,
        heading=heading,
        scheme=scheme,
        intervals=N,
        degree=d,
        mesh_states=X,
        collocation_states=Z,
        unknowns=w,
        monodromy=M,
        stats={
            "solver": solver,
            "status": status,
            "iterations": iters,
            "wall_time_s": wall,
            "residual": res,
        },
    )
    return _with_accuracy(orbit, s.max_defect, s.accuracy, p)


def _with_accuracy(
    orbit: PeriodicOrbit, max_defect: float, mode: str, p: np.ndarray | None = None
) -> PeriodicOrbit:
    """The orbit with its defects in ``stats`` (a new frozen result: the defect is a
    property of the finished orbit), after its accuracy contract; ``p`` its parameter
    vector if known."""
    err, scale = _defect_and_scale(orbit, 4, p)
    rel = (0.0 if err == 0.0 else math.inf) if scale == 0.0 else err / scale
    tq = orbit.torque
    enforce_accuracy(
        f"collocation orbit (N={orbit.intervals}, d={orbit.degree}, {orbit.scheme}) at "
        f"A={tq.A:g}, Omega={tq.Omega:g}",
        rel,
        max_defect,
        mode,
        hint="more intervals or a higher degree resolve the orbit better",
    )
    return orbit.with_stats(defect=err, relative_defect=rel)


def _solve_system(discretization, w0, p, tol, *, solver: str, robust: bool):
    """Newton on the square collocation system, and (``solver="ipopt"``, or ``robust`` after
    a Newton failure) IPOPT on the same equations polished by Newton steps.

    Returns ``(system, w, solver used, status, iterations, residual)``.
    """
    system = _system(*discretization)
    status, iters, res, w = "not run", 0, math.inf, w0
    if solver == "newton":
        w, status, iters, res = _newton(system, w0, p, tol)
    if solver == "ipopt" or (status != "converged" and robust):
        system = _system(*discretization, True)
        assert system.ipopt is not None  # built with with_ipopt=True
        sol = system.ipopt.solve(x0=w0, p=p, lbg=0, ubg=0)
        status, iters, w = sol.return_status, sol.iterations, sol.x
        if np.all(np.isfinite(w)):
            w, _, more, res = _newton(system, w, p, tol, max_iter=5)
            iters += more
        solver = "ipopt"
        if res <= tol:
            status = "converged"
    return system, w, solver, status, iters, res


def parameter_values(params: SleighParams, torque: CosineTorque, slip: Slip) -> np.ndarray:
    """The collocation system's parameter vector, in the :data:`PARAMETERS` layout."""
    return sleigh_parameters(params, slip, A=torque.A, Omega=torque.Omega)


def _newton(system: _System, w0, p, tol, *, max_iter: int = 30):
    """Damped Newton on the square collocation system with a sparse LU each step.

    A trial point is judged by its residual alone; the Jacobian and its LU are computed
    only where a step is taken (the last iterate, below ``tol``, needs none).
    """
    w = np.asarray(w0, float).copy()
    step: np.ndarray | None
    res, step = _residual_and_step(system, w, p)  # a start is rarely converged already
    for it in range(1, max_iter + 1):
        if not np.isfinite(res):
            return w, "diverged", it, res
        if res <= tol:
            return w, "converged", it - 1, res
        if step is None:
            step = _newton_step(system, w, p)
        if not np.all(np.isfinite(step)):  # singular Jacobian: a multiplier at +1 (fold)
            return w, "singular Jacobian", it, res
        lam = 1.0
        while True:  # backtracking on the max-norm: keeps a poor start from diverging
            w_try = w - lam * step
            res_try = _max_residual(system, w_try, p)
            if np.isfinite(res_try) and (res_try < res or lam < 1e-3):
                break
            lam *= 0.5
        if lam < 1e-3 and not res_try < res:
            return w, "line search failed", it, res
        w, res, step = w_try, res_try, None
    return w, ("converged" if res <= tol else "max iterations"), max_iter, res


def _max_residual(system: _System, w: np.ndarray, p) -> float:
    """``max |g(w)|`` of the collocation equations."""
    (g,) = evaluate(system.residual, w, p)
    return float(np.max(np.abs(g)))


def _residual_and_step(system: _System, w: np.ndarray, p) -> tuple[float, np.ndarray]:
    """``max |g(w)|`` and the Newton step ``J(w)^-1 g(w)`` in one call (the step NaN where
    the LU fails)."""
    try:
        g, step = evaluate(system.step, w, p)
    except RuntimeError:  # CSparse: "factorization failed, check if Jacobian is singular"
        return _max_residual(system, w, p), np.full(system.size, np.nan)
    return float(np.max(np.abs(g))), step.ravel()


def _newton_step(system: _System, w: np.ndarray, p) -> np.ndarray:
    """``J(w)^-1 g(w)``, NaN where the LU fails (a singular Jacobian)."""
    try:
        _, step = evaluate(system.step, w, p)
    except RuntimeError:  # CSparse: "factorization failed, check if Jacobian is singular"
        return np.full(system.size, np.nan)
    return step.ravel()


def transition_matrices(system: _System, w, p) -> tuple[np.ndarray, np.ndarray]:
    """The interval transition matrices ``Phi_k`` (``(N, n, n)``) and the collocation
    values' sensitivities ``dZ_k/dX_k`` (``(N, d n, n)``) at the unknowns ``w``."""
    return transitions_from_blocks(system, *evaluate(system.blocks, w, p))


def transitions_from_blocks(system: _System, Gx, Gz, Ex, Ez) -> tuple[np.ndarray, np.ndarray]:
    """:func:`transition_matrices` from the four outputs of ``system.blocks``."""
    N, n, dn = system.N, system.n, system.n * system.d
    Gx = Gx.reshape(dn, N, n).transpose(1, 0, 2)  # mapped outputs are horzcat'ed
    Gz = Gz.reshape(dn, N, dn).transpose(1, 0, 2)
    Ex = Ex.reshape(n, N, n).transpose(1, 0, 2)
    Ez = Ez.reshape(n, N, dn).transpose(1, 0, 2)
    dZ = -np.linalg.solve(Gz, Gx)  # (N, dn, n)
    return Ex + Ez @ dZ, dZ


def _monodromy(system: _System, w, p) -> np.ndarray:
    """``Phi_{N-1} ... Phi_0`` from the implicit-function Jacobians of each interval."""
    Phi, _ = transition_matrices(system, w, p)
    N, n = system.N, system.n
    M = np.eye(n)
    for k in range(N):
        M = Phi[k] @ M
    return M


def _unpack(system: _System, w, heading: bool):
    blocks = unknown_index(system.N, system.d, system.n, heading)
    Xi, Zi, _ = blocks
    X = w[Xi]
    last = X[0].copy()
    if heading:
        last[2] = w[blocks.theta_end]
    return np.vstack([X, last]), w[Zi]


def defect(orbit: PeriodicOrbit, points_per_interval: int = 4) -> float:
    """Max-norm of ``x'(t) - f(t, x(t))`` of the collocation polynomial between its
    collocation points (zero at them): an a-posteriori error indicator [state/time]."""
    return _defect_and_scale(orbit, points_per_interval)[0]


def relative_defect(orbit: PeriodicOrbit, points_per_interval: int = 4) -> float:
    """:func:`defect` over ``max |f(t, x(t))|`` at the same points: the orbit's accuracy
    estimate, independent of the collocation equations (which vanish at the collocation
    points by construction). Dimensionless; 0 for an exact orbit."""
    err, scale = _defect_and_scale(orbit, points_per_interval)
    if scale == 0.0:  # a constant orbit: exact iff the defect vanishes
        return 0.0 if err == 0.0 else math.inf
    return err / scale


def _defect_and_scale(
    orbit: PeriodicOrbit, points_per_interval: int, pv: np.ndarray | None = None
) -> tuple[float, float]:
    N, h = orbit.intervals, orbit.period / orbit.intervals
    s, L, dL = _defect_basis(orbit.scheme, orbit.degree, points_per_interval)
    P = np.concatenate([orbit.mesh_states[:-1, None, :], orbit.collocation_states], axis=1)
    x = np.einsum("qr,krn->kqn", L, P).reshape(-1, orbit.dimension)
    dx = np.einsum("qr,krn->kqn", dL, P).reshape(-1, orbit.dimension) / h
    t = ((np.arange(N)[:, None] + s[None, :]) * h).ravel()
    if pv is None:
        pv = parameter_values(orbit.params, orbit.torque, orbit.slip)
    f = _mapped_rhs(orbit.heading, t.size)
    (fx,) = evaluate(f, t[None, :], x.T, pv)
    fx = fx.T
    return float(np.max(np.abs(dx - fx))), float(np.max(np.abs(fx)))


@lru_cache(maxsize=64)
def _defect_basis(scheme: str, degree: int, points: int):
    mesh = collocation_mesh(scheme, degree)
    s = (np.arange(points) + 0.5) / points
    return s, mesh.basis(s), mesh.basis_derivative(s)


@lru_cache(maxsize=32)
def _mapped_rhs(heading: bool, n: int) -> ca.Function:
    f = _rhs_function(heading)
    t, x = ca.MX.sym("t", 1, n), ca.MX.sym("x", f.size1_in(1), n)
    p = PARAMETERS.symbol("p", ca.MX)
    return ca.Function("colloc_rhs_mapped", [t, x, p], [f.map(n)(t, x, ca.repmat(p, 1, n))])


@lru_cache(maxsize=2)
def _rhs_function(heading: bool) -> ca.Function:
    n = 3 if heading else 2
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", n), PARAMETERS.symbol()
    return ca.Function("colloc_rhs", [t, x, p], [_rhs(t, x, p, heading)])


def rhs_function(heading: bool = False) -> ca.Function:
    """``(t, x, p) -> dx``: the collocated right-hand side, ``p`` in :data:`PARAMETERS`."""
    return _rhs_function(bool(heading))


# --------------------------------------------------------------------------- starting points
def _start(
    guess: object,
    params: SleighParams,
    torque: CosineTorque,
    slip: Slip,
    s: CollocationSettings,
) -> np.ndarray:
    """The unknown vector Newton starts from: ``guess`` (an orbit, a limit cycle or a
    vector) on the mesh of ``s``, by default the one-term harmonic balance."""
    N, d, heading, scheme = s.intervals, s.degree, s.heading, s.scheme
    blocks = unknown_index(N, d, 3 if heading else 2, heading)
    Xi, Zi, size = blocks
    if isinstance(guess, np.ndarray | list | tuple) and not isinstance(guess, PeriodicOrbit):
        g = check_array("guess", guess)  # real and finite
        if g.shape != (size,):
            raise InvalidParameterError(
                "guess",
                f"array of shape {g.shape}",
                f"a PeriodicOrbit, a LimitCycle or {size} finite numbers",
            )
        return g
    if guess is None:
        # only a start: its own accuracy does not matter (the orbit's is checked)
        guess = start_cycle(params, torque, slip)
    if not isinstance(guess, PeriodicOrbit | LimitCycle):
        raise InvalidParameterError(
            "guess", guess, "a PeriodicOrbit, a LimitCycle, an array or None"
        )
    mesh = collocation_mesh(scheme, d)
    # the guess is a shape in phase: evaluate at the same phases of the new period
    T = 2.0 * math.pi / torque.Omega
    T_guess = guess.period
    t = ((np.arange(N)[:, None] + mesh.tau[None, :]) / N * T).ravel()
    t_g = t / T * T_guess
    if isinstance(guess, PeriodicOrbit):
        st = guess.state(t_g)[:, :2]
        theta = guess.state(t_g)[:, 2] if guess.heading else None
    else:  # u_x(t_g), omega(t_g) from one basis evaluation (the two methods make two)
        Ux, _, W, _ = guess.layout.basis(guess.Omega * t_g)
        c, n_x = guess.coefficients, 2 * guess.harmonics + 1
        st = np.column_stack([Ux @ c[:n_x], W @ c[n_x:]])
        theta = None
    if heading and theta is None:
        if isinstance(guess, LimitCycle):
            theta = guess.heading_oscillation(t_g) - guess.heading_oscillation(0.0)[0]
        else:  # integrate omega of the guess (trapezoid on the mesh: a start only)
            theta = _integrate_omega(guess, t_g)
    n = 3 if heading else 2
    vals = st if not heading else np.column_stack([st, theta])  # type: ignore[list-item]  # theta is set above whenever heading
    vals = vals.reshape(N, d + 1, n)
    w = np.zeros(size)
    w[Xi] = vals[:, 0, :]
    w[Zi] = vals[:, 1:, :]
    if heading:
        w[blocks.theta_end] = 0.0
    return w


def _integrate_omega(orbit: PeriodicOrbit, t: np.ndarray) -> np.ndarray:
    fine = np.linspace(0.0, orbit.period, 8 * orbit.intervals + 1)
    om = orbit.omega(fine)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(fine))])
    return np.interp(np.mod(t, orbit.period), fine, cum)
