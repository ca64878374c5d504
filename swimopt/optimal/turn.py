"""Optimal turns: change the mean heading by a given angle, fast or cheaply, under the limits.

The sleigh cruises on the straight limit cycle of the cosine ``A_c cos(Omega t)`` that
swims at ``v_ref`` (speed tracking, eq. (18)). At ``t = 0`` (a whole period) the maneuver starts;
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

The method's settings are one :class:`TurnSettings` (the ``[turn_optimal]`` table of a
problem file); the NLP's parameters and unknowns are the named layouts
``swimopt._symbolic.TURN`` and ``swimopt._symbolic.turn_decisions``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from .._io import write_json
from .._settings import resolve_settings
from .._symbolic import TURN, ParameterLayout, physical_fields, slip_velocity, turn_decisions
from .._validation import check_int, check_positive, check_real, check_times
from ..errors import ConvergenceError, InvalidParameterError
from ..periodic.collocation import collocation_mesh, periodic_orbit
from ..periodic.tracking import amplitude_for_speed
from ..sleigh.params import CosineTorque, SleighParams, Slip, require, resolve_slip
from ..torque import PlantState, TorqueCommand
from ._nlp import _nlpsol, _sleigh_rhs, _solve

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["OptimalTurn", "TurnPlayer", "TurnSettings", "optimal_turn"]

TURN_OBJECTIVES = ("min_time", "min_energy")
#: the NLP's parameter names, in ``swimopt._symbolic.TURN``'s order (kept for callers)
TURN_PARAMS = TURN.names
MAX_PERIODS = 64
#: the starts of a turn NLP, cheap first: the cruise torque, then a constant offset toward
#: the turn of half the torque left above the cruise, then the cruise at full amplitude
TURN_STARTS = ("cruise", "offset", "full amplitude")


@dataclass(frozen=True, kw_only=True)
class TurnSettings:
    """The settings of :func:`optimal_turn` (the ``[turn_optimal]`` table of a problem file).

    Parameters
    ----------
    angle
        The change of mean heading [rad], ``0 < |angle| <= pi`` (a problem file writes it in
        radians: 90 degrees is ``1.5707963267948966``).
    v_ref
        The cruise's mean speed (18) before and after [length/time], > 0 (speed tracking).
    tau_max
        ``|tau| <= tau_max`` [torque], > 0 and above the cruise amplitude.
    objective
        ``"min_time"`` (default) or ``"min_energy"`` (see :mod:`swimopt.optimal.turn`).
    rotor_inertia, rotor_speed_max
        The rotor model and its relative speed bound (as
        :func:`~swimopt.optimal.optimize_gait`), > 0 each, or None (default: no rotor, no
        bound; a bound needs the rotor); the rotor also returns to its cruise speed.
    samples_per_period
        ``n_s``, even, in [4, 64] (default 16): the maneuver's intervals per period (the
        resolution of the final time).
    degree
        Collocation points per interval, in [2, 7] (default 4).
    starts
        The effort of the globalized solve: each NLP (a number of intervals ``M``) is tried
        from the starts of ``TURN_STARTS`` in turn until one converges (a feasibility
        question must not be answered "no" by one unlucky IPOPT path), and at the final
        ``M`` every start is solved and the best optimum kept. ``"auto"`` (default): the
        first two; an int in [1, 3]: the first ``n``.
    """

    angle: float
    v_ref: float
    tau_max: float
    objective: str = "min_time"
    rotor_inertia: float | None = None
    rotor_speed_max: float | None = None
    samples_per_period: int = 16
    degree: int = 4
    starts: str | int = "auto"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        angle = check_real("angle", self.angle, low=-math.pi, high=math.pi)
        if angle == 0.0:
            raise InvalidParameterError("angle", angle, "nonzero, |angle| <= pi")
        set_(self, "angle", angle)
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "tau_max", check_positive("tau_max", self.tau_max))
        if not isinstance(self.objective, str) or self.objective not in TURN_OBJECTIVES:
            raise InvalidParameterError("objective", self.objective, f"one of {TURN_OBJECTIVES}")
        I_r, w_max = self.rotor_inertia, self.rotor_speed_max
        set_(self, "rotor_inertia", None if I_r is None else check_positive("rotor_inertia", I_r))
        w_max = None if w_max is None else check_positive("rotor_speed_max", w_max)
        if w_max is not None and self.rotor_inertia is None:
            raise InvalidParameterError("rotor_speed_max", w_max, "None unless rotor_inertia given")
        set_(self, "rotor_speed_max", w_max)
        n_s = check_int("samples_per_period", self.samples_per_period, low=4, high=64)
        if n_s % 2:
            raise InvalidParameterError("samples_per_period", n_s, "even")
        set_(self, "samples_per_period", n_s)
        set_(self, "degree", check_int("degree", self.degree, low=2, high=7))
        _turn_starts(self.starts)  # checked here, counted where the solve runs

    @property
    def start_count(self) -> int:
        """How many of ``TURN_STARTS`` each NLP may try (``starts`` resolved)."""
        return _turn_starts(self.starts)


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


def _decisions(S: _TurnStructure) -> ParameterLayout:
    """The named blocks of this structure's decision vector."""
    return turn_decisions(S.M, S.d, S.n)


