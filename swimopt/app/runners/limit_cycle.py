"""Kind ``limit_cycle``: a long simulation from rest and the harmonic-balance limit cycle
over it (Fig. 2 of the paper), with the mean ``u_x`` against the printed value."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar

from ...errors import InvalidParameterError
from ...periodic.limit_cycle_study import (
    MAX_PERIODS,
    LimitCycleStudySettings,
    limit_cycle_study,
)
from ...sleigh.params import CosineTorque
from ..io import write_json
from .base import Comparison, ProblemLike, Runner, RunOutput, run_folder, save_figure

__all__ = ["KIND", "MAX_PERIODS", "Settings", "run", "settings_from_table"]

KIND = "limit_cycle"
#: the settings of the ``[limit_cycle]`` table (documented on
#: :class:`~swimopt.periodic.limit_cycle_study.LimitCycleStudySettings`)
Settings = LimitCycleStudySettings
#: the quick run's periods (at most)
QUICK_PERIODS = 120


def _run(problem: ProblemLike, out_dir: Path, *, progress: bool) -> RunOutput:
    """Compute the study, write its data, figures and summary into ``out_dir``."""
    s: LimitCycleStudySettings = problem.settings
    out_dir = run_folder(problem, out_dir)
    P, torque = problem.sleigh, problem.forcing
    if P is None or not isinstance(torque, CosineTorque):  # what NEEDS asked of the file
        raise InvalidParameterError("problem", problem.name, "[sleigh] and [forcing] with A")
    study = limit_cycle_study(P, torque, s, slip=problem.slip, progress=progress)
    traj, hb1, hbK, periods = study.trajectory, study.hb1, study.hbK, s.periods
    pa = traj.period_averages()
    sim_u0 = float(pa.mean_u_x[-1])
    figures: dict[str, Path] = {}
    pa_label, pb_label = s.panels
    fig = traj.plot_velocity(limit_cycle=hb1)
    fig.axes[0].set_title(f"Fig. {s.figure}{pa_label}: convergence to the limit cycle")
    key = f"fig{s.figure}{pa_label}"
    figures[key] = save_figure(fig, out_dir / f"{key}_velocity.png")
    fig = traj.plot_path()
    fig.axes[0].set_title(f"Fig. {s.figure}{pb_label}: path of the sleigh")
    key = f"fig{s.figure}{pb_label}"
    figures[key] = save_figure(fig, out_dir / f"{key}_path.png")
    traj.save(out_dir)
    hb1.save(out_dir, "limit_cycle_K1")
    hbK.save(out_dir, f"limit_cycle_K{s.harmonics}")
    comparisons: list[Comparison] = []
    if "u0" in problem.paper:
        u0 = problem.paper["u0"]
        comparisons += [
            Comparison(
                f"Fig. {s.figure}: mean u_x (u_0)",
                u0,
                sim_u0,
                f"simulation, period {pa.mean_u_x.size} from rest",
            ),
            Comparison(f"Fig. {s.figure}: mean u_x (u_0)", u0, hb1.u_c, "one-term HB (15)"),
            Comparison(
                f"Fig. {s.figure}: mean u_x (u_0)", u0, hbK.u_c, f"{s.harmonics}-harmonic HB"
            ),
        ]
    summary: dict[str, Any] = {
        "mean_u_x_simulation": sim_u0,
        "mean_u_x_hb1": hb1.u_c,
        f"mean_u_x_hb{s.harmonics}": hbK.u_c,
        "mean_speed_eq18_simulation": float(pa.mean_speed[-1]),
        "mean_speed_eq18_hb1": hb1.mean_speed,
        "hb1": hb1.to_dict(),
        "periods": periods,
        "simulation_wall_time_s": traj.stats["wall_time_s"],
    }
    write_json(out_dir / "summary.json", summary)
    md = (
        f"One-term HB: u_c = {hb1.u_c:.6f}, A_x = {hb1.A_x:.6f}, B_x = {hb1.B_x:.6f}, "
        f"A_w = {hb1.A_w:.6f}, B_w = {hb1.B_w:.6f}; mean speed (18) = {hb1.mean_speed:.6f}. "
        f"Simulation ({periods} periods from rest): mean u_x = {sim_u0:.6f}, "
        f"mean speed (18) = {pa.mean_speed[-1]:.6f}."
    )
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


class LimitCycleRunner(Runner):
    """Kind ``limit_cycle``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    PAPER_KEYS: ClassVar[dict[str, str]] = {"u0": "finite"}

    def quick(self, settings: LimitCycleStudySettings) -> LimitCycleStudySettings:
        """The ``--quick`` run's settings: at most :data:`QUICK_PERIODS` periods."""
        return dataclasses.replace(settings, periods=min(settings.periods, QUICK_PERIODS))

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = LimitCycleRunner().run
settings_from_table = LimitCycleRunner.settings_from_table
