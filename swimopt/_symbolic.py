"""The one CasADi boundary: the named parameter layout, the symbolic sleigh, the NLP solvers.

Everything that hands numbers to a CasADi Function agrees here on where each number sits:

* :class:`ParameterLayout` packs named values into a vector and unpacks a vector (numeric
  or symbolic) into named fields, so no solver indexes a parameter vector by position.
  :data:`SLEIGH` is the one layout of the sleigh's model parameters and its forcing,
  ``(m, b, c, alpha, A_y, B_y, A, Omega, offset)``: the torque is ``A cos(Omega t) +
  offset`` and the slip (12) ``A_y sin(Omega t) + B_y cos(Omega t)``. Solvers that need
  more parameters (a reference speed, an MPC's history) extend it.
* :func:`sleigh_functions` builds, once per process, the CasADi Functions of eqs.
  (7)-(11), written once in :func:`velocity_rhs` and :func:`pose_rhs`.
* :func:`nlp_solver` is the single constructor of NLP solvers: it owns IPOPT's quiet
  defaults and tolerances, and the failure policy: :class:`SolveStatus` classifies a
  solver's return status (one success set) and carries the user-facing message, and
  :meth:`NLPSolution.require` raises :class:`~swimopt.errors.ConvergenceError` with the
  status and a hint.

This module imports nothing of swimopt above the ground (errors and validation), so
the sleigh, the periodic solvers and the controllers all build on it.
"""

from __future__ import annotations

import atexit
import contextlib
import enum
import os
import shutil
import tempfile
import threading
from collections.abc import Callable, Iterator, KeysView
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from .errors import ConvergenceError, InvalidParameterError

__all__ = [
    "GAIT_PARAMETERS",
    "OPTIMAL_PHYSICAL",
    "SLEIGH",
    "TURN",
    "NLPSolution",
    "NLPSolver",
    "ParameterFields",
    "ParameterLayout",
    "SleighFunctions",
    "SolveStatus",
    "balance_inputs",
    "evaluate",
    "nlp_solver",
    "pose_rhs",
    "sleigh_functions",
    "sleigh_parameters",
    "slip_velocity",
    "torque_expression",
    "turn_decisions",
    "velocity_rhs",
]


# --------------------------------------------------------------------------- layouts
class ParameterFields:
    """Named read-only view of a parameter vector (numbers or CasADi symbols).

    Scalar fields are single elements, vector fields slices; read them as attributes
    (``q.Omega``) or items (``q["Omega"]``).
    """

    __slots__ = ("_values",)

    def __init__(self, values: dict[str, Any]) -> None:
        object.__setattr__(self, "_values", dict(values))

    def __getattr__(self, name: str) -> Any:
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"no parameter field {name!r}") from None

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("ParameterFields are read-only (use replace)")

    def replace(self, **changes: Any) -> ParameterFields:
        """A copy with some fields replaced (e.g. a decision variable for a parameter)."""
        unknown = set(changes) - set(self._values)
        if unknown:
            raise InvalidParameterError("fields", sorted(unknown), f"among {list(self._values)}")
        return ParameterFields(self._values | changes)

    def keys(self) -> KeysView[str]:
        return self._values.keys()


