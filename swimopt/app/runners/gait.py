"""Kind ``gait``: an optimal periodic gait of the sleigh against the best cosine
(:func:`swimopt.optimal.optimize_gait`), replayed by direct simulation, and optionally the
cost-of-transport trade-off curves (:func:`swimopt.optimal.pareto.tradeoff_curves`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ..._validation import check_int, check_positive, check_real
from ...errors import InvalidParameterError
from ...optimal import optimize_gait, simulate_gait
from ...optimal.pareto import tradeoff_curves
from ..io import write_json
from .base import Runner, RunOutput, run_folder, save_figure

KIND = "gait"
OBJECTIVES = ("max_speed", "min_cost_of_transport", "min_torque_rms")
CONTROLS = ("piecewise", "fourier")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``gait`` problem (``[forcing] Omega`` is the gait frequency).

    Parameters
    ----------
    objective
        One of ``max_speed``, ``min_cost_of_transport``, ``min_torque_rms``.
    tau_max
        Torque limit, > 0.
    v_target
        Target mean speed (the minimizations), > 0, or 0 for none.
    control, harmonics, intervals
        Torque parameterization (``piecewise`` or ``fourier``), Fourier harmonics, mesh.
    turn_rate
        Prescribed mean turning rate (0: straight).
    free_period
        Optimize the period too.
    anchor_phase
        Pin the waveform's fundamental to ``cos(Omega t)`` (see :func:`optimize_gait`).
    foil_A, foil_periods, quick_foil_periods
        The foil check of ``studies/optimal_gaits.py``: the peak torque (and the cosine's
        amplitude) on the panel-method foil [N m per metre of span], 0 for none, and the
        periods of each foil run from rest (full, quick), >= 6.
    rotor_inertia, rotor_speed_max
        Rotor model (0: none) and its relative speed bound (0: none).
    negative_power
        ``counts`` or ``lost``.
    stability_margin
        Required ``1 - |mu|max`` in [0, 1), a constraint of the optimization (0: none).
    tradeoff_tau_max, tradeoff_v
        Torque limits and target speeds of the trade-off curves (empty: no curves).
    quick_tradeoff_points
        Target speeds of the quick run's curves (the first ones of ``tradeoff_v``), >= 2.
    """

    objective: str = "max_speed"
    tau_max: float = 1.0
    v_target: float = 0.0
    control: str = "piecewise"
    harmonics: int = 5
    intervals: int = 32
    turn_rate: float = 0.0
    free_period: bool = False
    anchor_phase: bool = False
    foil_A: float = 0.0
    foil_periods: int = 16
    quick_foil_periods: int = 14
    rotor_inertia: float = 0.0
    rotor_speed_max: float = 0.0
    negative_power: str = "counts"
    stability_margin: float = 0.0
    tradeoff_tau_max: tuple[float, ...] = ()
    tradeoff_v: tuple[float, ...] = ()
    quick_tradeoff_points: int = 3

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.objective not in OBJECTIVES:
            raise InvalidParameterError("objective", self.objective, f"one of {OBJECTIVES}")
        if self.control not in CONTROLS:
            raise InvalidParameterError("control", self.control, f"one of {CONTROLS}")
        set_(self, "tau_max", check_positive("tau_max", self.tau_max))
        set_(self, "v_target", check_real("v_target", self.v_target, low=0.0))
        set_(self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=30))
        set_(self, "intervals", check_int("intervals", self.intervals, low=8, high=400))
        set_(self, "turn_rate", check_real("turn_rate", self.turn_rate))
        set_(self, "rotor_inertia", check_real("rotor_inertia", self.rotor_inertia, low=0.0))
        set_(self, "rotor_speed_max", check_real("rotor_speed_max", self.rotor_speed_max, low=0.0))
        margin = check_real(
            "stability_margin", self.stability_margin, low=0.0, high=1.0, high_open=True
        )
        set_(self, "stability_margin", margin)
        for flag in ("free_period", "anchor_phase"):
            if not isinstance(getattr(self, flag), bool):
                raise InvalidParameterError(flag, getattr(self, flag), "true or false")
        set_(self, "foil_A", check_real("foil_A", self.foil_A, low=0.0))
        for name in ("foil_periods", "quick_foil_periods"):
            set_(self, name, check_int(name, getattr(self, name), low=6))
        for name in ("tradeoff_tau_max", "tradeoff_v"):
            if not isinstance(getattr(self, name), list | tuple):  # "" iterated as no value
                raise InvalidParameterError(name, getattr(self, name), "a list of numbers > 0")
            vals = tuple(
                check_positive(f"{name}[{i}]", x) for i, x in enumerate(getattr(self, name))
            )
            set_(self, name, vals)
        set_(
            self,
            "quick_tradeoff_points",
            check_int("quick_tradeoff_points", self.quick_tradeoff_points, low=2),
        )


def _run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("sleigh", "forcing"))
    P, slip, Omega = problem.sleigh, problem.slip, problem.forcing.Omega
    g = optimize_gait(
        P,
        Omega=Omega,
        tau_max=s.tau_max,
        objective=s.objective,
        control=s.control,
        harmonics=s.harmonics,
        slip=slip,
        v_target=s.v_target or None,
        turn_rate=s.turn_rate,
        free_period=s.free_period,
        anchor_phase=s.anchor_phase,
        rotor_inertia=s.rotor_inertia or None,
        rotor_speed_max=s.rotor_speed_max or None,
        negative_power=s.negative_power,
        stability_margin=s.stability_margin or None,
        intervals=s.intervals,
    )
    rep = simulate_gait(g, periods=2)
    g.save(out_dir)
    figures = {"gait": save_figure(g.plot(), out_dir / "gait.png")}
    summary = {
        "objective": s.objective,
        "objective_value": g.objective_value,
        "baseline_objective_value": None if g.baseline is None else g.baseline.objective_value,
        "gain": g.gain,
        "mean_speed": g.mean_speed,
        "replayed_mean_speed": rep.mean_speed,
        "cost_of_transport": g.cost_of_transport,
        "spectral_radius": g.spectral_radius,
        "stability_margin": s.stability_margin or None,
        "status": g.status,
        "solver": {k: g.stats[k] for k in ("status", "iterations", "wall_time_s")},
        "quick": quick,
    }
    comparisons: list = []  # no printed values: the paper optimizes nothing
    if s.tradeoff_tau_max and s.tradeoff_v:
        vs, taus = s.tradeoff_v, s.tradeoff_tau_max
        tr = tradeoff_curves(
            P,
            Omega=Omega,
            tau_max_values=taus,
            v_targets=vs,
            slip=slip,
            control=s.control,
            intervals=s.intervals,
            progress=progress,
        )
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


_Settings = Settings  # (the class attribute below shadows the name)


class GaitRunner(Runner):
    """Kind ``gait``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("sleigh", "Omega")

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(
            settings,
            tradeoff_v=settings.tradeoff_v[: settings.quick_tradeoff_points],
            tradeoff_tau_max=settings.tradeoff_tau_max[:1],
        )

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = GaitRunner().run
settings_from_table = GaitRunner.settings_from_table
