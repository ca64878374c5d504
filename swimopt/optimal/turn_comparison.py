"""The optimal turn beside the integral law (19)-(20) and the MPC, on the same sleigh and limits.

All three start on the cruise limit cycle (mean heading 0, mean speed ``v_ref``); the
reference switches to ``angle`` at ``t_switch`` (a whole number of periods). Each run
is a direct simulation (:func:`swimopt.sleigh.simulate`).

* ``settling_time``: from the switch until the mean heading over the last period (a
  sliding one-period window, at every output sample) stays within ``band_deg`` of the
  target. The period-window figure of
  :func:`swimopt.controllers.comparison.turn_metrics` (windows ``[kT, (k+1)T]``, a
  period's resolution) is reported too, as ``settling_time_windows``.
* ``lead_time``: how long before the switch the sliding mean left the old band (a
  controller with preview of the schedule turns early; the MPC is run without preview
  by default, so all three learn of the turn at the switch).
* ``energy``: the motor energy ``int tau omega dt`` from the switch to the end of the run
  (trapezoid on the output grid); ``peak_torque``.

The method's settings are one :class:`TurnComparisonSettings` (the ``[comparison]`` table of
a ``turn_optimal`` problem file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_json
from .._settings import resolve_settings
from .._validation import check_int, check_positive
from ..controllers.comparison import turn_metrics
from ..controllers.design import design_turn
from ..controllers.heading import HeadingSchedule
from ..errors import InvalidParameterError
from ..metrics import lead_time, settling_time, sliding_period_mean
from ..sleigh.params import require
from ..sleigh.simulate import simulate
from ..sleigh.trajectory import Trajectory
from ..torque import Controller
from .turn import OptimalTurn

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["TurnComparison", "TurnComparisonSettings", "compare_turn"]

COMPARED = ("integral", "mpc", "mpc_preview")


@dataclass(frozen=True, kw_only=True)
class TurnComparisonSettings:
    """The settings of :func:`compare_turn` (the ``[comparison]`` table of a ``turn_optimal``
    problem file).

    Parameters
    ----------
    switch_periods
        Periods of cruise before the switch, >= 2 (the integral law's window fills);
        default 3.
    after_periods
        Periods simulated after the switch, >= 4; default 40.
    band_deg
        Settling band of the period-mean heading [deg], > 0; default 2.
    controllers
        Which of ``("integral", "mpc", "mpc_preview")`` to compare with (``"mpc"``: no
        preview of the schedule; ``"mpc_preview"``: the MPC sees the switch coming);
        default ``("integral", "mpc")``.
    points_per_period
        Output samples per period of the simulations, >= 8 (default 64; a multiple of the
        controllers' samples per period, 16, keeps the grid as asked).
    """

    switch_periods: int = 3
    after_periods: int = 40
    band_deg: float = 2.0
    controllers: tuple[str, ...] = ("integral", "mpc")
    points_per_period: int = 64

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "switch_periods", check_int("switch_periods", self.switch_periods, low=2))
        set_(self, "after_periods", check_int("after_periods", self.after_periods, low=4))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        names = self.controllers
        if isinstance(names, str) or not isinstance(names, tuple | list):
            raise InvalidParameterError(
                "controllers", names, f"a sequence of names from {COMPARED}"
            )
        if any(not isinstance(c, str) or c not in COMPARED for c in names):
            raise InvalidParameterError("controllers", names, f"names from {COMPARED}")
        set_(self, "controllers", tuple(names))
        set_(
            self,
            "points_per_period",
            check_int("points_per_period", self.points_per_period, low=8),
        )


@dataclass(frozen=True)
class TurnComparison:
    """Simulated turns of the optimal torque, the integral law and the MPC.

    Attributes
    ----------
    turn
        The :class:`OptimalTurn` replayed.
    t_switch
        The switch time of the reference [time].
    metrics
        Label -> metrics (``settling_time``, ``energy``, ``peak_torque``, ...).
    trajectories
        Label -> :class:`~swimopt.sleigh.Trajectory`.
    """

    turn: OptimalTurn
    t_switch: float
    band_deg: float
    metrics: dict
    trajectories: dict = field(repr=False)

    def to_dict(self) -> dict:
        return {
            "turn": self.turn.to_dict(),
            "t_switch": self.t_switch,
            "band_deg": self.band_deg,
            "metrics": self.metrics,
        }

    def plot(self, ax: Any = None) -> Figure:
        """Period-mean heading and torque of each run; returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
        fig = ax[0].figure
        for i, (label, traj) in enumerate(self.trajectories.items()):
            pa = traj.period_averages()
            st = self.metrics[label]["settling_time"]
            ax[0].plot(
                pa.t_end,
                np.degrees(pa.mean_heading),
                ".-",
                color=f"C{i}",
                label=f"{label} (settles {st:.1f})",
            )
            ax[1].plot(traj.t, traj.tau, color=f"C{i}", lw=0.8, label=label)
        target = math.degrees(self.turn.angle)
        ax[0].axhspan(target - self.band_deg, target + self.band_deg, color="0.9")
        ax[0].axvline(self.t_switch, color="0.6", lw=0.8)
        ax[0].set(xlabel="t", ylabel="mean heading [deg]", title="turn: period-mean heading")
        ax[0].legend(fontsize=8)
        for s in (1, -1):
            ax[1].axhline(s * self.turn.tau_max, color="0.6", lw=0.8)
        ax[1].set(xlabel="t", ylabel=r"$\tau$", title="torque")
        fig.tight_layout()
        return fig

    def save(self, directory: str | Path, name: str = "turn_comparison") -> Path:
        """``<name>.json`` (metrics) in ``directory``."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        write_json(d / f"{name}.json", self.to_dict(), default=float)
        return d


def _energy(traj: Trajectory, t0: float) -> float:
    """``int_{t0}^{end} tau omega dt`` on the output grid (trapezoid)."""
    keep = traj.t >= t0 - 1e-12
    p = np.asarray(traj.tau)[keep] * np.asarray(traj.omega)[keep]
    return float(np.trapezoid(p, np.asarray(traj.t)[keep]))


def _sliding_settling(
    traj: Trajectory, t_switch: float, target: float, band_deg: float
) -> tuple[float, float]:
    """Settling (:func:`swimopt.metrics.settling_time`) and lead times of the one-period
    sliding mean of the heading."""
    tm, mean = sliding_period_mean(traj.t, traj.theta, traj.points_per_period)
    mean_deg = np.degrees(mean)
    settle = float(
        settling_time(tm, mean_deg, target=math.degrees(target), band=band_deg, t_start=t_switch)
    )
    lead = lead_time(tm, mean_deg, reference=0.0, band=band_deg, t_start=t_switch)
    return settle, lead


def compare_turn(
    turn: OptimalTurn,
    settings: TurnComparisonSettings | None = None,
    *,
    progress: bool = False,
    **shorthand: Any,
) -> TurnComparison:
    """Simulate the optimal turn, the integral law and the MPC on the same maneuver.

    Parameters
    ----------
    turn
        The optimal turn (its sleigh, slip, speed, frequency and torque limit are used for all).
    settings
        The method's :class:`TurnComparisonSettings` (``switch_periods``, ``after_periods``,
        ``band_deg``, ``controllers``, ``points_per_period``).
    progress
        Progress bars of the feedback simulations.
    **shorthand
        Fields of :class:`TurnComparisonSettings` as keywords, replacing those of
        ``settings`` (``compare_turn(turn, after_periods=20)``).

    Returns
    -------
    TurnComparison
    """
    s = resolve_settings(TurnComparisonSettings, settings, shorthand, caller="compare_turn")
    require("turn", turn, OptimalTurn)
    band_deg = s.band_deg
    T = turn.period
    t_switch, t_final = s.switch_periods * T, (s.switch_periods + s.after_periods) * T
    schedule = HeadingSchedule(times=(0.0, t_switch), headings=(0.0, turn.angle))
    runs: dict[str, Controller] = {"optimal": turn.controller(t_switch)}
    for name in s.controllers:
        opts: dict[str, Any] = {"preview": name == "mpc_preview"} if name != "integral" else {}
        runs[name] = design_turn(
            turn.params,
            turn.v_ref,
            schedule,
            Omega=turn.Omega,
            method=name.split("_")[0],
            tau_max=turn.tau_max,
            slip=turn.slip,
            **opts,
        ).controller
    metrics, trajs = {}, {}
    for label, ctrl in runs.items():
        traj = simulate(
            turn.params,
            ctrl,
            t_final,
            slip=turn.slip,
            x0=turn.cruise_state,
            points_per_period=s.points_per_period,
            progress=progress,
        )
        m = turn_metrics(traj, schedule, v_ref=turn.v_ref, tau_max=turn.tau_max, band_deg=band_deg)
        settle, lead = _sliding_settling(traj, t_switch, turn.angle, band_deg)
        metrics[label] = {
            "settling_time": settle,
            "lead_time": lead,
            "settling_time_windows": m.turns[0].settling_time,
            "overshoot": m.turns[0].overshoot,
            "energy": _energy(traj, t_switch),
            "peak_torque": m.peak_abs_tau,
            "torque_violation": m.torque_violation,
            "final_mean_heading_deg": m.final_mean_heading_deg,
            "final_mean_speed": m.final_mean_speed,
        }
        trajs[label] = traj
    return TurnComparison(turn, t_switch, band_deg, metrics, trajs)