@dataclass(frozen=True)
class ParameterLayout:
    """Where each named parameter sits in a flat vector.

    Parameters
    ----------
    fields
        ``((name, size), ...)`` in vector order; sizes >= 1.

    Examples
    --------
    >>> L = ParameterLayout.scalars("m", "Omega")
    >>> L.pack(m=1.0, Omega=2.0)
    array([1., 2.])
    >>> L.unpack([1.0, 2.0]).Omega
    2.0
    """

    fields: tuple[tuple[str, int], ...]

    def __post_init__(self) -> None:
        names = [n for n, _ in self.fields]
        if len(set(names)) != len(names):
            raise InvalidParameterError("fields", names, "distinct names")
        for name, size in self.fields:
            if not (isinstance(size, int) and size >= 1):
                raise InvalidParameterError(f"fields[{name}]", size, "an integer size >= 1")

    @classmethod
    def scalars(cls, *names: str) -> ParameterLayout:
        """A layout of scalar fields."""
        return cls(tuple((n, 1) for n in names))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.fields)

    @property
    def size(self) -> int:
        return sum(s for _, s in self.fields)

    def offsets(self) -> dict[str, tuple[int, int]]:
        """``name -> (start, stop)`` in the vector."""
        out, i = {}, 0
        for name, size in self.fields:
            out[name] = (i, i + size)
            i += size
        return out

    def position(self, name: str) -> int:
        """The index of the scalar field ``name`` in the vector (for hot loops that set one
        entry of a packed vector in place, rather than re-packing it)."""
        start, stop = self.offsets().get(name, (None, None))
        if start is None or stop != start + 1:
            scalars = [n for n, size in self.fields if size == 1]
            raise InvalidParameterError("name", name, f"a scalar field of {scalars}")
        return start

    def extend(self, *fields: tuple[str, int]) -> ParameterLayout:
        """This layout followed by more fields."""
        return ParameterLayout(self.fields + tuple(fields))

    def without(self, *names: str) -> ParameterLayout:
        """This layout without some fields (e.g. one that is a decision variable)."""
        missing = set(names) - set(self.names)
        if missing:
            raise InvalidParameterError("names", sorted(missing), f"among {list(self.names)}")
        return ParameterLayout(tuple(f for f in self.fields if f[0] not in names))

    def pack(self, **named: Any) -> np.ndarray:
        """The vector of the named values; every field must be given, no other."""
        unknown = set(named) - set(self.names)
        if unknown:
            raise InvalidParameterError(
                "parameters", sorted(unknown), f"names among {list(self.names)}"
            )
        missing = [n for n in self.names if n not in named]
        if missing:
            raise InvalidParameterError("parameters", missing, "given (every field of the layout)")
        parts = []
        for name, size in self.fields:
            v = np.asarray(named[name], dtype=float).ravel()
            if v.size != size:
                raise InvalidParameterError(name, f"{v.size} values", f"{size} values")
            parts.append(v)
        return np.concatenate(parts)

    def unpack(self, vector: Any) -> ParameterFields:
        """Named fields of ``vector`` (numpy, list, or a CasADi SX/MX/DM column)."""
        if isinstance(vector, list | tuple):
            vector = np.asarray(vector, dtype=float)
        n = vector.shape[0] if isinstance(vector, np.ndarray) else vector.size1()
        if n != self.size:
            raise InvalidParameterError("vector", f"{n} entries", f"{self.size} ({self.names})")
        out = {}
        for name, (a, b) in self.offsets().items():
            out[name] = vector[a] if b == a + 1 else vector[a:b]
        return ParameterFields(out)

    def symbol(self, name: str = "p", kind: type[ca.SX] | type[ca.MX] = ca.SX) -> Any:
        """A symbolic column of this layout's size (``ca.SX`` or ``ca.MX``)."""
        return kind.sym(name, self.size)

    def slice(self, name: str) -> slice:
        """The ``slice`` of field ``name`` in the vector."""
        start, stop = self.offsets()[name]
        return slice(start, stop)

    def indices(self, name: str) -> np.ndarray:
        """The positions of field ``name`` in the vector (an int array; for index arrays
        of a decision vector's blocks)."""
        start, stop = self.offsets()[name]
        return np.arange(start, stop)


#: the sleigh's model parameters and its forcing: the torque ``A cos(Omega t) + offset``
#: and the slip (12) at ``Omega``
SLEIGH = ParameterLayout.scalars("m", "b", "c", "alpha", "A_y", "B_y", "A", "Omega", "offset")

# -- the layouts of swimopt.optimal's gait NLP (issue 20 item 4) ---------------------------
#: the physical block of the optimal-control NLPs: the sleigh (7)-(11) and its slip (12)
OPTIMAL_PHYSICAL = ParameterLayout.scalars("m", "b", "c", "alpha", "A_y", "B_y")
#: the gait NLP's parameter vector: the physical block, then the problem's numbers (the
#: period ``T``, the torque limit, the mean-speed target ``v_ref``, the mean turning rate,
#: the rotor's inertia and speed bound, the smoothing of ``max(P, 0)``, the margin's radius)
GAIT_PARAMETERS = OPTIMAL_PHYSICAL.extend(
    *ParameterLayout.scalars(
        "T", "tau_max", "v_ref", "turn_rate", "I_r", "rotor_speed_max", "eps_lost", "rho"
    ).fields
)


