"""Optimal turns: change the mean heading by a given angle, fast or cheaply, under the limits.

The sleigh cruises on the straight limit cycle of the cosine ``A_c cos(Omega t)`` that
swims at ``v_mean`` (speed tracking). At ``t = 0`` (a whole period) the maneuver starts;
it ends after ``M`` sample intervals of ``T / n_s`` back on the same limit cycle, at the
phase of its end time, with every heading turned by ``angle``: from then on the cruise
torque keeps it there, so the mean heading has changed by exactly ``angle``.

On sample interval ``k`` the torque is ``a_k cos(Omega t) + u_k`` (a free amplitude and a
free offset: the class of the integral law (20) and the MPC, with both parts free), so
a :class:`TurnPlayer` reproduces it exactly in :func:`swimopt.sleigh.simulate` and on
the foil. ``|tau| <= tau_max`` is imposed at both ends of every interval, which is exact:
the extrema of ``cos(Omega t)`` fall on sample times (``n_s`` even), so the torque is
monotone within an interval. The problem is collocated like the gaits (one collocation
interval per sample, ``d`` Legendre points).

* ``"min_time"``: the fewest intervals ``M`` for which the terminal condition is
  reachable (doubling, then bisection over ``M``; each trial is a feasibility NLP that
  stays closest to the cruise torque): the free final time on the sample grid.
* ``"min_energy"``: the least motor energy ``int P dt`` (power as in
  :mod:`swimopt.optimal._nlp`) over the maneuver, the final time free on the grid
  ``M in {1, 1.25, 1.5, 2, 3} x M_min``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from .._io import write_json
from .._symbolic import slip_velocity
from .._validation import check_int, check_positive, check_real, check_times
from ..errors import ConvergenceError, InvalidParameterError
from ..periodic.collocation import collocation_mesh, periodic_orbit
from ..periodic.tracking import amplitude_for_speed
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from ..torque import PlantState, TorqueCommand
from ._nlp import _nlpsol, _sleigh_rhs, _solve

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["OptimalTurn", "TurnPlayer", "optimal_turn"]

TURN_OBJECTIVES = ("min_time", "min_energy")
TURN_PARAMS = ("m", "b", "c", "alpha", "A_y", "B_y", "Omega", "A_c", "tau_max", "I_r", "w_max")
MAX_PERIODS = 64


@dataclass(frozen=True)
class _TurnStructure:
    M: int
    d: int
    n_s: int
    rotor: bool
    rotor_bound: bool
    objective: str

    @property
    def n(self) -> int:
        return 4 if self.rotor else 3


@lru_cache(maxsize=128)
def _turn_nlp(S: _TurnStructure):
    """The collocated maneuver NLP: unknowns ``(a[M], u[M], X_0, Z_0, ..., X_M)``."""
    mesh = collocation_mesh("legendre", S.d)
    _, bq = mesh.runge_kutta()
    n, M, d = S.n, S.M, S.d
    size = 2 * M + M * (d + 1) * n + n
    w = ca.SX.sym("w", size)
    p = ca.SX.sym("p", len(TURN_PARAMS))
    P_ = dict(zip(TURN_PARAMS, ca.vertsplit(p), strict=True))
    phys = [P_[k] for k in ("m", "b", "c", "alpha")]
    Om = P_["Omega"]
    h = 2 * ca.pi / Om / S.n_s
    a, u = w[:M], w[M : 2 * M]
    off = 2 * M

    def X(k: int) -> ca.SX:
        return w[off + k * (d + 1) * n : off + k * (d + 1) * n + n]

    def Z(k: int, j: int) -> ca.SX:
        base = off + k * (d + 1) * n + n + j * n
        return w[base : base + n]

    energy: Any  # 0, then a CasADi expression
    reg: Any
    g, lo, hi, energy, reg = [], [], [], 0, 0
    for k in range(M):
        pts = [X(k)] + [Z(k, j) for j in range(d)]
        for j in range(d):
            t = (k + mesh.tau[j + 1]) * h
            tau = a[k] * ca.cos(Om * t) + u[k]
            wt = Om * t
            u_y, du_y = slip_velocity(P_["A_y"], P_["B_y"], ca.sin(wt), ca.cos(wt), Om)
            I_r = P_["I_r"] if S.rotor else None
            f = ca.vertcat(*_sleigh_rhs(pts[j + 1], tau, u_y, du_y, phys, rotor_inertia=I_r))
            g.append(sum(mesh.C[r, j] * pts[r] for r in range(d + 1)) - h * f)
            lo += [0.0] * n
            hi += [0.0] * n
            om = pts[j + 1][1]
            power = tau * (om - pts[j + 1][3]) if S.rotor else tau * om
            energy += h * bq[j] * power
            if S.rotor_bound:
                g.append((pts[j + 1][3] - om) / P_["w_max"])
                lo.append(-1.0)
                hi.append(1.0)
        g.append(X(k + 1) - sum(mesh.D[r] * pts[r] for r in range(d + 1)))
        lo += [0.0] * n
        hi += [0.0] * n
        for t in (k * h, (k + 1) * h):  # the torque bound, exact (monotone in the interval)
            g.append((a[k] * ca.cos(Om * t) + u[k]) / P_["tau_max"])
            lo.append(-1.0)
            hi.append(1.0)
        reg += h * ((a[k] - P_["A_c"]) ** 2 + u[k] ** 2) / P_["tau_max"] ** 2
    f_obj = reg if S.objective == "min_time" else energy + 1e-6 * reg
    solver = _nlpsol(
        f"turn_{S.objective}_{M}",
        {"x": w, "p": p, "f": f_obj, "g": ca.vertcat(*g)},
        {"ipopt.max_iter": 250, "ipopt.tol": 1e-9, "ipopt.constr_viol_tol": 1e-9},
    )
    energy_fn = ca.Function("turn_energy", [w, p], [energy])
    return solver, energy_fn, np.array(lo), np.array(hi), size


# --------------------------------------------------------------------------- controller
@dataclass(frozen=True)
class TurnPlayer:
    """Cruise cosine, the optimal maneuver from ``t_start`` (a whole period), cruise again.

    A controller (:class:`swimopt.torque.Controller`) sampled at ``T / n_s``.
    """

    A_c: float
    Omega: float
    amplitudes: tuple[float, ...]
    offsets: tuple[float, ...]
    samples_per_period: int
    t_start: float = 0.0

    @property
    def sample_time(self) -> float:
        return 2 * math.pi / self.Omega / self.samples_per_period

    def reset(self) -> None:
        """Stateless (a function of time)."""

    def command(self, state: PlantState) -> TorqueCommand:
        k = round((state.t - self.t_start) / self.sample_time)
        if 0 <= k < len(self.amplitudes):
            return TorqueCommand(self.amplitudes[k], self.Omega, self.offsets[k])
        return TorqueCommand(self.A_c, self.Omega, 0.0)


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class OptimalTurn:
    """An optimal change of mean heading.

    Attributes
    ----------
    params, slip, Omega, tau_max, v_mean, angle, objective
        The problem (``angle`` in radians).
    samples_per_period
        ``n_s``: the maneuver's intervals per period.
    A_c
        The cruise amplitude (speed tracking at ``v_mean``) [torque].
    amplitudes, offsets
        ``a_k``, ``u_k`` on each of the ``M`` intervals [torque].
    mesh_states
        ``(M + 1, n)`` states ``(u_x, omega, theta[, Omega_r])`` at the interval ends.
    cruise_state
        ``(u_x, omega, x, y, theta)`` at ``t = 0`` on the cruise limit cycle (mean heading 0).
    energy
        Motor energy over the maneuver [torque rad].
    stats
        ``trials`` (``M`` tried and whether feasible), wall time...
    """

    params: SleighParams
    slip: Slip
    Omega: float
    tau_max: float
    v_mean: float
    angle: float
    objective: str
    samples_per_period: int
    A_c: float
    amplitudes: np.ndarray
    offsets: np.ndarray
    mesh_states: np.ndarray
    cruise_state: np.ndarray
    energy: float
    rotor_inertia: float | None = None
    rotor_speed_max: float | None = None
    stats: dict = field(default_factory=dict)

    @property
    def period(self) -> float:
        return 2 * math.pi / self.Omega

    @property
    def intervals(self) -> int:
        return len(self.amplitudes)

    @property
    def duration(self) -> float:
        """The maneuver's length ``M T / n_s`` [time]."""
        return self.intervals * self.period / self.samples_per_period

    def torque(self, t) -> np.ndarray:
        """The maneuver torque at ``t`` in ``[0, duration)`` (cruise outside) [torque]."""
        t = check_times("t", t)
        k = np.floor(t / (self.period / self.samples_per_period) + 1e-12).astype(int)
        inside = (k >= 0) & (k < self.intervals)
        kk = np.clip(k, 0, self.intervals - 1)
        a = np.where(inside, self.amplitudes[kk], self.A_c)
        return a * np.cos(self.Omega * t) + np.where(inside, self.offsets[kk], 0.0)

    @property
    def peak_torque(self) -> float:
        t = np.linspace(0, self.duration, 64 * self.intervals + 1)[:-1]
        return float(np.max(np.abs(self.torque(t))))

    def controller(self, t_start: float = 0.0) -> TurnPlayer:
        """Cruise, the maneuver from ``t_start`` (a multiple of ``T / n_s``), cruise."""
        return TurnPlayer(
            self.A_c,
            self.Omega,
            tuple(map(float, self.amplitudes)),
            tuple(map(float, self.offsets)),
            self.samples_per_period,
            float(t_start),
        )

    def to_dict(self) -> dict:
        return {
            "objective": self.objective,
            "angle_deg": math.degrees(self.angle),
            "v_mean": self.v_mean,
            "Omega": self.Omega,
            "tau_max": self.tau_max,
            "params": self.params.to_dict(),
            "slip": self.slip.to_dict(),
            "samples_per_period": self.samples_per_period,
            "A_c": self.A_c,
            "duration": self.duration,
            "duration_periods": self.duration / self.period,
            "energy": self.energy,
            "peak_torque": self.peak_torque,
            "rotor_inertia": self.rotor_inertia,
            "rotor_speed_max": self.rotor_speed_max,
            "amplitudes": self.amplitudes.tolist(),
            "offsets": self.offsets.tolist(),
            "stats": {k: v for k, v in self.stats.items() if k != "solver"},
        }

    def plot(self, ax=None) -> Figure:
        """Torque and heading over the maneuver (with the cruise before and after)."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        fig = ax[0].figure
        t = np.linspace(-self.period, self.duration + 2 * self.period, 2000)
        ax[0].plot(t, self.torque(t), color="C0")
        for s in (1, -1):
            ax[0].axhline(s * self.tau_max, color="0.6", lw=0.8)
        ax[0].set(xlabel="t", ylabel=r"$\tau$", title=f"{self.objective} turn: torque")
        tm = np.linspace(0, self.duration, self.intervals + 1)
        ax[1].plot(tm, np.degrees(self.mesh_states[:, 2]), ".-")
        ax[1].axhline(math.degrees(self.angle), color="0.6", lw=0.8)
        ax[1].set(xlabel="t", ylabel=r"$\theta$ [deg]", title="heading during the maneuver")
        fig.tight_layout()
        return fig

    def save(self, directory: str | Path, name: str = "optimal_turn") -> Path:
        """``<name>.json`` in ``directory``."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        write_json(d / f"{name}.json", self.to_dict())
        return d


