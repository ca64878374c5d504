"""Nonlinear model predictive control of the sleigh's mean heading and mean speed.

The alternative to the integral heading law (19)-(20): at every sample the controller
solves a small NLP over a horizon of whole forcing periods and applies the first move.

Why this formulation
--------------------
* **The torque is piecewise constant**, held over each of the ``samples_per_period``
  intervals of a period (``TorqueCommand(amplitude=0, offset=u_k)``). The held value
  *is* the torque, so the hard bound ``|tau| <= tau_max`` on the decision variables
  holds at every instant, not only at the samples, and the optimizer is free to shape
  the whole waveform (under a binding limit it flattens the peaks of the cosine into a
  near-square wave, which carries more fundamental for the same peak).
* **The cost suits an oscillating system.** The instantaneous heading and speed
  oscillate on the limit cycle by design, so penalizing them would fight the
  propulsion. The cost uses the quantities the paper controls: the heading averaged
  over the last period, ``theta_bar(t) = (1/T) int_{t-T}^t theta`` (the window of eq.
  (19)), and the mean speed over the last period, ``|p(t) - p(t-T)| / T`` (eq. (17)-(18)
  with the displacement of the centre of mass); both evaluated at every node of the
  horizon with the measured history filling the window before ``t_0``. The torque is
  penalized as its deviation from the speed-tracking feedforward ``A cos(Omega t)``
  (sampled at interval midpoints and scaled by ``1/sinc(pi/N)`` so that its fundamental
  equals ``A``), so with zero heading error the optimum sits on the speed-tracking
  limit cycle rather than at zero torque.
* **Preview**: the reference heading at every node comes from the schedule, so the
  horizon sees a turn before it starts (``preview=False`` freezes it at its current
  value, for comparison).
* **Rotor speed**: with a rotor inertia ``I_r`` the state gains the rotor's absolute
  angular momentum ``h`` (``dh/dt = -tau``, the reaction of the body torque); the rotor
  speed relative to the body, ``h/I_r - omega``, is bounded softly (a slack with an L1 +
  L2 penalty), so the NLP is always feasible and the violation is reported.
  The plant does not measure ``h``: the controller integrates it from the torque it
  applied, which is exact for a held torque.

Discretization: multiple shooting with RK4 on the model's own right-hand side
(:func:`swimopt.sleigh.model.sleigh_functions` ``.full``, eqs. (7)-(11)), the slip (12)
evaluated at absolute time. The solver is built once per structure (samples per
period, horizon, substeps, rotor, solver) and shared by all controllers of that
structure: every physical quantity, the weights, the history and the references are
NLP parameters. Each solve is warm-started from the previous plan shifted by one
sample (the new last move is the one a period earlier: the plan is near-periodic).
"""

from __future__ import annotations

import math
import time
import warnings
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property, lru_cache
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from .._settings import resolve_settings
from .._symbolic import SLEIGH, ParameterLayout, nlp_solver
from .._validation import check_int, check_positive, check_real
from ..errors import ConvergenceError, InvalidParameterError, TargetShortfallWarning
from ..sleigh.model import parameter_vector, sleigh_functions
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from ..torque import PlantState, TorqueCommand
from .heading import HeadingSchedule

__all__ = [
    "MPCController",
    "MPCSettings",
    "MPCStats",
    "MPCWeights",
    "NMPCSettings",
    "feedforward_torque",
    "mpc_objective",
    "resolve_mpc_settings",
]

# fatrop (casadi 3.8) was measured and rejected: the period-window averages couple the
# stages of the cost, which its structure detection cannot represent (no convergence)
SOLVERS = ("ipopt", "sqpmethod")
SAFETY_BOUND = 5.0  # |tau| <= SAFETY_BOUND * A when no tau_max is given
#: default relative shortfall of the settled mean speed that is reported: the MPC tracks a
#: reachable v_ref to 0.1 % (the Fig. 3 turn with a binding tau_max = 1.1 A: 0.2 +- 1e-4)
SPEED_TOL = 0.005
#: periods over which the measured mean speed must agree (to SPEED_TOL / 10 of v_ref)
#: before the loop counts as settled
SETTLED_PERIODS = 3
#: constraint tolerance per solver: IPOPT keeps its own default (1e-4, with tol=1e-6 the
#: MPC's accuracy), the SQP is asked for 1e-8
_CONSTR_TOL = {"ipopt": None, "sqpmethod": 1e-8}


@dataclass(frozen=True, kw_only=True)
class MPCWeights:
    """Scales of the MPC cost: an error of this size, held for one period, costs 1.

    Parameters
    ----------
    heading
        Scale of the period-averaged heading error [rad], > 0.
    speed
        Scale of the mean-speed error [length/time], > 0; ``None``: 5% of ``v_ref``.
    torque
        Scale of the torque's deviation from the feedforward [torque], > 0;
        ``None``: 30% of the feedforward amplitude.
    rotor_slack
        Penalty per unit of rotor-speed limit violation (L1 and L2) per period, > 0.
    """

    heading: float = math.radians(1.0)
    speed: float | None = None
    torque: float | None = None
    rotor_slack: float = 1e4

    def __post_init__(self) -> None:
        object.__setattr__(self, "heading", check_positive("weights.heading", self.heading))
        if self.speed is not None:
            object.__setattr__(self, "speed", check_positive("weights.speed", self.speed))
        if self.torque is not None:
            object.__setattr__(self, "torque", check_positive("weights.torque", self.torque))
        object.__setattr__(
            self, "rotor_slack", check_positive("weights.rotor_slack", self.rotor_slack)
        )

    def to_dict(self) -> dict:
        return {
            "heading": self.heading,
            "speed": self.speed,
            "torque": self.torque,
            "rotor_slack": self.rotor_slack,
        }


