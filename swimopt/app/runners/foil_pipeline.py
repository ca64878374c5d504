"""Kind ``foil_pipeline``: foil -> surrogate sleigh -> controller -> foil (paper, Sects. 5-6,
Figs. 12-13).

1. The free foil (``[foil_pipeline]`` swimmer keys, as in kind ``foil``) from rest under
   ``[forcing]``; its limit cycle is fitted and the surrogate sleigh identified by (39); the
   sleigh is simulated under the same torque and compared (Fig. 12a-c).
2. A turn designed on the surrogate: swim at ``v_ref_bl`` body lengths per second at heading 0,
   then turn by ``turn_deg`` at ``t_turn``; the integral heading law (and, with
   ``mpc = true``, the MPC as the alternative) is applied to sleigh and foil (Fig. 13).

Checkpoints of both foil runs go to ``out_dir/checkpoints*``; ``resume`` continues them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ..._validation import check_int, check_positive, check_real
from ...errors import InvalidParameterError
from .base import Comparison, RunOutput, pyplot, run_folder
from .base import settings_from_table as _from_table
from .foil import Settings as FoilSettings
from .foil import swimmer_from_settings

KIND = "foil_pipeline"


@dataclass(frozen=True, kw_only=True)
class Settings(FoilSettings):
    """Settings of a ``foil_pipeline`` problem: the swimmer keys of kind ``foil`` and

    Parameters
    ----------
    v_ref_bl
        Target mean speed (body lengths per second).
    turn_deg
        The heading step (deg).
    t_turn, t_final
        Full run: time of the turn and end (s) (the paper: 50 and 70).
    quick_t_turn, quick_t_final
        The same for the quick run.
    samples_per_period
        Feedback samples per period of the integral law (divides ``steps_per_period``).
    mpc
        Also run the MPC alternative (full runs only: it is slow).
    slip, weights
        The surrogate's constraint (``"te"``: affine, the trailing edge's transverse velocity;
        ``"none"``: homogeneous) and the row weights of (39) (``"speed"``, ``"paper"``,
        ``"unit"``); see :func:`swimopt.pipeline.identify_foil`.
    criterion, phase_margin
        The choice of ``K_I`` on the surrogate (:func:`swimopt.controllers.design.integral_gain`):
        ``"settling"`` (the fastest settling of the surrogate) or ``"phase_margin"`` with
        ``phase_margin`` degrees on the surrogate's averaged heading loop (default 45: the
        foil's averaged turning damping is about twice the surrogate's, so a loop with a
        moderate margin on the surrogate is a well-damped, faster one on the foil).
    mpc_tau_max_factor
        The MPC's torque limit as a multiple of the forcing amplitude ``A`` (unbounded, the
        MPC's plan for the surrogate drives the foil to bang-bang torques far beyond ``A``).
    """

    periods: int = 30
    quick_periods: int = 14
    v_ref_bl: float = 0.385
    turn_deg: float = 90.0
    t_turn: float = 50.0
    t_final: float = 70.0
    quick_t_turn: float = 8.0
    quick_t_final: float = 20.0
    samples_per_period: int = 16
    mpc: bool = False
    slip: str = "te"
    weights: str = "speed"
    criterion: str = "phase_margin"
    phase_margin: float = 45.0
    mpc_tau_max_factor: float = 1.25

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "v_ref_bl", check_positive("v_ref_bl", self.v_ref_bl))
        object.__setattr__(
            self, "turn_deg", check_real("turn_deg", self.turn_deg, low=-180.0, high=180.0)
        )
        for a, b in (("t_turn", "t_final"), ("quick_t_turn", "quick_t_final")):
            tf = check_positive(b, getattr(self, b))
            object.__setattr__(self, b, tf)
            object.__setattr__(
                self,
                a,
                check_real(a, getattr(self, a), low=0.0, high=tf, low_open=True, high_open=True),
            )
        n = check_int("samples_per_period", self.samples_per_period, low=4)
        if self.steps_per_period % n:
            raise InvalidParameterError(
                "samples_per_period", n, f"a divisor of steps_per_period={self.steps_per_period}"
            )
        object.__setattr__(self, "samples_per_period", n)
        if not isinstance(self.mpc, bool):
            raise InvalidParameterError("mpc", self.mpc, "true or false")
        if self.slip not in ("te", "none"):
            raise InvalidParameterError("slip", self.slip, "'te' or 'none'")
        if self.criterion not in ("settling", "phase_margin"):
            raise InvalidParameterError("criterion", self.criterion, "'settling' or 'phase_margin'")
        object.__setattr__(
            self, "phase_margin", check_real("phase_margin", self.phase_margin, low=20.0, high=85.0)
        )
        object.__setattr__(
            self,
            "mpc_tau_max_factor",
            check_real("mpc_tau_max_factor", self.mpc_tau_max_factor, low=1.0, low_open=True),
        )
        if self.weights not in ("speed", "paper", "unit"):
            raise InvalidParameterError("weights", self.weights, "'speed', 'paper' or 'unit'")


def settings_from_table(table: dict, path: str) -> Settings:
    return _from_table(Settings, table, path, KIND)


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True,
        resume: bool = False) -> RunOutput:  # fmt: skip
    plt = pyplot()

    from ...pipeline import identify_foil, turn_foil

    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("forcing",))
    A, Omega = problem.forcing.A, problem.forcing.Omega
    sw = swimmer_from_settings(s)
    resume = resume or s.resume
    tag = "_quick" if quick else ""
    ident = identify_foil(sw, A, Omega, periods=s.quick_periods if quick else s.periods,
                          fit_periods=s.fit_periods, harmonics=s.harmonics, slip=s.slip,
                          weights=s.weights, steps_per_period=s.steps_per_period,
                          checkpoint_dir=out_dir / f"checkpoints_identify{tag}",
                          checkpoint_every=s.checkpoint_every, resume=resume,
                          progress=progress)  # fmt: skip
    ident.save(out_dir / "identification")
    figures = {}
    fig = ident.plot()
    figures["fig12_identification"] = out_dir / "fig12_identification.png"
    fig.savefig(figures["fig12_identification"], dpi=120)
    plt.close(fig)

    L = sw.chord
    t_turn, t_final = (s.quick_t_turn, s.quick_t_final) if quick else (s.t_turn, s.t_final)
    methods = ["integral"] + (["mpc"] if (s.mpc and not quick) else [])
    turns = {}
    for method in methods:
        design = (
            {"criterion": s.criterion, "phase_margin": s.phase_margin}
            if method == "integral"
            else {"tau_max": s.mpc_tau_max_factor * A}
        )
        turn = turn_foil(sw, ident.params, s.v_ref_bl * L, Omega, slip=ident.fit.slip,
                         slip_reference_A=A if s.slip == "te" else None, t_turn=t_turn,
                         t_final=t_final, turn_deg=s.turn_deg, method=method,
                         samples_per_period=s.samples_per_period if method == "integral"
                         else None, steps_per_period=s.steps_per_period,
                         checkpoint_dir=out_dir / f"checkpoints_turn_{method}{tag}",
                         checkpoint_every=s.checkpoint_every, resume=resume,
                         progress=progress, **design)  # fmt: skip
        turn.save(out_dir / "turn")
        fig = turn.plot()
        key = f"fig13_turn_{method}"
        figures[key] = out_dir / f"{key}.png"
        fig.savefig(figures[key], dpi=120)
        plt.close(fig)
        turns[method] = turn

    idd = ident.to_dict()
    summary = {
        "quick": quick,
        "identification": idd,
        "turns": {m: t.to_dict() for m, t in turns.items()},
    }
    (out_dir / "summary_pipeline.json").write_text(json.dumps(summary, indent=2, default=float))
    m = turns["integral"].metrics()
    comparisons = [
        Comparison(
            "Fig. 12c: surrogate vs foil mean speed difference [%]",
            0.18,
            100 * abs(ident.speed_error),
            "simulations from rest, last period",
        ),
        Comparison(
            "Fig. 13a: final mean heading, foil minus sleigh [deg]",
            1.0,
            abs(m["foil_minus_sleigh_heading_deg"]),
            f"integral law, t = {t_final:g} s",
        ),
        Comparison(
            "Fig. 13b: final mean speed of the foil [BL/s]",
            0.385,
            m["foil_speed_m_s"] / L,
            f"integral law, target {s.v_ref_bl:g} BL/s",
        ),
    ]
    if "mpc" in turns:
        mm = turns["mpc"].metrics()
        comparisons += [
            Comparison(
                "Fig. 13a (MPC): final mean heading, foil minus sleigh [deg]",
                1.0,
                abs(mm["foil_minus_sleigh_heading_deg"]),
                f"MPC, t = {t_final:g} s",
            ),
            Comparison(
                "Fig. 13b (MPC): final mean speed of the foil [BL/s]",
                0.385,
                mm["foil_speed_m_s"] / L,
                f"MPC, target {s.v_ref_bl:g} BL/s",
            ),
        ]
    f = ident.fit
    md = (
        f"### Foil -> surrogate -> controller -> foil ({'quick' if quick else 'full'})\n\n"
        f"Foil mean speed {ident.foil_mean_speed / L:.4f} BL/s, surrogate sleigh "
        f"{ident.sleigh_mean_speed / L:.4f} BL/s ({100 * ident.speed_error:+.3f}%; paper 0.18%);"
        f" surrogate (per metre of span, SI) m = {f.m:.4g}, b = {f.b:.4g}, c = {f.c:.4g}, "
        f"alpha = {f.alpha:.4g}; limit-cycle mismatch {100 * ident.orbit_mismatch:.2f}%.\n\n"
        f"Turn by {s.turn_deg:g} deg at t = {t_turn:g} s (integral law, K_I = "
        f"{turns['integral'].stats['K_I']:.4g}): at t = {t_final:g} s the foil's mean heading "
        f"is {m['foil_heading_deg']:.2f} deg (sleigh {m['sleigh_heading_deg']:.2f}, target "
        f"{m['target_heading_deg']:.0f}), its mean speed {m['foil_speed_m_s'] / L:.4f} BL/s "
        f"({100 * m['foil_speed_error']:+.2f}% of the target).\n"
    )
    if "mpc" in turns:
        mm = turns["mpc"].metrics()
        md += (
            f"\nMPC alternative (|tau| <= {s.mpc_tau_max_factor:g} A): foil heading "
            f"{mm['foil_heading_deg']:.2f} deg (sleigh {mm['sleigh_heading_deg']:.2f}), foil "
            f"speed {mm['foil_speed_m_s'] / L:.4f} BL/s.\n"
        )
    return RunOutput(summary=summary, figures=figures, comparisons=comparisons, markdown=md)