# --------------------------------------------------------------------------- solving
@dataclass(frozen=True)
class _Cruise:
    A_c: float
    X: np.ndarray  # (n_s, n) states at the sample phases, mean heading 0


def _cruise(params, slip, v_mean, Omega, n_s, d, I_r) -> _Cruise:
    lc = amplitude_for_speed(params, v_mean, Omega=Omega, slip=slip, harmonics=6)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    A = float(lc.torque.A)
    orbit = periodic_orbit(
        params,
        CosineTorque(A=A, Omega=Omega),
        slip=slip,
        intervals=n_s,
        degree=d,
        heading=True,
        guess=lc,
    )
    T = orbit.period
    t_fine = np.linspace(0, T, 64 * n_s + 1)
    theta_bar = np.trapezoid(orbit.state(t_fine)[:, 2], t_fine) / T
    X = orbit.mesh_states[:-1].copy()
    X[:, 2] -= theta_bar
    if I_r is not None:  # Omega_r = -(1/I_r) int tau, zero mean (that of omega)
        t = np.arange(n_s) * T / n_s
        X = np.column_stack([X, -A * np.sin(Omega * t) / (Omega * I_r)])
    return _Cruise(A, X)


def _turn_bounds(S: _TurnStructure, cruise: _Cruise, angle: float, tau_max: float, size: int):
    lbx, ubx = np.full(size, -np.inf), np.full(size, np.inf)
    M, n, d = S.M, S.n, S.d
    lbx[: 2 * M], ubx[: 2 * M] = -2 * tau_max, 2 * tau_max
    start = cruise.X[0]
    end = cruise.X[M % S.n_s].copy()
    end[2] += angle
    i0 = 2 * M
    iM = 2 * M + M * (d + 1) * n
    lbx[i0 : i0 + n] = ubx[i0 : i0 + n] = start
    lbx[iM : iM + n] = ubx[iM : iM + n] = end
    return lbx, ubx