@dataclass(frozen=True)
class MPCStats:
    """Per-step statistics of a closed-loop run of an :class:`MPCController`.

    Attributes
    ----------
    t
        Sample times [time].
    tau
        The torque applied from each sample [torque].
    solve_time
        Wall time of each NLP solve [s].
    iterations
        Solver iterations per step.
    success
        Whether each solve converged (on failure the shifted previous plan is applied).
    rotor_speed
        Rotor speed relative to the body at each sample (``nan`` without a rotor)
        [rad/time].
    rotor_violation
        ``max(0, |rotor_speed| - rotor_speed_max)`` at each sample (0 without a limit).
    objective
        The optimal cost of each step.
    period_t
        End times of the whole periods measured so far [time].
    period_speed
        The mean speed (18) measured over each of them from the plant's sampled pose:
        the displacement along the period's mean heading over ``T`` [length/time].
    v_ref
        The reference mean speed [length/time].
    """

    t: np.ndarray
    tau: np.ndarray
    solve_time: np.ndarray
    iterations: np.ndarray
    success: np.ndarray
    rotor_speed: np.ndarray
    rotor_violation: np.ndarray
    objective: np.ndarray
    period_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    period_speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v_ref: float = math.nan

    @property
    def reached_speed(self) -> float:
        """The mean speed of the last whole period [length/time] (NaN before one)."""
        return float(self.period_speed[-1]) if self.period_speed.size else math.nan

    def summary(self) -> dict:
        st = self.solve_time
        return {
            "steps": int(st.size),
            "solve_time_median_ms": float(np.median(st) * 1e3) if st.size else None,
            "solve_time_p95_ms": float(np.percentile(st, 95) * 1e3) if st.size else None,
            "solve_time_max_ms": float(np.max(st) * 1e3) if st.size else None,
            "iterations_median": float(np.median(self.iterations)) if st.size else None,
            "failed_solves": int(np.sum(~self.success)),
            "peak_abs_tau": float(np.max(np.abs(self.tau))) if st.size else None,
            "max_rotor_violation": float(np.max(self.rotor_violation)) if st.size else 0.0,
            # the target against what the plant reached (last whole period)
            "v_ref": self.v_ref,
            "reached_speed": self.reached_speed,
            "speed_shortfall": (self.v_ref - self.reached_speed) / self.v_ref,
        }


def feedforward_torque(A: float, Omega: float, sample_time: float, t0: float, n: int):
    """The held samples of ``A cos(Omega t)`` on ``n`` intervals from ``t0`` [torque].

    Midpoint samples scaled by ``1/sinc(Omega h / 2)``: the zero-order hold of
    ``cos(Omega (t_k + h/2))`` has the fundamental ``sinc(Omega h/2) cos(Omega t)`` with
    no phase shift, so the scaled samples carry exactly the fundamental ``A``.
    """
    half = 0.5 * Omega * sample_time
    k = np.arange(n)
    return (A * half / math.sin(half)) * np.cos(Omega * (t0 + (k + 0.5) * sample_time))


