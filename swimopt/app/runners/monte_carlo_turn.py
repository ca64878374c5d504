"""Kind ``monte_carlo_turn``: the Fig. 3 turn designed on a nominal surrogate and run on
many sleighs drawn around it (:func:`~swimopt.controllers.robustness.turn_robustness`).

Not yet in :data:`swimopt.app.runners.KINDS`: register it as
``"monte_carlo_turn": "swimopt.app.runners.monte_carlo_turn"``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..._validation import check_int, check_positive, check_real
from ...controllers.heading import HeadingSchedule
from ...controllers.robustness import turn_robustness
from ...errors import InvalidParameterError
from .base import RunOutput, run_folder
from .base import settings_from_table as _from_table

KIND = "monte_carlo_turn"
CONTROLLERS = ("integral", "mpc")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``monte_carlo_turn`` problem.

    Parameters
    ----------
    v_ref
        Target mean speed (18), > 0.
    headings
        ``[[t, heading_deg], ...]`` with at least one switch (the last is the turn).
    t_final
        Duration of each run, > 0 (rounded up to whole periods).
    n, spread, seed
        Sleighs drawn (>= 1), the relative half-width of the draw ([0, 0.9]), its seed.
    controllers
        Subset of ``["integral", "mpc"]``.
    n_mpc
        MPC runs (the first ``n_mpc`` sleighs of the draw), in [1, n].
    mpc_samples_per_period, mpc_horizon_periods
        MPC sampling ([4, 64]) and horizon ([2, 10] periods).
    band_deg, tail_periods
        Settling band [deg] > 0; periods averaged for the final values, >= 1.
    quick_n, quick_n_mpc
        ``n`` and ``n_mpc`` of the quick run.
    """

    v_ref: float = 0.2
    headings: tuple[tuple[float, float], ...] = ((0.0, 0.0), (100.0, 90.0))
    t_final: float = 350.0
    n: int = 1000
    spread: float = 0.2
    seed: int = 0
    controllers: tuple[str, ...] = CONTROLLERS
    n_mpc: int = 20
    mpc_samples_per_period: int = 8
    mpc_horizon_periods: int = 2
    band_deg: float = 2.0
    tail_periods: int = 5
    quick_n: int = 50
    quick_n_mpc: int = 2

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        set_(self, "headings", HeadingSchedule.validate_steps(self.headings))
        if len(self.headings) < 2:
            raise InvalidParameterError("headings", self.headings, "at least one switch")
        set_(self, "n", check_int("n", self.n, low=1))
        set_(self, "spread", check_real("spread", self.spread, low=0.0, high=0.9))
        set_(self, "seed", check_int("seed", self.seed, low=0))
        if isinstance(self.controllers, str) or not set(self.controllers) <= set(CONTROLLERS):
            raise InvalidParameterError(
                "controllers", self.controllers, f"a subset of {CONTROLLERS}"
            )
        set_(self, "controllers", tuple(self.controllers))
        if not self.controllers:
            raise InvalidParameterError("controllers", self.controllers, "not empty")
        set_(self, "n_mpc", check_int("n_mpc", self.n_mpc, low=1, high=self.n))
        for name, low, high in (("mpc_samples_per_period", 4, 64), ("mpc_horizon_periods", 2, 10)):
            set_(self, name, check_int(name, getattr(self, name), low=low, high=high))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        set_(self, "tail_periods", check_int("tail_periods", self.tail_periods, low=1))
        set_(self, "quick_n", check_int("quick_n", self.quick_n, low=1))
        set_(
            self,
            "quick_n_mpc",
            check_int("quick_n_mpc", self.quick_n_mpc, low=1, high=self.quick_n),
        )


def settings_from_table(table: dict, path: str) -> Settings:
    return _from_table(Settings, table, path, KIND)


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir)
    result = turn_robustness(
        problem.sleigh,
        s.v_ref,
        Omega=problem.forcing.Omega,
        headings=HeadingSchedule.from_degrees(s.headings),
        t_final=s.t_final,
        slip=problem.slip,
        n=s.quick_n if quick else s.n,
        spread=s.spread,
        seed=s.seed,
        controllers=s.controllers,
        n_mpc=s.quick_n_mpc if quick else s.n_mpc,
        band_deg=s.band_deg,
        tail_periods=s.tail_periods,
        mpc_options={
            "samples_per_period": s.mpc_samples_per_period,
            "horizon_periods": s.mpc_horizon_periods,
        },
        checkpoint=out_dir / "mpc_runs.jsonl",
        progress=progress,
    )
    result.save(out_dir)
    summary = result.summary()
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    return RunOutput(
        summary=summary,
        figures={"monte_carlo": out_dir / "monte_carlo.png"},
        markdown=markdown(result),
    )


def markdown(result) -> str:
    """A report section: the distributions of the three metrics per controller."""
    st = result.settings
    lines = [
        f"Turn {st['headings']['headings_deg'][-2]:g} -> {st['target_deg']:g} deg at "
        f"t = {st['t_switch']:g}, v_ref = {st['v_ref']:g}, designed on the nominal sleigh, run "
        f"on sleighs with m, b, c, I uniform within +-{100 * st['spread']:g}% (seed "
        f"{st['seed']}). Settling: into {st['band_deg']:g} deg of the target, from the switch.",
        "",
        "| controller | n | metric | mean | p5 | p50 | p95 | max | unsettled |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for ctrl, mets in result.summary().items():
        for name, row in mets.items():
            vals = [row.get(k, math.nan) for k in ("mean", "p5", "p50", "p95", "max")]
            cells = " | ".join(f"{v:.4g}" for v in vals)
            lines.append(f"| {ctrl} | {row['n']} | {name} | {cells} | {row['unsettled']} |")
    return "\n".join(lines)
