"""Kind ``gait``: an optimal periodic gait of the sleigh against the best cosine
(:func:`swimopt.optimal.optimize_gait`), replayed by direct simulation, and optionally the
cost-of-transport trade-off curves (:func:`swimopt.optimal.tradeoff_curves`).

The ``[gait]`` table is :class:`~swimopt.optimal.GaitSettings`; the further tables are
``[tradeoff]`` (:class:`~swimopt.optimal.TradeoffSettings`: the curves are drawn when it is
given) and ``[foil_check]`` (:class:`~swimopt.optimal.FoilCheckSettings`: read by
``studies/optimal_gaits.py``, not run here).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from ...optimal import (
    FoilCheckSettings,
    GaitSettings,
    TradeoffSettings,
    optimize_gait,
    simulate_gait,
    tradeoff_curves,
)
from ..io import write_json
from .base import ProblemLike, Runner, RunOutput, run_folder, save_figure

KIND = "gait"
#: the quick run's trade-off curves: the first torque limit, its first target speeds
QUICK_TRADEOFF_POINTS = 3
#: the quick run's foil check: periods of each foil run from rest (at most)
QUICK_FOIL_PERIODS = 14


def _run(problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool) -> RunOutput:
    s: GaitSettings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("sleigh", "forcing"))
    assert problem.sleigh is not None and problem.forcing is not None  # (run_folder checked)
    P, slip, Omega = problem.sleigh, problem.slip, problem.forcing.Omega
    g = optimize_gait(P, Omega, s, slip=slip)
    rep = simulate_gait(g, periods=2)
    g.save(out_dir)
    figures = {"gait": save_figure(g.plot(), out_dir / "gait.png")}
    summary: dict[str, Any] = {
        "objective": s.objective,
        "objective_value": g.objective_value,
        "baseline_objective_value": None if g.baseline is None else g.baseline.objective_value,
        "gain": g.gain,
        "mean_speed": g.mean_speed,
        "replayed_mean_speed": rep.mean_speed,
        "cost_of_transport": g.cost_of_transport,
        "spectral_radius": g.spectral_radius,
        "stability_margin": s.stability_margin,
        "status": g.status,
        "solver": {k: g.stats[k] for k in ("status", "iterations", "wall_time_s")},
        "quick": quick,
    }
    comparisons: list = []  # no printed values: the paper optimizes nothing
    curves: TradeoffSettings | None = problem.tables.get("tradeoff")
    if curves is not None:
        tr = tradeoff_curves(P, Omega, curves, slip=slip, progress=progress)
        tr.save(out_dir)
        figures["tradeoff"] = save_figure(tr.plot(), out_dir / "tradeoff.png")
        summary["tradeoff_monotone"] = tr.is_monotone()
    write_json(out_dir / "summary.json", summary, default=float)
    base = "-" if g.baseline is None else f"{g.baseline.objective_value:.6g}"
    gain = "-" if g.gain is None else f"{g.gain:+.1%}"
    md = (
        f"{s.objective} gait ({s.control}, tau_max = {s.tau_max:g}): {g.objective_value:.6g} "
        f"against the best cosine's {base} (gain {gain}); replayed mean speed "
        f"{rep.mean_speed:.6g}; Floquet |mu|max = {g.spectral_radius:.3f} ({g.status}).\n"
    )
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


class GaitRunner(Runner):
    """Kind ``gait``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = GaitSettings
    NEEDS = ("sleigh", "Omega")
    TABLES: ClassVar[Mapping[str, type[Any]]] = {
        "tradeoff": TradeoffSettings,
        "foil_check": FoilCheckSettings,
    }

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The ``--quick`` run's curves (the first torque limit and its first
        :data:`QUICK_TRADEOFF_POINTS` speeds) and foil check (:data:`QUICK_FOIL_PERIODS`)."""
        out = dict(tables)
        curves, foil = tables.get("tradeoff"), tables.get("foil_check")
        if curves is not None:
            out["tradeoff"] = dataclasses.replace(
                curves,
                tau_max_values=curves.tau_max_values[:1],
                v_targets=curves.v_targets[:QUICK_TRADEOFF_POINTS],
            )
        if foil is not None:
            out["foil_check"] = dataclasses.replace(
                foil, periods=min(foil.periods, QUICK_FOIL_PERIODS)
            )
        return out

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = GaitRunner().run
settings_from_table = GaitRunner.settings_from_table