def physical_fields(params: Any, slip: Any) -> dict[str, float]:
    """``m, b, c, alpha`` of a sleigh and ``A_y, B_y`` of a slip, by name: the leading block
    of every parameter layout that extends :data:`SLEIGH`'s physical fields (``pack(**...)``)."""
    return {
        "m": params.m,
        "b": params.b,
        "c": params.c,
        "alpha": params.alpha,
        "A_y": slip.A_y,
        "B_y": slip.B_y,
    }


def sleigh_parameters(
    params: Any, slip: Any, *, A: float = 0.0, Omega: float, offset: float = 0.0
) -> np.ndarray:
    """The :data:`SLEIGH` vector of a sleigh (anything with ``m, b, c, alpha``), a slip
    (``A_y, B_y``) and the torque ``A cos(Omega t) + offset``."""
    return SLEIGH.pack(**physical_fields(params, slip), A=A, Omega=Omega, offset=offset)


def torque_expression(t: Any, q: ParameterFields) -> Any:
    """``A cos(Omega t) + offset`` of :data:`SLEIGH` fields (symbolic)."""
    return q.A * ca.cos(q.Omega * t) + q.offset


def balance_inputs(q: ParameterFields, *, A: Any = None) -> tuple[Any, Any]:
    """The inputs ``x = (m b, m, c, alpha)`` and ``f = (A, Omega, A_y, B_y)`` of the
    harmonic-balance Functions (:mod:`swimopt.periodic.balance`) from :data:`SLEIGH`
    fields (symbolic); ``A`` replaces the amplitude when it is a decision variable."""
    amplitude = q.A if A is None else A
    x = ca.vertcat(q.m * q.b, q.m, q.c, q.alpha)
    f = ca.vertcat(amplitude, q.Omega, q.A_y, q.B_y)
    return x, f


# --------------------------------------------------------------------------- the sleigh
#: a number, a numpy array or a CasADi symbol: the model's formulas are written once for
#: all three (their operators are not typed as one family: Any)
Expr = Any


def velocity_rhs(
    u_x: Expr,
    omega: Expr,
    tau: Expr,
    u_y: Expr,
    du_y: Expr,
    *,
    m: Expr,
    b: Expr,
    c: Expr,
    alpha: Expr,
) -> tuple[Expr, Expr]:
    """Eqs. (7)-(8): the velocity dynamics. Works on CasADi symbols and on numbers.

    * (7)  ``du_x/dt   = b omega^2 + omega u_y - (c/m) u_x``
    * (8)  ``domega/dt = (tau - m b omega u_x - m b du_y/dt) / alpha``
    """
    du_x = b * omega**2 + omega * u_y - (c / m) * u_x
    domega = (tau - m * b * omega * u_x - m * b * du_y) / alpha
    return du_x, domega


def slip_velocity(
    A_y: Expr, B_y: Expr, sin_wt: Expr, cos_wt: Expr, rate: Expr
) -> tuple[Expr, Expr]:
    """Eq. (12): the slip ``u_y = A_y sin(wt) + B_y cos(wt)`` and its time derivative
    ``du_y/dt = rate (A_y cos(wt) - B_y sin(wt))``, ``rate = d(wt)/dt`` (the frequency).

    The one place of the formula: the callers pass ``sin(wt)`` and ``cos(wt)`` of their own
    backend (numpy, math, CasADi), so it works on numbers, arrays and symbols alike and a
    caller that also needs ``cos(wt)`` for the torque computes it once.
    """
    return A_y * sin_wt + B_y * cos_wt, rate * (A_y * cos_wt - B_y * sin_wt)


def pose_rhs(
    u_x: Expr,
    omega: Expr,
    theta: Expr,
    u_y: Expr,
    *,
    b: Expr,
    cos: Callable[[Expr], Expr] = np.cos,
    sin: Callable[[Expr], Expr] = np.sin,
) -> tuple[Expr, Expr, Expr]:
    """Eqs. (9)-(11): the motion of the centre of mass in the plane."""
    transverse = u_y + b * omega
    return (
        u_x * cos(theta) - transverse * sin(theta),
        u_x * sin(theta) + transverse * cos(theta),
        omega,
    )


