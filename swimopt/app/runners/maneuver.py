"""Kind ``maneuver``: speed tracking plus the integral heading law through a heading
schedule (Fig. 3 of the paper: mean speed 0.2, a 90 degree turn)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import ClassVar

import numpy as np

from ...controllers.comparison import ManeuverSettings, integral_maneuver
from ...metrics import settling_time
from ..io import write_json
from .base import Comparison, ProblemLike, Runner, RunOutput, pyplot, run_folder, save_figure

KIND = "maneuver"


def run(
    problem: ProblemLike, out_dir: Path, *, quick: bool = False, progress: bool = True
) -> RunOutput:
    plt = pyplot()
    s: ManeuverSettings = problem.settings
    out_dir = run_folder(problem, out_dir)
    P, slip = problem.sleigh, problem.slip
    assert P is not None and problem.forcing is not None  # NEEDS: sleigh, Omega
    Omega = problem.forcing.Omega
    man = integral_maneuver(P, s, Omega=Omega, slip=slip, progress=progress)
    lc, K_I, traj = man.limit_cycle, man.K_I, man.trajectory
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    pa = traj.period_averages()
    heading_deg = np.degrees(pa.mean_heading)
    target = math.degrees(s.schedule.final)
    last_switch = s.schedule.times[-1]
    tail = pa.t_end > s.t_final - 5 * traj.period
    final_heading = float(np.mean(heading_deg[tail]))
    final_speed = float(np.mean(pa.mean_speed[tail]))
    settle = float(
        settling_time(pa.t_end, heading_deg, target=target, band=1.0, t_start=last_switch)
    )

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
    designed = " (designed on the averaged heading model)" if man.designed else ""
    md = (
        f"Speed tracking gives A = {lc.torque.A:.6f} for v_ref = {s.v_ref:g} at "
        f"Omega = {Omega:g}; integral law with K_I = {K_I:.4g}{designed}. Final mean speed "
        f"{final_speed:.5f}, final mean heading {final_heading:.3f} deg, within 1 deg of "
        f"{target:g} deg {settle:.1f} time units after the turn; peak |tau_I| = "
        f"{summary['peak_abs_tau_I']:.4f} (A = {lc.torque.A:.4f}: tau_I is much smaller than A, "
        "as the paper notes)."
    )
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


class ManeuverRunner(Runner):
    """Kind ``maneuver``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = ManeuverSettings
    NEEDS = ("sleigh", "Omega")
    PAPER_KEYS: ClassVar[dict[str, str]] = {"mean_speed": "finite", "heading_deg": "finite"}

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return run(problem, out_dir, quick=quick, progress=progress)


settings_from_table = ManeuverRunner.settings_from_table
