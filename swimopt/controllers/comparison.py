"""Side-by-side closed-loop runs of heading controllers, and the metrics that compare them.

Used by the study ``studies/mpc_vs_integral.py`` and the runner kind
``turn_comparison``: one place for the maneuvers (the Fig. 3 turn, a waypoint
sequence), the controller set-ups (:func:`~swimopt.controllers.design.design_turn`) and
the metrics, so both report the same numbers.

Metrics (per turn, on the per-period averages of the trajectory, windows
``[jT, (j+1)T]``):

* settling time (:func:`swimopt.metrics.settling_time`): from the switch of the reference
  until the end of the first window from which on every mean heading is within
  ``band_deg`` of the new reference (0 if none is outside), among the windows ending before
  ``preview_margin`` periods ahead of the next switch (``inf`` if the last of them is still
  outside);
* overshoot: how far the mean heading goes past the new reference in the direction of
  the turn, as a fraction of the turn;
* lead: how long before the switch a period mean heading (its window end, within
  ``preview_margin`` periods before the switch) is already outside the band of the old
  reference (a controller with preview may start turning early); 0 if none is;
* mean-speed error: RMS and max of ``mean_speed - v_ref`` over the windows after the
  start-up (``skip_periods``);
* peak ``|tau|`` (over the run, and after the start-up) and the torque-limit violation
  ``max(0, peak - tau_max)``;
* controller time per step (median and 95th percentile).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._compat import DictReads
from .._settings import resolve_settings
from .._validation import check_array, check_int, check_nonnegative, check_positive, check_real
from ..errors import InvalidParameterError
from ..metrics import lead_time, settling_time
from ..sleigh import PeriodAverages, Trajectory, simulate
from ..sleigh.params import SleighParams, Slip
from ..torque import Controller, CosineTorque, PlantState, TorqueCommand
from .heading import HeadingSchedule, IntegralHeading

if TYPE_CHECKING:  # annotations only
    from ..periodic.limit_cycle import LimitCycle
    from .mpc import MPCSettings

__all__ = [
    "COMPARED",
    "Comparison",
    "ComparisonSettings",
    "LimitComparison",
    "ManeuverRun",
    "ManeuverSettings",
    "SwitchMetrics",
    "TurnMetrics",
    "TurnRun",
    "compare_controllers",
    "integral_maneuver",
    "plot_comparison",
    "run_controllers",
    "turn_metrics",
    "waypoint_schedule",
]


@dataclass(frozen=True)
class SwitchMetrics(DictReads):
    """The metrics of one switch of the reference (see the module docstring).

    Attributes
    ----------
    t_switch
        The switch [time].
    from_deg, to_deg
        The old and the new reference [deg].
    settling_time
        [time] (:func:`swimopt.metrics.settling_time`); ``inf``: not settled.
    overshoot
        Past the new reference, as a fraction of the turn; NaN without a window.
    lead_time
        [time], >= 0.
    """

    t_switch: float
    from_deg: float
    to_deg: float
    settling_time: float
    overshoot: float
    lead_time: float

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TurnMetrics(DictReads):
    """What :func:`turn_metrics` measures on a closed-loop trajectory (module docstring).

    Attributes
    ----------
    turns
        One :class:`SwitchMetrics` per switch of the schedule.
    settling_time_max, overshoot_max, lead_time_max
        Their largest values (NaN without a switch).
    speed_error_rms, speed_error_max
        Of ``mean_speed - v_ref`` after the start-up [length/time].
    peak_abs_tau, peak_abs_tau_after_startup
        ``max |tau|`` over the run and after the start-up [torque].
    tau_max
        The torque limit [torque], or ``None``.
    torque_violation
        ``max(0, peak_abs_tau - tau_max)`` (0 without a limit) [torque].
    final_mean_heading_deg, final_mean_speed
        The last period's mean heading [deg] and mean speed (18) [length/time].
    step_time_median_ms, step_time_p95_ms
        The controller's time per step [ms], ``None`` without ``step_times``.

    ``metrics["settling_time_max"]`` (the former dict) still reads, deprecated, for one round.
    """

    turns: tuple[SwitchMetrics, ...]
    settling_time_max: float
    overshoot_max: float
    lead_time_max: float
    speed_error_rms: float
    speed_error_max: float
    peak_abs_tau: float
    peak_abs_tau_after_startup: float
    tau_max: float | None
    torque_violation: float
    final_mean_heading_deg: float
    final_mean_speed: float
    step_time_median_ms: float | None = None
    step_time_p95_ms: float | None = None

    def to_dict(self) -> dict:
        """The former dict: ``turns`` a list of dicts, the step times only when measured."""
        out = asdict(self)
        out["turns"] = [t.to_dict() for t in self.turns]
        for key in ("step_time_median_ms", "step_time_p95_ms"):
            if out[key] is None:
                del out[key]
        return out


def waypoint_schedule(
    waypoints: Sequence[tuple[float, float]], v_ref: float, *, t_first: float = 40.0
) -> tuple[HeadingSchedule, np.ndarray]:
    """A heading schedule that flies the legs between waypoints at the mean speed ``v_ref``.

    The first leg's heading is held from ``t = 0`` (the start-up) and its length is
    swum from ``t_first``; each next heading starts when the previous leg's length has
    been covered at ``v_ref``.

    Returns
    -------
    (HeadingSchedule, switch_times)
    """
    v_ref = check_positive("v_ref", v_ref)
    t_first = check_positive("t_first", t_first)
    W = check_array("waypoints", waypoints)
    if W.ndim != 2 or W.shape[1] != 2 or W.shape[0] < 3:
        raise InvalidParameterError("waypoints", waypoints, "at least 3 (x, y) points")
    legs = np.diff(W, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    if np.any(lengths <= 0):
        raise InvalidParameterError("waypoints", waypoints, "distinct consecutive points")
    bearings = np.degrees(np.unwrap(np.arctan2(legs[:, 1], legs[:, 0])))
    switches = t_first + np.cumsum(lengths[:-1]) / v_ref
    steps = [(0.0, float(bearings[0]))] + [
        (float(t), float(b)) for t, b in zip(switches, bearings[1:], strict=True)
    ]
    return HeadingSchedule.from_degrees(steps), switches


class _Timed:
    """Measures the wall time of every ``command`` of the wrapped controller."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.Omega = inner.Omega
        self.sample_time = inner.sample_time
        self.times: list[float] = []

    def reset(self) -> None:
        self.inner.reset()
        self.times = []

    def command(self, state: PlantState) -> TorqueCommand:
        t0 = time.perf_counter()
        cmd = self.inner.command(state)
        self.times.append(time.perf_counter() - t0)
        return cmd


