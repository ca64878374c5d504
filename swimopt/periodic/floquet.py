"""Floquet multipliers of periodic orbits, and their independent cross-checks.

The monodromy matrix ``M`` of a ``T``-periodic orbit maps a perturbation of the
initial state to its value one period later; its eigenvalues are the Floquet
multipliers. :func:`~swimopt.periodic.collocation.periodic_orbit` gives ``M`` as the
derivative of the discrete period map of the collocation. This module adds

* :func:`variational_monodromy`: ``M`` by integrating the variational equations
  ``Phi' = J(t, x(t)) Phi``, ``Phi(0) = I``, together with the state, over one
  period with CasADi's CVODES (BDF, a different method from the collocation), from
  the orbit's initial state: the independent check of the collocation's ``M``;
* :func:`floquet_analysis`: the multipliers with their accuracy indicators (change
  under mesh refinement, the cross-check difference, the trivial multiplier's
  distance from 1 for the heading system, Liouville's formula for ``det M``).

Liouville: ``det M = exp(int_0^T tr J dt)``. For (7)-(8), ``tr J = -c/m - (m b/alpha)
u_x``, so ``det M = exp(-T (c/m + m b u_c / alpha))``, a closed form in the mean
speed ``u_c`` (both constraints: the slip enters ``J`` off the diagonal only).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .._io import write_json
from .._validation import check_int, check_tolerance, make_folder
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import require
from .collocation import PARAMETERS, PeriodicOrbit, parameter_values, periodic_orbit, rhs_function
from .multipliers import floquet_multipliers, multiplier_distance, split_trivial

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "FloquetAnalysis",
    "VariationalMonodromy",
    "floquet_analysis",
    "floquet_multipliers",
    "liouville_determinant",
    "multiplier_distance",
    "scipy_variational_monodromy",
    "split_trivial",
    "variational_monodromy",
]


def liouville_determinant(orbit: PeriodicOrbit) -> float:
    """``det M = exp(-T (c/m + m b u_c / alpha))`` (Liouville's formula on (7)-(8))."""
    P = orbit.params
    return float(math.exp(-orbit.period * (P.c / P.m + P.mb * orbit.u_c / P.alpha)))


# --------------------------------------------------------------------------- variational eqs
@dataclass(frozen=True)
class VariationalMonodromy:
    """The monodromy of an orbit by integrating the variational equations.

    Attributes
    ----------
    monodromy
        ``(n, n)``.
    multipliers
        Its eigenvalues, by decreasing modulus (complex).
    return_gap
        ``max |x(T) - x(0)|`` of the velocities: how periodic the orbit's initial
        state is for this integrator.
    wall_time_s
        Integration time [s].
    integrator
        ``"cvodes"`` or the ``solve_ivp`` method.
    """

    monodromy: np.ndarray
    multipliers: np.ndarray
    return_gap: float
    wall_time_s: float
    integrator: str


@lru_cache(maxsize=8)
def _variational_integrator(heading: bool, rtol: float, atol: float) -> ca.Function:
    """CVODES over one period of ``(x, Phi)`` with ``t`` scaled to ``s = t / T`` in [0, 1].

    The period enters through ``Omega`` in ``p``, so one integrator serves all parameters.
    """
    n = 3 if heading else 2
    f = rhs_function(heading)
    s = ca.MX.sym("s")
    x = ca.MX.sym("x", n)
    Phi = ca.MX.sym("Phi", n, n)
    p = PARAMETERS.symbol("p", ca.MX)
    T = 2.0 * ca.pi / PARAMETERS.unpack(p).Omega
    xs = ca.SX.sym("x", n)
    ts = ca.SX.sym("t")
    ps = PARAMETERS.symbol()
    jac = ca.Function("rhs_jac", [ts, xs, ps], [ca.jacobian(f(ts, xs, ps), xs)])
    t = s * T
    ode = ca.vertcat(T * f(t, x, p), ca.vec(T * ca.mtimes(jac(t, x, p), Phi)))
    dae = {"x": ca.vertcat(x, ca.vec(Phi)), "p": p, "t": s, "ode": ode}
    opts = {
        "abstol": atol,
        "reltol": rtol,
        "max_num_steps": 200000,
        "disable_internal_warnings": True,  # failures raise; SUNDIALS' lines are noise
    }
    return ca.integrator(f"variational_{n}", "cvodes", dae, 0.0, 1.0, opts)


def variational_monodromy(
    orbit: PeriodicOrbit, *, rtol: float = 1e-12, atol: float = 1e-13
) -> VariationalMonodromy:
    """The monodromy by CVODES on the variational equations from the orbit's ``x(0)``.

    Parameters
    ----------
    orbit
        A :class:`~swimopt.periodic.collocation.PeriodicOrbit`.
    rtol, atol
        CVODES tolerances, in [1e-16, 1e-4] (``swimopt._validation.MIN_TOLERANCE``).

    Returns
    -------
    VariationalMonodromy
    """
    require("orbit", orbit, PeriodicOrbit)
    rtol = check_tolerance("rtol", rtol, high=1e-4)
    atol = check_tolerance("atol", atol, high=1e-4)
    n = orbit.dimension
    F = _variational_integrator(orbit.heading, rtol, atol)
    x0 = orbit.mesh_states[0]
    wall = time.perf_counter()
    try:
        out = F(
            x0=np.concatenate([x0, np.eye(n).ravel(order="F")]),
            p=parameter_values(orbit.params, orbit.torque, orbit.slip),
        )
    except RuntimeError as exc:
        raise ConvergenceError(
            "CVODES integration of the variational equations failed",
            status=str(exc).splitlines()[-1][:200],
            hint="loosen rtol/atol",
        ) from None
    xf = np.asarray(out["xf"]).ravel()
    wall = time.perf_counter() - wall
    M = xf[n:].reshape(n, n, order="F")
    return VariationalMonodromy(
        monodromy=M,
        multipliers=floquet_multipliers(M),
        return_gap=float(np.max(np.abs(xf[:2] - x0[:2]))),
        wall_time_s=wall,
        integrator="cvodes",
    )


@lru_cache(maxsize=2)
def _rhs_and_jacobian(heading: bool) -> ca.Function:
    n = 3 if heading else 2
    f = rhs_function(heading)
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", n), PARAMETERS.symbol()
    fx = f(t, x, p)
    return ca.Function("rhs_and_jacobian", [t, x, p], [fx, ca.jacobian(fx, x)])


def scipy_variational_monodromy(
    orbit: PeriodicOrbit, *, method: str = "DOP853", rtol: float = 1e-12, atol: float = 1e-13
) -> VariationalMonodromy:
    """The monodromy by scipy's ``solve_ivp`` on the variational equations.

    A second integrator family (explicit Runge-Kutta by default) for cross-checks
    and as the baseline of the benchmark; the right-hand side and its Jacobian are
    the model's, evaluated by CasADi at each step.

    Parameters
    ----------
    orbit
        A :class:`~swimopt.periodic.collocation.PeriodicOrbit`.
    method
        A ``solve_ivp`` method: ``"DOP853"``, ``"RK45"``, ``"Radau"``, ``"BDF"``, ``"LSODA"``.
    rtol, atol
        Tolerances, in (0, 1e-4].

    Returns
    -------
    VariationalMonodromy
    """
    from scipy.integrate import solve_ivp

    require("orbit", orbit, PeriodicOrbit)
    methods = ("DOP853", "RK45", "Radau", "BDF", "LSODA")
    if method not in methods:
        raise InvalidParameterError("method", method, f"one of {methods}")
    rtol = check_tolerance("rtol", rtol, high=1e-4)
    atol = check_tolerance("atol", atol, high=1e-4)
    n = orbit.dimension
    F = _rhs_and_jacobian(orbit.heading)
    p = parameter_values(orbit.params, orbit.torque, orbit.slip)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        f, J = F(t, y[:n], p)
        Phi = y[n:].reshape(n, n)
        return np.concatenate([np.asarray(f).ravel(), (np.asarray(J) @ Phi).ravel()])

    x0 = orbit.mesh_states[0]
    wall = time.perf_counter()
    sol = solve_ivp(
        rhs,
        (0.0, orbit.period),
        np.concatenate([x0, np.eye(n).ravel()]),
        method=method,
        rtol=rtol,
        atol=atol,
    )
    wall = time.perf_counter() - wall
    if not sol.success:
        raise ConvergenceError(
            "scipy integration of the variational equations failed",
            status=str(sol.message),
            hint="loosen rtol/atol",
        )
    yT = sol.y[:, -1]
    M = yT[n:].reshape(n, n)
    return VariationalMonodromy(
        monodromy=M,
        multipliers=floquet_multipliers(M),
        return_gap=float(np.max(np.abs(yT[:2] - x0[:2]))),
        wall_time_s=wall,
        integrator=method,
    )


# --------------------------------------------------------------------------- the analysis
@dataclass(frozen=True)
class FloquetAnalysis:
    """Floquet multipliers of a periodic orbit with their accuracy indicators.

    Attributes
    ----------
    orbit
        The analysed :class:`~swimopt.periodic.collocation.PeriodicOrbit`.
    multipliers
        All multipliers (complex), by decreasing modulus.
    nontrivial
        Without the trivial multiplier of the heading system.
    refined_multipliers
        The multipliers on the mesh with ``refine_factor`` times the intervals, or
        ``None`` if not computed.
    refinement_change
        ``max |mu_N - mu_refined|``: the change under mesh refinement.
    variational_multipliers
        The multipliers by CVODES on the variational equations (or ``None``).
    crosscheck_difference
        ``max |mu_collocation - mu_variational|`` (nearest pairs), and
        ``crosscheck_monodromy_difference``, the max-norm of the monodromy difference.
    trivial_multiplier_error
        ``|mu_trivial - 1|`` (heading system), else ``None``.
    liouville_error
        ``|det M - exp(int tr J)|`` against the closed form (velocity components).
    stats
        Wall times of the pieces.
    """

    orbit: PeriodicOrbit
    multipliers: np.ndarray
    nontrivial: np.ndarray
    refined_multipliers: np.ndarray | None
    refinement_change: float | None
    variational_multipliers: np.ndarray | None
    crosscheck_difference: float | None
    crosscheck_monodromy_difference: float | None
    trivial_multiplier_error: float | None
    liouville_error: float
    stats: dict = field(default_factory=dict)

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.nontrivial)))

    @property
    def is_stable(self) -> bool:
        return bool(self.spectral_radius < 1.0)

    @property
    def floquet_exponents(self) -> np.ndarray:
        """``log(mu) / T`` of the nontrivial multipliers [1/time]."""
        return np.log(self.nontrivial.astype(complex)) / self.orbit.period

    def plot(self, ax=None) -> Figure:
        """The multipliers in the complex plane with the unit circle; returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(4.5, 4.5))
        else:
            fig = ax.figure
        phi = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(phi), np.sin(phi), color="0.6", lw=1, label="unit circle")
        mu = self.multipliers
        ax.plot(mu.real, mu.imag, "o", ms=8, mfc="none", color="C0", label="collocation")
        if self.variational_multipliers is not None:
            v = self.variational_multipliers
            ax.plot(v.real, v.imag, "x", ms=7, color="C3", label="variational (CVODES)")
        ax.axhline(0, color="0.85", lw=0.8)
        ax.axvline(0, color="0.85", lw=0.8)
        ax.set_aspect("equal")
        ax.set_xlabel(r"Re $\mu$")
        ax.set_ylabel(r"Im $\mu$")
        ax.legend(loc="upper left", fontsize=8)
        return fig

    def to_dict(self) -> dict:
        def cx(v: np.ndarray | None) -> list[list[float]] | None:
            return None if v is None else [[float(z.real), float(z.imag)] for z in v]

        return {
            "multipliers": cx(self.multipliers),
            "spectral_radius": self.spectral_radius,
            "is_stable": self.is_stable,
            "floquet_exponents": cx(self.floquet_exponents),
            "refined_multipliers": cx(self.refined_multipliers),
            "refinement_change": self.refinement_change,
            "variational_multipliers": cx(self.variational_multipliers),
            "crosscheck_difference": self.crosscheck_difference,
            "crosscheck_monodromy_difference": self.crosscheck_monodromy_difference,
            "trivial_multiplier_error": self.trivial_multiplier_error,
            "liouville_error": self.liouville_error,
            "stats": self.stats,
            "orbit": self.orbit.to_dict(),
        }

    def save(self, directory: str | Path, name: str = "floquet") -> Path:
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict())
        return d


def floquet_analysis(
    orbit: PeriodicOrbit, *, refine: bool = True, refine_factor: int = 2, crosscheck: bool = True
) -> FloquetAnalysis:
    """The multipliers of ``orbit`` with their accuracy indicators.

    Parameters
    ----------
    orbit
        A :class:`~swimopt.periodic.collocation.PeriodicOrbit`.
    refine
        Also solve on a mesh with ``refine_factor`` times the intervals (warm-started
        from ``orbit``) and report the change of the multipliers.
    refine_factor
        In [2, 8].
    crosscheck
        Also integrate the variational equations with CVODES and report the difference.
    """
    require("orbit", orbit, PeriodicOrbit)
    for name, v in (("refine", refine), ("crosscheck", crosscheck)):
        if not isinstance(v, bool):
            raise InvalidParameterError(name, v, "True or False")
    factor = check_int("refine_factor", refine_factor, low=2, high=8)
    stats: dict = {"orbit_wall_time_s": orbit.stats.get("wall_time_s")}
    mu = orbit.multipliers
    nontrivial, trivial = split_trivial(mu, orbit.heading)
    refined = change = None
    if refine:
        fine = periodic_orbit(
            orbit.params,
            orbit.torque,
            slip=orbit.slip,
            intervals=orbit.intervals * factor,
            degree=orbit.degree,
            scheme=orbit.scheme,
            heading=orbit.heading,
            guess=orbit,
        )
        refined = fine.multipliers
        change = multiplier_distance(mu, refined)
        stats["refined_intervals"] = fine.intervals
        stats["refined_wall_time_s"] = fine.stats["wall_time_s"]
    var_mu = diff = mdiff = None
    if crosscheck:
        var = variational_monodromy(orbit)
        var_mu = var.multipliers
        diff = multiplier_distance(mu, var_mu)
        mdiff = float(np.max(np.abs(var.monodromy - orbit.monodromy)))
        stats["variational_wall_time_s"] = var.wall_time_s
        stats["variational_return_gap"] = var.return_gap
    det_velocity = float(np.linalg.det(orbit.monodromy[:2, :2]))
    return FloquetAnalysis(
        orbit=orbit,
        multipliers=mu,
        nontrivial=nontrivial,
        refined_multipliers=refined,
        refinement_change=change,
        variational_multipliers=var_mu,
        crosscheck_difference=diff,
        crosscheck_monodromy_difference=mdiff,
        trivial_multiplier_error=None if trivial is None else float(abs(trivial - 1.0)),
        liouville_error=abs(det_velocity - liouville_determinant(orbit)),
        stats=stats,
    )