#: the starts of a turn NLP, cheap first: the cruise torque, then a constant offset toward
#: the turn of half the torque left above the cruise, then the cruise at full amplitude
TURN_STARTS = ("cruise", "offset", "full amplitude")
#: one solve of the turn: its structure, the decision vector and the stats
_Solved = tuple[_TurnStructure, np.ndarray, dict[str, Any]]


def _turn_guess(
    S: _TurnStructure, cruise: _Cruise, angle: float, size: int, start: str = "cruise",
    tau_max: float = 0.0,
) -> np.ndarray:  # fmt: skip
    mesh = collocation_mesh("legendre", S.d)
    M, n, d, n_s = S.M, S.n, S.d, S.n_s
    w = np.zeros(size)
    w[:M] = tau_max if start == "full amplitude" else cruise.A_c
    if start == "offset":
        w[M : 2 * M] = math.copysign(0.5 * (tau_max - cruise.A_c), angle)
    # cruise states at the collocation phases: linear between the sample states (a start)
    Xc = np.vstack([cruise.X, cruise.X[:1]])
    Xc[-1, 2] = cruise.X[0, 2]
    for k in range(M + 1):
        for j in range(d + 1 if k < M else 1):
            s = k + mesh.tau[j]
            i, frac = int(s) % n_s, s - int(s)
            x = (1 - frac) * Xc[i] + frac * Xc[i + 1]
            x = x.copy()
            x[2] += angle * s / M
            w[2 * M + k * (d + 1) * n + j * n : 2 * M + k * (d + 1) * n + (j + 1) * n] = x
    return w