@lru_cache(maxsize=128)
def _turn_nlp(S: _TurnStructure) -> tuple[Any, ca.Function, np.ndarray, np.ndarray, int]:
    """The collocated maneuver NLP: unknowns ``(a[M], u[M], X_0, Z_0, ..., X_M)`` in the
    blocks of ``swimopt._symbolic.turn_decisions``, parameters ``swimopt._symbolic.TURN``."""
    mesh = collocation_mesh("legendre", S.d)
    _, bq = mesh.runge_kutta()
    n, M, d = S.n, S.M, S.d
    layout = _decisions(S)
    w = ca.SX.sym("w", layout.size)
    v = layout.unpack(w)
    p = TURN.symbol()
    q = TURN.unpack(p)
    phys = [q.m, q.b, q.c, q.alpha]
    Om = q.Omega
    h = 2 * ca.pi / Om / S.n_s
    amplitudes, offsets = ca.vertsplit(v.a), ca.vertsplit(v.u)

    energy: Any  # 0, then a CasADi expression
    reg: Any
    g, lo, hi, energy, reg = [], [], [], 0, 0
    for k, (a_k, u_k) in enumerate(zip(amplitudes, offsets, strict=True)):
        pts = [v[f"X{k}"], *ca.vertsplit(v[f"Z{k}"], n)]
        for j in range(d):
            t = (k + mesh.tau[j + 1]) * h
            tau = a_k * ca.cos(Om * t) + u_k
            wt = Om * t
            u_y, du_y = slip_velocity(q.A_y, q.B_y, ca.sin(wt), ca.cos(wt), Om)
            I_r = q.I_r if S.rotor else None
            f = ca.vertcat(*_sleigh_rhs(pts[j + 1], tau, u_y, du_y, phys, rotor_inertia=I_r))
            g.append(sum(mesh.C[r, j] * pts[r] for r in range(d + 1)) - h * f)
            lo += [0.0] * n
            hi += [0.0] * n
            _, om, _, *rotor = ca.vertsplit(pts[j + 1])  # (u_x, omega, theta[, Omega_r])
            if S.rotor:
                (w_r,) = rotor  # the rotor's absolute speed
                power = tau * (om - w_r)
            else:
                power = tau * om
            energy += h * bq[j] * power
            if S.rotor_bound:  # (only with a rotor)
                g.append((w_r - om) / q.w_max)
                lo.append(-1.0)
                hi.append(1.0)
        g.append(v[f"X{k + 1}"] - sum(mesh.D[r] * pts[r] for r in range(d + 1)))
        lo += [0.0] * n
        hi += [0.0] * n
        for t in (k * h, (k + 1) * h):  # the torque bound, exact (monotone in the interval)
            g.append((a_k * ca.cos(Om * t) + u_k) / q.tau_max)
            lo.append(-1.0)
            hi.append(1.0)
        reg += h * ((a_k - q.A_c) ** 2 + u_k**2) / q.tau_max**2
    f_obj = reg if S.objective == "min_time" else energy + 1e-6 * reg
    solver = _nlpsol(
        f"turn_{S.objective}_{M}",
        {"x": w, "p": p, "f": f_obj, "g": ca.vertcat(*g)},
        {"ipopt.max_iter": 250, "ipopt.tol": 1e-9, "ipopt.constr_viol_tol": 1e-9},
    )
    energy_fn = ca.Function("turn_energy", [w, p], [energy])
    return solver, energy_fn, np.array(lo), np.array(hi), layout.size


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
    params, slip, Omega
        The sleigh, its slip (12) and the cruise frequency [rad/time].
    settings
        The method's :class:`TurnSettings` (``angle``, ``v_ref``, ``tau_max``, ``objective``,
        ...; each also readable as an attribute of the turn).
    A_c
        The cruise amplitude (speed tracking at ``v_ref``) [torque].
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
    settings: TurnSettings
    A_c: float
    amplitudes: np.ndarray
    offsets: np.ndarray
    mesh_states: np.ndarray
    cruise_state: np.ndarray
    energy: float
    stats: dict = field(default_factory=dict)

    @property
    def angle(self) -> float:
        """The change of mean heading [rad]."""
        return self.settings.angle

    @property
    def v_ref(self) -> float:
        """The cruise's mean speed (18) [length/time]."""
        return self.settings.v_ref

    @property
    def v_mean(self) -> float:
        """Deprecated name of ``v_ref`` (one release)."""
        warnings.warn(
            "OptimalTurn.v_mean is deprecated: read OptimalTurn.v_ref", DeprecationWarning, 2
        )
        return self.settings.v_ref

    @property
    def tau_max(self) -> float:
        """The torque limit [torque]."""
        return self.settings.tau_max

    @property
    def objective(self) -> str:
        """``"min_time"`` or ``"min_energy"``."""
        return self.settings.objective

    @property
    def samples_per_period(self) -> int:
        """``n_s``: the maneuver's intervals per period."""
        return self.settings.samples_per_period

    @property
    def rotor_inertia(self) -> float | None:
        """The rotor's inertia, or None (no rotor)."""
        return self.settings.rotor_inertia

    @property
    def rotor_speed_max(self) -> float | None:
        """The rotor's relative speed bound, or None."""
        return self.settings.rotor_speed_max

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

    def torque(self, t: float | np.ndarray) -> np.ndarray:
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
            "v_ref": self.v_ref,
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

    def plot(self, ax: Any = None) -> Figure:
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


