"""The steering response of a swimmer: its mean turning rate per unit torque offset.

Why a separate identification
-----------------------------
The surrogate sleigh of :func:`swimopt.pipeline.identify_foil` is fitted to the *straight*
limit cycle: the harmonics of ``u_x`` and ``omega`` at ``Omega`` and ``2 Omega`` through the
balance equations (39). On that orbit ``omega`` has zero mean, so nothing in the data measures
how the mean heading responds to a torque *bias*: a zero-frequency property of the yaw
dynamics. The integral heading law (19)-(20) acts through exactly that response (the averaged
heading model of :mod:`swimopt.controllers.design`),

    alpha d(omega_bar)/dt = tau_0 - D omega_bar,      d(theta_bar)/dt = omega_bar,

and the surrogate predicts ``D`` and ``alpha`` from parameters fitted at ``Omega``.

Measured on the paper's foil (``problems/foil_pipeline.toml``, at the amplitude of the Fig. 13
turn, ``A = 8.18``, a bias of 0.5 N m per metre of span from t = 12 s to 24 s): the foil turns
``g = 0.435 +- 0.005`` rad/s per N m; its surrogate, in the same experiment, ``0.683`` (ratio
0.64), and by its averaged model (the small-signal ``1/D``) ``0.778`` (ratio 0.56). The foil's
lag is below what period means resolve (its turning rate is set within the first period of
the bias), the surrogate's is ``alpha/D = 1.2-1.6`` s. So the straight-swimming surrogate
*overestimates* the foil's steering gain by a factor of about 1.6-1.8 and its rotational lag
many times: a ``K_I`` designed on it gives the foil's heading loop about half the designed
crossover (the sluggish Fig. 13 turn as printed, 3.8 degrees short at t = 70 s), and a gain
designed on the identified response is about three times larger (1.83 against 0.62). Why
(a reading, not a measurement): the surrogate's yaw damping is the knife edge's ``m b u_c``
(plus its correlation term), with ``b`` and ``m`` fixed by the oscillation at ``Omega`` and
``2 Omega``; the foil's mean yaw is set by the flow, the circulation it sheds while it turns,
which four constant sleigh parameters fitted at ``Omega`` need not reproduce at zero
frequency. The
slow mode: fitted with one time (above) the foil's lag sits at its lower bound, but its turning
rate under the bias rises within two periods to about its surrogate's (16 deg/s at 0.5 N m) and
then relaxes to a lower steady rate (10.9 deg/s). ``fit_steering(..., slow_mode=True)`` fits
that: early gain 0.66, steady 0.35 rad/s per N m, relaxation time 3.9 s, lag 0.62 s, with a
fifth of the one-time model's residual (0.7% against 3.3%); at 0.1 N m, 0.67 / 0.44 / 4.8 s.
In closed loop this is the slow creep of the foil's heading into the band after a turn, which
a gain designed on the early (surrogate-like) response leaves 2-4 degrees short at 20 s.
:mod:`swimopt.robust_gain` designs one gain for the foil and the surrogate from it. The
response is not linear either: under the 0.5 N m bias the foil swims 27% faster (0.48 against
0.38 BL/s), which raises its damping as the turn goes on, so the gain is identified at a bias
like the one the integral law holds late in the turn.

The experiment
--------------
:func:`identify_steering` runs the plant (the free foil, or a sleigh as an independent check)
under ``A cos(Omega t)``, adds a constant torque ``offset`` from ``t_on`` (a whole number of
periods) to ``t_final`` (:class:`SteeringStep`), and fits the period means of the heading with
the step response of the averaged model,

    theta_bar(t) = theta_0 + w_0 lag (1 - exp(-(t - t_0)/lag)) + g offset S(t - t_on),
    S(s) = s - lag (1 - exp(-s / lag))   (s >= 0; 0 before),

averaged over each period (``t_0`` the start of the fitted window): the turning-rate gain
``g = 1/D`` [rad/(s N m)], the lag ``alpha/D`` [s], and the free response ``w_0`` of the same
model (the heading still settling after the start from rest).
:func:`steering_integral_gain` then chooses ``K_I`` with
:func:`swimopt.controllers.design.integral_gain` on that identified model instead of the
surrogate's.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ._checkpoint import CheckpointStore, as_store
from ._io import atomic_path, write_json
from ._settings import resolve_settings
from ._validation import check_bool, check_int, check_positive, check_real, make_folder
from .controllers.design import IntegralGainDesign, averaged_heading_damping, integral_gain
from .errors import ConvergenceError, InvalidParameterError
from .foil.free_swimming import FreeSwimmer, FreeSwimRun, simulate_free
from .periodic.limit_cycle import LimitCycle
from .sleigh import SleighParams, Slip, Trajectory, simulate
from .torque import CosineTorque, PlantState, TorqueCommand

__all__ = [
    "SteeringResponse",
    "SteeringSettings",
    "SteeringStep",
    "averaged_steering_gain",
    "fit_steering",
    "identify_steering",
    "steering_integral_gain",
]


@dataclass(frozen=True)
class SteeringStep:
    """The experiment's torque law: ``A cos(Omega t)``, plus ``offset`` from ``t_on`` on.

    Speaks the :class:`swimopt.torque.Controller` protocol (sampled once per period, so the
    offset switches on exactly at the period boundary ``t_on``).

    Parameters
    ----------
    A, Omega
        The oscillating torque [torque], [rad/time].
    offset
        The torque bias [torque], finite and nonzero.
    t_on
        When the bias starts [time]: a whole number (>= 0) of periods ``2 pi / Omega``.
    """

    A: float
    Omega: float
    offset: float
    t_on: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "A", check_real("A", self.A))
        object.__setattr__(self, "Omega", check_positive("Omega", self.Omega))
        off = check_real("offset", self.offset)
        if off == 0.0:
            raise InvalidParameterError("offset", off, "nonzero (the bias to respond to)")
        object.__setattr__(self, "offset", off)
        t_on = check_real("t_on", self.t_on, low=0.0)
        n = t_on / self.period
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            raise InvalidParameterError(
                "t_on", t_on, f"a whole number of periods T = {self.period:.6g}"
            )
        object.__setattr__(self, "t_on", t_on)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.Omega

    @property
    def sample_time(self) -> float:
        return self.period

    def reset(self) -> None:
        """Nothing to forget."""

    def command(self, state: PlantState) -> TorqueCommand:
        on = state.t >= self.t_on - 1e-9 * self.period
        return TorqueCommand(self.A, self.Omega, self.offset if on else 0.0)


def _step_average(a: np.ndarray, b: np.ndarray, lag: float) -> np.ndarray:
    """Mean of ``S(s) = s - lag (1 - exp(-s/lag))`` (0 for s < 0) over ``[a, b]``."""

    def F(s: np.ndarray) -> np.ndarray:  # antiderivative of S with F(0) = 0
        s = np.maximum(s, 0.0)
        return 0.5 * s**2 - lag * s - lag**2 * (np.exp(-s / lag) - 1.0)

    return (F(b) - F(a)) / (b - a)


@dataclass(frozen=True)
class SteeringResponse:
    """The identified steering response (result of :func:`identify_steering`).

    Attributes
    ----------
    gain
        Mean turning rate per unit torque offset ``g = 1/D`` [rad/(time torque)].
    gain_stderr
        Its standard error from the least-squares fit (at the fitted lag).
    lag
        The rotational lag ``alpha/D`` of the averaged model [time]; at its lower bound
        ``T/50`` (``stats["lag_at_lower_bound"]``) when the response is faster than the
        period means resolve (the foil's).
    gain_initial, slow_time
        With a slow mode (``fit_steering(..., slow_mode=True)``): the early turning-rate gain
        [rad/(time torque)], which relaxes to the steady ``gain`` on ``slow_time`` [time].
        Without one: ``gain`` and ``None``.
    baseline_rate
        The mean turning rate of the fitted free response (the start's transient) at the start
        of the fitted window [rad/time].
    relative_residual
        RMS residual of the fit over the RMS of the offset's effect on the mean heading.
    offset, torque, t_on
        The experiment (:class:`SteeringStep`).
    t_start, t_end, mean_heading, model
        The fitted period means of the heading [rad] and the fitted model on them.
    mean_speed_before, mean_speed_after
        Mean speed (18) in the last straight period and the last period [length/time].
    record
        The plant's run (a foil :class:`~swimopt.foil.free_swimming.FreeSwimRun` or a sleigh
        :class:`~swimopt.sleigh.Trajectory`).
    stats
        Fit window, wall time.
    """

    gain: float
    gain_stderr: float
    lag: float
    gain_initial: float
    slow_time: float | None
    baseline_rate: float
    relative_residual: float
    offset: float
    torque: CosineTorque
    t_on: float
    t_start: np.ndarray = field(repr=False)
    t_end: np.ndarray = field(repr=False)
    mean_heading: np.ndarray = field(repr=False)
    model: np.ndarray = field(repr=False)
    mean_speed_before: float
    mean_speed_after: float
    record: FreeSwimRun | Trajectory = field(repr=False)
    stats: dict = field(default_factory=dict)

    @property
    def damping(self) -> float:
        """``D = 1/g`` of the averaged heading model [torque time]."""
        return 1.0 / self.gain

    @property
    def inertia(self) -> float:
        """``alpha = lag D`` of the averaged heading model [torque time^2]."""
        return self.lag / self.gain

    @property
    def slow_mode(self) -> tuple[float, float] | None:
        """``(gain_initial / gain, slow_time)`` of the slow mode, or ``None`` (see
        :func:`swimopt.controllers.design.averaged_heading_loop`)."""
        if self.slow_time is None:
            return None
        return self.gain_initial / self.gain, self.slow_time

    @property
    def turning_rate(self) -> float:
        """The steady mean turning rate the offset causes, ``g offset`` [rad/time]."""
        return self.gain * self.offset

    def to_dict(self) -> dict:
        return {
            "gain_rad_per_s_per_Nm": self.gain,
            "gain_stderr": self.gain_stderr,
            "lag_s": self.lag,
            "gain_initial_rad_per_s_per_Nm": self.gain_initial,
            "slow_time_s": self.slow_time,
            "damping": self.damping,
            "inertia": self.inertia,
            "turning_rate_deg_s": math.degrees(self.turning_rate),
            "baseline_rate_deg_s": math.degrees(self.baseline_rate),
            "relative_residual": self.relative_residual,
            "offset": self.offset,
            "A": self.torque.A,
            "Omega": self.torque.Omega,
            "t_on": self.t_on,
            "mean_speed_before": self.mean_speed_before,
            "mean_speed_after": self.mean_speed_after,
            "stats": self.stats,
        }

    def plot(self, ax=None, *, label: str = ""):
        """The period means of the heading and the fitted step response; returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4))
        else:
            fig = ax.figure
        tm = 0.5 * (self.t_start + self.t_end)
        pts = ax.plot(tm, np.degrees(self.mean_heading), "o", ms=3, label=f"{label} period means")
        ax.plot(
            tm,
            np.degrees(self.model),
            "-",
            lw=1,
            color=pts[0].get_color(),
            label=f"{label} averaged model, g = {self.gain:.3g}",
        )
        ax.axvline(self.t_on, color="0.6", ls=":", lw=0.8)
        ax.set_xlabel("t")
        ax.set_ylabel("mean heading [deg]")
        ax.set_title("steering response: mean heading under a torque offset")
        ax.legend(fontsize=8)
        return fig

    def save(self, directory: str | Path, name: str = "steering") -> Path:
        """Write ``<name>.json`` and ``<name>.csv`` (the fitted period means)."""

        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict(), default=float)
        with atomic_path(d / f"{name}.csv") as tmp:
            np.savetxt(
                tmp,
                np.column_stack([self.t_start, self.t_end, self.mean_heading, self.model]),
                delimiter=",",
                header="t_start,t_end,mean_heading_rad,model_rad",
                comments="",
            )
        return d


