"""Kind ``identify``: the surrogate sleigh of printed limit-cycle harmonics, problem (39)
(Sect. 5 of the paper: the foil's limit cycle gives m = 401.2119, b = 0.0959,
c = 22.3925, alpha = 0.4450).

The harmonics ``u_c, A_x, B_x, A_w, B_w`` are read from the ``[paper]`` table (they are
printed in the paper, the input of (39)), the forcing from ``[forcing]``. The runner
solves (39) with Clarabel and scipy's bounded least squares
(:func:`~swimopt.identify.identify_surrogate`; the ``[identify]`` table is its
:class:`~swimopt.identify.IdentifySettings`), compares the parameters with the printed ones,
then, with a ``[simulation]`` table (:class:`~swimopt.identify.FromRestSettings`), simulates
the surrogate from rest and compares its limit cycle with the printed harmonics (as in
Fig. 12b). ``--quick`` simulates at most 250 periods.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ...errors import InvalidParameterError
from ...identify.settings import FromRestSettings, IdentifySettings
from ...periodic import HarmonicLayout, LimitCycle
from ...sleigh import Slip
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, Runner, RunOutput, pyplot

KIND = "identify"
HARMONIC_KEYS = ("u_c", "A_x", "B_x", "A_w", "B_w")
PARAMETER_KEYS = ("m", "b", "c", "alpha")
ROUNDING = 5e-7  # half a unit of the sixth decimal of the printed harmonics
QUICK_PERIODS = 250  # the quick run's simulation from rest (at most)


def _run(problem, out_dir: Path) -> RunOutput:
    from ...identify import identify_surrogate, simulate_from_rest

    s: IdentifySettings = problem.settings
    sim: FromRestSettings | None = problem.tables.get("simulation")
    if problem.forcing is None:
        raise InvalidParameterError("problem", problem.name, "a [forcing] table")
    missing = [k for k in HARMONIC_KEYS if k not in problem.paper]
    if missing:
        raise InvalidParameterError(
            "paper", sorted(problem.paper), f"the printed harmonics {', '.join(HARMONIC_KEYS)}"
        )
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    torque = problem.forcing
    h = problem.paper
    z = HarmonicLayout(1).join(h["u_c"], [h["A_x"]], [h["B_x"]], [h["A_w"]], [h["B_w"]])
    printed = LimitCycle(
        coefficients=z,
        harmonics=1,
        torque=torque,
        slip=problem.slip or Slip(),
        stats={"source": "printed in the paper"},
    )
    fit = identify_surrogate(printed, torque, s)
    fit.save(out_dir)

    comparisons = []
    for key in PARAMETER_KEYS:
        if key in h:
            comparisons.append(
                Comparison(
                    f"Sect. 5, (39): surrogate {key}",
                    h[key],
                    getattr(fit, key),
                    f"Clarabel; weights '{s.weights}'; BVLS agrees to "
                    f"{fit.stats['second_solver_difference']:.1e}",
                )
            )

    summary = {
        "m": fit.m,
        "b": fit.b,
        "c": fit.c,
        "alpha": fit.alpha,
        "I_implied": fit.I,
        "status": fit.status,
        "condition_number": fit.condition_number,
        "relative_residual": fit.relative_residual,
        "second_solver_difference": fit.stats["second_solver_difference"],
        "residuals": dict(zip(fit.equation_names, map(float, fit.residuals), strict=True)),
        "sensitivity": fit.to_dict()["sensitivity"],
        "weights": s.weights,
    }
    # first-order effect of rounding the printed harmonics to six decimals (+-5e-7)
    rounding = np.abs(fit.sensitivity) @ (ROUNDING / np.abs(z))
    summary["rounding_effect_relative"] = dict(zip(PARAMETER_KEYS, rounding.tolist(), strict=True))
    figures = {}
    if sim is not None and fit.params is not None:
        periods = sim.periods
        traj = simulate_from_rest(fit.params, torque, sim, slip=printed.slip)
        pa = traj.period_averages()
        hb1 = fit.surrogate_limit_cycle(1)
        summary.update(
            {
                "surrogate_mean_u_x_simulation": float(pa.mean_u_x[-1]),
                "surrogate_mean_speed_simulation": float(pa.mean_speed[-1]),
                "surrogate_hb1": hb1.to_dict(),
                "simulated_periods": periods,
            }
        )
        comparisons.append(
            Comparison(
                "Sect. 5: u_c of the surrogate's limit cycle",
                h["u_c"],
                float(pa.mean_u_x[-1]),
                f"simulation of the identified sleigh, {periods} periods from rest",
            )
        )
        figures["fig12b_surrogate"] = _fig12b(traj, printed, out_dir / "fig12b_surrogate.png")
    write_json(out_dir / "summary.json", summary)

    md = _markdown(fit, h, torque, s.weights, rounding)
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


def _fig12b(traj, printed, path: Path) -> Path:
    """Fig. 12a/b-like: the surrogate from rest and its converged cycle against the printed."""
    plt = pyplot()
    fig, (ax0, ax) = plt.subplots(1, 2, figsize=(10, 4.2))
    n_last = 2 * traj.points_per_period
    tt = np.linspace(0.0, printed.period, 400)
    ax0.plot(traj.u_x, traj.omega, color="0.6", lw=0.6, label="surrogate, from rest")
    ax0.plot(printed.u_x(tt), printed.omega(tt), "k--", lw=1.4, label="printed harmonics (foil)")
    ax0.set_title("Fig. 12a-like: surrogate from rest")
    ax.plot(
        traj.u_x[-n_last:],
        traj.omega[-n_last:],
        "r-",
        lw=1.4,
        label="surrogate, converged (simulation)",
    )
    ax.plot(printed.u_x(tt), printed.omega(tt), "k--", lw=1.6, label="printed harmonics (foil)")
    ax.set_title("Fig. 12b-like: limit cycles")
    for a in (ax0, ax):
        a.set_xlabel(r"$u_x$")
        a.set_ylabel(r"$\omega$")
        a.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    return path


def _markdown(fit, h: dict, torque, weights: object, rounding: np.ndarray) -> str:
    """The report section: the identified parameters against the printed ones."""
    diffs = {
        k: abs(getattr(fit, k) / h[k] - 1) if h[k] else abs(getattr(fit, k))
        for k in PARAMETER_KEYS
        if k in h
    }
    rows = "\n".join(
        f"| {k} | {h.get(k, math.nan):.6g} | {getattr(fit, k):.6g} | "
        f"{(getattr(fit, k) / h[k] - 1) * 100 if k in h else math.nan:+.2f} % |"
        for k in PARAMETER_KEYS
    )
    md = (
        "Problem (39) on the printed harmonics with the forcing A = "
        f"{torque.A:g}, Omega = {torque.Omega:.6g} (weights '{weights}': the printed "
        "matrix, whose (15b) row is halved), solved with Clarabel; scipy's BVLS agrees to "
        f"{fit.stats['second_solver_difference']:.1e}.\n\n"
        "| parameter | paper | swimopt | difference |\n|---|---|---|---|\n" + rows + "\n\n"
        f"The implied I = alpha - m b^2 = {fit.I:.4g}"
        + (
            " is negative (only alpha enters the dynamics: reported, not rejected). "
            if fit.I < 0
            else ". "
        )
        + f"Column-scaled condition number {fit.condition_number:.3g}; relative residual "
        f"{fit.relative_residual:.3g} (zero only for harmonics that are exactly a sleigh's "
        "one-term balance). Sensitivities of m to the harmonics, d log m / d log z = "
        + ", ".join(f"{v:+.2f}" for v in fit.sensitivity[0])
        + " for (u_c, A_x, B_x, A_w, B_w). Rounding the printed harmonics to six decimals "
        "moves the parameters by at most "
        + ", ".join(f"{k} {v * 100:.2g} %" for k, v in zip(PARAMETER_KEYS, rounding, strict=True))
        + " (first order)"
        + (
            ", less than the differences to the printed values, which rounding therefore "
            "does not explain (unrounded inputs or lsqlin's tolerances may)."
            if max(diffs.values()) > 2 * max(rounding)
            else "."
        )
    )
    return md


def _num(v: object) -> int | float:
    if isinstance(v, np.floating | np.integer):
        return v.item()
    raise TypeError(type(v))


class IdentifyRunner(Runner):
    """Kind ``identify``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = IdentifySettings
    TABLES: ClassVar[Mapping[str, type[Any]]] = {"simulation": FromRestSettings}
    #: the printed surrogate (a printed sleigh parameter must be > 0: alpha = 0 divided by 0)
    PAPER_KEYS: ClassVar[dict[str, str]] = {
        **dict.fromkeys(HARMONIC_KEYS, "finite"),
        **dict.fromkeys(("m", "c", "alpha"), "positive"),
        "b": "nonnegative",
    }

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The ``--quick`` run's simulation: at most :data:`QUICK_PERIODS` periods."""
        sim = tables.get("simulation")
        if sim is None:
            return tables
        return {
            **tables,
            "simulation": dataclasses.replace(sim, periods=min(sim.periods, QUICK_PERIODS)),
        }

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = IdentifyRunner().run
settings_from_table = IdentifyRunner.settings_from_table
