"""The numerics of pseudo-arclength continuation of the forced sleigh's periodic orbits.

A branch is a curve ``y(s) = (w(s), lambda(s))`` of solutions of the collocation
equations ``g(w, p(lambda)) = 0`` of :mod:`swimopt.periodic.collocation` (the velocity
system (7)-(8), period ``T = 2 pi / Omega``), ``lambda`` any scalar of the sleigh, the
forcing or the slip (:data:`CONTINUATION_PARAMETERS`). Each step is

* **predictor** along the unit tangent ``t``: ``y_pred = y + h t``, where ``t`` solves the
  bordered system ``[g_w g_lambda; t_prev^T W] t = [0; 1]`` (normalised in ``W``);
* **corrector**: Newton on the bordered system ``g(y) = 0``,
  ``t^T W (y - y_pred) = 0`` (the hyperplane through the prediction), with CasADi's exact
  sparse Jacobians and a sparse LU per iteration.

``W`` weighs each collocation unknown by ``1 / (N (d + 1))`` and ``lambda`` by 1, so
``||y||_W`` is the RMS of the orbit plus the parameter (a mesh-independent metric, as
in AUTO). Because the parameter is an unknown, the bordered matrix stays regular at a
fold, where ``g_w`` is singular: the branch passes through folds in the parameter.

**Error control** (per step): a step is accepted when Newton reaches ``tol`` within
``max_newton`` iterations with every step contracting (``||dy_{k+1}|| <= 0.5
||dy_k||``), and the angle between the old and the new tangent is below
``max_angle``; otherwise it is halved (down to ``min_step``: the branch then ends with
that status). After an accepted step ``h`` grows by 1.5 when Newton needed at most 3
iterations and the angle was below half the bound, and shrinks by 0.7 when it needed
more than 5.

Along the branch the test functions of :mod:`swimopt.periodic.bifurcation` are
evaluated at every point; a sign change is located and reported as a special point.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from tqdm.auto import tqdm

from .._symbolic import SLEIGH, ParameterLayout
from .._validation import check_bool, check_choice, check_int, check_real
from ..errors import ConvergenceError, InvalidParameterError
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from .collocation import (
    SCHEMES,
    PeriodicOrbit,
    _system,
    _tableau,
    collocation_mesh,
    continuation_function,
    periodic_orbit,
    unknown_index,
)
from .multipliers import floquet_multipliers

__all__ = [
    "CONTINUATION_PARAMETERS",
    "ContinuationProblem",
    "ContinuationSettings",
]

#: ``m`` and ``b`` keep the moment of inertia
#: about the centre of mass ``I`` fixed (``alpha = I + m b^2`` changes with them);
#: ``I`` and ``alpha`` move the other one by the same amount
#: the scalars a branch can be continued in. ``offset`` is a constant bias torque
#: [torque] (``tau = A cos(Omega t) + offset``): the imperfection that breaks the
#: half-period symmetry and unfolds the pitchfork into a fold
CONTINUATION_PARAMETERS = ("A", "Omega", "c", "b", "m", "I", "alpha", "A_y", "B_y", "offset")
_SLEIGH_FIELDS = ("m", "b", "c", "I", "alpha")


# --------------------------------------------------------------------------- the problem
@dataclass(frozen=True)
class ContinuationProblem:
    """A forced sleigh with one (or two) of its scalars free, on one collocation mesh.

    Attributes
    ----------
    params, torque, slip
        The base problem; the free parameters' values replace its own.
    parameter
        The continuation parameter, one of :data:`CONTINUATION_PARAMETERS`.
    intervals, degree, scheme
        The collocation mesh (``N`` even: the half-period shift of the symmetry).
    offset
        A constant bias torque [torque] added to ``A cos(Omega t)``; 0 keeps the
        half-period symmetry.
    periods
        1, or 2 for the period-doubled orbits born at a PD: the mesh spans ``periods T``.
    """

    params: SleighParams
    torque: CosineTorque
    slip: Slip
    parameter: str
    intervals: int = 40
    degree: int = 4
    scheme: str = "legendre"
    offset: float = 0.0
    periods: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", check_real("offset", self.offset))
        check_int("periods", self.periods, low=1, high=2)
        require("params", self.params, SleighParams)
        require("torque", self.torque, CosineTorque)
        object.__setattr__(self, "slip", resolve_slip(self.slip))
        check_parameter_name("parameter", self.parameter)
        N = check_int("intervals", self.intervals, low=4, high=2000)
        if N % 2:
            raise InvalidParameterError("intervals", N, "an even integer (half-period symmetry)")
        check_int("degree", self.degree, low=1, high=9)
        if self.scheme not in SCHEMES:
            raise InvalidParameterError("scheme", self.scheme, f"one of {SCHEMES}")

    @property
    def value(self) -> float:
        """The continuation parameter's value in the base problem."""
        return self.value_of(self.parameter)

    def value_of(self, name: str) -> float:
        """Any continuation parameter's value in the base problem."""
        if name == "offset":
            return self.offset
        return base_value(self.params, self.torque, self.slip, name)

    def at(self, **values: float) -> tuple[SleighParams, CosineTorque, Slip]:
        """The problem with some parameters set (raises InvalidParameterError if invalid)."""
        sleigh = self.params.to_dict()
        keep = "alpha" if ("alpha" in values and "I" not in values) else "I"
        forcing = self.torque.to_dict()
        slip = self.slip.to_dict()
        for name, v in values.items():
            if name == "offset":
                continue  # not part of the objects: see p()
            if name == "alpha":
                sleigh["alpha"] = v
            elif name == "I":
                sleigh["I"] = v
            elif name in sleigh:
                sleigh[name] = v
            elif name in forcing:
                forcing[name] = v
            else:
                slip[name] = v
        inertia = {keep: sleigh[keep]}
        params = SleighParams(m=sleigh["m"], b=sleigh["b"], c=sleigh["c"], **inertia)
        return params, CosineTorque(**forcing), Slip(**slip)

    def p(self, **values: float) -> np.ndarray:
        """The collocation parameter vector with ``values`` set (checked: ``m, c, alpha,
        Omega > 0``, else InvalidParameterError naming the parameter)."""
        return self._vector(values)[0]

    def dp(self, name: str, value: float, **others: float) -> np.ndarray:
        """``dp/d(name)`` at ``value`` (exact: ``alpha = I + m b^2`` with ``I`` fixed
        for ``m`` and ``b``)."""
        return self._vector(others | {name: value}, name)[1]

    def _vector(self, values: dict, name: str | None = None):
        """``(p, dp/d(name))`` without building the parameter objects (the corrector
        calls this every iteration)."""
        q = self._base | values
        given_alpha = "alpha" in values and "I" not in values
        if given_alpha:
            alpha = q["alpha"]
        elif {"m", "b", "I"} & set(values):
            alpha = q["I"] + q["m"] * q["b"] ** 2
        else:
            alpha = self.params.alpha
        for field_name, v in (
            ("m", q["m"]),
            ("c", q["c"]),
            ("alpha", alpha),
            ("Omega", q["Omega"]),
        ):
            if not (math.isfinite(v) and 0.0 < v <= 1e12):
                culprit = next((k for k in values if k in (field_name, "I", "b")), field_name)
                raise InvalidParameterError(
                    culprit, values.get(culprit, v), f"a value keeping {field_name} in (0, 1e12]"
                )
        p = _pack(q, alpha)
        if name is None:
            return p, None
        unit = dict.fromkeys(_LAYOUT_FIELDS, 0.0)
        if name in ("I", "alpha"):
            unit["alpha"] = 1.0
        else:
            unit[name] = 1.0
            if name == "m" and not given_alpha:
                unit["alpha"] = q["b"] ** 2
            if name == "b" and not given_alpha:
                unit["alpha"] = 2.0 * q["m"] * q["b"]
        return p, np.array([unit[k] for k in _LAYOUT_FIELDS])

    @property
    def _base(self) -> dict:
        return {
            **self.params.to_dict(),
            **self.torque.to_dict(),
            **self.slip.to_dict(),
            "offset": self.offset,
        }

    @property
    def size(self) -> int:
        return unknown_index(self.intervals, self.degree, 2, False).size


