"""Kind ``turn_comparison``: the integral heading law (19)-(20) and MPC side by side on a
turning maneuver (Fig. 3: mean speed 0.2, 0 -> 90 degrees), with and without a
binding torque limit, through :func:`~swimopt.controllers.design.design_turn`."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ...controllers.comparison import (
    ComparisonSettings,
    TurnRun,
    compare_controllers,
    plot_comparison,
)
from ...controllers.mpc import NMPCSettings
from ...errors import InvalidParameterError
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, ProblemLike, Runner, RunOutput, pyplot

KIND = "turn_comparison"
#: the duration of the quick run [time] (``swimopt reproduce``): the turn at t = 100 and
#: its settling
QUICK_T_FINAL = 220.0


def _run(problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool) -> RunOutput:
    pyplot()  # the Agg backend before the library's plots import pyplot

    s: ComparisonSettings = problem.settings
    mpc: NMPCSettings = problem.tables.get("mpc") or NMPCSettings()
    if problem.sleigh is None or problem.forcing is None:
        raise InvalidParameterError("problem", problem.name, "a [sleigh] and a [forcing] table")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = compare_controllers(
        problem.sleigh,
        s,
        Omega=problem.forcing.Omega,
        slip=problem.slip,
        mpc=mpc,
        progress=progress,
    )
    lc = result.limit_cycle
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    A = lc.torque.A
    rows, figures, comparisons = [], {}, []
    target = math.degrees(s.schedule.final)
    for limit in result.limits:
        label = limit.label
        for r in limit.runs:
            m = {k: v for k, v in r.metrics.items() if k != "turns"}
            rows.append({"limit": label, "controller": r.label, **m, "turns": r.metrics["turns"]})
            comparisons += _comparisons(problem, r, label, s.v_ref, target)
        fig = plot_comparison(
            limit.runs,
            s.schedule,
            v_ref=s.v_ref,
            tau_max=limit.tau_max,
            title=f"{problem.name}: torque limit {label}",
        )
        key = f"comparison_{'free' if limit.tau_max is None else 'limit'}"
        figures[key] = out_dir / f"{key}.png"
        save_figure(fig, figures[key], dpi=110, tight=False)
    summary = {"A": A, "u_c": lc.u_c, "t_final": s.t_final, "quick": quick, "rows": rows}
    write_json(out_dir / "summary.json", summary)
    md = _markdown(rows, A, s, mpc)
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


def _comparisons(
    problem: ProblemLike, r: TurnRun, label: str, v_ref: float, target: float
) -> list[Comparison]:
    """The run's final mean speed and heading (last 5 periods) against the paper's."""
    pa = r.trajectory.period_averages()
    tail = slice(-5, None)
    return [
        Comparison(
            f"Fig. 3 ({r.label}, limit {label}): final mean speed (18)",
            problem.paper.get("mean_speed", v_ref),
            float(np.mean(pa.mean_speed[tail])),
            "closed loop, last 5 periods",
        ),
        Comparison(
            f"Fig. 3 ({r.label}, limit {label}): final mean heading [deg]",
            problem.paper.get("heading_deg", target),
            float(np.degrees(np.mean(pa.mean_heading[tail]))),
            "closed loop, last 5 periods",
        ),
    ]


def _fmt(v: float | None, fmt: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "not settled"
    return fmt.format(v)


def _markdown(
    rows: list[dict[str, Any]], A: float, s: ComparisonSettings, mpc: NMPCSettings
) -> str:
    lines = [
        f"Speed tracking: A = {A:.4f} for v_ref = {s.v_ref:g}. Integral law with K_I from "
        "the averaged heading model (`design_turn`), MPC with "
        f"{mpc.samples_per_period} samples per period over {mpc.horizon_periods} periods. "
        f"Settling: mean heading within {s.band_deg:g} deg.",
        "",
        "| limit | controller | K_I | settling | overshoot | speed error RMS | peak abs tau | "
        "violation | solve median [ms] | solve p95 [ms] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['limit']} | {r['controller']} | {_fmt(r.get('K_I'), '{:.4g}')} | "
            f"{_fmt(r['settling_time_max'], '{:.1f}')} | {_fmt(r['overshoot_max'], '{:.1%}')} | "
            f"{r['speed_error_rms']:.4f} | {r['peak_abs_tau']:.4f} | "
            f"{r['torque_violation']:.1e} | {_fmt(r['solve_time_median_ms'], '{:.2f}')} | "
            f"{_fmt(r['solve_time_p95_ms'], '{:.2f}')} |"
        )
    return "\n".join(lines) + "\n"


class TurnComparisonRunner(Runner):
    """Kind ``turn_comparison``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = ComparisonSettings
    TABLES: ClassVar[dict[str, type[Any]]] = {"mpc": NMPCSettings}
    NEEDS = ("sleigh", "Omega")
    PAPER_KEYS: ClassVar[dict[str, str]] = {"mean_speed": "finite", "heading_deg": "finite"}

    def quick(self, settings: ComparisonSettings) -> ComparisonSettings:
        """The ``--quick`` run's settings: at most ``QUICK_T_FINAL`` long."""
        return dataclasses.replace(settings, t_final=min(QUICK_T_FINAL, settings.t_final))

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = TurnComparisonRunner().run
settings_from_table = TurnComparisonRunner.settings_from_table
