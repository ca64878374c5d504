"""Kind ``turn_optimal``: the minimum-time (or minimum-energy) change of mean heading on
the sleigh (:func:`swimopt.optimal.turn.optimal_turn`), simulated beside the integral law
(19)-(20) and the MPC under the same torque limit
(:func:`swimopt.optimal.turn_comparison.compare_turn`).

The kind's table ``[turn_optimal]`` is :class:`~swimopt.optimal.turn.TurnSettings`; the
further tables ``[comparison]`` (:class:`~swimopt.optimal.turn_comparison.TurnComparisonSettings`)
and ``[foil_check]`` (:class:`~swimopt.optimal.turn_tracking.FoilTurnCheck`, read by
``studies/optimal_gaits.py``, not by this runner) map onto those methods' settings.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from ...optimal.turn import TurnSettings, optimal_turn
from ...optimal.turn_comparison import TurnComparisonSettings, compare_turn
from ...optimal.turn_tracking import FoilTurnCheck
from ..io import write_json
from .base import ProblemLike, Runner, RunOutput, run_folder, save_figure

KIND = "turn_optimal"

#: periods simulated after the switch in the ``--quick`` run (the full run: the file's)
QUICK_AFTER_PERIODS = 20


def _comparison(problem: ProblemLike) -> TurnComparisonSettings:
    """The ``[comparison]`` settings of ``problem`` (the defaults where the file has none)."""
    found = problem.tables.get("comparison")
    return TurnComparisonSettings() if found is None else found


def _run(problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool) -> RunOutput:
    s: TurnSettings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("sleigh", "forcing"))
    assert problem.sleigh is not None and problem.forcing is not None  # run_folder checked
    turn = optimal_turn(problem.sleigh, problem.forcing.Omega, s, slip=problem.slip)
    c = _comparison(problem)
    cmp = compare_turn(turn, c, progress=progress)
    cmp.save(out_dir)
    figures = {
        "turn": save_figure(turn.plot(), out_dir / "optimal_turn.png"),
        "comparison": save_figure(cmp.plot(), out_dir / "turn_comparison.png"),
    }
    summary = {
        "duration": turn.duration,
        "energy": turn.energy,
        "A_c": turn.A_c,
        "metrics": cmp.metrics,
        "quick": quick,
    }
    write_json(out_dir / "summary.json", summary, default=float)
    lines = [
        f"{s.objective} turn by {math.degrees(s.angle):g} deg at v = {s.v_ref:g}, "
        f"|tau| <= {s.tau_max:g}: maneuver {turn.duration:.2f} long. Settling: one-period mean "
        f"heading within {c.band_deg:g} deg of the target.",
        "",
        "| controller | settling | lead | energy | peak tau |",
        "|---|---|---|---|---|",
    ]
    for label, m in cmp.metrics.items():
        lines.append(
            f"| {label} | {m['settling_time']:.2f} | {m['lead_time']:.2f} | "
            f"{m['energy']:.4f} | {m['peak_torque']:.4f} |"
        )
    return RunOutput(summary=summary, figures=figures, markdown="\n".join(lines) + "\n")


class TurnOptimalRunner(Runner):
    """Kind ``turn_optimal``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = TurnSettings
    NEEDS = ("sleigh", "Omega")
    TABLES: ClassVar[Mapping[str, type[Any]]] = {
        "comparison": TurnComparisonSettings,
        "foil_check": FoilTurnCheck,
    }

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The ``--quick`` run: ``QUICK_AFTER_PERIODS`` periods after the switch."""
        found = tables.get("comparison")
        comparison = TurnComparisonSettings() if found is None else found
        quick = dataclasses.replace(comparison, after_periods=QUICK_AFTER_PERIODS)
        return {**tables, "comparison": quick}

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = TurnOptimalRunner().run
settings_from_table = TurnOptimalRunner.settings_from_table
