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
from dataclasses import asdict, dataclass

import numpy as np

from .._compat import DictReads
from .._validation import check_array, check_int, check_nonnegative, check_positive, check_real
from ..errors import InvalidParameterError
from ..metrics import lead_time, settling_time
from ..sleigh import PeriodAverages, Trajectory, simulate
from ..torque import Controller, PlantState, TorqueCommand
from .heading import HeadingSchedule

__all__ = [
    "SwitchMetrics",
    "TurnMetrics",
    "TurnRun",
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
    pa = _check_metric_inputs(traj, schedule, v_ref, tau_max, band_deg, skip_periods,
                              step_times, preview_margin)  # fmt: skip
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
        settle = (float(settling_time(pa.t_end[window], h[window], target=new, band=band_deg,
                                      t_start=ts)) if window.any() else 0.0)  # fmt: skip
        sign = 1.0 if new >= old else -1.0
        past = sign * (h[window] - new)
        overshoot = float(max(0.0, past.max()) / abs(new - old)) if past.size else math.nan
        lead = lead_time(pa.t_end, h, reference=old, band=band_deg, t_start=ts,
                         since=ts - preview_margin * T)  # fmt: skip
        turn = SwitchMetrics(t_switch=float(ts), from_deg=float(old), to_deg=float(new),
                             settling_time=settle, overshoot=overshoot, lead_time=lead)  # fmt: skip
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
    traj: Trajectory, schedule: HeadingSchedule, v_ref: float, tau_max: float | None,
    band_deg: float, skip_periods: int, step_times: Sequence[float] | None, preview_margin: float,
) -> PeriodAverages:  # fmt: skip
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
    params,
    v_ref: float,
    Omega: float,
    schedule: HeadingSchedule,
    t_final: float,
    *,
    slip=None,
    tau_max: float | None = None,
    setups: Sequence[tuple[str, dict]] = (("integral", {}), ("mpc", {})),
    progress: bool = False,
) -> list[TurnRun]:
    """Simulate each controller set-up on the same maneuver.

    Parameters
    ----------
    setups
        ``(label, design_turn keywords)``; the method is the label's first word.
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
            traj, schedule, v_ref=v_ref, tau_max=tau_max, step_times=timed.times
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