def _validate(
    params: SleighParams,
    slip: Slip | None,
    angle: float,
    v_mean: float,
    Omega: float,
    tau_max: float,
    objective: str,
    I_r: float | None,
    w_max: float | None,
    n_s: int,
    d: int,
) -> tuple[Slip, float, float, float, float, float | None, float | None, int, int]:
    """The checked arguments of :func:`optimal_turn` (raises InvalidParameterError)."""
    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    angle = check_real("angle", angle, low=-math.pi, high=math.pi)
    if angle == 0.0:
        raise InvalidParameterError("angle", angle, "nonzero, |angle| <= pi")
    v_mean = check_positive("v_mean", v_mean)
    Omega = check_positive("Omega", Omega)
    tau_max = check_positive("tau_max", tau_max)
    if objective not in TURN_OBJECTIVES:
        raise InvalidParameterError("objective", objective, f"one of {TURN_OBJECTIVES}")
    I_r = None if I_r is None else check_positive("rotor_inertia", I_r)
    w_max = None if w_max is None else check_positive("rotor_speed_max", w_max)
    if w_max is not None and I_r is None:
        raise InvalidParameterError("rotor_speed_max", w_max, "None unless rotor_inertia given")
    n_s = check_int("samples_per_period", n_s, low=4, high=64)
    if n_s % 2:
        raise InvalidParameterError("samples_per_period", n_s, "even")
    d = check_int("degree", d, low=2, high=7)
    return slip, angle, v_mean, Omega, tau_max, I_r, w_max, n_s, d