@dataclass(frozen=True)
class SleighFunctions:
    """The CasADi Functions of the sleigh model (built once, see :func:`sleigh_functions`).

    ``p`` is in the :data:`SLEIGH` layout throughout.

    Attributes
    ----------
    velocity
        ``(t, v[2], tau, p) -> dv[2]``: eqs. (7)-(8) with the harmonic slip (12); the
        torque ``tau`` is an input (``A`` and ``offset`` of ``p`` are not used).
    full
        ``(t, s[5], tau, p) -> ds[5]``: eqs. (7)-(11), ``tau`` an input.
    forced
        ``(t, s[5], p) -> ds[5]`` with the torque ``A cos(Omega t) + offset`` of ``p``.
        This is what the simulator integrates.
    """

    velocity: ca.Function
    full: ca.Function
    forced: ca.Function
    layout: ParameterLayout = SLEIGH


@lru_cache(maxsize=1)
def sleigh_functions() -> SleighFunctions:
    """Build (once per process) the CasADi Functions of eqs. (7)-(11)."""
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", 5)
    tau = ca.SX.sym("tau")
    p = ca.vertcat(*(ca.SX.sym(n) for n in SLEIGH.names))
    q = SLEIGH.unpack(p)
    wt = q.Omega * t
    u_y, du_y = slip_velocity(q.A_y, q.B_y, ca.sin(wt), ca.cos(wt), q.Omega)  # eq. (12)
    du_x, domega = velocity_rhs(s[0], s[1], tau, u_y, du_y, m=q.m, b=q.b, c=q.c, alpha=q.alpha)
    dx, dy, dtheta = pose_rhs(s[0], s[1], s[4], u_y, b=q.b, cos=ca.cos, sin=ca.sin)
    ds = ca.vertcat(du_x, domega, dx, dy, dtheta)
    # velocity depends only on s[0:2]; build it on its own symbols for clean inputs
    v = ca.SX.sym("v", 2)
    velocity = ca.Function(
        "sleigh_velocity",
        [t, v, tau, p],
        [ca.substitute(ca.vertcat(du_x, domega), s[:2], v)],
        ["t", "v", "tau", "p"],
        ["dv"],
    )
    full = ca.Function("sleigh_full", [t, s, tau, p], [ds], ["t", "s", "tau", "p"], ["ds"])
    forced = ca.Function(
        "sleigh_forced",
        [t, s, p],
        [ca.substitute(ds, tau, torque_expression(t, q))],
        ["t", "s", "p"],
        ["ds"],
    )
    return SleighFunctions(velocity=velocity, full=full, forced=forced)


# --------------------------------------------------------------------------- NLP solvers
class SolveStatus(enum.Enum):
    """The outcome of an NLP solve, with the message a user reads.

    ``value`` is ``(solver return statuses, message, success)``; the success set is
    written here once.
    """

    SUCCEEDED = (("Solve_Succeeded", "SOLVER_RET_SUCCESS", "success"), "solved", True)
    ACCEPTABLE = (("Solved_To_Acceptable_Level",), "solved to the acceptable level", True)
    MAX_ITERATIONS = (
        ("Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded"),
        "the iteration or time limit was reached before convergence",
        False,
    )
    INFEASIBLE = (
        ("Infeasible_Problem_Detected",),
        "the solver found the constraints locally infeasible",
        False,
    )
    RESTORATION_FAILED = (
        ("Restoration_Failed",),
        "the restoration phase failed (the constraints could not be met from here)",
        False,
    )
    STEP_TOO_SMALL = (
        ("Search_Direction_Becomes_Too_Small", "Error_In_Step_Computation"),
        "the steps became too small or could not be computed (ill-conditioned problem)",
        False,
    )
    DIVERGING = (("Diverging_Iterates",), "the iterates diverged", False)
    INVALID_NUMBER = (
        ("Invalid_Number_Detected",),
        "a NaN or infinity appeared in the problem functions",
        False,
    )
    NOT_ENOUGH_FREEDOM = (
        ("Not_Enough_Degrees_Of_Freedom",),
        "more equality constraints than unknowns",
        False,
    )
    FEASIBLE_POINT_FOUND = (
        ("Feasible_Point_Found",),
        "a feasible point was found, not an optimum",
        False,
    )
    UNKNOWN = ((), "the solver stopped with an unrecognized status", False)

    @property
    def message(self) -> str:
        return self.value[1]

    @property
    def success(self) -> bool:
        return self.value[2]

    @classmethod
    def from_return_status(cls, status: str | None) -> SolveStatus:
        """Classify a solver's ``return_status`` string."""
        for member in cls:
            if status in member.value[0]:
                return member
        return cls.UNKNOWN


