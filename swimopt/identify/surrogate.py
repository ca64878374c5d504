"""The sleigh surrogate of a limit cycle: the nonnegative least-squares problem (39).

Given the harmonics ``z`` of a limit cycle and the forcing, the balance equations are
linear in ``x = (m b, m, c, alpha)``: ``e(z; x) = C(z) x - d``. :func:`identify_surrogate`
solves

    min_x  1/2 || W (C x - d) ||^2    subject to  x >= 0                           (39)

in cvxpy with Clarabel. ``C`` and ``d`` come from :func:`swimopt.periodic.balance_matrix`,
the one place where the balance equations are written (with the corrected (15d)/(15e) and
the affine-slip terms), for ``K = 1`` (the paper's five equations) or any ``K`` (``4K + 1``
equations).

Row weights ``W``. For ``K = 1`` without slip ``balance_matrix`` returns the rows of the
printed ``C`` of (39) up to sign and order, except that the printed ``sin(2 Omega t)`` row
is (15b) halved. Least squares is not invariant to row scaling, so the default weighting
``"paper"`` halves that row, which reproduces the paper's example; ``"unit"`` uses the
rows as ``balance_matrix`` scales them (the Galerkin projections times ``-2`` or ``-4``).
For an exactly consistent system (harmonics of a sleigh's own harmonic-balance orbit) all
weightings give the same answer.

Scale and identifiability. All equations but the ``cos(Omega t)`` balance of ``omega`` are
homogeneous in ``x``; only the forcing ``2A`` of that row fixes the scale of ``x``. The
mass ``m`` enters only through the inertia ``m du_x/dt`` of the ``2 Omega`` harmonics of
``u_x``, which are small when damping dominates (``c/m >> 2 Omega``), so ``m`` (and ``c``
with it) is the least identifiable combination while ``b`` and ``alpha`` are well
determined. The result reports the singular values and condition number of the
column-scaled, weighted ``C`` and the sensitivity of each parameter to each harmonic.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cvxpy as cp
import numpy as np
from scipy.optimize import lsq_linear

from .._io import jsonable_items, write_json
from .._settings import resolve_settings
from .._validation import (
    check_array,
    check_bool,
    check_int,
    enforce_accuracy,
    make_folder,
)
from ..errors import ConvergenceError, InvalidParameterError
from ..periodic import HarmonicLayout, LimitCycle, balance_matrix, harmonic_balance
from ..sleigh import CosineTorque, SleighParams, Slip
from .settings import SURROGATE_MAX_RESIDUAL, IdentifySettings

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "PARAMETER_NAMES",
    "SURROGATE_MAX_PREDICTION",
    "SURROGATE_MAX_RESIDUAL",
    "SurrogateFit",
    "equation_names",
    "identify_surrogate",
]

#: default tolerance of the surrogate's prediction contract: the largest accepted
#: ``stats["prediction_error"]`` (a bound of the relative error of its predicted u_c)
SURROGATE_MAX_PREDICTION = 0.05

PARAMETER_NAMES = ("m", "b", "c", "alpha")
X_NAMES = ("mb", "m", "c", "alpha")
CLARABEL_OPTIONS = {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "max_iter": 200}
ACTIVE_TOL = 1e-9  # a scaled unknown below this (relative) sits on its bound x_j = 0
ACTIVE_THRESHOLDS = (1e-9, 1e-7, 1e-5, 1e-3)  # candidates tried by the polish


def equation_names(K: int) -> tuple[str, ...]:
    """Names of the ``4K + 1`` balance equations, in the order of ``balance_matrix``."""
    K = check_int("K", K, low=1, high=1000)  # the layouts' bound (10**12 never returned)
    names = ["u_x: mean (15a)"]
    for k in range(1, K + 1):
        tag = (" (15b)", " (15c)") if k == 1 else ("", "")
        names += [f"u_x: sin({2 * k}Wt){tag[0]}", f"u_x: cos({2 * k}Wt){tag[1]}"]
    for k in range(1, K + 1):
        n = 2 * k - 1
        tag = (" (15d)", " (15e)") if k == 1 else ("", "")
        w = "Wt" if n == 1 else f"{n}Wt"
        names += [f"omega: sin({w}){tag[0]}", f"omega: cos({w}){tag[1]}"]
    return tuple(names)


def row_weights(kind, K: int) -> np.ndarray:
    """The row weights ``W`` of (39) for ``K`` harmonics.

    ``"paper"``: ones, with the (15b) row (``sin(2 Omega t)``, first harmonic) halved, as in
    the printed ``C`` of (39). ``"unit"``: ones. Or an array of ``4K + 1`` positive numbers.
    """
    n = 4 * K + 1
    if isinstance(kind, str):
        if kind == "unit":
            return np.ones(n)
        if kind == "paper":
            w = np.ones(n)
            w[1] = 0.5
            return w
        raise InvalidParameterError("weights", kind, "'paper', 'unit' or an array of weights")
    w = check_array("weights", kind)  # real (complex weights lost their .imag)
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise InvalidParameterError("weights", kind, f"{n} finite positive numbers")
    return w


@lru_cache(maxsize=16)
def _qp(n_rows: int):
    """The cvxpy problem (39) in scaled unknowns ``y = x / s``, built once per size.

    ``G = W C diag(s)`` and ``h = W d`` are parameters, so re-solving for new data only
    updates their values (cvxpy's DPP caches the canonicalization).
    """
    G = cp.Parameter((n_rows, 4), name="G")
    h = cp.Parameter(n_rows, name="h")
    y = cp.Variable(4, nonneg=True, name="y")
    problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(G @ y - h)))
    return problem, G, h, y


def _solve_scaled(G: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, dict]:
    """Clarabel on the scaled problem, then an active-set polish.

    Clarabel is asked for 1e-12 gaps first; on these small, well-scaled problems it can
    stop with ``InsufficientProgress`` that close to round-off, so it is retried with its
    default tolerances. Either way its solution fixes the active set (which unknowns sit
    on ``x = 0``), and the least-squares solution on the free unknowns is taken instead
    when it satisfies the KKT conditions (free unknowns positive, the gradient on the
    bound ones nonnegative): the same minimizer, to round-off.
    """
    problem, Gp, hp, y = _qp(G.shape[0])
    Gp.value, hp.value = G, h
    status, attempts, last_error = None, [], ""
    for options in (CLARABEL_OPTIONS, {}):
        try:
            with warnings.catch_warnings():
                # cvxpy's "Solution may be inaccurate" is the status optimal_inaccurate,
                # which is recorded (stats["solver_status"]); the fit is then checked by
                # the active-set polish, the second solver and the accuracy contract
                warnings.filterwarnings("ignore", "Solution may be inaccurate", UserWarning)
                problem.solve(solver=cp.CLARABEL, **options)
            status = problem.status
        except cp.error.SolverError as exc:
            status, last_error = "solver_error", str(exc)
        attempts.append(str(status))
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and y.value is not None:
            break
    else:
        raise ConvergenceError(
            "the surrogate QP (39) failed in Clarabel",
            status=str(status),
            hint=f"{last_error} check that the limit cycle harmonics are finite and that "
            "the balance matrix is not degenerate (a limit cycle with zero amplitudes)",
        )
    st = problem.solver_stats
    info = {
        "solver": "clarabel",
        "solver_status": str(status),
        "clarabel_attempts": attempts,
        "iterations": int(st.num_iters or 0),
        "solve_time_s": float(st.solve_time or 0.0),
    }
    y_ip = np.maximum(np.asarray(y.value, dtype=float), 0.0)
    scale = max(float(np.max(y_ip)), 1e-300)
    info["polish"] = "none (no active set passed the KKT check)"
    info["polish_change"] = 0.0
    # where the objective is nearly flat along a bound, the interior point stops a little
    # inside it: try increasingly generous thresholds for "on the bound"
    for threshold in ACTIVE_THRESHOLDS:
        free = y_ip > threshold * scale
        y_as = _active_set_solve(G, h, free)
        grad = G.T @ (G @ y_as - h)
        if np.all(y_as[free] > 0) and np.all(grad[~free] >= -1e-10 * np.linalg.norm(h)):
            info["polish"] = f"active-set least squares (bound threshold {threshold:g})"
            info["polish_change"] = float(np.max(np.abs(y_as - y_ip)) / scale)
            return y_as, info
    return y_ip, info


def _solve_reference(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The same scaled problem by scipy's bounded least squares (BVLS, an active-set
    method unrelated to Clarabel's interior point): the second-solver check."""
    return lsq_linear(G, h, bounds=(0.0, np.inf), method="bvls", tol=1e-15).x


def _active_set_solve(G, h, free) -> np.ndarray:
    y = np.zeros(G.shape[1])
    if free.any():
        y[free] = np.linalg.lstsq(G[:, free], h, rcond=None)[0]
    return y


def _params_of(x: np.ndarray) -> np.ndarray:
    """``(m, b, c, alpha)`` from ``x = (m b, m, c, alpha)`` (``b = x0 / x1``)."""
    mb, m, c, alpha = x
    b = mb / m if m > 0 else math.nan
    return np.array([m, b, c, alpha])


@dataclass(frozen=True)
class SurrogateFit:
    """The sleigh surrogate of a limit cycle, from the least-squares problem (39).

    Attributes
    ----------
    x
        ``(m b, m, c, alpha)``, the unknowns of (39).
    params
        The surrogate sleigh, or ``None`` unless ``status == "optimal"``.
    status
        ``"optimal"``; ``"degenerate"`` when ``m``, ``c`` or ``alpha`` hit their bound 0
        (no sleigh has a limit cycle near these harmonics); ``"unidentifiable"`` when an
        unknown does not enter the equations at all (a zero column of ``C``, e.g. no
        ``2 Omega`` harmonics of ``u_x``, so no ``m``).
    limit_cycle
        The limit cycle that was fitted (from data: ``params = None``).
    torque
        The forcing ``A cos(Omega t)``.
    slip
        The slip used in the balance equations.
    harmonics
        ``K``: ``4K + 1`` equations.
    weights
        Row weights ``W`` of (39).
    equation_names
        One name per balance equation.
    C, d
        The balance equations ``C x - d`` of :func:`swimopt.periodic.balance_matrix`
        (unweighted).
    residuals
        ``C x - d`` per equation (unweighted, in the units of ``balance_matrix``).
    singular_values
        Of the column-scaled, weighted ``W C diag(s)`` (columns of unit norm).
    condition_number
        Their ratio largest / smallest: the identifiability measure (``inf`` when an
        unknown does not enter the equations).
    sensitivity
        ``(4, 4K + 1)``: ``d log p_i / d log z_j`` for ``p = (m, b, c, alpha)`` and the
        harmonic coefficients ``z``: a 1 % error in ``z_j`` makes a ``sensitivity[i, j]``
        % error in ``p_i``. Computed on the active set of the solution.
    stats
        ``solver``, ``solver_status``, ``iterations``, ``wall_time_s``, ``active_bounds``
        (names of unknowns at 0), ``second_solver`` and ``second_solver_difference``
        (max-norm of the difference of ``x`` to scipy's BVLS, relative to max ``|x|``).
    """

    x: np.ndarray
    params: SleighParams | None
    status: str
    limit_cycle: LimitCycle
    torque: CosineTorque
    slip: Slip
    harmonics: int
    weights: np.ndarray
    equation_names: tuple[str, ...]
    C: np.ndarray
    d: np.ndarray
    residuals: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    sensitivity: np.ndarray
    stats: dict = field(default_factory=dict)

    # ---------------------------------------------------------------- parameters
    @property
    def m(self) -> float:
        return float(self.x[1])

    @property
    def b(self) -> float:
        return float(_params_of(self.x)[1])

    @property
    def c(self) -> float:
        return float(self.x[2])

    @property
    def alpha(self) -> float:
        return float(self.x[3])

    @property
    def I(self) -> float:  # noqa: E743 - the paper's name
        """``alpha - m b^2``, the implied inertia about the centre of mass (may be < 0)."""
        return float(self.alpha - self.m * self.b**2)

    @property
    def residual_norm(self) -> float:
        """``|| W (C x - d) ||``."""
        return float(np.linalg.norm(self.weights * self.residuals))

    @property
    def relative_residual(self) -> float:
        """``|| W (C x - d) || / || W d ||``: 0 when the harmonics are a sleigh's exact
        one-term (``K``-term) balance, growing with the mismatch of the model."""
        d_norm = float(np.linalg.norm(self.weights * self.d))
        return self.residual_norm / d_norm if d_norm > 0 else math.inf

    @property
    def accuracy(self) -> float:
        """The fit's accuracy estimate, :attr:`relative_residual` (smaller is better)."""
        return self.relative_residual

    def surrogate_limit_cycle(self, harmonics: int | None = None) -> LimitCycle:
        """The surrogate's own limit cycle by harmonic balance (default ``K`` of the fit)."""
        if self.params is None:
            raise InvalidParameterError("params", None, "a non-degenerate surrogate")
        return harmonic_balance(
            self.params,
            self.torque,
            slip=self.slip,
            harmonics=self.harmonics if harmonics is None else harmonics,
            guess=self.limit_cycle,  # the data's orbit: a start next to the answer
        )

    # ---------------------------------------------------------------- output
    def to_dict(self) -> dict:
        out = {
            "status": self.status,
            "x": dict(zip(X_NAMES, map(float, self.x), strict=True)),
            "m": self.m,
            "b": self.b,
            "c": self.c,
            "alpha": self.alpha,
            "I": self.I,
            "harmonics": self.harmonics,
            "torque": self.torque.to_dict(),
            "slip": self.slip.to_dict(),
            "weights": [float(w) for w in self.weights],
            "residuals": dict(zip(self.equation_names, map(float, self.residuals), strict=True)),
            "relative_residual": self.relative_residual,
            "singular_values": [float(s) for s in self.singular_values],
            "condition_number": float(self.condition_number),
            "sensitivity": {
                p: [float(v) for v in row]
                for p, row in zip(PARAMETER_NAMES, self.sensitivity, strict=True)
            },
            "limit_cycle": self.limit_cycle.to_dict(),
            "stats": jsonable_items(self.stats),
        }
        return out

    def save(self, directory: str | Path, name: str = "surrogate") -> Path:
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict())
        return d

    def plot(self, ax=None) -> Figure:
        """The fitted limit cycle against the surrogate's own (harmonic balance, same K)."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5, 4))
        else:
            fig = ax.figure
        lc = self.limit_cycle
        tt = np.linspace(0.0, lc.period, 400)
        ax.plot(lc.u_x(tt), lc.omega(tt), "k--", lw=1.6, label=f"fitted (K={lc.harmonics})")
        if self.params is not None:
            try:
                own = self.surrogate_limit_cycle()
                ax.plot(
                    own.u_x(tt),
                    own.omega(tt),
                    "r-",
                    lw=1.0,
                    label=f"surrogate sleigh, HB (K={own.harmonics})",
                )
            except ConvergenceError:
                pass
        ax.set_xlabel(r"$u_x$")
        ax.set_ylabel(r"$\omega$")
        ax.legend(loc="best", fontsize=8)
        return fig


def _system(
    z: np.ndarray, K: int, torque: CosineTorque, slip: Slip, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    C, d = balance_matrix(z, K=K, A=torque.A, Omega=torque.Omega, A_y=slip.A_y, B_y=slip.B_y)
    return w[:, None] * C, w * d, C, d


@dataclass(frozen=True)
class RowSolution:
    """The solution of ``min 1/2 ||G y - h||^2, y >= 0`` on column-scaled rows (39)."""

    x: np.ndarray
    scale: np.ndarray
    free: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    stats: dict


def solve_rows(WC: np.ndarray, Wd: np.ndarray, *, verify: bool = True) -> RowSolution:
    """Problem (39) for any stack of weighted rows ``W C``, ``W d`` (one limit cycle or
    many): column scaling, Clarabel with the active-set polish, optionally scipy's BVLS
    as the second solver, and the identifiability measures."""
    verify = check_bool("verify", verify)
    norms = np.linalg.norm(WC, axis=0)
    s = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)
    G = WC * s
    y, info = _solve_scaled(G, Wd)
    x = s * y
    free = y > ACTIVE_TOL * max(1.0, float(np.max(y)))
    stats = dict(info)
    stats["active_bounds"] = [X_NAMES[j] for j in range(4) if not free[j]]
    if verify:
        x_ref = s * _solve_reference(G, Wd)
        stats["second_solver"] = "scipy.optimize.lsq_linear (bvls)"
        stats["second_solver_difference"] = float(
            np.max(np.abs(x - x_ref)) / max(np.max(np.abs(x_ref)), 1e-300)
        )
    sv = np.linalg.svd(G, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 1e-14 * sv[0] and np.all(norms > 0) else math.inf
    return RowSolution(
        x=x, scale=s, free=free, singular_values=sv, condition_number=cond, stats=stats
    )


def fit_status(x: np.ndarray, condition_number: float, active_bounds) -> str:
    """``"optimal"``, ``"degenerate"`` or ``"unidentifiable"`` (see :class:`SurrogateFit`)."""
    m, _, c, alpha = _params_of(x)
    if not np.isfinite(condition_number):
        # an unknown does not enter the equations (e.g. no 2 Omega harmonics, so no m):
        # the minimizer is not unique and whatever value the solver returns means nothing
        return "unidentifiable"
    if not (m > 0 and c > 0 and alpha > 0) or set(active_bounds) & {"m", "c", "alpha"}:
        return "degenerate"
    return "optimal"


def params_of_solution(x: np.ndarray) -> SleighParams:
    """The sleigh of ``x = (m b, m, c, alpha)``."""
    m, b, c, alpha = _params_of(x)
    return SleighParams(m=m, b=b, c=c, alpha=alpha)


@dataclass(frozen=True)
class BalanceRows:
    """The weighted balance equations (39) of one limit cycle: ``W C x - W d``.

    Built by :func:`balance_rows`, shared by :func:`identify_surrogate` and the
    multi-gait identification (:mod:`swimopt.identify.multi_gait`).
    """

    WC: np.ndarray
    Wd: np.ndarray
    C: np.ndarray
    d: np.ndarray
    z: np.ndarray
    harmonics: int
    weights: np.ndarray
    torque: CosineTorque
    slip: Slip


def balance_rows(
    limit_cycle: LimitCycle,
    torque: CosineTorque | None = None,
    *,
    harmonics: int | None = None,
    weights="paper",
    use_slip: bool = True,
) -> BalanceRows:
    """Validate the arguments of (39) for one limit cycle and build its rows.

    The parameters are those of :func:`identify_surrogate`; raises
    :class:`~swimopt.errors.InvalidParameterError` naming a bad one.
    """
    if not isinstance(limit_cycle, LimitCycle):
        raise InvalidParameterError("limit_cycle", limit_cycle, "a swimopt LimitCycle")
    if torque is None:
        if limit_cycle.torque is None:
            raise InvalidParameterError(
                "torque",
                None,
                "a CosineTorque: the limit cycle was fitted without the torque amplitude A",
            )
        torque = limit_cycle.torque
    elif not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a swimopt CosineTorque or None")
    if abs(torque.Omega - limit_cycle.Omega) > 1e-9 * limit_cycle.Omega:
        raise InvalidParameterError(
            "torque.Omega", torque.Omega, f"the limit cycle's Omega={limit_cycle.Omega:g}"
        )
    if torque.A == 0.0:
        raise InvalidParameterError("torque.A", 0.0, "nonzero (A fixes the scale of x)")
    K_lc = limit_cycle.harmonics
    K = K_lc if harmonics is None else check_int("harmonics", harmonics, low=1, high=K_lc)
    use_slip = check_bool("use_slip", use_slip)
    w = row_weights(weights, K)
    slip = limit_cycle.slip if use_slip else Slip()
    z = HarmonicLayout(K_lc).resize(limit_cycle.coefficients, K)
    if not np.all(np.isfinite(z)) or not np.any(z[2 * K + 1 :]):
        raise InvalidParameterError(
            "limit_cycle.coefficients", z, "finite, with a nonzero omega harmonic"
        )

    WC, Wd, C, d = _system(z, K, torque, slip, w)
    return BalanceRows(
        WC=WC, Wd=Wd, C=C, d=d, z=z, harmonics=K, weights=w, torque=torque, slip=slip
    )


def identify_surrogate(
    limit_cycle: LimitCycle,
    torque: CosineTorque | None = None,
    settings: IdentifySettings | None = None,
    **shorthand: Any,
) -> SurrogateFit:
    """The sleigh whose balance equations a limit cycle satisfies best: problem (39).

    Solves ``min 1/2 ||W (C x - d)||^2`` subject to ``x = (m b, m, c, alpha) >= 0`` in
    cvxpy with Clarabel, on column-scaled unknowns, with ``C(z), d`` the balance
    equations of :func:`swimopt.periodic.balance_matrix` at the limit cycle's harmonics.

    Parameters
    ----------
    limit_cycle
        The limit cycle, usually from :func:`~swimopt.identify.fit_limit_cycle`.
    torque
        The forcing ``A cos(Omega t)`` of the limit cycle; its ``Omega`` must match.
        ``None`` takes the limit cycle's own torque (which must be known: a fit made
        with ``A=...``, or a harmonic-balance limit cycle).
    settings
        The method's settings (:class:`~swimopt.identify.settings.IdentifySettings`: the harmonics
        ``K`` of the
        balance equations, the row weights, the slip, the second solver and the accuracy
        contract); None: the defaults.
    **shorthand
        Fields of :class:`~swimopt.identify.settings.IdentifySettings` as keywords (``harmonics=1``,
        ``use_slip=False``, ...), replacing those of ``settings``. The accuracy contract:
        when the fit's :attr:`SurrogateFit.relative_residual` (its accuracy estimate: how
        much of the balance equations the identified sleigh leaves unexplained) exceeds
        ``max_residual`` (default :data:`SURROGATE_MAX_RESIDUAL`), ``"raise"``
        (:class:`~swimopt.errors.AccuracyError`), ``"warn"`` (default,
        :class:`~swimopt.errors.AccuracyWarning`) or ``"ignore"``.

    Returns
    -------
    SurrogateFit

    Raises
    ------
    InvalidParameterError
        Bad arguments (named).
    ConvergenceError
        If Clarabel fails.
    AccuracyError
        With ``accuracy="raise"``, when the relative residual exceeds ``max_residual``.
    """
    st = resolve_settings(IdentifySettings, settings, shorthand, caller="identify_surrogate")
    mode, max_residual = st.accuracy, st.max_residual
    wall = time.perf_counter()
    rows = balance_rows(
        limit_cycle, torque, harmonics=st.harmonics, weights=st.weights, use_slip=st.use_slip
    )
    WC, Wd, C, d = rows.WC, rows.Wd, rows.C, rows.d
    z, K, w, slip, torque = rows.z, rows.harmonics, rows.weights, rows.slip, rows.torque
    sol = solve_rows(WC, Wd, verify=st.verify)
    x, s, free, stats = sol.x, sol.scale, sol.free, dict(sol.stats)
    sv, cond = sol.singular_values, sol.condition_number

    # sensitivity d log p / d log z by central differences on the active set
    sens = np.full((4, z.size), np.nan)
    p0 = _params_of(x)
    if np.isfinite(cond) and free[1] and np.all(p0[[0, 2, 3]] != 0):
        for j in range(z.size):
            if z[j] == 0.0:
                continue
            h = 1e-6 * abs(z[j])
            xs = []
            for sign in (1.0, -1.0):
                zj = z.copy()
                zj[j] += sign * h
                Gj, hj, _, _ = _system(zj, K, torque, slip, w)
                xs.append(_params_of(s * _active_set_solve(Gj * s, hj, free)))
            sens[:, j] = (xs[0] - xs[1]) / (2 * h) * z[j] / p0

    status = fit_status(x, cond, stats["active_bounds"])
    params = params_of_solution(x) if status == "optimal" else None
    stats.update(_prediction(params, torque, slip, K, limit_cycle))
    stats["wall_time_s"] = time.perf_counter() - wall
    fit = SurrogateFit(
        x=x,
        params=params,
        status=status,
        limit_cycle=limit_cycle,
        torque=torque,
        slip=slip,
        harmonics=K,
        weights=w,
        equation_names=equation_names(K),
        C=C,
        d=d,
        residuals=C @ x - d,
        singular_values=sv,
        condition_number=cond,
        sensitivity=sens,
        stats=stats,
    )
    enforce_accuracy(
        f"surrogate identification (K={K}, status {status})",
        fit.accuracy,
        max_residual,
        mode,
        hint="the limit cycle is not close to any sleigh's: check A and Omega, try more "
        "harmonics or use_slip",
    )
    _enforce_prediction(fit, mode)
    return fit


def _enforce_prediction(fit: SurrogateFit, mode: str) -> None:
    """The prediction contract: ``stats["prediction_error"]`` against
    :data:`SURROGATE_MAX_PREDICTION` (an optimal surrogate only)."""
    if fit.params is None:
        return
    enforce_accuracy(
        f"surrogate prediction of u_c (K={fit.harmonics}): predicted "
        f"{fit.stats['predicted_u_c']:.6g}, data {fit.limit_cycle.u_c:.6g}",
        fit.stats["prediction_error"],
        SURROGATE_MAX_PREDICTION,
        mode,
        hint="the surrogate's own motion differs from the data's: more harmonics (K)",
    )


def _prediction(params, torque, slip, K: int, data: LimitCycle) -> dict:
    """The surrogate's predicted ``u_c`` (its own ``K``-term balance) and
    ``prediction_error``: a bound of the relative difference between the data's ``u_c``
    and the mean ``u_x`` the surrogate sleigh truly settles to, by the triangle inequality
    ``(|u_pred - u_data| + eps |u_pred| / (1 - eps)) / |u_data|``, ``eps`` the balance's
    calibrated estimate (:mod:`~swimopt.periodic.hb_error`); ``inf`` when that fails."""
    if params is None:
        return {"predicted_u_c": math.nan, "prediction_error": math.nan}
    try:
        lc = harmonic_balance(params, torque, slip=slip, harmonics=K, guess=data, accuracy="ignore")
    except ConvergenceError:
        return {"predicted_u_c": math.nan, "prediction_error": math.inf}
    u, u0, eps = lc.u_c, data.u_c, lc.accuracy
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = (abs(u - u0) + eps * abs(u) / (1.0 - eps)) / abs(u0) if eps < 1 else math.inf
    return {"predicted_u_c": u, "prediction_error": float(bound)}