def optimal_turn(
    params: SleighParams,
    *,
    angle: float,
    v_mean: float,
    Omega: float,
    tau_max: float,
    objective: str = "min_time",
    slip: Slip | None = None,
    rotor_inertia: float | None = None,
    rotor_speed_max: float | None = None,
    samples_per_period: int = 16,
    degree: int = 4,
    starts: str | int = "auto",
) -> OptimalTurn:
    """The fastest (or cheapest) change of mean heading by ``angle`` at mean speed ``v_mean``.

    Parameters
    ----------
    params
        The sleigh.
    angle
        The change of mean heading [rad], ``0 < |angle| <= pi``.
    v_mean
        The cruise's mean speed (18) before and after [length/time] (speed tracking).
    Omega
        The cruise frequency [rad/time].
    tau_max
        ``|tau| <= tau_max`` [torque], above the cruise amplitude.
    objective
        ``"min_time"`` or ``"min_energy"`` (see the module docstring).
    slip
        The slip (12), or ``None``.
    rotor_inertia, rotor_speed_max
        The rotor model and its relative speed bound (as :func:`optimize_gait`); the rotor
        also returns to its cruise speed.
    samples_per_period
        ``n_s``, even, in [4, 64]: the maneuver's intervals per period (the resolution
        of the final time).
    degree
        Collocation points per interval, in [2, 7].
    starts
        The effort of the globalized solve: each NLP (a number of intervals ``M``) is
        tried from the starts of :data:`TURN_STARTS` in turn until one converges (a
        feasibility question must not be answered "no" by one unlucky IPOPT path), and at
        the final ``M`` every start is solved and the best optimum kept. ``"auto"``
        (default): the first two; an int in [1, 3]: the first ``n``.

    Returns
    -------
    OptimalTurn
        ``stats["trials"]``: ``(M, feasible)`` per NLP tried; ``stats["starts"]``: per
        start at the final ``M`` its status and objective; ``stats["optima_spread"]``.

    Raises
    ------
    InvalidParameterError
        For a bad argument (named).
    ConvergenceError
        When no maneuver of up to 64 periods is found, or the final solve fails.
    """
    slip, angle, v_mean, Omega, tau_max, I_r, w_max, n_s, d = _validate(
        params, slip, angle, v_mean, Omega, tau_max, objective, rotor_inertia,
        rotor_speed_max, samples_per_period, degree,
    )  # fmt: skip
    n_starts = _turn_starts(starts)
    cruise = _cruise(params, slip, v_mean, Omega, n_s, d, I_r)
    if cruise.A_c >= tau_max:
        raise InvalidParameterError("tau_max", tau_max, f"> the cruise amplitude {cruise.A_c:.6g}")
    # the NLP's parameters, in the order of TURN_PARAMS
    p = np.array([params.m, params.b, params.c, params.alpha, slip.A_y, slip.B_y, Omega,
                  cruise.A_c, tau_max, I_r or 1.0, w_max or 1.0])  # fmt: skip

    def solve_from(M: int, obj: str, start: str):
        S = _TurnStructure(M, d, n_s, I_r is not None, w_max is not None, obj)
        solver, energy_fn, lbg, ubg, size = _turn_nlp(S)
        lbx, ubx = _turn_bounds(S, cruise, angle, tau_max, size)
        w, st = _solve(
            solver,
            what=f"optimal turn ({obj}, {M} intervals)",
            hint="more periods, a larger tau_max or a smaller angle",
            x0=_turn_guess(S, cruise, angle, size, start, tau_max),
            p=p,
            lbx=lbx,
            ubx=ubx,
            lbg=lbg,
            ubg=ubg,
        )
        return S, w, st | {"energy": float(energy_fn(w, p)), "start": start}

    def solve(M: int, obj: str):
        """The first start that converges (a feasibility answer), else the last error."""
        for i, start in enumerate(TURN_STARTS[:n_starts]):
            try:
                return solve_from(M, obj, start)
            except ConvergenceError:
                if i == n_starts - 1:
                    raise
        raise AssertionError("unreachable")  # pragma: no cover

    M_best, best, trials = _min_intervals(solve, n_s)
    if objective == "min_energy":
        best, M_best = _least_energy(solve, M_best, best, trials)
    best = _best_start(solve_from, best, TURN_STARTS[:n_starts])
    S, w, st = best
    # the result's fields the problem already fixes (the solve adds the rest)
    given = {"params": params, "slip": slip, "Omega": Omega, "tau_max": tau_max,
             "v_mean": v_mean, "angle": angle, "objective": objective,
             "samples_per_period": n_s, "rotor_inertia": I_r, "rotor_speed_max": w_max}  # fmt: skip
    return _turn_result(given, cruise, S, w, st, trials)