def turn_metrics(
    traj,
    schedule: HeadingSchedule,
    *,
    v_ref: float,
    tau_max: float | None = None,
    band_deg: float = 2.0,
    skip_periods: int = 5,
    step_times: Sequence[float] | None = None,
    preview_margin: float = 3.0,
) -> TurnMetrics:
    """The comparison metrics of a closed-loop trajectory (see the module docstring).

    Parameters
    ----------
    traj
        A :class:`~swimopt.sleigh.Trajectory` (or anything with ``period`` > 0, a
        nonempty finite ``tau`` and ``period_averages()``), covering more than
        ``skip_periods`` periods.
    schedule
        The heading reference that was tracked.
    v_ref
        The mean-speed reference [length/time], finite.
    tau_max
        The torque limit [torque], > 0, or ``None``.
    band_deg, skip_periods, preview_margin
        The settling band [deg] (> 0), the start-up periods left out of the speed error
        (integer >= 0) and the preview margin [periods] (>= 0), see the module docstring.
    step_times
        Controller times per step [s], finite and >= 0, or ``None``.

    Raises
    ------
    InvalidParameterError
        For any input outside the above.
    """
    pa = _check_metric_inputs(
        traj,
        schedule,
        v_ref=v_ref,
        tau_max=tau_max,
        band_deg=band_deg,
        skip_periods=skip_periods,
        step_times=step_times,
        preview_margin=preview_margin,
    )
    v_ref = float(v_ref)
    h = np.degrees(pa.mean_heading)
    switches = list(schedule.times[1:])
    refs = np.degrees(schedule.headings)
    turns = []
    T = traj.period
    for i, ts in enumerate(switches):
        old, new = refs[i], refs[i + 1]
        # a turn is judged until `preview_margin` before the next switch, where a
        # controller with preview may already be turning for the next one
        t_next = switches[i + 1] - preview_margin * T if i + 1 < len(switches) else math.inf
        window = (pa.t_end > ts) & (pa.t_end <= t_next)
        # inf: still outside when the next turn (or the run) begins; an empty window: 0
        settle = 0.0
        if window.any():
            settle = float(
                settling_time(pa.t_end[window], h[window], target=new, band=band_deg, t_start=ts)
            )
        sign = 1.0 if new >= old else -1.0
        past = sign * (h[window] - new)
        overshoot = float(max(0.0, past.max()) / abs(new - old)) if past.size else math.nan
        lead = lead_time(
            pa.t_end, h, reference=old, band=band_deg, t_start=ts, since=ts - preview_margin * T
        )
        turn = SwitchMetrics(
            t_switch=float(ts),
            from_deg=float(old),
            to_deg=float(new),
            settling_time=settle,
            overshoot=overshoot,
            lead_time=lead,
        )
        turns.append(turn)
    speed = pa.mean_speed[skip_periods:]
    peak = float(np.max(np.abs(traj.tau)))
    t = getattr(traj, "t", None)
    late = (np.asarray(t) >= skip_periods * T) if t is not None else slice(None)
    timed = step_times is not None and len(step_times) > 0
    st = np.asarray(step_times) * 1e3 if timed else None
    return TurnMetrics(
        turns=tuple(turns),
        settling_time_max=max((t.settling_time for t in turns), default=math.nan),
        overshoot_max=max((t.overshoot for t in turns), default=math.nan),
        lead_time_max=max((t.lead_time for t in turns), default=math.nan),
        speed_error_rms=float(np.sqrt(np.mean((speed - v_ref) ** 2))),
        speed_error_max=float(np.max(np.abs(speed - v_ref))),
        peak_abs_tau=peak,
        peak_abs_tau_after_startup=float(np.max(np.abs(np.asarray(traj.tau)[late]))),
        tau_max=tau_max,
        torque_violation=0.0 if tau_max is None else float(max(0.0, peak - tau_max)),
        final_mean_heading_deg=float(h[-1]),
        final_mean_speed=float(pa.mean_speed[-1]),
        step_time_median_ms=None if st is None else float(np.median(st)),
        step_time_p95_ms=None if st is None else float(np.percentile(st, 95)),
    )