def _slow_average(a: np.ndarray, b: np.ndarray, tau: float) -> np.ndarray:
    """Mean of ``E(s) = tau (1 - exp(-s/tau))`` (0 for s < 0) over ``[a, b]``: the heading of
    a turning rate ``exp(-s/tau)`` that starts at ``s = 0`` (the slow mode of the response)."""

    def G(s: np.ndarray) -> np.ndarray:  # antiderivative of E with G(0) = 0
        s = np.maximum(s, 0.0)
        return tau * s + tau**2 * (np.exp(-s / tau) - 1.0)

    return (G(b) - G(a)) / (b - a)


def _period_means(record) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    pa = record.period_averages()  # a PeriodAverages, of the foil's record or the sleigh's
    return pa.t_start, pa.t_end, pa.mean_heading, pa.mean_speed


def _free_average(a: np.ndarray, b: np.ndarray, lag: float) -> np.ndarray:
    """Mean of ``E(s) = lag (1 - exp(-s/lag))`` over ``[a, b]``, ``0 <= a < b`` (the heading
    of the free response ``omega_bar = exp(-s/lag)`` of the averaged model)."""
    return lag - lag**2 * (np.exp(-a / lag) - np.exp(-b / lag)) / (b - a)


def _linear_fit(
    ts: np.ndarray,
    te: np.ndarray,
    y: np.ndarray,
    t_on: float,
    lag: float,
    slow: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # columns: theta_0, the free response (the start's transient, referred to the window's
    # start so that it stays bounded; it relaxes on the slow time when there is one), the
    # bias's step response, and with ``slow`` the bias's slow mode (a turning rate that
    # relaxes from the early gain to the steady one on the time ``slow``)
    t0 = ts[0]
    free_time = lag if slow is None else slow
    cols = [
        np.ones_like(ts),
        _free_average(ts - t0, te - t0, free_time),
        _step_average(ts - t_on, te - t_on, lag),
    ]
    if slow is not None:
        cols.append(_slow_average(ts - t_on, te - t_on, slow))
    X = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    return coef, r, X


def _fit_times(
    ts: np.ndarray,
    te: np.ndarray,
    th: np.ndarray,
    t_on: float,
    *,
    lo: float,
    hi: float,
    slow_mode: bool,
) -> tuple[float, float | None]:
    """The nonlinear times of the fit: the lag (and the slow time) minimizing the residual."""
    from scipy.optimize import minimize, minimize_scalar

    if not slow_mode:

        def rss(log_lag: float) -> float:
            return float(np.sum(_linear_fit(ts, te, th, t_on, math.exp(log_lag))[1] ** 2))

        opt = minimize_scalar(rss, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
        return float(opt.x), None

    def rss2(z: np.ndarray | tuple[float, float]) -> float:
        lag, slow = math.exp(z[0]), math.exp(z[1])
        return float(np.sum(_linear_fit(ts, te, th, t_on, lag, slow)[1] ** 2))

    # the slow time is at least a period (faster is the lag's), at most the window's scale
    lo_s = math.log(te[1] - ts[0]) if ts.size > 1 else lo
    starts = [(a, b) for a in np.linspace(lo, hi, 6) for b in np.linspace(lo_s, hi, 6)]
    best = min(starts, key=rss2)
    opt = minimize(
        rss2,
        np.array(best),
        method="Nelder-Mead",
        bounds=[(lo, hi), (lo_s, hi)],
        options={"xatol": 1e-6, "fatol": 1e-14, "maxiter": 2000},
    )
    return float(opt.x[0]), math.exp(float(opt.x[1]))


def fit_steering(
    record: FreeSwimRun | Trajectory,
    torque: CosineTorque,
    *,
    offset: float,
    t_on: float,
    fit_from: float = 0.0,
    slow_mode: bool = False,
) -> SteeringResponse:
    """Fit the averaged model's step response to a record of a :class:`SteeringStep`.

    Parameters
    ----------
    record
        The run (foil or sleigh) under ``SteeringStep(torque.A, torque.Omega, offset, t_on)``.
    torque
        Its oscillating part.
    offset, t_on
        The bias [torque] and when it started [time].
    fit_from
        Periods starting before this time [time] are left out (the start from rest).
    slow_mode
        Also fit a slow mode: a turning rate per unit bias that starts at ``gain_initial`` and
        relaxes to the steady ``gain`` on the time ``slow_time`` (the foil's: its early
        response to a bias is faster than its steady one). Its free response (the start's
        transient) then relaxes on ``slow_time`` too.

    Raises
    ------
    InvalidParameterError
        Too few periods before or after ``t_on`` in the fitted window (>= 2 before, >= 4 after).
    ConvergenceError
        When the fit does not explain the record (relative residual above 0.2, or a lag at
        the edge of its search range): the response is not that of the averaged model.
    """
    if not isinstance(record, (FreeSwimRun, Trajectory)):
        raise InvalidParameterError("record", record, "a FreeSwimRun or a sleigh Trajectory")
    if not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a swimopt CosineTorque")
    offset = check_real("offset", offset)
    if offset == 0.0:
        raise InvalidParameterError("offset", offset, "nonzero")
    t_on = check_real("t_on", t_on, low=0.0)
    fit_from = check_real("fit_from", fit_from, low=0.0, high=t_on)
    ts_all, te_all, th_all, v_all = _period_means(record)
    T = torque.period
    keep = ts_all >= fit_from - 1e-9 * T
    ts, te, th = ts_all[keep], te_all[keep], th_all[keep]
    n_before = int(np.sum(te <= t_on + 1e-9 * T))
    n_after = ts.size - n_before
    if n_before < 2 or n_after < 4:
        raise InvalidParameterError(
            "record",
            f"{n_before} periods before t_on, {n_after} after",
            ">= 2 whole periods before t_on (from fit_from) and >= 4 after",
        )
    span = float(te[-1] - t_on)
    lo, hi = math.log(T / 50.0), math.log(5.0 * span)
    slow_mode = check_bool("slow_mode", slow_mode)
    log_lag, slow = _fit_times(ts, te, th, t_on, lo=lo, hi=hi, slow_mode=slow_mode)
    lag = math.exp(log_lag)
    coef, r, X = _linear_fit(ts, te, th, t_on, lag, slow)
    effect = X[:, 2:] @ coef[2:]
    rel = float(np.sqrt(np.mean(r**2)) / max(np.sqrt(np.mean(effect**2)), 1e-300))
    dof = max(1, ts.size - X.shape[1] - 1 - (slow is not None))
    cov = float(np.sum(r**2)) / dof * np.linalg.pinv(X.T @ X)
    g = float(coef[2]) / offset
    g_err = float(math.sqrt(max(cov[2, 2], 0.0))) / abs(offset)
    g0 = g if slow is None else g + float(coef[3]) / offset
    # a lag below the period's resolution (the foil's) is a valid answer: the model is then an
    # integrator within the data's resolution; a lag at the upper end is not (g and lag trade)
    at_lower = log_lag - lo < 1e-3
    at_upper = hi - log_lag < 1e-3
    if not (math.isfinite(g) and g > 0 and g0 > 0 and rel <= 0.2 and not at_upper):
        raise ConvergenceError(
            "the averaged heading model does not fit the steering experiment",
            status=f"gain={g:.4g}, lag={lag:.4g}, relative_residual={rel:.3g}",
            hint="run longer after t_on, start the bias later (after the transient), or use a "
            "smaller offset (the linear averaged model)",
        )
    before = np.nonzero(te_all <= t_on + 1e-9 * T)[0]
    return SteeringResponse(
        gain=g,
        gain_stderr=g_err,
        lag=lag,
        gain_initial=g0,
        slow_time=slow,
        baseline_rate=float(coef[1]),
        relative_residual=rel,
        offset=offset,
        torque=torque,
        t_on=t_on,
        t_start=ts,
        t_end=te,
        mean_heading=th,
        model=X @ coef,
        mean_speed_before=float(v_all[before[-1]]) if before.size else math.nan,
        mean_speed_after=float(v_all[-1]),
        record=record,
        stats={
            "fit_from": fit_from,
            "periods_before": n_before,
            "periods_after": n_after,
            "lag_at_lower_bound": at_lower,
            "lag_bounds": (math.exp(lo), math.exp(hi)),
            "slow_mode": slow is not None,
            "wall_time_s": record.stats.get("wall_time_s"),
        },
    )


@dataclass(frozen=True, kw_only=True)
class SteeringSettings:
    """The steering experiment of :func:`identify_steering` and its fit.

    Parameters
    ----------
    offset
        The torque bias [torque], finite and nonzero; small enough for a linear response (a
        mean turning rate of a few degrees per period at most).
    t_on
        Start of the bias [time], >= 0, a whole number of forcing periods (checked with the
        torque); the plant should be on its limit cycle by then (the foil from rest: about
        10 periods).
    t_final
        End [time], > 0 and at least 4 periods after ``t_on`` (a few lags ``alpha/D``).
    fit_from
        Start of the fitted window [time], in ``[0, t_on]``; None: ``max(0, t_on - 4 T)``.
    slow_mode
        Fit the slow mode too (:func:`fit_steering`).
    steps_per_period
        Foil only: time steps per period of :func:`~swimopt.foil.free_swimming.simulate_free`,
        >= 8.
    checkpoint_every
        Foil only: seconds of wall time between checkpoints of the foil's run (into the
        ``store`` of :func:`identify_steering`), > 0; None: the simulation's default.
    """

    offset: float
    t_on: float
    t_final: float
    fit_from: float | None = None
    slow_mode: bool = False
    steps_per_period: int = 32
    checkpoint_every: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        offset = check_real("offset", self.offset)
        if offset == 0.0:
            raise InvalidParameterError("offset", offset, "nonzero (the bias to respond to)")
        set_(self, "offset", offset)
        set_(self, "t_on", check_real("t_on", self.t_on, low=0.0))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        if self.fit_from is not None:
            set_(self, "fit_from", check_real("fit_from", self.fit_from, low=0.0, high=self.t_on))
        set_(self, "slow_mode", check_bool("slow_mode", self.slow_mode))
        set_(self, "steps_per_period", check_int("steps_per_period", self.steps_per_period, low=8))
        if self.checkpoint_every is not None:
            set_(
                self, "checkpoint_every", check_positive("checkpoint_every", self.checkpoint_every)
            )

    def for_sleigh(self) -> SteeringSettings:
        """The same experiment (offset and window) for a sleigh: the foil-only settings at
        their sleigh values, fitted without the slow mode (the surrogate beside a foil)."""
        return dataclasses.replace(
            self, slow_mode=False, steps_per_period=32, checkpoint_every=None
        )  # _FOIL_ONLY's values


#: the foil-only settings and their values for a sleigh (anything else is refused, not ignored)
_FOIL_ONLY = {"steps_per_period": 32, "checkpoint_every": None}


def _foil_only(
    s: SteeringSettings, store: CheckpointStore | None, resume: bool, store_name: str
) -> None:
    """Refuse the foil's options on a sleigh (they would be silently ignored)."""
    for key, default in _FOIL_ONLY.items():
        if getattr(s, key) != default:
            raise InvalidParameterError(
                key, getattr(s, key), f"{default!r} for a sleigh (foil only)"
            )
    if resume:
        raise InvalidParameterError("resume", resume, "False for a sleigh (foil only)")
    if store is not None:
        raise InvalidParameterError(store_name, store, "None for a sleigh (foil only)")


def _simulate_foil(
    plant: FreeSwimmer,
    step: SteeringStep,
    s: SteeringSettings,
    *,
    store: CheckpointStore | None,
    resume: bool,
    progress: bool,
) -> FreeSwimRun:
    """The foil's run of the experiment, its checkpoints in ``store``."""
    options: dict[str, Any] = {
        "steps_per_period": s.steps_per_period,
        "checkpoint_every": s.checkpoint_every,
        "resume": resume,
        "progress": progress,
        "store": store,
    }
    return simulate_free(plant, step, s.t_final, **options)


def _legacy_store(
    store: CheckpointStore | None, shorthand: dict[str, Any]
) -> tuple[CheckpointStore | None, str]:
    """``checkpoint_dir`` (deprecated, one release) as the store in that folder; the store and
    the name it came by (for messages)."""
    if "checkpoint_dir" not in shorthand:
        return as_store(store), "store"
    folder = shorthand.pop("checkpoint_dir")
    warnings.warn(
        "identify_steering(checkpoint_dir=...) is deprecated: pass store=DirectoryStore(folder)",
        DeprecationWarning,
        stacklevel=3,
    )
    if store is not None:
        raise InvalidParameterError("checkpoint_dir", folder, "not given with store")
    return as_store(folder, "checkpoint_dir"), "checkpoint_dir"


def identify_steering(
    plant: FreeSwimmer | SleighParams,
    torque: CosineTorque,
    settings: SteeringSettings | None = None,
    *,
    slip: Slip | None = None,
    x0: ArrayLike | None = None,
    record: FreeSwimRun | Trajectory | None = None,
    store: CheckpointStore | None = None,
    resume: bool = False,
    progress: bool = False,
    **shorthand: Any,
) -> SteeringResponse:
    """Run a steering experiment on a plant and identify its steering response.

    The plant swims under ``torque`` and, from ``t_on`` to ``t_final``, an added constant
    ``offset`` (:class:`SteeringStep`); :func:`fit_steering` fits the averaged heading model to
    the period means of its heading.

    Parameters
    ----------
    plant
        The free foil (:class:`~swimopt.foil.free_swimming.FreeSwimmer`, simulated from rest by
        :func:`~swimopt.foil.free_swimming.simulate_free`) or a sleigh
        (:class:`~swimopt.sleigh.SleighParams`, by :func:`~swimopt.sleigh.simulate`).
    torque
        The oscillating torque ``A cos(Omega t)`` (the operating point: use the amplitude of
        the maneuver the gain is for).
    settings
        The experiment and the fit (:class:`SteeringSettings`: ``offset``, ``t_on`` and
        ``t_final`` have no default: give them here or as keywords).
    slip, x0
        Sleigh only: its prescribed slip and initial state (e.g. on its limit cycle).
    record
        A finished record of the same experiment to reuse (then nothing is simulated).
    store
        Foil only: where the foil's run keeps its checkpoints
        (:class:`~swimopt._checkpoint.CheckpointStore`), or None.
    resume
        Foil only: continue the run checkpointed in ``store``.
    progress
        Foil only: show a progress bar.
    **shorthand
        Fields of :class:`SteeringSettings` (``offset=..., t_on=..., t_final=...``),
        replacing those of ``settings``. Deprecated (one release): ``checkpoint_dir`` (a
        folder: now ``store=DirectoryStore(folder)``).

    Returns
    -------
    SteeringResponse
    """
    if not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a swimopt CosineTorque")
    resume, progress = check_bool("resume", resume), check_bool("progress", progress)
    store, store_name = _legacy_store(store, shorthand)
    s = resolve_settings(SteeringSettings, settings, shorthand, caller="identify_steering")
    if isinstance(plant, SleighParams):
        _foil_only(s, store, resume, store_name)
    step = SteeringStep(A=torque.A, Omega=torque.Omega, offset=s.offset, t_on=s.t_on)
    T = torque.period
    if s.t_final < step.t_on + 4 * T - 1e-9 * T:
        limit = f">= t_on + 4 periods = {step.t_on + 4 * T:.6g}"
        raise InvalidParameterError("t_final", s.t_final, limit)
    fit_from = max(0.0, step.t_on - 4 * T) if s.fit_from is None else s.fit_from
    if isinstance(plant, FreeSwimmer):
        if slip is not None or x0 is not None:
            raise InvalidParameterError("slip/x0", (slip, x0), "None for the foil (from rest)")
        if record is None:
            record = _simulate_foil(plant, step, s, store=store, resume=resume, progress=progress)
        elif not isinstance(record, FreeSwimRun):
            raise InvalidParameterError("record", record, "None or a FreeSwimRun for the foil")
    elif isinstance(plant, SleighParams):
        if record is None:
            record = simulate(plant, step, s.t_final, slip=slip, x0=x0, points_per_period=64)
        elif not isinstance(record, Trajectory):
            raise InvalidParameterError("record", record, "None or a Trajectory for a sleigh")
    else:
        raise InvalidParameterError("plant", plant, "a FreeSwimmer or a SleighParams")
    return fit_steering(
        record,
        torque,
        offset=step.offset,
        t_on=step.t_on,
        fit_from=fit_from,
        slow_mode=s.slow_mode,
    )


def averaged_steering_gain(limit_cycle: LimitCycle) -> float:
    """The turning-rate gain ``1/D`` a sleigh's averaged heading model predicts
    [rad/(time torque)] on its straight limit cycle (``D`` of
    :func:`~swimopt.controllers.design.averaged_heading_damping`)."""
    if not isinstance(limit_cycle, LimitCycle) or limit_cycle.params is None:
        raise InvalidParameterError("limit_cycle", limit_cycle, "a sleigh's LimitCycle")
    return 1.0 / averaged_heading_damping(limit_cycle)


def steering_integral_gain(
    response: SteeringResponse,
    limit_cycle: LimitCycle,
    *,
    criterion: Literal["phase_margin", "settling"] = "phase_margin",
    phase_margin: float = 45.0,
    samples_per_period: int = 16,
    step_deg: float = 90.0,
    band_deg: float = 2.0,
) -> IntegralGainDesign:
    """``K_I`` of the law (19) designed on the *identified* steering response.

    The design of :func:`swimopt.controllers.design.integral_gain` (the discrete loop of the
    window (19) around the averaged heading model), with the model's ``D = 1/g`` and
    ``alpha = lag/g`` from the experiment instead of the surrogate's.

    Parameters
    ----------
    response
        From :func:`identify_steering` on the plant to be steered, at the maneuver's amplitude.
    limit_cycle
        The speed-tracking limit cycle of the maneuver (its frequency and forward speed).
    criterion, phase_margin, samples_per_period, step_deg, band_deg
        As in :func:`~swimopt.controllers.design.integral_gain`.
    """
    if not isinstance(response, SteeringResponse):
        raise InvalidParameterError("response", response, "a SteeringResponse")
    if abs(response.torque.Omega - limit_cycle.Omega) > 1e-9 * limit_cycle.Omega:
        raise InvalidParameterError(
            "response.torque.Omega",
            response.torque.Omega,
            f"the limit cycle's Omega = {limit_cycle.Omega:.6g}",
        )
    N = check_int("samples_per_period", samples_per_period, low=4, high=512)
    return integral_gain(
        limit_cycle,
        criterion=criterion,
        phase_margin=phase_margin,
        samples_per_period=N,
        step_deg=step_deg,
        band_deg=band_deg,
        damping=response.damping,
        inertia=response.inertia,
        slow_mode=response.slow_mode,
    )
