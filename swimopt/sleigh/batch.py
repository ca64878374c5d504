"""Batch simulation: many sleighs at once, vectorized over parameter sets and initial states.

One fixed-step explicit Runge-Kutta march advances ``n`` sleighs together, each state
component a numpy array over the parameter-set axis, so the Python overhead of a step is
paid once for all sets. The right-hand side is the single definition of eqs. (7)-(11) in
:mod:`swimopt.sleigh.model` (:func:`velocity_rhs`, :func:`pose_rhs`), here on numpy arrays.

Open-loop ``"rk8"`` runs (the default) go to compiled code instead
(:func:`swimopt.sleigh.compiled.batch_open_loop`: the SX step's instructions emitted as C
loops over 4 sets, SIMD): 0.125 s CPU for 1,000 sleighs x 100 periods against 1.4 s for ONE
scipy DOP853 solve of all of them stacked at the same accuracy (``benchmarks/bench_batch.py``,
2026-12-23). Feedback and ``"rk4"`` runs, and ``compiled_path=False``, march in numpy.

Why numpy and not CasADi ``map`` (measured, 1,000 sleighs x 100 periods, the same RK4
step, 64 steps per period; ``python benchmarks/bench_batch.py --casadi`` repeats it): the
numpy march took 4.6 s; the RK4 step as a CasADi SX Function mapped over the 1,000 sets
took 28 s in CasADi's virtual machine (``mapaccum`` over a period, ``map`` over the sets)
and 10 s JIT-compiled (gcc -O2), on the same loaded 2-core machine. Why fixed steps: the
sleigh is smooth and not stiff (its time scales ``m/c``, ``alpha/(m b u)``, ``1/Omega`` are
of one order), so a step tied to the forcing period costs no more than an adaptive one
and needs no per-set step control, and it puts the samples of the integral heading law
(19) on step boundaries: the held feedback torque is constant within every step, so the
method keeps its order through the zero-order hold. Why 8th order by default: at a
relative error of the mean speed of 1e-6 the 12-stage Dormand-Prince formula needs 6
steps per period (72 evaluations) where RK4 needs 64 (256 evaluations).

Per-period averages (eqs. (17)-(18)) come from two quadrature states integrated with
the motion, ``int theta dt`` and ``int u_x dt``, so they carry the integrator's order too.
"""

from __future__ import annotations

import itertools
import time as _time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import DOP853 as _DOP853
from tqdm.auto import tqdm

from .._io import atomic_path
from .._symbolic import slip_velocity
from .._validation import check_array, check_int, check_real, check_size, make_folder
from ..errors import InvalidParameterError, SimulationError
from ..torque import HeadingErrorWindow, reference_heading
from . import compiled
from .model import STATE_NAMES, pose_rhs, velocity_rhs
from .params import CosineTorque, SleighParams, Slip, resolve_slip

if TYPE_CHECKING:  # annotations only: xarray is imported on first use (import cost)
    import xarray as xr

__all__ = [
    "MAX_BATCH_STATES",
    "MAX_BATCH_STEPS",
    "MAX_STEPS_PER_PERIOD",
    "BatchResult",
    "IntegralFeedback",
    "simulate_batch",
]

#: the most fixed steps per forcing period (and feedback samples per period): the rk8
#: error is 3e-10 at 16 already; 1e9 ran without end. Raise it
#: (``swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD = ...``) if ever needed.
MAX_STEPS_PER_PERIOD = 1024
#: the most time steps of one batch (``n_periods * steps_per_period``; every step is one
#: vectorized Runge-Kutta step over all sets, about 1 ms): raise it
#: (``swimopt.sleigh.batch.MAX_BATCH_STEPS = ...``) for a longer run
MAX_BATCH_STEPS = 10_000_000
#: the most states a batch holds, ``n * (n_periods + 16)`` (the period boundaries, the
#: state and its 13 Runge-Kutta stages; 7 floats each: 10**7 are 560 MB); a larger batch
#: ran out of memory. Raise it
#: (``swimopt.sleigh.batch.MAX_BATCH_STATES = ...``) or split the batch.
MAX_BATCH_STATES = 10_000_000