def _check_metric_inputs(
    traj: Trajectory,
    schedule: HeadingSchedule,
    *,
    v_ref: float,
    tau_max: float | None,
    band_deg: float,
    skip_periods: int,
    step_times: Sequence[float] | None,
    preview_margin: float,
) -> PeriodAverages:
    """Validate :func:`turn_metrics`' inputs; returns the trajectory's period averages."""
    if not isinstance(schedule, HeadingSchedule):
        raise InvalidParameterError("schedule", schedule, "a HeadingSchedule")
    if not callable(getattr(traj, "period_averages", None)) or not hasattr(traj, "tau"):
        raise InvalidParameterError("traj", type(traj).__name__, "a Trajectory")
    check_positive("traj.period", getattr(traj, "period", None))
    check_array("traj.tau", traj.tau, min_length=1)
    check_real("v_ref", v_ref)
    if tau_max is not None:
        check_positive("tau_max", tau_max)
    check_positive("band_deg", band_deg)
    skip = check_int("skip_periods", skip_periods, low=0)
    check_nonnegative("preview_margin", preview_margin)
    if step_times is not None:
        times = check_array("step_times", step_times, ndim=1)
        if np.any(times < 0):
            raise InvalidParameterError("step_times", "negative times", ">= 0 [s]")
    pa = traj.period_averages()
    n = len(pa.mean_speed)
    if skip >= n:
        raise InvalidParameterError(
            "skip_periods", skip_periods, f"< {n}, the periods of the trajectory"
        )
    return pa


@dataclass
class TurnRun:
    """One closed-loop run of a comparison.

    Attributes
    ----------
    label
        ``"integral"``, ``"mpc"``, ``"mpc (no preview)"`` ...
    controller
        The controller (as returned by ``design_turn``).
    trajectory
        The simulated :class:`~swimopt.sleigh.Trajectory`.
    metrics
        :meth:`TurnMetrics.to_dict` of the run's :func:`turn_metrics`, with the controller's
        ``solve_time_median_ms``, ``solve_time_p95_ms``, ``failed_solves`` (and ``K_I``).
    """

    label: str
    controller: Controller
    trajectory: Trajectory
    metrics: dict