#: the heading's column in the states ``(u_x, omega, theta[, Omega_r])``
_THETA = 2


def _cruise(params: SleighParams, slip: Slip, Omega: float, s: TurnSettings) -> _Cruise:
    """The cruise limit cycle at ``s.v_ref`` (speed tracking), sampled at the ``n_s`` phases."""
    n_s, I_r = s.samples_per_period, s.rotor_inertia
    lc = amplitude_for_speed(params, s.v_ref, Omega=Omega, slip=slip, harmonics=6)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    A = float(lc.torque.A)
    orbit = periodic_orbit(
        params,
        CosineTorque(A=A, Omega=Omega),
        slip=slip,
        intervals=n_s,
        degree=s.degree,
        heading=True,
        guess=lc,
    )
    T = orbit.period
    t_fine = np.linspace(0, T, 64 * n_s + 1)
    theta_bar = np.trapezoid(orbit.state(t_fine)[:, _THETA], t_fine) / T
    X = orbit.mesh_states[:-1].copy()
    X[:, _THETA] -= theta_bar
    if I_r is not None:  # Omega_r = -(1/I_r) int tau, zero mean (that of omega)
        t = np.arange(n_s) * T / n_s
        X = np.column_stack([X, -A * np.sin(Omega * t) / (Omega * I_r)])
    return _Cruise(A, X)


