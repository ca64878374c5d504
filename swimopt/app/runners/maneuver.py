"""Kind ``maneuver``: speed tracking plus the integral heading law through a heading
schedule (Fig. 3 of the paper: mean speed 0.2, a 90 degree turn)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..._validation import check_int, check_positive, check_real
from ...controllers import HeadingSchedule, IntegralHeading
from ...controllers.design import integral_gain
from ...periodic.tracking import amplitude_for_speed
from ...sleigh import simulate
from ...torque import CosineTorque
from ..io import write_json
from .base import Comparison, RunOutput, pyplot, run_folder, save_figure
from .base import settings_from_table as _from_table

KIND = "maneuver"


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``maneuver`` problem.

    Parameters
    ----------
    v_ref
        Target mean speed (18), > 0.
    headings
        ``[[t, heading_deg], ...]``: the reference heading schedule, from t = 0.
    t_final
        Duration, > 0.
    K_I
        Integral gain of (19), >= 0; by default designed on the period-averaged heading
        model for the shortest settling into a 2 degree band
        (:func:`~swimopt.controllers.design.integral_gain`).
    samples_per_period
        Feedback updates per period, >= 4.
    harmonics
        ``K`` of the speed-tracking balance.
    """

    v_ref: float
    headings: tuple[tuple[float, float], ...] = ((0.0, 0.0), (150.0, 90.0))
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
        set_(self, "headings", HeadingSchedule.validate_steps(self.headings))

    @property
    def schedule(self) -> HeadingSchedule:
        return HeadingSchedule.from_degrees(self.headings)


def settings_from_table(table: dict, path: str) -> Settings:
    return _from_table(Settings, table, path, KIND)


def settle_time(
    t_end: np.ndarray,
    mean_heading_deg: np.ndarray,
    target_deg: float,
    since: float,
    band_deg: float,
) -> float:
    """First period end after ``since`` from which the mean heading stays in the band."""
    idx = np.nonzero(t_end > since)[0]
    inside = np.abs(mean_heading_deg - target_deg) <= band_deg
    for i in idx:
        if np.all(inside[i:]):
            return float(t_end[i] - since)
    return math.inf


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    plt = pyplot()
    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir)
    P, slip, Omega = problem.sleigh, problem.slip, problem.forcing.Omega
    lc = amplitude_for_speed(P, s.v_ref, slip=slip, harmonics=s.harmonics, Omega=Omega)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    if s.K_I is None:
        turn = abs(s.headings[-1][1] - s.headings[-2][1]) if len(s.headings) > 1 else 90.0
        K_I = integral_gain(lc, samples_per_period=s.samples_per_period, step_deg=turn).K_I
    else:
        K_I = s.K_I
    ctrl = IntegralHeading(
        CosineTorque(A=lc.torque.A, Omega=Omega),
        K_I=K_I,
        schedule=s.schedule,
        samples_per_period=s.samples_per_period,
    )
    traj = simulate(P, ctrl, s.t_final, slip=slip, progress=progress)
    pa = traj.period_averages()
    heading_deg = np.degrees(pa.mean_heading)
    target = s.headings[-1][1]
    last_switch = s.headings[-1][0]
    tail = pa.t_end > s.t_final - 5 * traj.period
    final_heading = float(np.mean(heading_deg[tail]))
    final_speed = float(np.mean(pa.mean_speed[tail]))
    settle = settle_time(pa.t_end, heading_deg, target, last_switch, 1.0)

    figures = {}
    panels = [
        (
            "fig3a",
            "speed",
            lambda ax: traj.plot_speed(ax, reference=s.v_ref),
            "Fig. 3a: mean speed (18) tracks the reference",
        ),
        ("fig3b", "path", traj.plot_path, "Fig. 3b: path of the sleigh"),
        (
            "fig3c",
            "velocity",
            lambda ax: traj.plot_velocity(ax, limit_cycle=lc),
            "Fig. 3c: convergence to the limit cycle",
        ),
        (
            "fig3d",
            "heading",
            lambda ax: traj.plot_heading(ax, reference=s.schedule),
            "Fig. 3d: heading and its period mean",
        ),
    ]
    for key, what, draw, title in panels:
        fig, ax = plt.subplots(figsize=(5, 4))
        draw(ax)
        ax.set_title(title, fontsize=10)
        figures[key] = save_figure(fig, out_dir / f"{key}_{what}.png")
    traj.save(out_dir)
    comparisons = [
        Comparison(
            "Fig. 3: final mean speed (18)",
            problem.paper.get("mean_speed", s.v_ref),
            final_speed,
            "closed loop, last 5 periods",
        ),
        Comparison(
            "Fig. 3: final mean heading [deg]",
            problem.paper.get("heading_deg", target),
            final_heading,
            "closed loop, last 5 periods",
        ),
    ]
    summary = {
        "amplitude": lc.torque.A,
        "K_I": K_I,
        "final_mean_speed": final_speed,
        "final_mean_heading_deg": final_heading,
        "settle_time_1deg": settle,
        "max_mean_heading_deg": float(heading_deg.max()),
        "peak_abs_tau": float(np.max(np.abs(traj.tau))),
        "peak_abs_tau_I": float(np.max(np.abs(traj.tau_feedback))),
        "wall_time_s": traj.stats["wall_time_s"],
    }
    write_json(out_dir / "summary.json", summary)
    designed = " (designed on the averaged heading model)" if s.K_I is None else ""
    md = (
        f"Speed tracking gives A = {lc.torque.A:.6f} for v_ref = {s.v_ref:g} at "
        f"Omega = {Omega:g}; integral law with K_I = {K_I:.4g}{designed}. Final mean speed "
        f"{final_speed:.5f}, final mean heading {final_heading:.3f} deg, within 1 deg of "
        f"{target:g} deg {settle:.1f} time units after the turn; peak |tau_I| = "
        f"{summary['peak_abs_tau_I']:.4f} (A = {lc.torque.A:.4f}: tau_I is much smaller than A, "
        "as the paper notes)."
    )
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)