def run_controllers(
    params: SleighParams,
    v_ref: float,
    Omega: float,
    schedule: HeadingSchedule,
    t_final: float,
    *,
    slip: Slip | None = None,
    tau_max: float | None = None,
    setups: Sequence[tuple[str, dict[str, Any]]] = (("integral", {}), ("mpc", {})),
    band_deg: float = 2.0,
    progress: bool = False,
) -> list[TurnRun]:
    """Simulate each controller set-up on the same maneuver.

    Parameters
    ----------
    params
        The sleigh (the plant and the controllers' model).
    v_ref, Omega, schedule
        The mean-speed target [length/time], the forcing frequency [rad/time] and the
        heading reference (as in :func:`~swimopt.controllers.design.design_turn`).
    t_final
        Duration [time], > 0.
    slip, tau_max
        The prescribed slip (12) and the torque limit [torque], or ``None``.
    setups
        ``(label, design_turn keywords)``; the method is the label's first word (the
        keywords may hold ``mpc``, an MPC settings object).
    band_deg
        The settling band of the metrics [deg] (:func:`turn_metrics`), > 0.
    progress
        Show the simulations' progress bars.
    """
    from .design import design_turn

    runs = []
    for label, options in setups:
        method = label.split()[0]
        turn = design_turn(
            params,
            v_ref,
            schedule,
            Omega=Omega,
            method=method,
            tau_max=tau_max,
            slip=slip,
            **options,
        )
        ctrl = turn.controller
        timed = _Timed(ctrl)
        traj = simulate(params, timed, t_final, slip=slip, progress=progress)
        steps = ctrl.stats.solve_time if hasattr(ctrl, "stats") else timed.times
        metrics = turn_metrics(
            traj, schedule, v_ref=v_ref, tau_max=tau_max, band_deg=band_deg, step_times=timed.times
        ).to_dict()  # a run's row: the metrics and the solver's times
        if hasattr(ctrl, "stats"):
            s = ctrl.stats.summary()
            metrics.update(
                {
                    "solve_time_median_ms": s["solve_time_median_ms"],
                    "solve_time_p95_ms": s["solve_time_p95_ms"],
                    "failed_solves": s["failed_solves"],
                }
            )
        else:
            metrics.update(
                {
                    "solve_time_median_ms": float(np.median(steps) * 1e3),
                    "solve_time_p95_ms": float(np.percentile(steps, 95) * 1e3),
                    "failed_solves": 0,
                }
            )
        if turn.gain is not None:
            metrics["K_I"] = turn.gain.K_I
        runs.append(TurnRun(label=label, controller=ctrl, trajectory=traj, metrics=metrics))
    return runs