@dataclass(frozen=True)
class Tableau:
    """The Butcher tableau of an explicit Runge-Kutta method."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


# "rk8": the 12-stage, 8th-order Dormand-Prince formula that scipy's adaptive DOP853
# uses, here with a fixed step (its error estimators are not needed); "rk4": classical.
TABLEAUS = {
    "rk8": Tableau(A=np.asarray(_DOP853.A), B=np.asarray(_DOP853.B), C=np.asarray(_DOP853.C)),
    "rk4": Tableau(
        A=np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]]),
        B=np.array([1, 2, 2, 1]) / 6.0,
        C=np.array([0, 0.5, 0.5, 1.0]),
    ),
}


@dataclass(frozen=True, kw_only=True)
class IntegralFeedback:
    """The integral heading law (19)-(20) as the batch simulator applies it.

    ``tau = A cos(Omega t) + tau_I`` with ``tau_I = -K_I * (trapezoidal integral of
    theta - theta_r over the last period)``, sampled ``samples_per_period`` times per
    period and held in between: the same discrete law as
    :class:`swimopt.controllers.IntegralHeading`, vectorized.

    Parameters
    ----------
    K_I
        Integral gain(s) [torque/(rad time)], >= 0: one number, or one per parameter set.
    times
        Switching times of the reference heading, increasing, the first 0 [time].
    headings
        The reference heading from each switching time on [rad].
    samples_per_period
        Feedback updates per forcing period, >= 4.
    """

    K_I: float | np.ndarray
    times: tuple[float, ...] = (0.0,)
    headings: tuple[float, ...] = (0.0,)
    samples_per_period: int = 32

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        gains = check_array("K_I", self.K_I)
        if gains.ndim > 1 or np.any(gains < 0):
            raise InvalidParameterError("K_I", self.K_I, "a number >= 0 or a 1-d array of them")
        set_(self, "K_I", float(gains) if gains.ndim == 0 else gains)
        times = tuple(check_real(f"times[{i}]", t, low=0.0) for i, t in enumerate(self.times))
        heads = tuple(check_real(f"headings[{i}]", h) for i, h in enumerate(self.headings))
        if not times or times[0] != 0.0 or len(times) != len(heads):
            raise InvalidParameterError(
                "times/headings", (self.times, self.headings), "equal lengths, times[0] = 0"
            )
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise InvalidParameterError("times", times, "strictly increasing")
        set_(self, "times", times)
        set_(self, "headings", heads)
        set_(
            self,
            "samples_per_period",
            check_size(
                "samples_per_period",
                self.samples_per_period,
                low=4,
                high=MAX_STEPS_PER_PERIOD,
                setting="swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD",
            ),
        )

    @classmethod
    def from_law(cls, law) -> IntegralFeedback:
        """From an :class:`~swimopt.controllers.IntegralHeading` (read by attribute, so
        this module does not import the controllers)."""
        try:
            return cls(
                K_I=law.K_I,
                times=tuple(law.schedule.times),
                headings=tuple(law.schedule.headings),
                samples_per_period=law.samples_per_period,
            )
        except AttributeError:
            raise InvalidParameterError(
                "law", law, "an IntegralHeading (K_I, schedule, samples_per_period)"
            ) from None

    def reference(self, t: float | np.ndarray) -> np.ndarray | np.float64:
        """The reference heading at times ``t`` [rad]."""
        return reference_heading(self.times, self.headings, t)

    def window(self, n: int, sample_time: float | np.ndarray) -> HeadingErrorWindow:
        """An empty window of the law (19) for ``n`` sets sampled every ``sample_time``
        [time] (one number, or one per set)."""
        return HeadingErrorWindow(self.samples_per_period, sample_time, n)

    def held_torque(
        self, window: HeadingErrorWindow, t: float, theta: np.ndarray, gains: np.ndarray
    ) -> np.ndarray:
        """One sample of the law (19) for every set: the headings ``theta`` [rad] at ``t``
        [time] into ``window``; returns the held ``tau_I`` [torque], shape ``(n,)``, the
        torque :class:`~swimopt.controllers.IntegralHeading` commands for the same samples."""
        window.push(theta - self.reference(t))
        return window.torque(gains)


@dataclass(frozen=True)
class BatchResult:
    """Many sleigh runs, sampled once per forcing period.

    Arrays have the parameter-set axis first (``n`` sets); ``period`` runs over the
    ``n_periods`` whole periods ``[k T_i, (k + 1) T_i]`` of each set's own period ``T_i``.

    Attributes
    ----------
    params
        The ``n`` sleighs.
    A, Omega
        ``(n,)``: each set's forcing amplitude [torque] and frequency [rad/time].
    slip
        The ``n`` slips (12).
    period_state
        ``(n, n_periods + 1, 5)``: ``(u_x, omega, x, y, theta)`` at each period boundary.
    mean_speed
        ``(n, n_periods)``: eq. (18), the displacement over the period projected on the
        period's mean heading, over ``T`` [length/time].
    mean_heading
        ``(n, n_periods)``: the heading averaged over each period [rad].
    mean_u_x
        ``(n, n_periods)``: ``u_x`` averaged over each period [length/time].
    max_abs_tau_feedback
        ``(n,)``: the largest held feedback torque ``|tau_I|`` (0 in open loop) [torque].
    stats
        ``method``, ``steps_per_period``, ``wall_time_s``, ``feedback``.
    """

    params: tuple[SleighParams, ...]
    A: np.ndarray
    Omega: np.ndarray
    slip: tuple[Slip, ...]
    period_state: np.ndarray
    mean_speed: np.ndarray
    mean_heading: np.ndarray
    mean_u_x: np.ndarray
    max_abs_tau_feedback: np.ndarray
    stats: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in (
            "A",
            "Omega",
            "period_state",
            "mean_speed",
            "mean_heading",
            "mean_u_x",
            "max_abs_tau_feedback",
        ):
            value = getattr(self, name)
            if not isinstance(value, np.ndarray) or value.dtype.kind != "f":
                raise InvalidParameterError(name, type(value).__name__, "a float numpy array")
            value.setflags(write=False)
        if not isinstance(self.params, tuple) or not isinstance(self.slip, tuple):
            raise InvalidParameterError("params/slip", (self.params, self.slip), "tuples")
        if not isinstance(self.stats, dict):
            raise InvalidParameterError("stats", self.stats, "a dict")

    @property
    def n_sets(self) -> int:
        return len(self.params)

    @property
    def n_periods(self) -> int:
        return self.mean_speed.shape[1]

    @property
    def period(self) -> np.ndarray:
        """``(n,)``: ``2 pi / Omega`` [time]."""
        return 2.0 * np.pi / self.Omega

    def final_mean_speed(self, periods: int = 1) -> np.ndarray:
        """``(n,)``: eq. (18) averaged over the last ``periods`` periods [length/time]."""
        periods = check_int("periods", periods, low=1, high=self.n_periods)
        return self.mean_speed[:, -periods:].mean(axis=1)

    def to_dataset(self) -> xr.Dataset:
        """The result as an :class:`xarray.Dataset` with dimensions ``set``, ``period``,
        ``boundary`` and ``state``; the parameters are coordinates on ``set``."""
        import xarray as xr

        coords = {
            "set": np.arange(self.n_sets),
            "period": np.arange(self.n_periods),
            "boundary": np.arange(self.n_periods + 1),
            "state": list(STATE_NAMES),
        }
        for key in ("m", "b", "c", "alpha"):
            coords[key] = ("set", np.array([getattr(p, key) for p in self.params]))
        coords["A"] = ("set", np.asarray(self.A))
        coords["Omega"] = ("set", np.asarray(self.Omega))
        coords["A_y"] = ("set", np.array([s.A_y for s in self.slip]))
        coords["B_y"] = ("set", np.array([s.B_y for s in self.slip]))
        data = {
            "mean_speed": (("set", "period"), np.asarray(self.mean_speed)),
            "mean_heading": (("set", "period"), np.asarray(self.mean_heading)),
            "mean_u_x": (("set", "period"), np.asarray(self.mean_u_x)),
            "period_state": (("set", "boundary", "state"), np.asarray(self.period_state)),
            "max_abs_tau_feedback": ("set", np.asarray(self.max_abs_tau_feedback)),
        }
        attrs = {k: v for k, v in self.stats.items() if isinstance(v, int | float | str)}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def save(self, directory: str | Path, name: str = "batch") -> Path:
        """Write ``<name>.nc`` (netCDF) into ``directory``; returns the directory."""
        d = Path(directory)
        make_folder("directory", directory)
        with atomic_path(d / f"{name}.nc") as tmp:
            self.to_dataset().to_netcdf(tmp)
        return d

    def plot(self, ax=None, *, max_lines: int = 200):
        """The per-period mean speed (18) of (up to ``max_lines``) sets against the period."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(5, 4))
        else:
            fig = ax.figure
        k = np.arange(1, self.n_periods + 1)
        for row in self.mean_speed[:max_lines]:
            ax.plot(k, row, lw=0.5, alpha=0.4)
        ax.set_xlabel("period")
        ax.set_ylabel("mean speed (18)")
        ax.set_title(f"{self.n_sets} sleighs", fontsize=10)
        return fig