@dataclass(frozen=True)
class NLPSolution:
    """One NLP solve.

    Attributes
    ----------
    x, lam_x, lam_g
        The primal solution and the multipliers.
    f
        The objective at ``x``.
    status
        The classified :class:`SolveStatus`.
    return_status
        The solver's own status string.
    iterations
        Solver iterations (``-1`` if unreported).
    """

    x: np.ndarray
    f: float
    lam_x: np.ndarray
    lam_g: np.ndarray
    status: SolveStatus
    return_status: str
    iterations: int

    @property
    def ok(self) -> bool:
        """The solver succeeded and ``x`` is finite."""
        return self.status.success and bool(np.all(np.isfinite(self.x)))

    def require(self, what: str, *, hint: str) -> NLPSolution:
        """``self`` if :attr:`ok`, else raise :class:`ConvergenceError` naming ``what``."""
        if self.ok:
            return self
        reason = "non-finite solution" if self.status.success else self.status.message
        raise ConvergenceError(
            f"{what}: {reason}",
            status=self.return_status,
            hint=hint,
            stats={"iterations": self.iterations},
        )


class NLPSolver:
    """A built CasADi NLP solver; call :meth:`solve`. Made by :func:`nlp_solver`."""

    def __init__(self, function: ca.Function, plugin: str) -> None:
        self.function = function
        self.plugin = plugin

    def solve(self, **args: Any) -> NLPSolution:
        """Solve with the nlpsol arguments (``x0, p, lbx, ubx, lbg, ubg, lam_x0, lam_g0``)."""
        sol = self.function(**args)
        try:
            st = self.function.stats()
        except RuntimeError as exc:
            # CasADi 3.8's sqpmethod can fail to report (its stats() raised after
            # convexify_strategy="eigen-clip"): an unknown status, never a success
            st = {"return_status": f"stats unavailable ({str(exc).splitlines()[-1]})"}
        raw = str(st.get("return_status") or "unknown")
        return NLPSolution(
            x=np.asarray(sol["x"]).ravel(),
            f=float(sol["f"]),
            lam_x=np.asarray(sol["lam_x"]).ravel(),
            lam_g=np.asarray(sol["lam_g"]).ravel(),
            status=SolveStatus.from_return_status(raw),
            return_status=raw,
            iterations=int(st.get("iter_count", -1)),
        )


PLUGINS = ("ipopt", "sqpmethod")
#: IPOPT's options in every swimopt solve: quiet, and the square-system accuracy
#: (``show_eval_warnings``: CasADi's "NaN detected" lines on stderr say nothing the
#: solver's status, raised as a ConvergenceError, does not; issue 11's "noise")
IPOPT_DEFAULTS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "show_eval_warnings": False,
    # nothing reads lam_p; computing it printed "Failed to calculate multipliers" after a
    # failed (NaN) solve
    "calc_lam_p": False,
    # nor the Lagrangian's gradient CasADi builds for it (lam_x is IPOPT's own bound
    # multipliers): the largest function of a collocation NLP, 37 % of a built gait NLP's
    # instructions and of the time to load it from the disk cache (issue 22)
    "no_nlp_grad": True,
}
#: the warm start of a receding-horizon solve from the previous plan and multipliers
IPOPT_WARM_START = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-3,
    "ipopt.warm_start_bound_push": 1e-6,
    "ipopt.warm_start_mult_bound_push": 1e-6,
}
SQP_DEFAULTS = {
    "qpsol": "qrqp",
    "show_eval_warnings": False,
    "print_time": False,
    "print_header": False,
    "print_iteration": False,
    "print_status": False,
    "qpsol_options": {
        "print_iter": False,
        "print_header": False,
        "print_info": False,
        "error_on_fail": False,
        # qrqp's default is 1,000 active-set iterations: on the MPC's Fig. 3 turn the QPs
        # of its 3 failing SQP solves (of 191) ran into it, one step taking 4.3 s; with 100
        # the closed loop is bitwise the same (every torque and SQP iteration count) and
        # its slowest step 0.55 s (issue 22)
        "max_iter": 100,
    },
    "error_on_fail": False,
}


