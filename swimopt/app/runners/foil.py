"""Kind ``foil``: the free-swimming Joukowski foil from rest under ``tau = A cos(Omega t)``
(paper, Sect. 4, Figs. 10-12b): its figure-8 limit cycle, the slip at the trailing edge and the
wake.

The ``[foil]`` table is the run's :class:`~swimopt.foil.free_swimming.FoilRunSettings`
(periods, the fit, the free-swimming options); the swimmer is the ``[swimmer]`` table, a
:class:`~swimopt.foil.free_swimming.JoukowskiSwimmer` (SI units; default the 36 cm x 14 cm
neutrally buoyant robot of :func:`swimopt.foil.free_swimming.default_swimmer`), and the torque
``[forcing]`` (``A`` in N m per metre of span, ``Omega`` in rad/s). The run writes checkpoints
into ``out_dir/checkpoints`` (a :class:`~swimopt._checkpoint.DirectoryStore`) every
``checkpoint_every`` simulated seconds and, with ``swimopt run FILE --resume``, continues from
the last one. The quick run: at most :data:`QUICK_PERIODS` periods.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..._checkpoint import DirectoryStore
from ...foil.analysis import figure_eight_checks
from ...foil.free_swimming import FoilRunSettings, FreeSwimmer, FreeSwimRun, JoukowskiSwimmer
from ...torque import CosineTorque
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, ProblemLike, Runner, RunOutput, pyplot, run_folder

if TYPE_CHECKING:  # annotations only: the identification stack is imported where a run starts
    from ...periodic.limit_cycle import LimitCycle

KIND = "foil"
#: Forcing periods of the quick run at most (the foil is near its limit cycle after 14 s).
QUICK_PERIODS = 14
#: The swimmer's table, shared by the foil kinds.
SWIMMER_TABLES: Mapping[str, type[Any]] = {"swimmer": JoukowskiSwimmer}


def swimmer_of(problem: ProblemLike) -> FreeSwimmer:
    """The :class:`~swimopt.foil.free_swimming.FreeSwimmer` of a problem's ``[swimmer]``
    table (the default :class:`~swimopt.foil.free_swimming.JoukowskiSwimmer` without one)."""
    spec = problem.tables.get("swimmer") or JoukowskiSwimmer()
    return spec.build()


def checkpoint_store(out_dir: Path, name: str, *, quick: bool) -> DirectoryStore:
    """The store of a run's checkpoints: ``out_dir/<name>`` (``<name>_quick`` for a quick
    run, so that the two never continue each other)."""
    return DirectoryStore(out_dir / (f"{name}_quick" if quick else name))


def _figures(fr: FreeSwimRun, lc: LimitCycle, out_dir: Path, *, harmonics: int) -> dict[str, Path]:
    """Figs. 10, 11 and 12b of the run ``fr`` with its fitted limit cycle ``lc``."""
    plt = pyplot()  # the Agg backend before the run's plots import pyplot
    L = fr.chord
    figures = {}
    fig = fr.plot_wake()
    fig.suptitle("Fig. 10: the foil and its point-vortex wake")
    figures["fig10_wake"] = out_dir / "fig10_wake.png"
    save_figure(fig, figures["fig10_wake"], dpi=120, tight=False)
    fig = fr.plot_slip()
    fig.suptitle("Fig. 11: transverse velocity at the trailing edge")
    figures["fig11_slip"] = out_dir / "fig11_slip.png"
    save_figure(fig, figures["fig11_slip"], dpi=120, tight=False)
    fig, ax = plt.subplots(figsize=(5, 4))
    fr.plot(ax)
    tt = np.linspace(0, fr.period, 200)
    ax.plot(
        lc.u_x(tt) / L,
        np.degrees(lc.omega(tt)),
        "k--",
        lw=1.2,
        label=f"fitted limit cycle (K={harmonics})",
    )
    ax.legend(fontsize=8)
    ax.set_title("Fig. 12b: the foil's figure-8 limit cycle")
    figures["fig12b_limit_cycle"] = out_dir / "fig12b_limit_cycle.png"
    save_figure(fig, figures["fig12b_limit_cycle"], dpi=120, tight=False)

    return figures


def _run(
    problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
) -> RunOutput:
    from ...foil.free_swimming import swim_from_rest
    from ...identify import fit_limit_cycle

    s: FoilRunSettings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("forcing",))
    torque = problem.forcing
    assert isinstance(torque, CosineTorque)  # NEEDS forcing: load_problem checked A
    A, Omega = torque.A, torque.Omega
    sw = swimmer_of(problem)
    store = checkpoint_store(out_dir, "checkpoints", quick=quick)
    fr = swim_from_rest(sw, torque, s, store=store, resume=resume, progress=progress)
    fr.save(out_dir, "foil_run")
    lc = fit_limit_cycle(
        fr.t,
        fr.u_x,
        fr.omega,
        Omega,
        harmonics=s.harmonics,
        periods=s.fit_periods,
        A=A,
        u_y=fr.slip,
        drift_tol=None,
    )
    checks = figure_eight_checks(fr)
    pa = fr.period_averages()
    L = fr.chord
    figures = _figures(fr, lc, out_dir, harmonics=s.harmonics)
    slip = fr.slip[-s.steps_per_period :]
    te = fr.te_body_vy[-s.steps_per_period :]
    periods = s.periods
    summary = {
        "quick": quick,
        "A_N": A,
        "Omega_rad_s": Omega,
        "periods": periods,
        "mean_speed_m_s": float(pa.mean_speed[-1]),
        "mean_speed_bl_per_s": float(pa.mean_speed[-1] / fr.chord),
        "mean_heading_deg": math.degrees(float(pa.mean_heading[-1])),
        **checks,
        "slip_amplitude_over_te_velocity": float(np.ptp(slip) / max(np.ptp(te), 1e-300)),
        "fit": {
            "u_c": lc.u_c,
            "A_x": lc.A_x,
            "B_x": lc.B_x,
            "A_w": lc.A_w,
            "B_w": lc.B_w,
            "drift": lc.stats["drift"],
            "fit_residual": lc.stats["fit_residual"],
        },
        "coupling": {
            k: fr.stats[k]
            for k in (
                "mean_iterations",
                "max_iterations",
                "jacobian_evaluations",
                "solver_calls",
                "wall_time_s",
                "resumed_from_step",
                "vortices_pushed_out",
                "steps_panel_limited",
                "steps_inexact",
            )
        },
        "swimmer": sw.to_dict(),
    }
    write_json(out_dir / "summary_foil.json", summary)
    comparisons = [
        Comparison(
            "Fig. 12b: dominant harmonic of omega / Omega",
            1.0,
            float(checks["omega_dominant_harmonic"]),
            "last period of the foil",
        ),
        Comparison(
            "Fig. 12b: dominant harmonic of u_x / Omega",
            2.0,
            float(checks["u_x_dominant_harmonic"]),
            "last period of the foil",
        ),
    ]
    md = (
        f"### Free-swimming foil ({'quick' if quick else 'full'}: {periods} periods)\n\n"
        f"Joukowski foil {L * 100:.0f} cm x {summary['swimmer']['width_m'] * 100:.1f} cm, "
        f"buoyancy ratio {sw.buoyancy_ratio:.2f}, A = {A:g} N, f = {Omega / 2 / math.pi:g} Hz. "
        f"Mean speed {summary['mean_speed_bl_per_s']:.4f} BL/s "
        f"({summary['mean_speed_m_s']:.4f} m/s); omega at Omega with mean/amplitude "
        f"{checks['omega_mean_over_amplitude']:.2e}; u_x at 2 Omega; orbit repeats to "
        f"{100 * checks['orbit_repeatability']:.2f}% period to period. Coupling: "
        f"{fr.stats['mean_iterations']:.1f} flow solves per step on average "
        f"(max {fr.stats['max_iterations']}).\n"
    )
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)


class FoilRunner(Runner):
    """Kind ``foil``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = FoilRunSettings
    TABLES = SWIMMER_TABLES
    NEEDS = ("forcing",)
    PAPER_KEYS: ClassVar[dict[str, str]] = {"omega_harmonic": "finite", "u_x_harmonic": "finite"}

    def quick(self, settings: FoilRunSettings) -> FoilRunSettings:
        """The ``--quick`` run's settings: at most :data:`QUICK_PERIODS` periods."""
        return dataclasses.replace(settings, periods=min(settings.periods, QUICK_PERIODS))

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress, resume=resume)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = FoilRunner().run
settings_from_table = FoilRunner.settings_from_table