def plot_comparison(
    runs: Sequence[TurnRun],
    schedule: HeadingSchedule,
    *,
    v_ref: float,
    tau_max: float | None = None,
    title: str = "",
):
    """Mean heading, mean speed and torque of several runs, one above the other."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    t_end = max(float(r.trajectory.t[-1]) for r in runs)
    tt = np.linspace(0, t_end, 2000)
    axes[0].step(tt, np.degrees(schedule(tt)), "k--", where="post", lw=1, label="reference")
    for r, col in zip(runs, colors, strict=False):
        tr = r.trajectory
        pa = tr.period_averages()
        axes[0].plot(tr.t, np.degrees(tr.theta), color=col, lw=0.4, alpha=0.5)
        axes[0].plot(pa.t_end, np.degrees(pa.mean_heading), ".-", color=col, label=r.label)
        axes[1].plot(pa.t_end, pa.mean_speed, ".-", color=col, label=r.label)
        axes[2].plot(tr.t, tr.tau, color=col, lw=0.7, label=r.label)
    axes[1].axhline(v_ref, color="k", ls="--", lw=1, label="reference")
    if tau_max is not None:
        for s in (1, -1):
            axes[2].axhline(s * tau_max, color="k", ls=":", lw=1)
    axes[0].set_ylabel("heading [deg]\n(dots: period mean)")
    axes[1].set_ylabel("mean speed (18)")
    axes[2].set_ylabel(r"torque $\tau$")
    axes[2].set_xlabel("t")
    for ax in axes:
        ax.legend(loc="best", fontsize=8)
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- maneuvers
@dataclass(frozen=True, kw_only=True)
class ManeuverSettings:
    """A turning maneuver flown by the integral heading law (19)-(20) with the amplitude
    from speed tracking (18) (:func:`integral_maneuver`; the ``[maneuver]`` table of a
    problem file, Fig. 3).

    Parameters
    ----------
    v_ref
        Target mean speed (18) [length/time], > 0.
    schedule
        The reference heading (a :class:`~swimopt.controllers.heading.HeadingSchedule`, or
        in a problem file ``[[t, heading_deg], ...]``), from t = 0.
    t_final
        Duration [time], > 0.
    K_I
        Integral gain of (19) [torque/(rad time)], >= 0; ``None``: designed on the
        period-averaged heading model for the shortest settling of the last turn into a
        2 degree band (:func:`~swimopt.controllers.design.integral_gain`).
    samples_per_period
        Feedback updates per period, >= 4.
    harmonics
        ``K`` of the speed-tracking balance, >= 1.
    """

    v_ref: float
    schedule: HeadingSchedule = field(
        default_factory=lambda: HeadingSchedule.from_degrees(((0.0, 0.0), (150.0, 90.0)))
    )
    t_final: float = 450.0
    K_I: float | None = None
    samples_per_period: int = 32
    harmonics: int = 1

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        if self.K_I is not None:
            set_(self, "K_I", check_real("K_I", self.K_I, low=0.0))
        set_(
            self,
            "samples_per_period",
            check_int("samples_per_period", self.samples_per_period, low=4),
        )
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1))
        set_(self, "schedule", HeadingSchedule.of(self.schedule))

    @property
    def turn_deg(self) -> float:
        """The last turn of the schedule [deg] (90 without a turn): the designed step."""
        h = self.schedule.headings
        return abs(math.degrees(h[-1] - h[-2])) if len(h) > 1 else 90.0


@dataclass(frozen=True)
class ManeuverRun:
    """A closed-loop maneuver of the integral law (:func:`integral_maneuver`).

    Attributes
    ----------
    limit_cycle
        The speed-tracking limit cycle: its amplitude is the feedforward ``A``.
    K_I
        The gain used [torque/(rad time)].
    designed
        Whether ``K_I`` was designed (else it was given).
    controller
        The :class:`~swimopt.controllers.IntegralHeading` law.
    trajectory
        The simulated :class:`~swimopt.sleigh.Trajectory`.
    """

    limit_cycle: LimitCycle
    K_I: float
    designed: bool
    controller: IntegralHeading
    trajectory: Trajectory


def integral_maneuver(
    params: SleighParams,
    settings: ManeuverSettings | None = None,
    *,
    Omega: float,
    slip: Slip | None = None,
    progress: bool = False,
    **shorthand: Any,
) -> ManeuverRun:
    """Speed tracking (18) and the integral heading law (19)-(20) through a heading schedule,
    simulated (Fig. 3 of the paper).

    Parameters
    ----------
    params
        The sleigh.
    settings
        The maneuver and the law (:class:`ManeuverSettings`); its fields may be given as
        keywords instead (``**shorthand``).
    Omega
        Forcing frequency [rad/time], > 0.
    slip
        The prescribed slip (12), or ``None``.
    progress
        Show the simulation's progress bar.

    Returns
    -------
    ManeuverRun
    """
    from ..periodic.tracking import amplitude_for_speed
    from .design import integral_gain

    s = resolve_settings(ManeuverSettings, settings, shorthand, caller="integral_maneuver")
    lc = amplitude_for_speed(params, s.v_ref, slip=slip, harmonics=s.harmonics, Omega=Omega)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    K_I = s.K_I
    if K_I is None:
        design = integral_gain(lc, samples_per_period=s.samples_per_period, step_deg=s.turn_deg)
        K_I = design.K_I
    ctrl = IntegralHeading(
        CosineTorque(A=lc.torque.A, Omega=Omega),
        K_I=K_I,
        schedule=s.schedule,
        samples_per_period=s.samples_per_period,
    )
    traj = simulate(params, ctrl, s.t_final, slip=slip, progress=progress)
    return ManeuverRun(
        limit_cycle=lc, K_I=K_I, designed=s.K_I is None, controller=ctrl, trajectory=traj
    )


#: the controllers :func:`compare_controllers` runs
COMPARED = ("integral", "mpc")


@dataclass(frozen=True, kw_only=True)
class ComparisonSettings:
    """The integral law (19)-(20) against MPC on one maneuver, without and with torque
    limits (:func:`compare_controllers`; the ``[turn_comparison]`` table of a problem file).

    Parameters
    ----------
    v_ref
        Target mean speed (18) [length/time], > 0.
    schedule
        The reference heading (a :class:`~swimopt.controllers.heading.HeadingSchedule`, or
        in a problem file ``[[t, heading_deg], ...]``), from t = 0.
    t_final
        Duration [time], > 0.
    limits
        Torque limits as multiples of the speed-tracking amplitude ``A``; ``0`` means no
        limit. Each > 1 or 0.
    controllers
        Distinct names from :data:`~swimopt.controllers.comparison.COMPARED`.
    band_deg
        Settling band of the mean heading [deg], > 0 (:func:`turn_metrics`).
    """

    v_ref: float = 0.2
    schedule: HeadingSchedule = field(
        default_factory=lambda: HeadingSchedule.from_degrees(((0.0, 0.0), (100.0, 90.0)))
    )
    t_final: float = 220.0
    limits: tuple[float, ...] = (0.0, 1.1)
    controllers: tuple[str, ...] = COMPARED
    band_deg: float = 2.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        set_(self, "schedule", HeadingSchedule.of(self.schedule))
        if isinstance(self.limits, str | bytes) or not hasattr(self.limits, "__iter__"):
            raise InvalidParameterError("limits", self.limits, "a list of numbers")
        limits = tuple(check_real(f"limits[{i}]", x, low=0.0) for i, x in enumerate(self.limits))
        if not limits or any(0.0 < x <= 1.0 for x in limits):
            raise InvalidParameterError(
                "limits", self.limits, "a non-empty list of 0 (no limit) or factors > 1"
            )
        set_(self, "limits", limits)
        if isinstance(self.controllers, str) or not hasattr(self.controllers, "__iter__"):
            raise InvalidParameterError("controllers", self.controllers, "a list of names")
        ctrls = tuple(self.controllers)
        if not ctrls or any(c not in COMPARED for c in ctrls) or len(set(ctrls)) != len(ctrls):
            raise InvalidParameterError(
                "controllers", self.controllers, f"distinct names from {list(COMPARED)}"
            )
        set_(self, "controllers", ctrls)


@dataclass(frozen=True)
class LimitComparison:
    """The runs of :func:`compare_controllers` at one torque limit.

    Attributes
    ----------
    factor
        The limit as a multiple of ``A`` (0: none).
    tau_max
        The limit [torque], or ``None``.
    runs
        One :class:`TurnRun` per controller.
    """

    factor: float
    tau_max: float | None
    runs: tuple[TurnRun, ...]

    @property
    def label(self) -> str:
        """``"1.1 A"``, or ``"none"`` without a limit."""
        return f"{self.factor:g} A" if self.tau_max else "none"


@dataclass(frozen=True)
class Comparison:
    """What :func:`compare_controllers` returns.

    Attributes
    ----------
    limit_cycle
        The speed-tracking limit cycle (its amplitude is ``A``).
    limits
        One :class:`LimitComparison` per torque limit, in the settings' order.
    """

    limit_cycle: LimitCycle
    limits: tuple[LimitComparison, ...]


def compare_controllers(
    params: SleighParams,
    settings: ComparisonSettings | None = None,
    *,
    Omega: float,
    slip: Slip | None = None,
    mpc: MPCSettings | None = None,
    progress: bool = False,
    **shorthand: Any,
) -> Comparison:
    """The integral law and MPC on one maneuver at each torque limit (:func:`run_controllers`).

    Parameters
    ----------
    params
        The sleigh.
    settings
        The maneuver, the limits and the controllers (:class:`ComparisonSettings`); its
        fields may be given as keywords instead (``**shorthand``).
    Omega
        Forcing frequency [rad/time], > 0.
    slip
        The prescribed slip (12), or ``None``.
    mpc
        The MPC's settings (:class:`~swimopt.controllers.mpc.NMPCSettings`) without a
        ``tau_max`` (each row's limit is one of ``limits``); ``None``: the defaults.
    progress
        Show the simulations' progress bars.

    Returns
    -------
    Comparison
    """
    from ..periodic.tracking import amplitude_for_speed

    s = resolve_settings(ComparisonSettings, settings, shorthand, caller="compare_controllers")
    if mpc is not None and mpc.tau_max is not None:
        # each row's limit comes from `limits` (the row without one must have none)
        raise InvalidParameterError("mpc.tau_max", mpc.tau_max, "None (the limits are `limits`)")
    lc = amplitude_for_speed(params, s.v_ref, slip=slip, Omega=Omega)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    A = lc.torque.A
    setups = [(c, {"mpc": mpc} if c == "mpc" else {}) for c in s.controllers]
    limits = []
    for factor in s.limits:
        tau_max = factor * A if factor > 0 else None
        runs = run_controllers(
            params,
            s.v_ref,
            Omega,
            s.schedule,
            s.t_final,
            slip=slip,
            tau_max=tau_max,
            setups=setups,
            band_deg=s.band_deg,
            progress=progress,
        )
        limits.append(LimitComparison(factor=factor, tau_max=tau_max, runs=tuple(runs)))
    return Comparison(limit_cycle=lc, limits=tuple(limits))