@lru_cache(maxsize=1)
def _jit_directory() -> str:
    """This process's folder for CasADi's jit files (the C source, the object, the shared
    library), removed at exit."""
    path = tempfile.mkdtemp(prefix="swimopt-jit-")
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return path


_CHDIR_LOCK = threading.Lock()


@contextlib.contextmanager
def _in_jit_directory() -> Iterator[None]:
    """Make :func:`_jit_directory` the working directory while CasADi compiles.

    nlpsol's jit writes its C source and objects into the working directory whatever its
    options say (``jit_name`` must be a bare name; the shell compiler's ``directory`` moves
    only a copy), and keeps them for the solver's lifetime: a process that ends without
    running the destructors (a Dask worker stopped by its nanny, the interpreter's exit with
    the solver cached) left them in the user's folder. The working directory is the
    process's, so other threads see the change for the duration of the compile.
    """
    with _CHDIR_LOCK:
        previous = os.getcwd()
        os.chdir(_jit_directory())
        try:
            yield
        finally:
            os.chdir(previous)


def nlp_solver(
    name: str,
    nlp: dict,
    *,
    plugin: str = "ipopt",
    tol: float = 1e-12,
    constr_viol_tol: float | None = 1e-12,
    max_iter: int = 200,
    warm_start: bool = False,
    jit: bool = False,
    options: dict | None = None,
) -> NLPSolver:
    """The NLP solver of ``nlp`` (``{"x", "p", "f", "g"}``) with swimopt's defaults.

    Parameters
    ----------
    name
        The CasADi Function's name.
    nlp
        The problem, as for ``casadi.nlpsol``.
    plugin
        ``"ipopt"`` or ``"sqpmethod"`` (with the ``qrqp`` QP solver).
    tol
        IPOPT's ``tol`` / the SQP's dual tolerance ``tol_du``.
    constr_viol_tol
        IPOPT's ``constr_viol_tol`` / the SQP's ``tol_pr``; ``None`` keeps the solver's
        own default (IPOPT: 1e-4).
    max_iter
        Iteration limit.
    warm_start
        IPOPT: start from the given point and multipliers (:data:`IPOPT_WARM_START`).
    jit
        Compile the NLP's functions (derivatives included) to C once per process (with the
        system's C compiler; its files in a temporary folder of this process, removed at exit,
        not in the working directory).
    options
        Further solver options, applied last.
    """
    if plugin not in PLUGINS:
        raise InvalidParameterError("plugin", plugin, f"one of {PLUGINS}")
    if plugin == "ipopt":
        opts: dict = dict(IPOPT_DEFAULTS) | {"ipopt.tol": tol}
        if constr_viol_tol is not None:
            opts["ipopt.constr_viol_tol"] = constr_viol_tol
        opts["ipopt.max_iter"] = max_iter
        if warm_start:
            opts |= IPOPT_WARM_START
    else:
        opts = dict(SQP_DEFAULTS) | {"max_iter": max_iter, "tol_du": tol}
        if constr_viol_tol is not None:
            opts["tol_pr"] = constr_viol_tol
    opts.update(options or {})
    if jit:
        opts |= {
            "jit": True,
            "compiler": "shell",
            # the files stay in _jit_directory, removed at exit: CasADi removing them too
            # would only warn that they are gone
            "jit_cleanup": False,
            "jit_options": {"flags": ["-O2"], "verbose": False, "cleanup": False},
        }
        with _in_jit_directory():
            return NLPSolver(ca.nlpsol(name, plugin, nlp, opts), plugin)
    return NLPSolver(ca.nlpsol(name, plugin, nlp, opts), plugin)


