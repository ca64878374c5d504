"""Kind ``turn_comparison``: the integral heading law (19)-(20) and MPC side by side on a
turning maneuver (Fig. 3: mean speed 0.2, 0 -> 90 degrees), with and without a
binding torque limit, through :func:`~swimopt.controllers.design.design_turn`."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..._validation import check_int, check_positive, check_real
from ...controllers.comparison import plot_comparison, run_controllers
from ...controllers.heading import HeadingSchedule
from ...errors import InvalidParameterError
from ...periodic.tracking import amplitude_for_speed
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, Runner, RunOutput, pyplot

KIND = "turn_comparison"
CONTROLLERS = ("integral", "mpc")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``turn_comparison`` problem.

    Parameters
    ----------
    v_ref
        Target mean speed (18), > 0.
    headings
        ``[[t, heading_deg], ...]``: the reference heading schedule, from t = 0.
    t_final
        Duration, > 0.
    limits
        Torque limits as multiples of the speed-tracking amplitude ``A``; ``0`` means no
        limit. Each > 1 or 0.
    controllers
        Subset of ``["integral", "mpc"]``.
    mpc_samples_per_period, mpc_horizon_periods
        MPC sampling (in [4, 64]) and horizon (in [2, 10] periods).
    band_deg
        Settling band of the mean heading [deg], > 0.
    quick_t_final
        Duration of the quick run (``swimopt reproduce``), > 0.
    """

    v_ref: float = 0.2
    headings: tuple[tuple[float, float], ...] = ((0.0, 0.0), (100.0, 90.0))
    t_final: float = 220.0
    limits: tuple[float, ...] = (0.0, 1.1)
    controllers: tuple[str, ...] = CONTROLLERS
    mpc_samples_per_period: int = 8
    mpc_horizon_periods: int = 2
    band_deg: float = 2.0
    quick_t_final: float = 200.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "v_ref", check_positive("v_ref", self.v_ref))
        set_(self, "t_final", check_positive("t_final", self.t_final))
        set_(self, "quick_t_final", check_positive("quick_t_final", self.quick_t_final))
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        set_(
            self,
            "mpc_samples_per_period",
            check_int("mpc_samples_per_period", self.mpc_samples_per_period, low=4, high=64),
        )
        set_(
            self,
            "mpc_horizon_periods",
            check_int("mpc_horizon_periods", self.mpc_horizon_periods, low=2, high=10),
        )
        set_(self, "headings", HeadingSchedule.validate_steps(self.headings))
        if isinstance(self.limits, str | bytes) or not hasattr(self.limits, "__iter__"):
            raise InvalidParameterError("limits", self.limits, "a list of numbers")
        limits = tuple(check_real(f"limits[{i}]", x, low=0.0) for i, x in enumerate(self.limits))
        if not limits or any(0.0 < x <= 1.0 for x in limits):
            raise InvalidParameterError(
                "limits", self.limits, "a non-empty list of 0 (no limit) or factors > 1"
            )
        set_(self, "limits", limits)
        if isinstance(self.controllers, str) or not hasattr(self.controllers, "__iter__"):
            raise InvalidParameterError("controllers", self.controllers, "a list of names")
        ctrls = tuple(self.controllers)
        if not ctrls or any(c not in CONTROLLERS for c in ctrls) or len(set(ctrls)) != len(ctrls):
            raise InvalidParameterError(
                "controllers", self.controllers, f"distinct names from {list(CONTROLLERS)}"
            )
        set_(self, "controllers", ctrls)

    @property
    def schedule(self) -> HeadingSchedule:
        return HeadingSchedule.from_degrees(self.headings)


def _run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    pyplot()  # the Agg backend before the library's plots import pyplot

    s: Settings = problem.settings
    if problem.sleigh is None or problem.forcing is None:
        raise InvalidParameterError("problem", problem.name, "a [sleigh] and a [forcing] table")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    P, slip, Omega = problem.sleigh, problem.slip, problem.forcing.Omega
    lc = amplitude_for_speed(P, s.v_ref, slip=slip, Omega=Omega)
    assert lc.torque is not None  # amplitude_for_speed returns the cycle of its torque
    A = lc.torque.A
    t_final = s.t_final
    schedule = s.schedule
    mpc_opts = {
        "samples_per_period": s.mpc_samples_per_period,
        "horizon_periods": s.mpc_horizon_periods,
    }
    setups = [(c, mpc_opts if c == "mpc" else {}) for c in s.controllers]
    rows, figures, comparisons = [], {}, []
    target = s.headings[-1][1]
    for factor in s.limits:
        tau_max = factor * A if factor > 0 else None
        label = f"{factor:g} A" if tau_max else "none"
        runs = run_controllers(
            P,
            s.v_ref,
            Omega,
            schedule,
            t_final,
            slip=slip,
            tau_max=tau_max,
            setups=setups,
            progress=progress,
        )
        for r in runs:
            m = {k: v for k, v in r.metrics.items() if k != "turns"}
            rows.append({"limit": label, "controller": r.label, **m, "turns": r.metrics["turns"]})
            pa = r.trajectory.period_averages()
            tail = slice(-5, None)
            comparisons.append(
                Comparison(
                    f"Fig. 3 ({r.label}, limit {label}): final mean speed (18)",
                    problem.paper.get("mean_speed", s.v_ref),
                    float(np.mean(pa.mean_speed[tail])),
                    "closed loop, last 5 periods",
                )
            )
            comparisons.append(
                Comparison(
                    f"Fig. 3 ({r.label}, limit {label}): final mean heading [deg]",
                    problem.paper.get("heading_deg", target),
                    float(np.degrees(np.mean(pa.mean_heading[tail]))),
                    "closed loop, last 5 periods",
                )
            )
        fig = plot_comparison(
            runs,
            schedule,
            v_ref=s.v_ref,
            tau_max=tau_max,
            title=f"{problem.name}: torque limit {label}",
        )
        key = f"comparison_{'free' if tau_max is None else 'limit'}"
        figures[key] = out_dir / f"{key}.png"
        save_figure(fig, figures[key], dpi=110, tight=False)
    summary = {"A": A, "u_c": lc.u_c, "t_final": t_final, "quick": quick, "rows": rows}
    write_json(out_dir / "summary.json", summary)
    md = _markdown(rows, A, s)
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


def _fmt(v: float | None, fmt: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "not settled"
    return fmt.format(v)


def _markdown(rows, A, s) -> str:
    lines = [
        f"Speed tracking: A = {A:.4f} for v_ref = {s.v_ref:g}. Integral law with K_I from "
        "the averaged heading model (`design_turn`), MPC with "
        f"{s.mpc_samples_per_period} samples per period over {s.mpc_horizon_periods} periods. "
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


_Settings = Settings  # (the class attribute below shadows the name)


class TurnComparisonRunner(Runner):
    """Kind ``turn_comparison``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("sleigh", "Omega")
    PAPER_KEYS: ClassVar[dict[str, str]] = {"mean_speed": "finite", "heading_deg": "finite"}

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(settings, t_final=min(settings.quick_t_final, settings.t_final))

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = TurnComparisonRunner().run
settings_from_table = TurnComparisonRunner.settings_from_table