def _broadcast(name: str, value, kind: type) -> list:
    items = [value] if isinstance(value, kind) else value
    if not isinstance(items, Sequence) or isinstance(items, str) or not items:
        raise InvalidParameterError(name, value, f"a {kind.__name__} or a non-empty sequence")
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise InvalidParameterError(f"{name}[{i}]", item, f"a {kind.__name__}")
    return list(items)


def _batch_rhs(
    p: Mapping[str, np.ndarray],
    A: np.ndarray,
    Omega: np.ndarray,
    A_y: np.ndarray,
    B_y: np.ndarray,
) -> Callable[[np.ndarray, np.ndarray, np.ndarray | float], np.ndarray]:
    """``(t, S, offset) -> dS/dt`` of all sets, eqs. (7)-(12), with the quadratures of
    ``theta`` and ``u_x`` (the state ``S`` is ``(7, n)``)."""
    with_slip = bool(np.any(A_y) or np.any(B_y))

    def rhs(t: np.ndarray, S: np.ndarray, offset: np.ndarray | float) -> np.ndarray:
        wt = Omega * t
        if with_slip:
            sin_wt, cos_wt = np.sin(wt), np.cos(wt)
            u_y, du_y = slip_velocity(A_y, B_y, sin_wt, cos_wt, Omega)  # eq. (12)
        else:
            cos_wt, u_y, du_y = np.cos(wt), 0.0, 0.0
        u_x, omega, theta = S[0], S[1], S[4]
        du_x, domega = velocity_rhs(
            u_x,
            omega,
            A * cos_wt + offset,
            u_y,
            du_y,
            m=p["m"],
            b=p["b"],
            c=p["c"],
            alpha=p["alpha"],
        )
        dx, dy, dtheta = pose_rhs(u_x, omega, theta, u_y, b=p["b"])
        return np.array([du_x, domega, dx, dy, dtheta, theta, u_x])

    return rhs


