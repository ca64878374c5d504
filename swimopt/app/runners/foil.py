"""Kind ``foil``: the free-swimming Joukowski foil from rest under ``tau = A cos(Omega t)``
(paper, Sect. 4, Figs. 10-12b): its figure-8 limit cycle, the slip at the trailing edge and the
wake.

The swimmer is built from the ``[foil]`` table (a symmetric Joukowski foil, SI units; default
the 36 cm x 14 cm neutrally buoyant robot of :func:`swimopt.foil.free_swimming.default_swimmer`)
and the torque from ``[forcing]`` (``A`` in N m per metre of span, ``Omega`` in rad/s). The run
writes checkpoints into ``out_dir/checkpoints`` every ``checkpoint_every`` simulated seconds and,
with ``resume`` (the setting, or ``swimopt run FILE --resume``), continues from the last one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..._validation import check_int, check_nonnegative, check_positive, check_real
from ...errors import InvalidParameterError
from ...foil.analysis import figure_eight_checks
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, Runner, RunOutput, pyplot, run_folder

if TYPE_CHECKING:  # annotations only: the foil's solver is imported where a run starts
    from ...foil.free_swimming import FreeSwimmer

KIND = "foil"


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``foil`` problem (SI units).

    Parameters
    ----------
    chord, epsilon, n_panels
        The Joukowski foil: chord (m), thickness parameter (0.445: 14 cm width at 36 cm chord),
        panels.
    density, buoyancy
        Fluid density (kg/m^3) and body-to-fluid density ratio (1: neutrally buoyant).
    drag_linear, drag_coefficient
        Chordwise drag ``-(c_lin + 1/2 rho C_D chord |u|) u``: ``c_lin`` (N s/m^2), ``C_D``.
    core_fraction
        Core radius of the shed vortices as a fraction of the chord (see
        :data:`swimopt.foil.free_swimming.CORE_FRACTION`).
    periods, quick_periods
        Forcing periods of the full and of the quick run.
    steps_per_period
        Time steps per forcing period.
    fit_periods, harmonics
        Whole periods fitted at the end of the run and ``K`` of the fit.
    checkpoint_every
        Simulated seconds between checkpoints (> 0).
    resume
        Continue from the last checkpoint in ``out_dir/checkpoints``.
    """

    chord: float = 0.36
    epsilon: float = 0.445
    n_panels: int = 64
    density: float = 1000.0
    buoyancy: float = 1.0
    drag_linear: float = 20.0
    drag_coefficient: float = 0.0
    core_fraction: float = 0.05
    periods: int = 30
    quick_periods: int = 14
    steps_per_period: int = 32
    fit_periods: int = 4
    harmonics: int = 1
    checkpoint_every: float = 5.0
    resume: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "chord", check_positive("chord", self.chord))
        object.__setattr__(
            self,
            "epsilon",
            check_real("epsilon", self.epsilon, low=0.0, high=1.0, low_open=True, high_open=True),
        )
        object.__setattr__(
            self, "n_panels", check_int("n_panels", self.n_panels, low=16, high=1024)
        )
        object.__setattr__(self, "density", check_positive("density", self.density))
        object.__setattr__(self, "buoyancy", check_positive("buoyancy", self.buoyancy))
        object.__setattr__(
            self,
            "core_fraction",
            check_real("core_fraction", self.core_fraction, low=0.0, high=0.5, low_open=True),
        )
        for name in ("drag_linear", "drag_coefficient"):
            object.__setattr__(self, name, check_nonnegative(name, getattr(self, name)))
        fp = check_int("fit_periods", self.fit_periods, low=2)
        object.__setattr__(self, "fit_periods", fp)
        for name in ("periods", "quick_periods"):
            object.__setattr__(self, name, check_int(name, getattr(self, name), low=fp + 2))
        object.__setattr__(
            self, "steps_per_period", check_int("steps_per_period", self.steps_per_period, low=8)
        )
        object.__setattr__(
            self, "harmonics", check_int("harmonics", self.harmonics, low=1, high=10)
        )
        object.__setattr__(
            self, "checkpoint_every", check_positive("checkpoint_every", self.checkpoint_every)
        )
        if not isinstance(self.resume, bool):
            raise InvalidParameterError("resume", self.resume, "true or false")