#: the collocation parameter vector's fields, in order (the sleigh's named layout)
_LAYOUT_FIELDS = tuple(SLEIGH.names)


def _pack(q: dict, alpha: float) -> np.ndarray:
    return np.array([q[k] if k != "alpha" else alpha for k in _LAYOUT_FIELDS], float)


def check_parameter_name(name: str, value: object) -> str:
    if value not in CONTINUATION_PARAMETERS:
        raise InvalidParameterError(name, value, f"one of {CONTINUATION_PARAMETERS}")
    return str(value)


def base_value(params: SleighParams, torque: CosineTorque, slip: Slip, name: str) -> float:
    """The value of a continuation parameter in a problem."""
    if name in _SLEIGH_FIELDS:
        return float(getattr(params, name))
    if name in ("A", "Omega"):
        return float(getattr(torque, name))
    return float(getattr(slip, name))


@dataclass(frozen=True, kw_only=True)
class ContinuationSettings:
    """Step control and stopping of a branch (all checked on creation).

    Attributes
    ----------
    step
        First step ``h`` in the ``W`` metric (parameter units where the parameter
        dominates), > 0.
    min_step, max_step
        Bounds of ``h``; the branch ends when a step fails at ``min_step``.
    max_points
        Most points on the branch, >= 2.
    tol
        Max-norm of the collocation residual accepted by the corrector, in (0, 1e-6].
    max_newton
        Most corrector iterations per step, in [2, 20].
    max_angle
        Largest angle between successive tangents [rad], in (0, pi/2).
    locate_tol
        The accuracy of a located special point in the parameter (absolute, relative
        to ``1 + |lambda|``), in (0, 1e-6].
    intervals, degree, scheme
        The collocation mesh of a new branch (:func:`swimopt.continuation`):
        ``intervals`` even, in [4, 2000] (the half-period symmetry), ``degree`` in [1, 9],
        ``scheme`` ``"legendre"`` or ``"radau"``. A switched branch keeps its branch's.
    detect_points
        Locate LP, BP, PD and NS points along the branch.
    checkpoint_every
        Points between checkpoints of the branch (with a store), >= 1.
    """

    step: float = 0.02
    min_step: float = 1e-7
    max_step: float = 0.05
    max_points: int = 300
    tol: float = 1e-11
    max_newton: int = 8
    max_angle: float = 0.2
    locate_tol: float = 1e-11
    intervals: int = 40
    degree: int = 4
    scheme: str = "legendre"
    detect_points: bool = True
    checkpoint_every: int = 25

    def __post_init__(self) -> None:
        check_real("step", self.step, low=0.0, low_open=True)
        check_real("min_step", self.min_step, low=0.0, high=self.step, low_open=True)
        check_real("max_step", self.max_step, low=self.step)
        check_int("max_points", self.max_points, low=2, high=1_000_000)
        check_real("tol", self.tol, low=0.0, high=1e-6, low_open=True)
        check_int("max_newton", self.max_newton, low=2, high=20)
        check_real("max_angle", self.max_angle, low=0.0, high=math.pi / 2, low_open=True)
        check_real("locate_tol", self.locate_tol, low=0.0, high=1e-6, low_open=True)
        N = check_int("intervals", self.intervals, low=4, high=2000)
        if N % 2:
            raise InvalidParameterError("intervals", N, "an even integer (half-period symmetry)")
        check_int("degree", self.degree, low=1, high=9)
        check_choice("scheme", self.scheme, SCHEMES)
        check_bool("detect_points", self.detect_points)
        check_int("checkpoint_every", self.checkpoint_every, low=1)