def _turn_bounds(
    S: _TurnStructure, cruise: _Cruise, angle: float, tau_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """The decision vector's bounds: ``|a_k|, |u_k| <= 2 tau_max``, the maneuver from the
    cruise at ``t = 0`` to the cruise turned by ``angle`` at its end phase."""
    layout = _decisions(S)
    sizes = dict(layout.fields)
    lo = {name: np.full(size, -np.inf) for name, size in sizes.items()}
    hi = {name: np.full(size, np.inf) for name, size in sizes.items()}
    for name in ("a", "u"):
        lo[name], hi[name] = np.full(S.M, -2 * tau_max), np.full(S.M, 2 * tau_max)
    end = cruise.X[S.M % S.n_s].copy()
    end[_THETA] += angle
    lo["X0"] = hi["X0"] = cruise.X[0]
    lo[f"X{S.M}"] = hi[f"X{S.M}"] = end
    return layout.pack(**lo), layout.pack(**hi)


#: one solve of the turn: its structure, the decision vector and the stats
_Solved = tuple[_TurnStructure, np.ndarray, dict[str, Any]]


def _turn_guess(
    S: _TurnStructure, cruise: _Cruise, angle: float, *, start: str, tau_max: float
) -> np.ndarray:
    """The start ``start`` of ``TURN_STARTS``: its torque, and the cruise states
    (linear between the sample states) turned gradually by ``angle``."""
    mesh = collocation_mesh("legendre", S.d)
    M, d, n_s = S.M, S.d, S.n_s
    a = np.full(M, tau_max if start == "full amplitude" else cruise.A_c)
    u = np.zeros(M)
    if start == "offset":
        u[:] = math.copysign(0.5 * (tau_max - cruise.A_c), angle)
    # cruise states at the collocation phases: linear between the sample states (a start)
    Xc = np.vstack([cruise.X, cruise.X[:1]])
    Xc[-1, _THETA] = cruise.X[0, _THETA]

    def state(s: float) -> np.ndarray:
        i, frac = int(s) % n_s, s - int(s)
        x = (1 - frac) * Xc[i] + frac * Xc[i + 1]
        x[_THETA] += angle * s / M
        return x

    blocks: dict[str, np.ndarray] = {"a": a, "u": u, f"X{M}": state(M + mesh.tau[0])}
    for k in range(M):
        blocks[f"X{k}"] = state(k + mesh.tau[0])
        blocks[f"Z{k}"] = np.concatenate([state(k + mesh.tau[j]) for j in range(1, d + 1)])
    return _decisions(S).pack(**blocks)


def _deprecated_names(shorthand: dict[str, Any], caller: str) -> dict[str, Any]:
    """``shorthand`` with the old keyword ``v_mean`` renamed ``v_ref`` (one release, with a
    DeprecationWarning; both at once is an error)."""
    if "v_mean" not in shorthand:
        return shorthand
    if "v_ref" in shorthand:
        raise TypeError(f"{caller}() got both v_ref and its deprecated name v_mean")
    warnings.warn(
        f"{caller}(v_mean=...) is deprecated: the mean speed is v_ref", DeprecationWarning, 3
    )
    out = dict(shorthand)
    out["v_ref"] = out.pop("v_mean")
    return out


def optimal_turn(
    params: SleighParams,
    Omega: float,
    settings: TurnSettings | None = None,
    *,
    slip: Slip | None = None,
    **shorthand: Any,
) -> OptimalTurn:
    """The fastest (or cheapest) change of mean heading by ``angle`` at mean speed ``v_ref``.

    Parameters
    ----------
    params
        The sleigh.
    Omega
        The cruise frequency [rad/time], > 0.
    settings
        The method's :class:`TurnSettings` (``angle`` [rad], ``v_ref``, ``tau_max``,
        ``objective``, the rotor, ``samples_per_period``, ``degree``, ``starts``).
    slip
        The slip (12), or ``None``.
    **shorthand
        Fields of :class:`TurnSettings` as keywords, replacing those of ``settings``
        (``optimal_turn(params, 1.0, angle=pi / 2, v_ref=0.2, tau_max=1.0)``).
        ``v_mean`` is the deprecated name of ``v_ref`` (a DeprecationWarning).

    Returns
    -------
    OptimalTurn
        ``stats["trials"]``: ``(M, feasible)`` per NLP tried; ``stats["starts"]``: per
        start at the final ``M`` its status and objective; ``stats["optima_spread"]``.

    Raises
    ------
    InvalidParameterError
        For a bad argument (named), or ``tau_max`` not above the cruise amplitude.
    ConvergenceError
        When no maneuver of up to 64 periods is found, or the final solve fails.
    """
    shorthand = _deprecated_names(shorthand, "optimal_turn")
    s = resolve_settings(TurnSettings, settings, shorthand, caller="optimal_turn")
    require("params", params, SleighParams)
    slip = resolve_slip(slip)
    Omega = check_positive("Omega", Omega)
    cruise = _cruise(params, slip, Omega, s)
    if cruise.A_c >= s.tau_max:
        raise InvalidParameterError(
            "tau_max", s.tau_max, f"> the cruise amplitude {cruise.A_c:.6g}"
        )
    p = TURN.pack(
        **physical_fields(params, slip),
        Omega=Omega,
        A_c=cruise.A_c,
        tau_max=s.tau_max,
        I_r=s.rotor_inertia or 1.0,
        w_max=s.rotor_speed_max or 1.0,
    )
    starts = TURN_STARTS[: s.start_count]

    def solve_from(M: int, obj: str, start: str) -> _Solved:
        S = _TurnStructure(
            M,
            s.degree,
            s.samples_per_period,
            s.rotor_inertia is not None,
            s.rotor_speed_max is not None,
            obj,
        )
        solver, energy_fn, lbg, ubg, _ = _turn_nlp(S)
        lbx, ubx = _turn_bounds(S, cruise, s.angle, s.tau_max)
        w, st = _solve(
            solver,
            what=f"optimal turn ({obj}, {M} intervals)",
            hint="more periods, a larger tau_max or a smaller angle",
            x0=_turn_guess(S, cruise, s.angle, start=start, tau_max=s.tau_max),
            p=p,
            lbx=lbx,
            ubx=ubx,
            lbg=lbg,
            ubg=ubg,
        )
        return S, w, st | {"energy": float(energy_fn(w, p)), "start": start}

    def solve(M: int, obj: str) -> _Solved:
        """The first start that converges (a feasibility answer), else the last error."""
        for i, start in enumerate(starts):
            try:
                return solve_from(M, obj, start)
            except ConvergenceError:
                if i == len(starts) - 1:
                    raise
        raise AssertionError("unreachable")  # pragma: no cover

    M_best, best, trials = _min_intervals(solve, s.samples_per_period)
    if s.objective == "min_energy":
        best, M_best = _least_energy(solve, M_best, best, trials)
    best = _best_start(solve_from, best, starts)
    return _turn_result(s, cruise, best, trials, params=params, slip=slip, Omega=Omega)


def _turn_starts(starts: object) -> int:
    """The number of starts of ``optimal_turn(starts=...)`` (raises InvalidParameterError)."""
    if isinstance(starts, str) and starts == "auto":
        return 2
    if isinstance(starts, str):
        allowed = f"'auto' or an int in [1, {len(TURN_STARTS)}]"
        raise InvalidParameterError("starts", starts, allowed)
    return check_int("starts", starts, low=1, high=len(TURN_STARTS))


def _min_intervals(
    solve: Callable[[int, str], _Solved], n_s: int
) -> tuple[int, _Solved, list[tuple[int, bool]]]:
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
        outcomes.append(
            {
                "start": start,
                "status": r["status"],
                "objective": r["objective"],
                "iterations": r["iterations"],
            }
        )
    values = [r[2]["objective"] for r in found.values()]
    top = min(values)
    key = next(
        k for k in starts if k in found and found[k][2]["objective"] <= top + 1e-9 * abs(top)
    )
    S, w, st = found[key]
    spread = (max(values) - top) / max(abs(top), 1e-300)
    return S, w, st | {"starts": outcomes, "optima_spread": spread}


def _least_energy(
    solve: Callable[[int, str], _Solved],
    M_min: int,
    best: _Solved,
    trials: list[tuple[int, bool]],
) -> tuple[_Solved, int]:
    """The least-energy solve over ``M in {1, 1.25, 1.5, 2, 3} x M_min`` (``trials`` grows)."""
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


def _turn_result(
    s: TurnSettings,
    cruise: _Cruise,
    best: _Solved,
    trials: list[tuple[int, bool]],
    *,
    params: SleighParams,
    slip: Slip,
    Omega: float,
) -> OptimalTurn:
    """The :class:`OptimalTurn` of a solve: the problem, and the solution's waveform, mesh
    states and energy (read from the named blocks of the decision vector)."""
    S, w, st = best
    v = _decisions(S).unpack(w)
    u_x, omega, theta, *_ = cruise.X[0]  # the cruise at t = 0
    return OptimalTurn(
        params=params,
        slip=slip,
        Omega=Omega,
        settings=s,
        A_c=cruise.A_c,
        amplitudes=np.atleast_1d(v.a).copy(),
        offsets=np.atleast_1d(v.u).copy(),
        mesh_states=np.vstack([v[f"X{k}"] for k in range(S.M + 1)]),
        cruise_state=np.array([u_x, omega, 0.0, 0.0, theta]),
        energy=st["energy"],
        stats=st | {"trials": trials},
    )