def swimmer_from_settings(s: Settings) -> FreeSwimmer:
    """The :class:`~swimopt.foil.free_swimming.FreeSwimmer` of a settings object."""
    from ...foil import joukowski_foil
    from ...foil.free_swimming import FreeSwimmer

    foil = joukowski_foil(epsilon=s.epsilon, n_panels=s.n_panels, chord=s.chord)
    mass = s.buoyancy * s.density * foil.area
    return FreeSwimmer(foil=foil, density=s.density, mass=mass, drag_linear=s.drag_linear,
                       drag_coefficient=s.drag_coefficient,
                       core_radius=s.core_fraction * s.chord)  # fmt: skip


def _run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True,
        resume: bool = False) -> RunOutput:  # fmt: skip
    plt = pyplot()

    from ...controllers import OpenLoop
    from ...foil.free_swimming import simulate_free
    from ...identify import fit_limit_cycle

    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("forcing",))
    A, Omega = problem.forcing.A, problem.forcing.Omega
    sw = swimmer_from_settings(s)
    periods = s.periods
    T = 2 * math.pi / Omega
    ck = out_dir / ("checkpoints_quick" if quick else "checkpoints")
    fr = simulate_free(sw, OpenLoop(A=A, Omega=Omega), periods * T,
                       steps_per_period=s.steps_per_period, checkpoint_dir=ck,
                       checkpoint_every=s.checkpoint_every, resume=resume or s.resume,
                       progress=progress)  # fmt: skip
    fr.save(out_dir, "foil_run")
    lc = fit_limit_cycle(fr.t, fr.u_x, fr.omega, Omega, harmonics=s.harmonics,
                         periods=s.fit_periods, A=A, u_y=fr.slip, drift_tol=None)  # fmt: skip
    checks = figure_eight_checks(fr)
    pa = fr.period_averages()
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
    tt = np.linspace(0, T, 200)
    ax.plot(
        lc.u_x(tt) / L,
        np.degrees(lc.omega(tt)),
        "k--",
        lw=1.2,
        label=f"fitted limit cycle (K={s.harmonics})",
    )
    ax.legend(fontsize=8)
    ax.set_title("Fig. 12b: the foil's figure-8 limit cycle")
    figures["fig12b_limit_cycle"] = out_dir / "fig12b_limit_cycle.png"
    save_figure(fig, figures["fig12b_limit_cycle"], dpi=120, tight=False)

    slip = fr.slip[-s.steps_per_period :]
    te = fr.te_body_vy[-s.steps_per_period :]
    summary = {
        "quick": quick, "A_N": A, "Omega_rad_s": Omega, "periods": periods,
        "mean_speed_m_s": float(pa.mean_speed[-1]),
        "mean_speed_bl_per_s": float(pa.mean_speed[-1] / fr.chord),
        "mean_heading_deg": math.degrees(float(pa.mean_heading[-1])),
        **checks,
        "slip_amplitude_over_te_velocity": float(np.ptp(slip) / max(np.ptp(te), 1e-300)),
        "fit": {"u_c": lc.u_c, "A_x": lc.A_x, "B_x": lc.B_x, "A_w": lc.A_w, "B_w": lc.B_w,
                "drift": lc.stats["drift"], "fit_residual": lc.stats["fit_residual"]},
        "coupling": {k: fr.stats[k] for k in ("mean_iterations", "max_iterations",
                                              "jacobian_evaluations", "solver_calls",
                                              "wall_time_s", "resumed_from_step",
                                              "vortices_pushed_out", "steps_panel_limited",
                                              "steps_inexact")},
        "swimmer": sw.to_dict(),
    }  # fmt: skip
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


_Settings = Settings  # (the class attribute below shadows the name)


class FoilRunner(Runner):
    """Kind ``foil``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("forcing",)
    PAPER_KEYS: ClassVar[dict[str, str]] = {"omega_harmonic": "finite", "u_x_harmonic": "finite"}

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(settings, periods=settings.quick_periods)

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress, resume=resume)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = FoilRunner().run
settings_from_table = FoilRunner.settings_from_table