# --------------------------------------------------------------------------- the NLP
@lru_cache(maxsize=8)
def _rk4(n_per: int, substeps: int, rotor: bool) -> ca.Function:
    """One held-torque interval ``h = T/n_per``: ``(t, s, u, p) -> s_next`` by RK4."""
    full = sleigh_functions().full
    nx = 6 if rotor else 5
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", nx)
    u = ca.SX.sym("u")
    p = SLEIGH.symbol()
    h = 2 * ca.pi / SLEIGH.unpack(p).Omega / n_per / substeps

    def f(tt: ca.SX, ss: ca.SX) -> ca.SX:
        ds = full(tt, ss[:5], u, p)
        return ca.vertcat(ds, -u) if rotor else ds

    x = s
    for i in range(substeps):
        ti = t + i * h
        k1 = f(ti, x)
        k2 = f(ti + h / 2, x + h / 2 * k1)
        k3 = f(ti + h / 2, x + h / 2 * k2)
        k4 = f(ti + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("mpc_rk4", [t, s, u, p], [x], ["t", "s", "u", "p"], ["s_next"])


#: a decision vector: numbers, or the NLP's symbols (the layout's views keep its type)
_Vec = TypeVar("_Vec", np.ndarray, ca.SX, ca.MX)


@dataclass(frozen=True)
class _Layout:
    """Decision variables stage by stage, ``(x_0, u_0, [sigma_0], x_1, u_1, ..., x_n)``.

    Stage-wise order keeps the KKT matrix banded for the sparse factorization.
    """

    n_per: int
    n: int  # intervals in the horizon
    nx: int
    rotor: bool

    @property
    def stride(self) -> int:
        return self.nx + 1 + (1 if self.rotor else 0)

    @property
    def n_w(self) -> int:
        return self.n * self.stride + self.nx

    @property
    def ix(self) -> np.ndarray:
        """Indices of the states, column ``k`` for node ``k``."""
        return (np.arange(self.n + 1) * self.stride)[None, :] + np.arange(self.nx)[:, None]

    @property
    def iu(self) -> np.ndarray:
        return np.arange(self.n) * self.stride + self.nx

    @property
    def isl(self) -> np.ndarray:
        return np.arange(self.n) * self.stride + self.nx + 1

    def X(self, w: _Vec) -> _Vec:
        """The nodes as columns ``(nx, n + 1)``."""
        if isinstance(w, np.ndarray):
            return w[self.ix]
        return ca.reshape(w[self.ix.ravel(order="F").tolist()], self.nx, self.n + 1)

    def U(self, w: _Vec) -> _Vec:
        return w[self.iu] if isinstance(w, np.ndarray) else w[self.iu.tolist()]

    def S(self, w: _Vec) -> _Vec:
        return w[self.isl] if isinstance(w, np.ndarray) else w[self.isl.tolist()]

    def pack(self, X, U, S=None) -> np.ndarray:
        w = np.zeros(self.n_w)
        w[self.ix] = X
        w[self.iu] = U
        if self.rotor:
            w[self.isl] = 0.0 if S is None else S
        return w

    @cached_property
    def parameters(self) -> ParameterLayout:
        """The NLP's parameters: the sample time ``t0``, the sleigh (:data:`SLEIGH`), the
        measured state, the history of ``theta, x, y`` over the last period, the
        reference headings and the feedforward moves over the horizon, the target speed,
        the inverse squared weight scales and, with a rotor, its inertia, speed limit and
        slack penalty."""
        fields = [
            ("t0", 1),
            ("model", SLEIGH.size),
            ("s0", self.nx),
            ("hth", self.n_per),
            ("hx", self.n_per),
            ("hy", self.n_per),
            ("ref", self.n),
            ("uff", self.n),
            ("v_ref", 1),
            ("wth", 1),
            ("wv", 1),
            ("wu", 1),
        ]
        if self.rotor:
            fields += [("Ir", 1), ("rmax", 1), ("ws", 1)]
        return ParameterLayout(tuple(fields))


def _objective_terms(theta, x, y, U, q, L: _Layout):
    """The cost of a horizon from its node values (history first); works on SX and numpy.

    ``theta, x, y``: the ``n_per`` history samples followed by the ``n + 1`` nodes.
    """
    N, n = L.n_per, L.n
    T = 2 * math.pi / SLEIGH.unpack(q.model).Omega
    J = 0
    for k in range(1, n + 1):
        j = k + N  # index of node k in the history-prefixed arrays
        window = theta[j - N : j + 1]
        th_bar = (sum(window[1:-1]) + 0.5 * (window[0] + window[-1])) / N
        dx, dy = x[j] - x[j - N], y[j] - y[j - N]
        v_bar = (dx**2 + dy**2 + 1e-12) ** 0.5 / T
        J = J + q.wth * (th_bar - q.ref[k - 1]) ** 2
        J = J + q.wv * (v_bar - q.v_ref) ** 2
    for k in range(n):
        J = J + q.wu * (U[k] - q.uff[k]) ** 2
    return J / N  # per period: independent of the sampling


@lru_cache(maxsize=8)
def _build(
    n_per: int,
    n: int,
    substeps: int,
    rotor: bool,
    *,
    solver: str,
    max_iter: int,
    extra_options: tuple = (),
    jit: bool = False,
) -> tuple[_Layout, Any, np.ndarray, np.ndarray]:
    L = _Layout(n_per, n, 6 if rotor else 5, rotor)
    F = _rk4(n_per, substeps, rotor)
    w = ca.SX.sym("w", L.n_w)
    P = L.parameters.symbol("P")
    q = L.parameters.unpack(P)
    X, U = L.X(w), L.U(w)
    h = 2 * ca.pi / SLEIGH.unpack(q.model).Omega / n_per
    # constraints stage by stage: [initial state], [rotor limits of node k], gap k
    g, lbg, ubg = [], [], []

    def add(expr: ca.SX, lo: float, hi: float) -> None:
        g.append(expr)
        lbg.extend([lo] * expr.shape[0])
        ubg.extend([hi] * expr.shape[0])

    add(X[:, 0] - q.s0, 0.0, 0.0)
    if rotor:
        Sl = L.S(w)
    for k in range(n):
        if rotor:
            r = X[5, k] / q.Ir - X[1, k]  # rotor speed relative to the body
            add(r - Sl[k] - q.rmax, -np.inf, 0.0)
            add(r + Sl[k] + q.rmax, 0.0, np.inf)
        add(X[:, k + 1] - F(q.t0 + k * h, X[:, k], U[k], q.model), 0.0, 0.0)
    theta = ca.vertcat(q.hth, X[4, :].T)
    x = ca.vertcat(q.hx, X[2, :].T)
    y = ca.vertcat(q.hy, X[3, :].T)
    J = _objective_terms(
        [theta[i] for i in range(theta.shape[0])],
        [x[i] for i in range(x.shape[0])],
        [y[i] for i in range(y.shape[0])],
        [U[i] for i in range(n)],
        q,
        L,
    )
    if rotor:
        J = J + q.ws * ca.sum1(Sl + Sl**2) / n_per
    nlp = {"x": w, "p": P, "f": J, "g": ca.vertcat(*g)}
    nlp_solver_ = nlp_solver(
        f"mpc_{solver}_{n_per}_{n}_{int(rotor)}",
        nlp,
        plugin=solver,
        tol=1e-6,
        constr_viol_tol=_CONSTR_TOL[solver],
        max_iter=max_iter,
        warm_start=solver == "ipopt",
        jit=jit,
        options=dict(extra_options),
    )
    return L, nlp_solver_, np.array(lbg, dtype=float), np.array(ubg, dtype=float)


# --------------------------------------------------------------------------- settings


def _weights(value: Any) -> MPCWeights:
    """``weights`` of a settings object: an :class:`MPCWeights`, or None (the defaults, as
    the constructors accepted before)."""
    if value is None:
        return MPCWeights()
    require("weights", value, MPCWeights)
    return value


@dataclass(frozen=True, kw_only=True)
class MPCSettings:
    """The optimal control problem both MPCs solve (:class:`MPCController` and
    :class:`~swimopt.controllers.realtime.RealTimeMPC`): one object hands the same problem to
    either; each controller's own options are in :class:`NMPCSettings` and
    :class:`~swimopt.controllers.realtime.RealTimeSettings`, which extend it.

    Parameters
    ----------
    tau_max
        Hard torque limit ``|tau| <= tau_max`` [torque], > 0, or ``None`` (then a safety
        bound of ``5 A`` keeps the optimizer's trial points sane); the controller checks that
        it exceeds ``(pi/4) A`` (below that even a square wave cannot carry the feedforward's
        fundamental ``A``).
    samples_per_period
        Held-torque intervals per period, in [4, 64].
    horizon_periods
        Horizon length in whole periods, in [2, 10].
    substeps
        RK4 steps per interval, in [1, 8].
    rotor_inertia
        Rotor inertia ``I_r`` [mass length^2] > 0 to model the rotor; ``None``: no rotor.
    rotor_speed_max
        Soft limit of the rotor speed relative to the body [rad/time], > 0; needs
        ``rotor_inertia``; ``None``: no limit.
    weights
        Cost scales (:class:`MPCWeights`).
    preview
        Whether the horizon sees the future reference (else it is frozen at its current
        value).
    max_failures
        Consecutive failed solves tolerated (the shifted plan is applied meanwhile) before
        :class:`~swimopt.errors.ConvergenceError` is raised, >= 0.
    """

    tau_max: float | None = None
    samples_per_period: int = 8
    horizon_periods: int = 2
    substeps: int = 2
    rotor_inertia: float | None = None
    rotor_speed_max: float | None = None
    weights: MPCWeights = MPCWeights()
    preview: bool = True
    max_failures: int = 8

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.tau_max is not None:
            set_(self, "tau_max", check_positive("tau_max", self.tau_max))
        set_(
            self,
            "samples_per_period",
            check_int("samples_per_period", self.samples_per_period, low=4, high=64),
        )
        set_(
            self,
            "horizon_periods",
            check_int("horizon_periods", self.horizon_periods, low=2, high=10),
        )
        set_(self, "substeps", check_int("substeps", self.substeps, low=1, high=8))
        if self.rotor_inertia is not None:
            set_(self, "rotor_inertia", check_positive("rotor_inertia", self.rotor_inertia))
        if self.rotor_speed_max is not None:
            if self.rotor_inertia is None:
                raise InvalidParameterError(
                    "rotor_speed_max", self.rotor_speed_max, "None unless rotor_inertia is given"
                )
            set_(self, "rotor_speed_max", check_positive("rotor_speed_max", self.rotor_speed_max))
        set_(self, "weights", _weights(self.weights))
        if not isinstance(self.preview, bool):
            raise InvalidParameterError("preview", self.preview, "True or False")
        set_(self, "max_failures", check_int("max_failures", self.max_failures, low=0))

    def problem(self) -> MPCSettings:
        """The shared part alone (a plain :class:`MPCSettings`), e.g. to hand this problem to
        the other controller."""
        return MPCSettings(**{f.name: getattr(self, f.name) for f in fields(MPCSettings)})


@dataclass(frozen=True, kw_only=True)
class NMPCSettings(MPCSettings):
    """The settings of an :class:`MPCController`: the problem (:class:`MPCSettings`, whose
    fields come first) and the NLP solver (a problem file's ``[mpc]`` table).

    Parameters
    ----------
    tau_max, samples_per_period, horizon_periods, substeps, rotor_inertia, rotor_speed_max,
    weights, preview, max_failures
        As in :class:`MPCSettings`.
    solver
        ``"ipopt"`` (interior point) or ``"sqpmethod"`` (SQP with CasADi's ``qrqp``).
    max_iter
        Iteration limit per solve, in [1, 1e6] (IPOPT's option is a C int).
    solver_options
        Extra CasADi ``nlpsol`` options (flat, e.g. ``{"ipopt.tol": 1e-8}``), hashable
        values only, or ``None``.
    jit
        Compile the NLP's functions to C with the system compiler (once per process and
        structure; needs a C compiler).
    speed_tol
        Relative shortfall reported: once the mean speed measured over whole periods has
        settled (``SETTLED_PERIODS`` periods agreeing to ``speed_tol / 10``) more than
        ``speed_tol * v_ref`` away from ``v_ref`` (e.g. a ``tau_max`` too small for the
        target), a :class:`~swimopt.errors.TargetShortfallWarning` names the reached and
        the target speed (once per :meth:`MPCController.reset`). In (0, 1).
    """

    solver: str = "ipopt"
    max_iter: int = 100
    solver_options: Mapping[str, Any] | None = None
    jit: bool = False
    speed_tol: float = SPEED_TOL

    def __post_init__(self) -> None:
        super().__post_init__()
        set_ = object.__setattr__
        if self.solver not in SOLVERS:
            raise InvalidParameterError("solver", self.solver, f"one of {SOLVERS}")
        # IPOPT's option is a C int (10**12 failed inside CasADi)
        set_(self, "max_iter", check_int("max_iter", self.max_iter, low=1, high=1_000_000))
        if self.solver_options is not None:
            if not isinstance(self.solver_options, Mapping):
                raise InvalidParameterError("solver_options", self.solver_options, "None or a dict")
            set_(self, "solver_options", dict(self.solver_options))
        if not isinstance(self.jit, bool):
            raise InvalidParameterError("jit", self.jit, "True or False")
        set_(
            self,
            "speed_tol",
            check_real(
                "speed_tol", self.speed_tol, low=0.0, high=1.0, low_open=True, high_open=True
            ),
        )


S = TypeVar("S", bound=MPCSettings)


def resolve_mpc_settings(
    cls: type[S], settings: MPCSettings | None, shorthand: Mapping[str, Any], *, caller: str
) -> S:
    """The settings a controller of settings class ``cls`` runs with: ``settings`` (a ``cls``,
    or a plain :class:`MPCSettings`, whose problem is completed with ``cls``'s defaults for
    the controller's own fields) with the ``shorthand`` keywords replacing fields
    (as every method's settings meet their call)."""
    if type(settings) is MPCSettings and cls is not MPCSettings:
        settings = cls(**{f.name: getattr(settings, f.name) for f in fields(MPCSettings)})
    elif settings is not None and not isinstance(settings, cls):
        raise InvalidParameterError(
            "settings", type(settings).__name__, f"an MPCSettings, a {cls.__name__} or None"
        )
    return resolve_settings(cls, settings, shorthand, caller=caller)


def _check_inputs(c: Any, torque: CosineTorque, v_ref: float, schedule: Any, slip: Any) -> None:
    """Validate and store on ``c`` the inputs :class:`MPCController` and
    :class:`~swimopt.controllers.realtime.RealTimeMPC` share besides their settings (the
    feedforward, ``v_ref``, the schedule, the slip), and the settings' fields as attributes
    (``c.options`` already set); the one cross-check of the two: ``tau_max`` >
    ``(pi/4) A``."""
    require("torque", torque, CosineTorque)
    c.torque = torque
    c.A = check_positive("torque.A", torque.A)
    c.Omega = torque.Omega
    # >= 1e-8: the speed weight 1/(0.05 v_ref)^2 overflowed at 1e-300 (OverflowError)
    c.v_ref = check_real("v_ref", v_ref, low=1e-8)
    if not isinstance(schedule, HeadingSchedule):
        schedule = HeadingSchedule.constant(check_real("schedule", schedule))
    c.schedule = schedule
    c.slip = resolve_slip(slip)
    s = c.options
    for f in fields(s):
        setattr(c, f.name, getattr(s, f.name))
    if s.tau_max is not None and s.tau_max <= 0.25 * math.pi * c.A:
        raise InvalidParameterError(
            "tau_max",
            s.tau_max,
            f"> (pi/4) A = {0.25 * math.pi * c.A:.6g}: below it no waveform bounded by "
            "tau_max has the fundamental A that the mean speed needs",
        )


# --------------------------------------------------------------------------- controller


class MPCController:
    """Nonlinear MPC of the mean heading and mean speed with hard torque limits.

    Implements the controller interface of :mod:`swimopt.torque`, like
    :class:`~swimopt.controllers.IntegralHeading`, so :func:`swimopt.sleigh.simulate`
    runs it unchanged. See the module docstring for the formulation.

    Parameters
    ----------
    params
        The sleigh model the controller predicts with.
    torque
        The feedforward ``A cos(Omega t)``, ``A > 0`` (from speed tracking,
        :func:`~swimopt.periodic.tracking.amplitude_for_speed`); ``Omega`` is the
        forcing frequency of the periodic horizon.
    settings
        The problem and the solver (:class:`NMPCSettings`; a plain :class:`MPCSettings`
        takes the solver's defaults); ``None``: the defaults. Its fields may be given as
        keywords instead (``**shorthand``, e.g. ``tau_max=1.1``), replacing the object's.
    v_ref
        Reference mean speed [length/time], >= 1e-8.
    schedule
        The reference mean heading; a number is a constant heading [rad].
    slip
        The prescribed slip (12) the model predicts with, or ``None``.
    **shorthand
        Fields of :class:`NMPCSettings`.

    Attributes
    ----------
    options
        The :class:`NMPCSettings` it runs with (its fields are also attributes:
        ``mpc.horizon_periods``, ...).

    Examples
    --------
    >>> lc = amplitude_for_speed(params, 0.2, Omega=1.0)                  # doctest: +SKIP
    >>> mpc = MPCController(params, lc.torque, v_ref=0.2,                 # doctest: +SKIP
    ...                     schedule=HeadingSchedule.from_degrees([(0, 0), (60, 90)]))
    >>> traj = simulate(params, mpc, 150.0)                               # doctest: +SKIP
    """

    # the inputs and the settings' fields, set by _check_inputs
    options: NMPCSettings
    torque: CosineTorque
    A: float
    Omega: float
    v_ref: float
    schedule: HeadingSchedule
    slip: Slip
    tau_max: float | None
    samples_per_period: int
    horizon_periods: int
    substeps: int
    rotor_inertia: float | None
    rotor_speed_max: float | None
    weights: MPCWeights
    preview: bool
    max_failures: int
    solver: str
    max_iter: int
    solver_options: dict[str, Any] | None
    jit: bool
    speed_tol: float

    def __init__(
        self,
        params: SleighParams,
        torque: CosineTorque,
        settings: MPCSettings | None = None,
        *,
        v_ref: float,
        schedule: HeadingSchedule | float = 0.0,
        slip: Slip | None = None,
        **shorthand: Any,
    ) -> None:
        require("params", params, SleighParams)
        self.params = params
        self.options = resolve_mpc_settings(
            NMPCSettings, settings, shorthand, caller="MPCController"
        )
        _check_inputs(self, torque, v_ref, schedule, slip)
        self.solver_name = self.solver  # (the former attribute's name)
        self.period = 2 * math.pi / self.Omega
        self.sample_time = self.period / self.samples_per_period
        self._n = self.horizon_periods * self.samples_per_period
        self._rotor = self.rotor_inertia is not None
        self._L, self._solver, self._lbg, self._ubg = _build(
            self.samples_per_period,
            self._n,
            self.substeps,
            self._rotor,
            solver=self.solver,
            max_iter=self.max_iter,
            extra_options=tuple(sorted((self.solver_options or {}).items())),
            jit=self.jit,
        )
        self._F = _rk4(self.samples_per_period, self.substeps, self._rotor)
        self._p_model = parameter_vector(params, self.slip, self.Omega)
        self._A_ff = self.A
        # without a limit, a generous bound still keeps the optimizer's trial points sane
        self._tau_bound = self.tau_max if self.tau_max is not None else SAFETY_BOUND * self.A
        w = self.weights
        w_speed = w.speed if w.speed is not None else 0.05 * self.v_ref
        w_torque = w.torque if w.torque is not None else 0.3 * self.A
        self._w = np.array([w.heading**-2, w_speed**-2, w_torque**-2])
        self.reset()

    # ------------------------------------------------------------------ interface
    def reset(self) -> None:
        N = self.samples_per_period
        self._hist: dict[str, deque] = {k: deque(maxlen=N) for k in ("theta", "x", "y")}
        self._w0: np.ndarray | None = None
        self._lam_g: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self._h_rotor: float | None = None
        self._last_t: float | None = None
        self._last_u = 0.0
        self._failures = 0
        # the pose at the last N + 1 samples: the displacement of each whole period
        self._pose: deque = deque(maxlen=N + 1)
        self._periods: dict[str, list[float]] = {"t": [], "speed": []}
        self._shortfall_warned = False
        self._log: dict[str, list] = {
            k: []
            for k in (
                "t",
                "tau",
                "solve_time",
                "iterations",
                "success",
                "rotor_speed",
                "rotor_violation",
                "objective",
            )
        }
        self.last_plan: dict[str, np.ndarray] | None = None

    def command(self, state: PlantState) -> TorqueCommand:
        t0 = float(state.t)
        s = np.array([state.u_x, state.omega, state.x, state.y, state.theta])
        if self._rotor:
            if self._h_rotor is None:
                # the rotor starts at rest relative to the body
                self._h_rotor = self.rotor_inertia * state.omega  # type: ignore[operator]  # _rotor => set
            elif self._last_t is not None:
                # dh/dt = -tau with the held torque: exact dead reckoning
                self._h_rotor -= self._last_u * (t0 - self._last_t)
            s = np.append(s, self._h_rotor)
        N, L = self.samples_per_period, self._L
        for key, val in (("theta", state.theta), ("x", state.x), ("y", state.y)):
            hist = self._hist[key]
            if not hist:
                hist.extend([val] * N)  # at rest before t = 0
        P = self._parameters(t0, s)
        w0 = self._guess(t0, s)
        lbx, ubx = self._bounds()
        args: dict[str, Any] = {"x0": w0, "p": P, "lbx": lbx, "ubx": ubx}
        args |= {"lbg": self._lbg, "ubg": self._ubg}
        if self._lam_g is not None and self.solver_name == "ipopt":
            args["lam_g0"], args["lam_x0"] = self._lam_g, self._lam_x
        wall = time.perf_counter()
        sol = self._solver.solve(**args)
        solve_time = time.perf_counter() - wall
        ok = sol.ok
        if ok:
            self._failures = 0
            self._w0 = sol.x
            self._lam_g = sol.lam_g
            self._lam_x = sol.lam_x
            u = float(sol.x[L.iu[0]])
            objective = sol.f
        else:
            self._failures += 1
            if self._failures > self.max_failures:
                raise ConvergenceError(
                    f"MPC solve failed {self._failures} times in a row at t={t0:.6g}: "
                    f"{sol.status.message}",
                    status=sol.return_status,
                    hint="lengthen the horizon, relax tau_max or the weights, or raise max_iter",
                    stats={"iter_count": sol.iterations},
                )
            self._w0 = w0  # apply the shifted previous plan
            self._lam_g = self._lam_x = None
            u = float(w0[L.iu[0]])
            objective = float("nan")
        if self.tau_max is not None:
            # IPOPT may sit within its bound_relax_factor outside a bound: the limit is hard
            u = min(max(u, -self.tau_max), self.tau_max)
        self._record(
            t0, s, u, solve_time=solve_time, iterations=sol.iterations, ok=ok, objective=objective
        )
        for key, val in (("theta", state.theta), ("x", state.x), ("y", state.y)):
            self._hist[key].append(val)
        self._measure_period(state)
        self._last_t, self._last_u = t0, u
        X = L.X(self._w0)
        self.last_plan = {
            "t": t0 + self.sample_time * np.arange(L.n + 1),
            "theta": np.asarray(X[4]),
            "u": np.asarray(L.U(self._w0)),
        }
        return TorqueCommand(0.0, self.Omega, u)

    # ------------------------------------------------------------------ parts
    def _references(self, t0: float) -> np.ndarray:
        tk = t0 + self.sample_time * np.arange(1, self._n + 1)
        if self.preview:
            return np.asarray(self.schedule(tk), dtype=float)
        return np.full(self._n, float(self.schedule(t0)))

    def _parameters(self, t0: float, s: np.ndarray, hist: dict | None = None) -> np.ndarray:
        hist = self._hist if hist is None else hist
        uff = feedforward_torque(self._A_ff, self.Omega, self.sample_time, t0, self._n)
        w_heading, w_speed, w_torque = self._w
        named = {
            "t0": t0,
            "model": self._p_model,
            "s0": s,
            "hth": list(hist["theta"]),
            "hx": list(hist["x"]),
            "hy": list(hist["y"]),
            "ref": self._references(t0),
            "uff": uff,
            "v_ref": self.v_ref,
            "wth": w_heading,
            "wv": w_speed,
            "wu": w_torque,
        }
        if self._rotor:
            rmax = self.rotor_speed_max if self.rotor_speed_max is not None else 1e9
            named |= {"Ir": self.rotor_inertia, "rmax": rmax, "ws": self.weights.rotor_slack}
        return self._L.parameters.pack(**named)

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        L = self._L
        lbx = np.full(L.n_w, -np.inf)
        ubx = np.full(L.n_w, np.inf)
        lbx[L.iu] = -self._tau_bound
        ubx[L.iu] = self._tau_bound
        if self._rotor:
            lbx[L.isl] = 0.0
        return lbx, ubx

    def _guess(self, t0: float, s: np.ndarray) -> np.ndarray:
        L, N = self._L, self.samples_per_period
        if self._w0 is None:
            U = feedforward_torque(self._A_ff, self.Omega, self.sample_time, t0, L.n)
            if self.tau_max is not None:
                U = np.clip(U, -self.tau_max, self.tau_max)
            X = self._rollout(t0, s, U)
        else:
            X_old = np.asarray(L.X(self._w0))
            U_old = np.asarray(L.U(self._w0)).ravel()
            # shift by one sample; the new last move repeats the one a period before
            U = np.append(U_old[1:], U_old[L.n - N])
            X = np.column_stack(
                [
                    X_old[:, 1:],
                    np.asarray(
                        self._F(
                            t0 + (L.n - 1) * self.sample_time, X_old[:, -1], U[-1], self._p_model
                        )
                    ).ravel(),
                ]
            )
            X[:, 0] = s
        return L.pack(X, U)

    def _rollout(self, t0: float, s: np.ndarray, U: np.ndarray) -> np.ndarray:
        X = np.empty((s.size, U.size + 1))
        X[:, 0] = s
        for k, u in enumerate(U):
            X[:, k + 1] = np.asarray(
                self._F(t0 + k * self.sample_time, X[:, k], u, self._p_model)
            ).ravel()
        return X

    def _measure_period(self, state: PlantState) -> None:
        """At each whole period of samples: its mean speed (18), measured from the pose,
        and the shortfall check (see ``speed_tol``)."""
        N = self.samples_per_period
        self._pose.append((state.x, state.y, state.theta))
        if len(self._log["t"]) % N or len(self._pose) < N + 1:
            return
        (x0, y0, _), (x1, y1, _) = self._pose[0], self._pose[-1]
        heading = float(np.mean([p[2] for p in list(self._pose)[1:]]))
        v = ((x1 - x0) * math.cos(heading) + (y1 - y0) * math.sin(heading)) / self.period
        self._periods["t"].append(float(state.t))
        self._periods["speed"].append(v)
        last = np.array(self._periods["speed"][-SETTLED_PERIODS:])
        if self._shortfall_warned or last.size < SETTLED_PERIODS:
            return
        settled = np.ptp(last) <= 0.1 * self.speed_tol * self.v_ref
        off = abs(float(last.mean()) - self.v_ref) > self.speed_tol * self.v_ref
        if settled and off:
            self._shortfall_warned = True
            limit = f" with |tau| <= tau_max={self.tau_max:g}" if self.tau_max else ""
            warnings.warn(
                f"MPC settled at mean speed {last.mean():.6g}, target v_ref={self.v_ref:.6g} "
                f"({(last.mean() - self.v_ref) / self.v_ref:+.2%}) by t={state.t:.6g}{limit}; "
                "raise tau_max, or lower v_ref",
                TargetShortfallWarning,
                stacklevel=3,
            )

    def _record(
        self,
        t0: float,
        s: np.ndarray,
        u: float,
        *,
        solve_time: float,
        iterations: int,
        ok: bool,
        objective: float,
    ) -> None:
        log = self._log
        log["t"].append(t0)
        log["tau"].append(u)
        log["solve_time"].append(solve_time)
        log["iterations"].append(iterations)
        log["success"].append(ok)
        log["objective"].append(objective)
        if self._rotor:
            r = s[5] / self.rotor_inertia - s[1]
            log["rotor_speed"].append(r)
            lim = self.rotor_speed_max
            log["rotor_violation"].append(0.0 if lim is None else max(0.0, abs(r) - lim))
        else:
            log["rotor_speed"].append(float("nan"))
            log["rotor_violation"].append(0.0)

    # ------------------------------------------------------------------ results
    @property
    def stats(self) -> MPCStats:
        """Statistics of the steps since the last :meth:`reset`."""
        log = self._log
        return MPCStats(
            t=np.asarray(log["t"], dtype=float),
            tau=np.asarray(log["tau"], dtype=float),
            solve_time=np.asarray(log["solve_time"], dtype=float),
            iterations=np.asarray(log["iterations"], dtype=int),
            success=np.asarray(log["success"], dtype=bool),
            rotor_speed=np.asarray(log["rotor_speed"], dtype=float),
            rotor_violation=np.asarray(log["rotor_violation"], dtype=float),
            objective=np.asarray(log["objective"], dtype=float),
            period_t=np.asarray(self._periods["t"], dtype=float),
            period_speed=np.asarray(self._periods["speed"], dtype=float),
            v_ref=self.v_ref,
        )

    def settings(self) -> dict:
        """The controller's settings (JSON-ready)."""
        return {
            "method": "mpc",
            "A": self.A,
            "Omega": self.Omega,
            "v_ref": self.v_ref,
            "tau_max": self.tau_max,
            "samples_per_period": self.samples_per_period,
            "horizon_periods": self.horizon_periods,
            "substeps": self.substeps,
            "rotor_inertia": self.rotor_inertia,
            "rotor_speed_max": self.rotor_speed_max,
            "weights": self.weights.to_dict(),
            "preview": self.preview,
            "solver": self.solver_name,
            "schedule": self.schedule.to_dict(),
            "speed_tol": self.speed_tol,
        }

    def __repr__(self) -> str:
        return (
            f"MPCController(A={self.A:.6g}, Omega={self.Omega:.6g}, v_ref={self.v_ref:.6g}, "
            f"tau_max={self.tau_max}, samples_per_period={self.samples_per_period}, "
            f"horizon_periods={self.horizon_periods}, solver={self.solver_name!r})"
        )


def mpc_objective(controller: MPCController, state: PlantState, U) -> float:
    """The MPC cost of the move sequence ``U`` from ``state``, by single shooting in numpy.

    An independent evaluation of the tracking cost the NLP minimizes (a plain rollout
    of the RK4 step and a numpy evaluation of the terms, no multiple-shooting
    constraints; the rotor-slack penalty is not included), with the controller's
    current history (or, before its first step, the state repeated as at rest); used by
    the tests and the benchmark.
    """
    c = controller
    U = np.asarray(U, dtype=float).ravel()
    if U.size != c._n:
        raise InvalidParameterError("U", U.size, f"{c._n} moves (the horizon)")
    s = np.array([state.u_x, state.omega, state.x, state.y, state.theta])
    if c._rotor:
        s = np.append(
            s,
            c._h_rotor if c._h_rotor is not None else c.rotor_inertia * state.omega,  # type: ignore[operator]  # _rotor => set
        )
    N = c.samples_per_period
    hist = {
        k: (list(c._hist[k]) if c._hist[k] else [v] * N)
        for k, v in (("theta", state.theta), ("x", state.x), ("y", state.y))
    }
    X = c._rollout(state.t, s, U)
    q = c._L.parameters.unpack(c._parameters(state.t, s, hist))
    return float(
        _objective_terms(
            np.concatenate([hist["theta"], X[4]]),
            np.concatenate([hist["x"], X[2]]),
            np.concatenate([hist["y"], X[3]]),
            U,
            q,
            c._L,
        )
    )