def _check_run(
    n_periods: int,
    n: int,
    *,
    feedback: IntegralFeedback | None,
    steps_per_period: int | None,
) -> int:
    """The checked steps per period of a batch of ``n`` sets over ``n_periods`` (its work
    bounded, the feedback's sampling fitting the steps)."""
    if feedback is not None and not isinstance(feedback, IntegralFeedback):
        raise InvalidParameterError("feedback", feedback, "an IntegralFeedback or None")
    if steps_per_period is None:
        steps_per_period = 8 if feedback is None else feedback.samples_per_period
    spp = check_size(
        "steps_per_period",
        steps_per_period,
        low=4,
        high=MAX_STEPS_PER_PERIOD,
        setting="swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD",
    )
    _check_work(n_periods, spp, n)
    _check_feedback(feedback, spp, n)
    return spp


def _check_work(n_periods: int, spp: int, n: int) -> None:
    """Bound the steps (time) and the stored states (memory) of a batch."""
    check_size(
        "n_periods",
        n_periods,
        low=1,
        high=max(1, MAX_BATCH_STEPS // spp),
        setting=f"swimopt.sleigh.batch.MAX_BATCH_STEPS (= {MAX_BATCH_STEPS})",
    )
    per_set = MAX_BATCH_STATES // n - 15  # the state and the Runge-Kutta stages besides
    if per_set < 1:
        raise InvalidParameterError(
            "params",
            f"{n} parameter sets",
            f"at most {MAX_BATCH_STATES // 16} (raise swimopt.sleigh.batch.MAX_BATCH_STATES)",
        )
    check_size(
        "n_periods",
        n_periods,
        low=1,
        high=per_set,
        setting=f"swimopt.sleigh.batch.MAX_BATCH_STATES (= {MAX_BATCH_STATES} for {n} sets)",
    )


def _sizes(**lists) -> int:
    lengths = {k: len(v) for k, v in lists.items() if len(v) != 1}
    if len(set(lengths.values())) > 1:
        raise InvalidParameterError(
            "/".join(lengths), lengths, "lengths 1 or all equal (the parameter-set axis)"
        )
    return next(iter(lengths.values()), 1)


def _column(values: list, n: int, attr: str) -> np.ndarray:
    col = np.array([getattr(v, attr) for v in values], dtype=float)
    return np.broadcast_to(col, (n,)).copy() if col.size == 1 else col


def _initial_states(x0, n: int) -> np.ndarray:
    if x0 is None:
        return np.zeros((5, n))
    s0 = check_array("x0", x0)
    if s0.shape == (5,):
        return np.repeat(s0[:, None], n, axis=1)
    if s0.shape == (n, 5):
        return s0.T.copy()
    raise InvalidParameterError("x0", f"array of shape {s0.shape}", f"shape (5,) or ({n}, 5)")


def simulate_batch(
    params: SleighParams | Sequence[SleighParams],
    torque: CosineTorque | Sequence[CosineTorque],
    n_periods: int,
    *,
    slip: Slip | Sequence[Slip] | None = None,
    x0=None,
    feedback: IntegralFeedback | None = None,
    steps_per_period: int | None = None,
    method: str = "rk8",
    progress: bool = False,
    compiled_path: bool = True,
) -> BatchResult:
    """Simulate many sleighs at once, eqs. (7)-(11), by a vectorized fixed-step Runge-Kutta.

    ``params``, ``torque``, ``slip`` and ``x0`` are each one value (shared by all sets) or
    one per parameter set; all given per set must have the same length ``n``. Each set
    runs ``n_periods`` of its own forcing period ``2 pi / Omega``.

    Parameters
    ----------
    params
        The sleigh(s).
    torque
        The forcing ``A cos(Omega t)``: one, or one per set (each set may have its own
        ``Omega``).
    n_periods
        Whole forcing periods to simulate, >= 1, at most ``MAX_BATCH_STEPS /
        steps_per_period`` and ``MAX_BATCH_STATES / n - 15``.
    slip
        The prescribed slip (12), one or one per set; ``None`` is ``u_y = 0``.
    x0
        Initial states ``(u_x, omega, x, y, theta)``: shape ``(5,)`` or ``(n, 5)``; default
        at rest at the origin.
    feedback
        The integral heading law (19)-(20) added to the torque, or ``None`` (open loop).
        ``K_I`` may be one gain or one per set.
    steps_per_period
        Fixed steps per forcing period, in ``[4, MAX_STEPS_PER_PERIOD]``, a multiple of
        the feedback's samples per period (one step per sample at least, so the held
        torque is constant within a step). Default 8 in open loop,
        ``feedback.samples_per_period`` with feedback.
        Measured relative error of the per-period mean speed (18) over 100 periods of
        sleighs within +-20% of Fig. 3's (``benchmarks/bench_batch.py``): ``"rk8"`` 5e-7 at 6
        steps, 6e-8 at 8 (compiled: 2.1e-7), 3e-9 at 12, 3e-10 at 16; ``"rk4"`` 1.3e-6 at 64.
    method
        ``"rk8"`` (default): the 8th-order Dormand-Prince formula of scipy's DOP853 with
        a fixed step; ``"rk4"``: the classical 4th-order Runge-Kutta.
    progress
        Show a progress bar over the periods (the numpy march).
    compiled_path
        Open-loop ``"rk8"`` in compiled C (:mod:`swimopt.sleigh.compiled`); ``False``: numpy.

    Returns
    -------
    BatchResult

    Raises
    ------
    InvalidParameterError
        For a bad argument (named).
    SimulationError
        When a state becomes non-finite (naming the first sets concerned).
    """
    plist = _broadcast("params", params, SleighParams)
    tlist = _broadcast("torque", torque, CosineTorque)
    slist = _broadcast("slip", resolve_slip(slip) if slip is None else slip, Slip)
    x0_rows = None if x0 is None else check_array("x0", x0)
    rows = [None] * (x0_rows.shape[0] if x0_rows is not None and x0_rows.ndim == 2 else 1)
    n = _sizes(params=plist, torque=tlist, slip=slist, x0=rows)
    n_periods = check_int("n_periods", n_periods, low=1)
    spp = _check_run(n_periods, n, feedback=feedback, steps_per_period=steps_per_period)
    if method not in TABLEAUS:
        raise InvalidParameterError("method", method, f"one of {sorted(TABLEAUS)}")
    gains = None if feedback is None else np.broadcast_to(np.asarray(feedback.K_I, float), (n,))
    S0 = _initial_states(x0_rows, n)

    p = {k: _column(plist, n, k) for k in ("m", "b", "c", "alpha")}
    A, Omega = _column(tlist, n, "A"), _column(tlist, n, "Omega")
    A_y, B_y = _column(slist, n, "A_y"), _column(slist, n, "B_y")
    h = 2.0 * np.pi / Omega / spp
    rhs = _batch_rhs(p, A, Omega, A_y, B_y)
    wall, max_tau_I = _time.perf_counter(), np.zeros(n)
    if feedback is None and method == "rk8" and compiled_path:
        boundary = _compiled(p, A, Omega, A_y, B_y, S0, n_periods=n_periods, spp=spp)
        label = "rk8 (compiled C)"
    else:
        boundary, max_tau_I = _march(
            rhs,
            TABLEAUS[method],
            S0,
            n_periods,
            spp,
            h,
            feedback=feedback,
            gains=gains,
            progress=progress,
        )
        label = f"{method} (numpy, fixed step, vectorized over sets)"
    wall = _time.perf_counter() - wall
    return _result(
        plist,
        slist,
        boundary,
        max_tau_I,
        n=n,
        A=A,
        Omega=Omega,
        spp=spp,
        wall=wall,
        feedback=feedback,
        method=label,
    )


def _check_feedback(feedback: IntegralFeedback | None, spp: int, n: int) -> None:
    """The feedback's sampling fits the steps, and its gains the ``n`` sets."""
    if feedback is None:
        return
    if spp % feedback.samples_per_period:
        raise InvalidParameterError(
            "steps_per_period",
            spp,
            f"a multiple of feedback.samples_per_period={feedback.samples_per_period}",
        )
    if np.ndim(feedback.K_I) == 1 and np.size(feedback.K_I) != n:
        raise InvalidParameterError("feedback.K_I", feedback.K_I, f"1 or {n} gains")


def _compiled(
    p: Mapping[str, np.ndarray],
    A: np.ndarray,
    Omega: np.ndarray,
    A_y: np.ndarray,
    B_y: np.ndarray,
    S0: np.ndarray,
    *,
    n_periods: int,
    spp: int,
) -> np.ndarray:
    """Open loop: the compiled march of :mod:`swimopt.sleigh.compiled`, set after set (the
    same formula and step as the numpy march, one C call per set instead of one numpy
    expression per stage over all sets)."""
    P = np.column_stack([p["m"], p["b"], p["c"], p["alpha"], A_y, B_y, A, Omega, 0 * A])
    boundary, _ = compiled.batch_open_loop(P, S0, n_periods, spp)
    _check_finite(boundary[-1], n_periods * spp)
    return boundary


def _march(
    rhs: Callable[[np.ndarray, np.ndarray, np.ndarray | float], np.ndarray],
    tableau: Tableau,
    S0: np.ndarray,
    n_periods: int,
    spp: int,
    h: np.ndarray,
    *,
    feedback: IntegralFeedback | None,
    gains: np.ndarray | None,
    progress: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Step all sets through ``n_periods``; the states at the period boundaries and the
    largest held feedback torque of each set."""
    n = S0.shape[1]
    K = np.empty((tableau.A.shape[0], 7, n))
    S = np.vstack([S0, np.zeros((2, n))])  # + quadratures of theta and u_x
    boundary = np.empty((n_periods + 1, 7, n))
    boundary[0] = S
    offset: np.ndarray | float = 0.0
    max_tau_I = np.zeros(n)
    if feedback is not None:
        per_sample = spp // feedback.samples_per_period
        # eq. (19): the window of IntegralHeading, one column per set (swimopt.torque)
        window = feedback.window(n, h * per_sample)
    for k in tqdm(range(n_periods), desc="batch", disable=not progress, unit="period"):
        for j in range(spp):
            t = (k * spp + j) * h
            if feedback is not None and gains is not None and j % per_sample == 0:  # gains: K_I
                offset = feedback.held_torque(window, t, S[4], gains)
                np.maximum(max_tau_I, np.abs(offset), out=max_tau_I)
            S = _rk_step(rhs, tableau, t, S, h, offset=offset, K=K)
        boundary[k + 1] = S
        _check_finite(S, k * spp)
    return boundary, max_tau_I


def _check_finite(S: np.ndarray, step: int) -> None:
    if not np.all(np.isfinite(S)):
        bad = np.nonzero(~np.all(np.isfinite(S), axis=0))[0]
        raise SimulationError(f"non-finite state in sets {bad[:10].tolist()}", step=step)


def _rk_step(
    rhs: Callable[[np.ndarray, np.ndarray, np.ndarray | float], np.ndarray],
    tableau: Tableau,
    t: np.ndarray,
    S: np.ndarray,
    h: np.ndarray,
    *,
    offset: np.ndarray | float,
    K: np.ndarray,
) -> np.ndarray:
    """One explicit Runge-Kutta step of all sets; ``K`` is the stage buffer."""
    A, B, C = tableau.A, tableau.B, tableau.C
    K[0] = rhs(t, S, offset)
    for i in range(1, A.shape[0]):
        # one tensordot per stage: the combination costs one call whatever the stage
        K[i] = rhs(t + C[i] * h, S + h * np.tensordot(A[i, :i], K[:i], axes=1), offset)
    return S + h * np.tensordot(B, K, axes=1)


def _result(
    plist: list[SleighParams],
    slist: list[Slip],
    boundary: np.ndarray,
    max_tau_I: np.ndarray,
    *,
    n: int,
    A: np.ndarray,
    Omega: np.ndarray,
    spp: int,
    wall: float,
    feedback: IntegralFeedback | None,
    method: str,
) -> BatchResult:
    """Per-period averages (17)-(18) from the states at the period boundaries."""
    T = 2.0 * np.pi / Omega
    B = np.transpose(boundary, (2, 0, 1))  # (n, n_periods + 1, 7)
    heading = np.diff(B[:, :, 5], axis=1) / T[:, None]
    vx = np.diff(B[:, :, 2], axis=1) / T[:, None]
    vy = np.diff(B[:, :, 3], axis=1) / T[:, None]
    speed = vx * np.cos(heading) + vy * np.sin(heading)  # eq. (18)
    mean_u_x = np.diff(B[:, :, 6], axis=1) / T[:, None]
    full = (lambda v: v * n) if len(plist) == 1 else (lambda v: v)
    slips = slist * n if len(slist) == 1 else slist
    return BatchResult(
        params=tuple(full(plist)),
        A=A,
        Omega=Omega,
        slip=tuple(slips),
        period_state=np.ascontiguousarray(B[:, :, :5]),
        mean_speed=speed,
        mean_heading=heading,
        mean_u_x=mean_u_x,
        max_abs_tau_feedback=max_tau_I,
        stats={
            "method": method,
            "steps_per_period": spp,
            "wall_time_s": wall,
            "feedback": "integral heading (19)-(20)" if feedback is not None else "none",
            "n_sets": n,
        },
    )
