"""Kind ``turn_optimal``: the minimum-time (or minimum-energy) change of mean heading on
the sleigh (:func:`swimopt.optimal.turn.optimal_turn`), simulated beside the integral law
(19)-(20) and the MPC under the same torque limit
(:func:`swimopt.optimal.turn_comparison.compare_turn`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from ..._validation import check_int, check_positive, check_real
from ...errors import InvalidParameterError
from ...optimal.turn import TURN_OBJECTIVES, optimal_turn
from ...optimal.turn_comparison import COMPARED, compare_turn
from ..io import write_json
from .base import Runner, RunOutput, run_folder, save_figure

KIND = "turn_optimal"


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``turn_optimal`` problem (``[forcing] Omega`` is the cruise frequency).

    Parameters
    ----------
    angle_deg
        Change of mean heading [deg], nonzero, ``|angle| <= 180``.
    v_mean
        Cruise mean speed, > 0.
    tau_max
        Torque limit, > 0 (above the cruise amplitude).
    objective
        ``min_time`` or ``min_energy``.
    samples_per_period
        Maneuver intervals per period (even, in [4, 64]).
    controllers
        Compared with: names from ``integral``, ``mpc``, ``mpc_preview``.
    after_periods, quick_after_periods
        Periods simulated after the switch (full and quick runs), >= 4.
    band_deg
        Settling band [deg], > 0.
    foil_cruise_periods, foil_after_periods
        The foil check of ``studies/optimal_gaits.py``: periods of cruise from rest before
        the turn and periods after it (>= 4 each).
    foil_steering_offset
        Torque offset of the foil's steering experiment (:mod:`swimopt.steering`), whose
        identified response gives ``K_I`` of both foil laws [N m per metre of span], > 0.
    """

    angle_deg: float = 90.0
    v_mean: float = 0.2
    tau_max: float = 1.0
    objective: str = "min_time"
    samples_per_period: int = 16
    controllers: tuple[str, ...] = ("integral", "mpc")
    after_periods: int = 40
    quick_after_periods: int = 20
    band_deg: float = 2.0
    foil_cruise_periods: int = 10
    foil_after_periods: int = 20
    foil_steering_offset: float = 0.5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "angle_deg", check_real("angle_deg", self.angle_deg, low=-180, high=180))
        set_(self, "v_mean", check_positive("v_mean", self.v_mean))
        set_(self, "tau_max", check_positive("tau_max", self.tau_max))
        if self.objective not in TURN_OBJECTIVES:
            raise InvalidParameterError("objective", self.objective, f"one of {TURN_OBJECTIVES}")
        set_(
            self,
            "samples_per_period",
            check_int("samples_per_period", self.samples_per_period, low=4, high=64),
        )
        ctrls = tuple(self.controllers)
        if any(c not in COMPARED for c in ctrls):
            raise InvalidParameterError("controllers", self.controllers, f"names from {COMPARED}")
        set_(self, "controllers", ctrls)
        set_(self, "after_periods", check_int("after_periods", self.after_periods, low=4))
        set_(
            self,
            "quick_after_periods",
            check_int("quick_after_periods", self.quick_after_periods, low=4),
        )
        set_(self, "band_deg", check_positive("band_deg", self.band_deg))
        for name in ("foil_cruise_periods", "foil_after_periods"):
            set_(self, name, check_int(name, getattr(self, name), low=4))
        set_(
            self,
            "foil_steering_offset",
            check_positive("foil_steering_offset", self.foil_steering_offset),
        )


def _run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("sleigh", "forcing"))
    P, slip, Omega = problem.sleigh, problem.slip, problem.forcing.Omega
    turn = optimal_turn(P, angle=math.radians(s.angle_deg), v_mean=s.v_mean, Omega=Omega,
                        tau_max=s.tau_max, objective=s.objective, slip=slip,
                        samples_per_period=s.samples_per_period)  # fmt: skip
    after = s.after_periods
    cmp = compare_turn(turn, after_periods=after, band_deg=s.band_deg,
                       controllers=s.controllers, progress=progress)  # fmt: skip
    cmp.save(out_dir)
    figures = {
        "turn": save_figure(turn.plot(), out_dir / "optimal_turn.png"),
        "comparison": save_figure(cmp.plot(), out_dir / "turn_comparison.png"),
    }
    summary = {"duration": turn.duration, "energy": turn.energy, "A_c": turn.A_c,
               "metrics": cmp.metrics, "quick": quick}  # fmt: skip
    write_json(out_dir / "summary.json", summary, default=float)
    lines = [
        f"{s.objective} turn by {s.angle_deg:g} deg at v = {s.v_mean:g}, |tau| <= {s.tau_max:g}: "
        f"maneuver {turn.duration:.2f} long. Settling: one-period mean heading within "
        f"{s.band_deg:g} deg of the target.",
        "",
        "| controller | settling | lead | energy | peak tau |",
        "|---|---|---|---|---|",
    ]
    for label, m in cmp.metrics.items():
        lines.append(f"| {label} | {m['settling_time']:.2f} | {m['lead_time']:.2f} | "
                     f"{m['energy']:.4f} | {m['peak_torque']:.4f} |")  # fmt: skip
    return RunOutput(summary=summary, figures=figures, markdown="\n".join(lines) + "\n")


_Settings = Settings  # (the class attribute below shadows the name)


class TurnOptimalRunner(Runner):
    """Kind ``turn_optimal``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("sleigh", "Omega")

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(settings, after_periods=settings.quick_after_periods)

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = TurnOptimalRunner().run
settings_from_table = TurnOptimalRunner.settings_from_table