def _turn_starts(starts) -> int:
    """The number of starts of ``optimal_turn(starts=...)`` (raises InvalidParameterError)."""
    if isinstance(starts, str) and starts == "auto":
        return 2
    if isinstance(starts, str):
        allowed = f"'auto' or an int in [1, {len(TURN_STARTS)}]"
        raise InvalidParameterError("starts", starts, allowed)
    return check_int("starts", starts, low=1, high=len(TURN_STARTS))


def _min_intervals(solve, n_s: int):
    """Smallest feasible ``M`` (doubling from one period, then bisection)."""
    trials: list[tuple[int, bool]] = []

    def attempt(M: int) -> _Solved | None:
        try:
            out = solve(M, "min_time")
        except ConvergenceError:
            trials.append((M, False))
            return None
        trials.append((M, True))
        return out

    lo, M = 0, n_s
    best = attempt(M)
    while best is None:
        lo, M = M, 2 * M
        if M > MAX_PERIODS * n_s:
            raise ConvergenceError(
                f"no turn within {MAX_PERIODS} periods",
                status="infeasible",
                hint="raise tau_max or lower the angle",
                stats={"trials": trials},
            )
        best = attempt(M)
    hi = M
    while hi - lo > 1:
        mid = (lo + hi) // 2
        out = attempt(mid)
        if out is None:
            lo = mid
        else:
            hi, best = mid, out
    return hi, best, trials


def _best_start(
    solve_from: Callable[[int, str, str], _Solved], best: _Solved, starts: Sequence[str]
) -> _Solved:
    """At the final ``M``, every start solved: the lowest objective kept (within 1e-9
    relative, the earliest start), with the outcomes and their spread in the stats."""
    S, _, st = best
    found, outcomes = {st["start"]: best}, []
    for start in starts:
        if start not in found:
            try:
                found[start] = solve_from(S.M, S.objective, start)
            except ConvergenceError as exc:
                outcomes.append({"start": start, "status": str(exc.status), "objective": None})
                continue
        r = found[start][2]
        outcomes.append({"start": start, "status": r["status"], "objective": r["objective"],
                         "iterations": r["iterations"]})  # fmt: skip
    values = [r[2]["objective"] for r in found.values()]
    top = min(values)
    key = next(
        k for k in starts if k in found and found[k][2]["objective"] <= top + 1e-9 * abs(top)
    )
    S, w, st = found[key]
    spread = (max(values) - top) / max(abs(top), 1e-300)
    return S, w, st | {"starts": outcomes, "optima_spread": spread}


def _least_energy(solve, M_min: int, best, trials):
    results = []
    for f in (1.0, 1.25, 1.5, 2.0, 3.0):
        M = max(M_min, round(f * M_min))
        try:
            results.append((M, solve(M, "min_energy")))
            trials.append((M, True))
        except ConvergenceError:
            trials.append((M, False))
    if not results:
        raise ConvergenceError("minimum-energy turn", status="all solves failed", hint="")
    M, out = min(results, key=lambda r: r[1][2]["energy"])
    return out, M


def _turn_result(given: dict, cruise, S, w, st, trials) -> OptimalTurn:
    """The :class:`OptimalTurn` of a solve: ``given`` (the problem's fields) and the
    solution's waveform, mesh states and energy."""
    M, n, d = S.M, S.n, S.d
    idx = 2 * M + np.arange(M + 1)[:, None] * (d + 1) * n + np.arange(n)[None, :]
    x0 = cruise.X[0]
    return OptimalTurn(
        **given,
        A_c=cruise.A_c,
        amplitudes=w[:M].copy(),
        offsets=w[M : 2 * M].copy(),
        mesh_states=w[idx],
        cruise_state=np.array([x0[0], x0[1], 0.0, 0.0, x0[2]]),
        energy=st["energy"],
        stats=st | {"trials": trials},
    )
