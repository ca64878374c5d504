"""Kind ``limit_cycle``: a long simulation from rest and the harmonic-balance limit cycle
over it (Fig. 2 of the paper), with the mean ``u_x`` against the printed value."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from ..._validation import check_file_name, check_int
from ...errors import InvalidParameterError
from ...periodic import harmonic_balance
from ...sleigh import simulate
from ..io import write_json
from .base import Comparison, Runner, RunOutput, run_folder, save_figure

KIND = "limit_cycle"
#: the most periods a limit_cycle run simulates (1e7 samples at 64 per period)
MAX_PERIODS = 150_000


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``limit_cycle`` problem.

    Parameters
    ----------
    periods
        Forcing periods simulated from rest, in ``[10, MAX_PERIODS]``.
    harmonics
        ``K`` of the accurate balance compared beside the one-term balance, >= 1.
    panels
        Figure labels of the portrait and the path (``["a", "b"]`` for Fig. 2a-b).
    figure
        Figure number in the paper, used in file names.
    """

    periods: int = 200
    harmonics: int = 5
    panels: tuple[str, str] = ("a", "b")
    figure: str = "2"

    def __post_init__(self) -> None:
        # bounded here, so that the error names this key (simulate's own bound, on the
        # samples, would name its t_final, a parameter the file does not have)
        periods = check_int("periods", self.periods, low=10, high=MAX_PERIODS)
        object.__setattr__(self, "periods", periods)
        object.__setattr__(self, "harmonics", check_int("harmonics", self.harmonics, low=1))
        if not isinstance(self.panels, list | tuple) or len(self.panels) != 2:
            raise InvalidParameterError("panels", self.panels, "two labels, e.g. ['a', 'b']")
        # both go into file names: plain names only, nothing that leaves the run's folder
        panels = tuple(check_file_name("panels", p) for p in self.panels)
        object.__setattr__(self, "panels", panels)
        check_file_name("figure", self.figure)


def _run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir)
    P, torque, slip = problem.sleigh, problem.forcing, problem.slip
    periods = s.periods
    traj = simulate(P, torque, periods * torque.period, slip=slip, progress=progress)
    hb1 = harmonic_balance(P, torque, slip=slip, harmonics=1)
    hbK = harmonic_balance(P, torque, slip=slip, harmonics=s.harmonics, guess=hb1)
    pa = traj.period_averages()
    sim_u0 = float(pa.mean_u_x[-1])
    figures = {}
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
    comparisons = []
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
    summary = {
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


_Settings = Settings  # (the class attribute below shadows the name)


class LimitCycleRunner(Runner):
    """Kind ``limit_cycle``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    PAPER_KEYS: ClassVar[dict[str, str]] = {"u0": "finite"}

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(settings, periods=min(settings.periods, 120))

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = LimitCycleRunner().run
settings_from_table = LimitCycleRunner.settings_from_table