def evaluate(f: ca.Function, *args) -> list[np.ndarray]:
    """``f(*args)`` as dense numpy arrays of the outputs' shapes, through CasADi's buffer
    interface (inputs: arrays of the inputs' sizes, read column-major).

    Why: ``np.asarray`` of a DM output goes through a Python list of its elements, 1.4 ms
    of a 2 ms monodromy (the blocks are 8 x 320 per output); the buffer writes into numpy
    memory. A buffer per call (10 us): safe when threads share ``f``.
    """
    n_in, sparsities = _layout(f)
    if len(args) != len(n_in):
        raise InvalidParameterError("args", f"{len(args)} inputs", f"{len(n_in)} for {f.name()}")
    buf, run = f.buffer()
    inputs = [np.ascontiguousarray(a, dtype=float).reshape(-1, order="F") for a in args]
    for i, a in enumerate(inputs):
        if a.size != n_in[i]:  # the buffer would read past the array
            raise InvalidParameterError(f"input {i}", f"{a.size} values", f"{n_in[i]}")
        # the SWIG typemap takes the buffer and its size as one argument (the stub lists two)
        buf.set_arg(i, memoryview(a))  # type: ignore[call-arg, arg-type]
    outputs = [np.empty(sp.nnz()) for sp in sparsities]
    for i, out in enumerate(outputs):
        buf.set_res(i, memoryview(out))  # type: ignore[call-arg, arg-type]
    run()
    return [_dense(sp, out) for sp, out in zip(sparsities, outputs, strict=True)]


_LAYOUTS: dict[int, tuple[ca.Function, tuple[int, ...], tuple[ca.Sparsity, ...]]] = {}


def _layout(f: ca.Function) -> tuple[tuple[int, ...], tuple[ca.Sparsity, ...]]:
    """The input sizes and output sparsities of ``f``, kept per Function (each query is a
    SWIG call; ``f`` is held so its id is not reused)."""
    entry = _LAYOUTS.get(id(f))
    if entry is None or entry[0] is not f:
        if len(_LAYOUTS) > 512:  # the Functions evaluated here are few and cached
            _LAYOUTS.clear()
        n_in = tuple(f.nnz_in(i) for i in range(f.n_in()))
        entry = (f, n_in, tuple(f.sparsity_out(i) for i in range(f.n_out())))
        _LAYOUTS[id(f)] = entry
    return entry[1], entry[2]


def _dense(sparsity: ca.Sparsity, nonzeros: np.ndarray) -> np.ndarray:
    """The matrix of ``sparsity`` with these ``nonzeros`` (column-major order)."""
    if sparsity.is_dense():
        return nonzeros.reshape((sparsity.size1(), sparsity.size2()), order="F")
    out = np.zeros((sparsity.size1(), sparsity.size2()))
    rows, cols = sparsity.get_triplet()
    out[rows, cols] = nonzeros
    return out


# --------------------------------------------------------------------------- turn layouts
#: the parameters of the optimal-turn NLP (:mod:`swimopt.optimal.turn`): the sleigh, the
#: slip (12), the cruise frequency and amplitude, the torque limit and the rotor's inertia and
#: relative speed bound (1 where there is no rotor or no bound: unused then)
TURN = ParameterLayout.scalars(
    "m", "b", "c", "alpha", "A_y", "B_y", "Omega", "A_c", "tau_max", "I_r", "w_max"
)


@lru_cache(maxsize=128)
def turn_decisions(intervals: int, degree: int, states: int) -> ParameterLayout:
    """The decision vector of the optimal-turn NLP (:mod:`swimopt.optimal.turn`).

    Blocks, in vector order: ``a`` and ``u``, the amplitude and the offset of the torque on
    each of the ``M = intervals`` sample intervals [torque]; then for each interval ``k`` the
    state ``X{k}`` at its start and ``Z{k}``, the states at its ``degree`` collocation points
    (one after another); last ``X{M}``, the state at the end of the maneuver. A state has
    ``states`` entries ``(u_x, omega, theta[, Omega_r])``.

    Parameters
    ----------
    intervals
        ``M`` >= 1.
    degree
        Collocation points per interval, >= 1.
    states
        Entries of a state, >= 1.
    """
    fields: list[tuple[str, int]] = [("a", intervals), ("u", intervals)]
    for k in range(intervals):
        fields += [(f"X{k}", states), (f"Z{k}", degree * states)]
    fields.append((f"X{intervals}", states))
    return ParameterLayout(tuple(fields))