# --------------------------------------------------------------------------- symmetry
def symmetry_permutation(N: int, d: int) -> tuple[np.ndarray, np.ndarray]:
    """``(index, sign)`` with ``(R w) = sign * w[index]`` the half-period symmetry
    ``(u_x, omega)(t) -> (u_x, -omega)(t + T/2)`` of the unknowns.

    The torque and the slip both change sign over half a period, and (7)-(8) are
    invariant under ``(omega, u_y, tau) -> -(omega, u_y, tau)``: ``R`` maps solutions to
    solutions. A symmetric orbit (``R w = w``) has zero mean turning rate.
    """
    n, block = 2, (d + 1) * 2
    i = np.arange(N * block)
    k, offset = i // block, i % block
    index = ((k + N // 2) % N) * block + offset
    sign = np.where(offset % n == 1, -1.0, 1.0)
    return index, sign


def symmetry_defect(w: np.ndarray, N: int, d: int) -> float:
    """``max |w - R w|``: zero on a symmetric orbit."""
    index, sign = symmetry_permutation(N, d)
    return float(np.max(np.abs(w - sign * w[index])))


# --------------------------------------------------------------------------- numerics
@dataclass
class _Point:
    """One solution on a branch: unknowns, parameter, tangent, and its diagnostics."""

    w: np.ndarray
    lam: float
    t: np.ndarray
    mu: np.ndarray = field(default_factory=lambda: np.zeros(2, complex))
    iterations: int = 0
    step: float = 0.0
    #: ``(sign, log|det|)`` of the bordered matrix ``[g_w g_lambda; (W t)^T]`` (only where
    #: computed: see :meth:`_Solver.point`)
    det: tuple[float, float] = (1.0, 0.0)

    @property
    def layout(self) -> ParameterLayout:
        """The named blocks of ``y`` and ``t``: the orbit's ``w``, then ``lam``."""
        return branch_layout(self.w.size)

    @property
    def y(self) -> np.ndarray:
        return self.layout.pack(w=self.w, lam=self.lam)

    @property
    def t_lam(self) -> float:
        """The tangent's component along the parameter (zero at a fold: the test LP)."""
        return float(self.layout.unpack(self.t).lam)


def branch_layout(n: int) -> ParameterLayout:
    """The unknowns of a branch point (and of its tangent): the orbit's ``n`` collocation
    unknowns ``w``, then the continuation parameter ``lam``."""
    return _branch_layout(n)


@lru_cache(maxsize=16)
def _branch_layout(n: int) -> ParameterLayout:
    return ParameterLayout((("w", n), ("lam", 1)))


class _Solver:
    """The bordered Newton machinery of one :class:`ContinuationProblem`."""

    def __init__(
        self,
        problem: ContinuationProblem,
        settings: ContinuationSettings,
        symmetric: bool = False,
        fixed: dict | None = None,
    ) -> None:
        self.problem, self.settings = problem, settings
        self.fixed = dict(fixed or {})
        N, d = problem.intervals, problem.degree
        self.F = continuation_function(N, d, problem.scheme, problem.periods)
        self.system = _system(N, d, False, problem.scheme, False, problem.periods)
        sparsity = self.F.sparsity_out(1)
        self._ccs = tuple(np.asarray(v) for v in sparsity.get_ccs())
        self.n = problem.size
        #: a branch point's unknowns ``y`` (and a tangent): the orbit's ``w``, then the
        #: continuation parameter ``lam``
        self.y_layout = branch_layout(self.n)
        colind, row = self._ccs
        self._border = _bordered_pattern(colind, row, self.n)
        _, _, rows, indptr = self._border
        self._bordered_matrix = sp.csc_matrix(
            (np.ones(rows.size), rows, indptr), shape=(self.n + 1, self.n + 1)
        )
        # CasADi's buffer interface evaluates straight into these numpy arrays (the
        # list conversion of DM outputs cost more than the evaluation itself)
        self._io = [
            np.zeros(self.n),
            np.zeros(len(_LAYOUT_FIELDS)),
            np.zeros(len(_LAYOUT_FIELDS)),
            np.zeros(self.n),
            np.zeros(sparsity.nnz()),
            np.zeros(self.n),
        ]
        self._buffer, self._trigger = self.F.buffer()
        self._gather = _interval_gather(colind, row, N, d)
        self.last_jw: np.ndarray | None = None  # g_w's nonzeros at the corrector's end
        # (the stubs list a size argument the Python binding does not take: it reads the
        # buffer's own size)
        for i, arr in enumerate(self._io[:3]):
            self._buffer.set_arg(i, memoryview(arr))  # type: ignore[call-arg, arg-type]
        for i, arr in enumerate(self._io[3:]):
            self._buffer.set_res(i, memoryview(arr))  # type: ignore[call-arg, arg-type]
        self.weights = np.append(np.full(self.n, 1.0 / (N * (d + 1))), 1.0)
        self.symmetric = symmetric
        self.last_lu = None  # the corrector's last factorization (for the tangent)
        self._sym = symmetry_permutation(N, d)

    def split(self, y: np.ndarray) -> tuple[np.ndarray, float]:
        """``(w, lam)`` of a branch vector ``y`` (``w`` a view: writing it writes ``y``)."""
        parts = self.y_layout.unpack(y)
        return parts.w, float(parts.lam)

    def join(self, w: np.ndarray, lam: float) -> np.ndarray:
        """The branch vector ``y`` of ``(w, lam)``."""
        return self.y_layout.pack(w=w, lam=lam)

    def project(self, w: np.ndarray) -> np.ndarray:
        """The symmetric part of ``w`` on a symmetric branch (no-op otherwise): keeps
        Newton on the symmetric branch through a symmetry-breaking branch point."""
        if not self.symmetric:
            return w
        index, sign = self._sym
        return 0.5 * (w + sign * w[index])

    def evaluate(self, w: np.ndarray, lam: float):
        """``(g, nonzeros of g_w, g_lambda)`` at a point."""
        name = self.problem.parameter
        p, dp = self.problem._vector(self.fixed | {name: lam}, name)
        w_in, p_in, dp_in, g, jw, gl = self._io
        w_in[:], p_in[:], dp_in[:] = w, p, dp
        self._trigger()
        return g.copy(), jw.copy(), gl.copy()

    def jacobian(self, jw: np.ndarray) -> sp.csc_matrix:
        """``g_w`` as a sparse matrix from its nonzeros."""
        colind, row = self._ccs
        return sp.csc_matrix((jw, row, colind), shape=(self.n, self.n))

    def bordered(self, jw: np.ndarray, gl: np.ndarray, t: np.ndarray):
        """The LU of ``[g_w g_lambda; (W t)^T]``, assembled on its fixed pattern."""
        jw_pos, bottom_pos, _, _ = self._border
        n = self.n
        data = self._bordered_matrix.data  # the pattern is fixed: refill the values only
        data[jw_pos] = jw
        wt = self.weights * t
        data[bottom_pos] = wt[:n]
        data[-(n + 1) : -1] = gl
        data[-1] = wt[n]
        return spla.splu(self._bordered_matrix)

    def tangent(self, w: np.ndarray, lam: float, t_prev: np.ndarray, lu=None) -> np.ndarray:
        """The unit tangent at a point, oriented by ``t_prev``; ``lu`` (the corrector's last
        factorization, bordered by ``t_prev`` at the last iterate, an O(last Newton step)
        away) saves a Jacobian and a factorization."""
        if lu is None:
            _, jw, gl = self.evaluate(w, lam)
            lu = self.bordered(jw, gl, t_prev)
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        t = lu.solve(rhs)
        t_w, t_lam = self.split(t)
        t = self.join(self.project(t_w), t_lam)
        return t / self.norm(t)

    def bordered_det(self, w: np.ndarray, lam: float, t: np.ndarray) -> tuple[float, float]:
        """``(sign, log|det|)`` of the bordered matrix ``[g_w g_lambda; (W t)^T]``: its sign
        changes at a branch point (two branches cross, the matrix is singular) and not at
        a fold (it is regular)."""
        _, jw, gl = self.evaluate(w, lam)
        return _lu_det(self.bordered(jw, gl, t))

    def norm(self, v: np.ndarray) -> float:
        return float(np.sqrt(np.sum(self.weights * v * v)))

    def correct(
        self, y_pred: np.ndarray, t: np.ndarray, strict: bool = True
    ) -> tuple[np.ndarray, int, str]:
        """Newton on ``g = 0``, ``(W t)^T (y - y_pred) = 0``; ``(y, iterations, status)``.

        ``strict=False`` (locating a special point inside a bracket, where the bordered
        matrix may be nearly singular) drops the contraction test and allows twice the
        iterations."""
        s = self.settings
        y = y_pred.copy()
        w_view, _ = self.split(y)
        w_view[:] = self.project(w_view)
        previous = math.inf
        max_newton = s.max_newton if strict else 2 * s.max_newton
        for it in range(1, max_newton + 1):
            try:
                g, jw, gl = self.evaluate(*self.split(y))
            except InvalidParameterError:
                return y, it, "parameter left its valid range"
            res = float(np.max(np.abs(g)))
            if not np.isfinite(res):
                return y, it, "diverged"
            if res <= s.tol and it > 1:
                self.last_jw = jw
                return y, it - 1, "converged"
            rhs = np.append(g, float(np.sum(self.weights * t * (y - y_pred))))
            try:
                lu = self.bordered(jw, gl, t)
                dy = lu.solve(rhs)
            except RuntimeError:
                return y, it, "singular bordered Jacobian"
            self.last_lu = lu
            size = self.norm(dy)
            if strict and size > 0.5 * previous and previous > 1e-9:
                return y, it, "Newton not contracting"
            previous = size
            y = y - dy
            w_view, _ = self.split(y)
            w_view[:] = self.project(w_view)
        g, _, _ = self.evaluate(*self.split(y))
        if float(np.max(np.abs(g))) <= s.tol:
            return y, max_newton, "converged"
        return y, max_newton, "max Newton iterations"

    def multipliers(self, w: np.ndarray, lam: float, jw: np.ndarray | None = None):
        """The Floquet multipliers at a point, from ``g_w`` (its nonzeros ``jw`` if known):
        its interval blocks are the collocation's ``G_X, G_Z`` and (negated) ``E_X, E_Z``,
        whose transition matrices multiply to the monodromy (as in
        :func:`~swimopt.periodic.collocation.transition_matrices`)."""
        if jw is None:
            jw = self.evaluate(w, lam)[1]
        index, present = self._gather
        blocks = np.where(present, jw[index], 0.0)  # (N, d n + n, n + d n)
        n, dn = 2, 2 * self.problem.degree
        Gx, Gz = blocks[:, :dn, :n], blocks[:, :dn, n:]
        Ex, Ez = -blocks[:, dn:, :n], -blocks[:, dn:, n:]
        Phi = Ex + Ez @ -np.linalg.solve(Gz, Gx)
        M = np.eye(2)
        for P in Phi:
            M = P @ M
        return floquet_multipliers(M)

    def point(
        self,
        y: np.ndarray,
        t: np.ndarray,
        iterations: int = 0,
        step: float = 0.0,
        with_det: bool = False,
        jw: np.ndarray | None = None,
    ):
        """The point with its multipliers (and, ``with_det``, its bordered determinant;
        otherwise computed only where :func:`~swimopt.periodic.bifurcation.detect` needs
        it)."""
        w, lam = self.split(y)
        w = w.copy()
        det = (1.0, 0.0)
        if with_det:
            try:
                det = self.bordered_det(w, lam, t)
            except RuntimeError:  # exactly singular: a branch point itself
                det = (0.0, 0.0)
        return _Point(w, lam, t, self.multipliers(w, lam, jw), iterations, step, det)


def _interval_gather(colind: np.ndarray, row: np.ndarray, N: int, d: int):
    """``(index, present)``: where each entry of interval ``k``'s Jacobian block (rows: its
    ``d n`` collocation and ``n`` continuity equations; columns: ``X_k, Z_k``) sits among
    ``g_w``'s nonzeros, and whether it is a structural nonzero at all."""
    n = 2
    size = (d + 1) * n
    col = np.repeat(np.arange(colind.size - 1), np.diff(colind))
    k_row, r_local = row // size, row % size
    k_col, c_local = col // size, col % size
    mine = k_row == k_col  # the interval's own block (not the periodic corner)
    index = np.zeros((N, size, size), dtype=int)
    present = np.zeros((N, size, size), dtype=bool)
    nz = np.nonzero(mine)[0]
    index[k_row[nz], r_local[nz], c_local[nz]] = nz
    present[k_row[nz], r_local[nz], c_local[nz]] = True
    return index, present


def _bordered_pattern(colind: np.ndarray, row: np.ndarray, n: int):
    """Where ``g_w``'s nonzeros, the bottom row and the last column sit in the CSC arrays
    of the bordered matrix: ``(jw_pos, bottom_pos, rows, indptr)``."""
    counts = np.diff(colind)
    indptr = np.concatenate([[0], np.cumsum(counts + 1), [0]])
    indptr[-1] = indptr[-2] + n + 1
    col_of = np.repeat(np.arange(n), counts)
    jw_pos = np.arange(row.size) + col_of  # each earlier column gained one bottom entry
    bottom_pos = indptr[1 : n + 1] - 1
    rows = np.empty(indptr[-1], dtype=row.dtype)
    rows[jw_pos] = row
    rows[bottom_pos] = n
    rows[indptr[n] :] = np.arange(n + 1)
    return jw_pos, bottom_pos, rows, indptr


def _lu_det(lu) -> tuple[float, float]:
    diag = lu.U.diagonal()
    sign = _parity(lu.perm_r) * _parity(lu.perm_c) * float(np.prod(np.sign(diag)))
    return sign, float(np.sum(np.log(np.abs(diag))))


def _parity(perm: np.ndarray) -> float:
    """The sign of a permutation (+1 even, -1 odd): ``(-1)^(n - cycles)``. Each index is
    labelled by the smallest index of its cycle by pointer doubling (``log2 n`` vector
    steps); the cycles are the indices that are their own label."""
    q = np.asarray(perm)
    n = q.size
    label = np.arange(n)
    for _ in range(max(1, int(n).bit_length())):
        label = np.minimum(label, label[q])
        q = q[q]
    cycles = int(np.count_nonzero(label == np.arange(n)))
    return -1.0 if (n - cycles) % 2 else 1.0


def start_orbit(problem: ContinuationProblem, start: PeriodicOrbit | None, tol: float):
    """The first orbit of a branch (``offset = 0``): ``start`` re-solved on the branch's
    mesh (or from harmonic balance). Raises ConvergenceError when it cannot be solved."""
    params, torque, slip = problem.at()
    guess = start
    if start is not None:
        require("start", start, PeriodicOrbit)
        if start.heading:
            raise InvalidParameterError("start", "heading=True orbit", "a velocity-system orbit")
    return periodic_orbit(
        params,
        torque,
        slip=slip,
        intervals=problem.intervals,
        degree=problem.degree,
        scheme=problem.scheme,
        guess=guess,
        tol=max(tol, 1e-12),
        accuracy="warn",
    )


# --------------------------------------------------------------------------- gait
def gait_motion(w: np.ndarray, problem: ContinuationProblem, lam: float) -> dict[str, float]:
    """The rigid motion per period of the orbit with unknowns ``w`` at parameter ``lam``.

    Over one period the body turns by ``dtheta = mean(omega) T`` and its contact point
    moves by the chord ``z = int e^{i theta} (u_x + i (u_y + b omega)) dt`` (``theta(0) =
    0``; the collocation's own quadrature): repeated, this is a circle of radius
    ``R = |z| / (2 |sin(dtheta / 2)|)`` swept at ``mean_speed = R dtheta / T`` (sign:
    forward along the mean heading), or a straight line (``R = inf``) when
    ``dtheta = 0``.

    The pose is that of the contact point P (eqs. (9)-(10)); every body point moves on
    a circle about the same centre. ``alignment = cos`` of the angle between the chord
    and the mean heading: about 1 for a gait swimming forward, about 0 for one whose
    contact point moves sideways (then the sign of ``mean_speed`` carries no meaning).

    Returns ``u_c`` [length/time], ``turning_rate`` ``dtheta / T`` [rad/time],
    ``mean_speed`` [length/time], ``radius`` [length], ``alignment``, ``period``
    [time], ``norm`` (RMS of ``(u_x, omega)`` over a period).
    """
    params, torque, slip = problem.at(**{problem.parameter: lam})
    N, d = problem.intervals, problem.degree
    _, Zi, _ = unknown_index(N, d, 2, False)
    Z = w[Zi]  # (N, d, 2)
    a, b = _tableau(problem.scheme, d)
    T = torque.period * problem.periods  # the orbit's period
    h = T / N
    u, om = Z[:, :, 0], Z[:, :, 1]
    theta_mesh = np.concatenate([[0.0], np.cumsum(h * (om @ b))])
    theta = theta_mesh[:-1, None] + h * (om @ a.T)
    tau = collocation_mesh(problem.scheme, d).tau[1:]
    t = (np.arange(N)[:, None] + tau[None, :]) * h
    v = slip.u_y(t, torque.Omega) + params.b * om
    z = complex(np.sum((np.exp(1j * theta) * (u + 1j * v)) @ b) * h)
    dtheta = float(theta_mesh[-1])
    theta_bar = float(np.sum(theta @ b) / N)
    along = (z * np.exp(-1j * (theta_bar))).real
    alignment = along / abs(z) if abs(z) > 0 else 1.0
    forward = 1.0 if along >= 0 else -1.0
    if abs(dtheta) < 1e-13:
        radius, speed = math.inf, abs(z) / T
    else:
        radius = abs(z) / (2.0 * abs(math.sin(dtheta / 2.0)))
        speed = radius * abs(dtheta) / T
    return {
        "period": T,
        "u_c": float(np.sum(u @ b) / N),
        "turning_rate": dtheta / T,
        "mean_speed": forward * speed,
        "radius": radius,
        "alignment": float(alignment),
        "norm": float(np.sqrt(np.sum((u**2 + om**2) @ b) / N)),
    }


# --------------------------------------------------------------------------- stepping
def step_along(solver: _Solver, current: _Point, h: float):
    """One predictor-corrector step of size ``h`` from ``current``, with the error
    control of the module docstring. Returns ``(point or None, status)``."""
    s = solver.settings
    y_pred = current.y + h * current.t
    solver.last_lu = solver.last_jw = None
    y, iters, status = solver.correct(y_pred, current.t)
    if status != "converged":
        return None, status
    try:
        t = solver.tangent(*solver.split(y), current.t, solver.last_lu)
    except (RuntimeError, InvalidParameterError):
        return None, "singular bordered Jacobian"
    cos = float(np.sum(solver.weights * t * current.t))
    if cos < 0:  # the bordered solve keeps the orientation; guard anyway
        t = -t
        cos = -cos
    angle = math.acos(min(1.0, cos))
    if angle > s.max_angle:
        return None, f"tangent angle {angle:.3g} rad above {s.max_angle:g}"
    return solver.point(y, t, iters, h, jw=solver.last_jw), "accepted"


def next_step(h: float, point: _Point, angle_ok: bool, settings: ContinuationSettings) -> float:
    """The adaptation of the module docstring: grow on easy steps, shrink on hard ones."""
    if point.iterations <= 3 and angle_ok:
        h *= 1.5
    elif point.iterations > 5:
        h *= 0.7
    return float(min(settings.max_step, max(settings.min_step, h)))


def run_branch(
    solver: _Solver,
    first: _Point,
    h: float,
    bounds: tuple[float, float],
    *,
    on_point,
    progress: bool = False,
    max_points: int | None = None,
) -> str:
    """Step from ``first`` until a bound, ``max_points`` or a failed minimum step;
    ``on_point(previous, point)`` is called for every accepted point (detection,
    recording, checkpoints) and ends the branch by returning a status. Returns the
    branch's end status."""
    s = solver.settings
    total = max_points or s.max_points
    current, count = first, 1
    bar = tqdm(
        total=total, disable=not progress, desc=f"branch in {solver.problem.parameter}", leave=False
    )
    bar.update(1)
    try:
        while count < total:
            point, status = step_along(solver, current, h)
            if point is None:
                h *= 0.5
                if h < s.min_step:
                    return f"step below min_step after: {status}"
                continue
            if not bounds[0] <= point.lam <= bounds[1]:
                # shorten the step to end (just inside) on the bound, then stop there
                edge = bounds[0] if point.lam < bounds[0] else bounds[1]
                gap = edge - current.lam
                if abs(gap) <= 1e-9 * (1.0 + abs(edge)):
                    return f"reached the bound of {solver.problem.parameter} in {list(bounds)}"
                h *= (1.0 - 1e-10) * gap / (point.lam - current.lam)
                continue
            cos = float(np.sum(solver.weights * point.t * current.t))
            h = next_step(h, point, math.acos(min(1.0, cos)) < 0.5 * s.max_angle, s)
            stop = on_point(current, point)
            current, count = point, count + 1
            bar.update(1)
            if stop:
                return str(stop)
        return "max_points reached"
    finally:
        bar.close()


def biased_start(solver: _Solver, w: np.ndarray) -> np.ndarray:
    """The unknowns at the problem's ``offset`` from those at ``offset = 0``: Newton in
    the unknowns, the offset raised in steps halved on failure."""
    problem, target = solver.problem, solver.problem.offset
    own = problem.parameter == "offset"  # then the offset is the solver's lambda itself
    done, step = 0.0, target
    while done != target:
        if not own:
            solver.fixed["offset"] = done + step
        trial = _newton_fixed(solver, w, done + step if own else problem.value)
        if trial is None:
            step *= 0.5
            if abs(step) < 1e-6 * abs(target):
                raise ConvergenceError(
                    f"the start orbit at offset {target:g}",
                    status="Newton failed",
                    hint="a smaller offset, or start the branch in the offset itself",
                )
            continue
        w, done = trial, done + step
        step = target - done
    solver.fixed.pop("offset", None)
    return w


def _newton_fixed(solver: _Solver, w: np.ndarray, lam: float) -> np.ndarray | None:
    for _ in range(15):
        g, jw, _ = solver.evaluate(w, lam)
        res = float(np.max(np.abs(g)))
        if not np.isfinite(res):
            return None
        if res <= solver.settings.tol:
            return w
        try:
            w = w - spla.splu(solver.jacobian(jw)).solve(g)
        except RuntimeError:
            return None
    return None


def initial_point(solver: _Solver, w: np.ndarray, direction: int) -> _Point:
    """The branch's first point with the tangent pointing to ``direction`` in lambda."""
    lam = solver.problem.value
    guess = solver.join(np.zeros(solver.n), float(direction))  # along lambda
    _, jw, gl = solver.evaluate(w, lam)
    rhs = solver.join(np.zeros(solver.n), 1.0)  # the border row: t_lam ... = 1
    try:
        t = solver.bordered(jw, gl, guess).solve(rhs)
    except RuntimeError as exc:
        raise ConvergenceError(
            "the start of the branch is singular in the parameter direction",
            status="singular bordered Jacobian",
            hint="start at a regular point (not exactly at a fold)",
        ) from exc
    t = t / solver.norm(t)
    if solver.split(t)[1] * direction < 0:
        t = -t
    return solver.point(solver.join(w, lam), t, with_det=True)


def wall_clock() -> float:
    return time.perf_counter()


def check_bounds(bounds, value: float, name: str = "bounds") -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in bounds)
    except (TypeError, ValueError):
        raise InvalidParameterError(name, bounds, "a pair (low, high) of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InvalidParameterError(name, bounds, "finite low < high")
    if not lo <= value <= hi:
        raise InvalidParameterError(name, bounds, f"an interval containing the start {value:g}")
    return lo, hi


def check_direction(direction: object) -> int:
    if direction not in (1, -1) or isinstance(direction, bool):
        raise InvalidParameterError("direction", direction, "+1 or -1")
    return 1 if direction == 1 else -1
