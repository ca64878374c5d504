"""Kind ``foil_pipeline``: foil -> surrogate sleigh -> controller -> foil (paper, Sects. 5-6,
Figs. 12-13).

1. The free foil (``[foil_pipeline]`` swimmer keys, as in kind ``foil``) from rest under
   ``[forcing]``; its limit cycle is fitted and the surrogate sleigh identified by (39); the
   sleigh is simulated under the same torque and compared (Fig. 12a-c).
2. The foil's steering response (:mod:`swimopt.steering`): a short foil run at the turn's
   amplitude with a torque offset ``steering_offset`` from ``steering_t_on`` to
   ``steering_t_final``; its mean turning rate per unit offset against the surrogate's (the
   same experiment on the surrogate, and the averaged model's closed form).
3. The turn: swim at ``v_ref_bl`` body lengths per second at heading 0, then turn by
   ``turn_deg`` at ``t_turn`` (the paper: 50 s of 70 s). The integral heading law with
   ``K_I`` designed on the surrogate (the paper's method as printed) and with ``K_I`` designed
   on the foil's identified steering response, both applied to sleigh and foil (Fig. 13);
   with ``mpc = true`` (full runs) also the MPC alternative, with ``rti = true`` (quick and
   full runs) the real-time iteration MPC under the same torque limit, and with ``rti_c =
   true`` its C export (``export_controller``, built with ``cc``) driven through ctypes with
   the foil run's measured states: the torques of the same run from the C controller.

Quick run: the identification over ``quick_periods``, the steering experiment from
``quick_steering_t_on`` to ``quick_steering_t_final``, the turn at ``quick_t_turn`` of
``quick_t_final`` (20 s after the turn, as in the paper, but 40 s earlier).

Checkpoints of both foil runs go to ``out_dir/checkpoints*``; ``resume`` continues them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np

from ..._validation import check_int, check_positive, check_real
from ...errors import InvalidParameterError
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, Runner, RunOutput, pyplot, run_folder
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
    rti
        Also run the real-time iteration MPC
        (:class:`~swimopt.controllers.realtime.RealTimeMPC`, one QP per sample, the QP solver
        of its C export) on the surrogate, under the MPC's torque limit
        (``mpc_tau_max_factor``), in quick and full runs (its QPs cost milliseconds of the
        foil run's minute).
    rti_c
        With ``rti``: export it to C (:func:`~swimopt.controllers.export.export_controller`
        into ``out_dir/rti_c``), build a shared library with ``cc`` and drive it through
        ctypes with the measured states of the foil run: the report gives the largest
        difference of its torques from the Python controller's.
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
    steering_offset
        The steering experiment's torque offset (N m per metre of span).
    steering_t_on, steering_t_final
        Full run: when the offset starts (whole periods, after the foil's start from rest)
        and the experiment's end (s).
    quick_steering_t_on, quick_steering_t_final
        The same for the quick run.
    steering_slow_mode
        Fit the foil's steering response with its slow mode (an early turning-rate gain that
        relaxes to a lower steady one, :func:`swimopt.steering.fit_steering`).
    steering_gain
        The second integral-law case: ``"robust"`` (default: one ``K_I`` with the shortest
        worst-case settling time over the foil's identified response and the surrogate,
        :func:`swimopt.robust_gain.robust_integral_gain`) or ``"steering"`` (``K_I`` on the
        foil's response alone, chosen by ``steering_criterion``, ``steering_phase_margin``).
    steering_criterion, steering_phase_margin
        The choice of ``K_I`` on the identified steering response for
        ``steering_gain = "steering"`` (as ``criterion``, ``phase_margin``).
    """

    periods: int = 30
    quick_periods: int = 14
    v_ref_bl: float = 0.385
    turn_deg: float = 90.0
    t_turn: float = 50.0
    t_final: float = 70.0
    quick_t_turn: float = 10.0
    quick_t_final: float = 30.0
    samples_per_period: int = 16
    mpc: bool = False
    rti: bool = False
    rti_c: bool = False
    slip: str = "te"
    weights: str = "speed"
    criterion: str = "phase_margin"
    phase_margin: float = 45.0
    mpc_tau_max_factor: float = 1.25
    steering_offset: float = 0.5
    steering_t_on: float = 12.0
    steering_t_final: float = 24.0
    quick_steering_t_on: float = 8.0
    quick_steering_t_final: float = 14.0
    steering_slow_mode: bool = True
    steering_gain: str = "robust"
    steering_criterion: str = "settling"
    steering_phase_margin: float = 60.0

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
        for name in ("mpc", "rti", "rti_c"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(name, getattr(self, name), "true or false")
        if self.rti_c and not self.rti:
            raise InvalidParameterError("rti_c", self.rti_c, "false unless rti = true")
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
        self._check_steering()

    def _check_steering(self) -> None:
        off = check_real("steering_offset", self.steering_offset)
        if off == 0.0:
            raise InvalidParameterError("steering_offset", off, "nonzero")
        object.__setattr__(self, "steering_offset", off)
        for a, b in (("steering_t_on", "steering_t_final"),
                     ("quick_steering_t_on", "quick_steering_t_final")):  # fmt: skip
            # whole periods and 4 periods of response are checked by swimopt.steering
            t_on = check_positive(a, getattr(self, a))
            object.__setattr__(self, a, t_on)
            object.__setattr__(self, b, check_real(b, getattr(self, b), low=t_on, low_open=True))
        if self.steering_criterion not in ("settling", "phase_margin"):
            raise InvalidParameterError(
                "steering_criterion", self.steering_criterion, "'settling' or 'phase_margin'"
            )
        if self.steering_gain not in ("robust", "steering"):
            raise InvalidParameterError(
                "steering_gain", self.steering_gain, "'robust' or 'steering'"
            )
        if not isinstance(self.steering_slow_mode, bool):
            raise InvalidParameterError("steering_slow_mode", self.steering_slow_mode,
                                        "true or false")  # fmt: skip
        pm = check_real("steering_phase_margin", self.steering_phase_margin, low=20.0, high=85.0)
        object.__setattr__(self, "steering_phase_margin", pm)


def settings_from_table(table: dict, path: str) -> Settings:
    return _from_table(Settings, table, path, KIND)


def _steering(sw, ident, s: Settings, A_turn: float, slip, out_dir: Path, tag: str, *,
              quick: bool, resume: bool, progress: bool) -> dict:  # fmt: skip
    """The foil's steering response at the turn's amplitude, and the surrogate's."""
    from ...steering import identify_steering
    from ...torque import CosineTorque

    t_on, t_end = ((s.quick_steering_t_on, s.quick_steering_t_final) if quick
                   else (s.steering_t_on, s.steering_t_final))  # fmt: skip
    torque = CosineTorque(A=A_turn, Omega=ident.Omega)
    foil = identify_steering(sw, torque, offset=s.steering_offset, t_on=t_on, t_final=t_end,
                             steps_per_period=s.steps_per_period,
                             slow_mode=s.steering_slow_mode,
                             checkpoint_dir=out_dir / f"checkpoints_steering{tag}",
                             checkpoint_every=s.checkpoint_every, resume=resume,
                             progress=progress)  # fmt: skip
    sleigh = identify_steering(ident.params, torque, offset=s.steering_offset, t_on=t_on,
                               t_final=t_end, slip=slip)  # fmt: skip
    foil.save(out_dir / "steering", "steering_foil")
    sleigh.save(out_dir / "steering", "steering_surrogate")
    return {"foil": foil, "surrogate": sleigh}


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True,
        resume: bool = False) -> RunOutput:  # fmt: skip
    pyplot()  # the Agg backend before the library's plots import pyplot

    from ...pipeline import identify_foil, tracking_limit_cycle, turn_foil
    from ...steering import averaged_steering_gain
    from ...torque import CosineTorque

    s: Settings = problem.settings
    out_dir = run_folder(problem, out_dir, needs=("forcing",))
    A, Omega = problem.forcing.A, problem.forcing.Omega
    sw = swimmer_from_settings(s)
    resume = resume or s.resume
    tag = "_quick" if quick else ""
    ident = identify_foil(sw, CosineTorque(A=A, Omega=Omega),
                          periods=s.quick_periods if quick else s.periods,
                          fit_periods=s.fit_periods, harmonics=s.harmonics,
                          slip_model="trailing_edge" if s.slip == "te" else "none",
                          weights=s.weights,  # type: ignore[arg-type]  # checked in Settings
                          steps_per_period=s.steps_per_period,
                          checkpoint_dir=out_dir / f"checkpoints_identify{tag}",
                          checkpoint_every=s.checkpoint_every, resume=resume,
                          progress=progress)  # fmt: skip
    ident.save(out_dir / "identification")
    figures = {}
    fig = ident.plot()
    figures["fig12_identification"] = out_dir / "fig12_identification.png"
    save_figure(fig, figures["fig12_identification"], dpi=120, tight=False)

    L = sw.chord
    v_ref = s.v_ref_bl * L
    slip_ref = A if s.slip == "te" else None
    lc, slip_turn, _ = tracking_limit_cycle(ident.params, v_ref, Omega, slip=ident.fit.slip,
                                            slip_reference_A=slip_ref)  # fmt: skip
    assert lc.torque is not None  # amplitude_for_speed's cycle, with its torque
    steer = _steering(sw, ident, s, float(lc.torque.A), slip_turn, out_dir, tag, quick=quick,
                      resume=resume, progress=progress)  # fmt: skip
    fig = steer["foil"].plot(label="foil")
    steer["surrogate"].plot(ax=fig.axes[0], label="surrogate")
    figures["steering_response"] = out_dir / "steering_response.png"
    save_figure(fig, figures["steering_response"], dpi=120, tight=False)
    g_closed = averaged_steering_gain(lc)

    t_turn, t_final = (s.quick_t_turn, s.quick_t_final) if quick else (s.t_turn, s.t_final)
    cases: list[
        tuple[Literal["integral", "mpc", "rti"], Literal["surrogate", "steering", "robust"]]
    ]
    cases = [("integral", "surrogate"), ("integral", s.steering_gain)]  # type: ignore[list-item]
    cases += [("mpc", "surrogate")] if (s.mpc and not quick) else []
    cases += [("rti", "surrogate")] if s.rti else []
    turns = {}
    for method, gain in cases:
        if method == "integral":
            crit = ((s.criterion, s.phase_margin) if gain == "surrogate"
                    else (s.steering_criterion, s.steering_phase_margin))  # fmt: skip
            design: dict[str, Any] = {"criterion": crit[0], "phase_margin": crit[1],
                      "samples_per_period": s.samples_per_period}  # fmt: skip
            if gain != "surrogate":
                design["steering"] = steer["foil"]
            if gain == "robust":  # chosen by its own minimax criterion
                del design["criterion"], design["phase_margin"]
        else:
            design = {"tau_max": s.mpc_tau_max_factor * A}
            if method == "rti":  # the integral law's sampling (see turn_foil)
                design["samples_per_period"] = s.samples_per_period
        key = method if method != "integral" else f"integral_{gain}"
        turn = turn_foil(sw, ident.params, v_ref, Omega=Omega, slip=ident.fit.slip,
                         slip_reference_A=slip_ref, t_turn=t_turn, t_final=t_final,
                         turn_deg=s.turn_deg, method=method, gain=gain,
                         steps_per_period=s.steps_per_period,
                         checkpoint_dir=out_dir / f"checkpoints_turn_{key}{tag}",
                         checkpoint_every=s.checkpoint_every, resume=resume,
                         progress=progress, **design)  # fmt: skip
        turn.save(out_dir / "turn")
        fig = turn.plot()
        figures[f"fig13_turn_{key}"] = out_dir / f"fig13_turn_{key}.png"
        save_figure(fig, figures[f"fig13_turn_{key}"], dpi=120, tight=False)
        turns[key] = turn
    if s.rti_c:
        turns["rti"].stats["c_export"] = c_export_check(turns["rti"], out_dir / "rti_c")

    steering_summary = {
        "foil": steer["foil"].to_dict(), "surrogate_same_experiment": steer["surrogate"].to_dict(),
        "surrogate_averaged_model_gain": g_closed,
        "ratio_foil_to_surrogate_experiment": steer["foil"].gain / steer["surrogate"].gain,
        "ratio_foil_to_surrogate_averaged_model": steer["foil"].gain / g_closed,
    }  # fmt: skip
    summary = {"quick": quick, "identification": ident.to_dict(), "steering": steering_summary,
               "turns": {m: t.to_dict() for m, t in turns.items()}}  # fmt: skip
    write_json(out_dir / "summary_pipeline.json", summary)
    return RunOutput(summary=summary, figures=figures,
                     comparisons=_comparisons(ident, turns, L, s.v_ref_bl, t_final),
                     markdown=_markdown(ident, steering_summary, turns, s, L, quick, t_turn,
                                        t_final))  # fmt: skip


_LABELS = {
    "integral_surrogate": "integral law, K_I on the surrogate (as printed)",
    "integral_steering": "integral law, K_I on the foil's steering response",
    "integral_robust": "integral law, one K_I for foil and sleigh (minimax settling)",
    "mpc": "MPC",
    "rti": "real-time MPC (RTI)",
}


def _comparisons(ident, turns, L, v_ref_bl, t_final) -> list[Comparison]:
    rows = [
        Comparison(
            "Fig. 12c: surrogate vs foil mean speed difference [%]",
            0.18,
            100 * abs(ident.speed_error),
            "simulations from rest, last period",
        )
    ]
    for key, turn in turns.items():
        m = turn.metrics()
        name = {"integral_surrogate": "", "integral_steering": " (steering K_I)",
                "integral_robust": " (robust K_I)",
                "mpc": " (MPC)", "rti": " (RTI)"}[key]  # fmt: skip
        rows += [
            Comparison(
                f"Fig. 13a{name}: final mean heading, foil minus sleigh [deg]",
                1.0,
                abs(m["foil_minus_sleigh_heading_deg"]),
                f"{_LABELS[key]}, t = {t_final:g} s",
            ),
            Comparison(
                f"Fig. 13b{name}: final mean speed of the foil [BL/s]",
                0.385,
                m["foil_speed_m_s"] / L,
                f"{_LABELS[key]}, target {v_ref_bl:g} BL/s",
            ),
        ]
    return rows


def _robust_line(turns) -> str:
    """The robust design's choice and its predicted settling times, or nothing."""
    robust = turns.get("integral_robust")
    if robust is None:
        return ""
    dz = robust.stats["design"]
    times = ", ".join(f"{n} {'not within' if v is None else f'{v:.1f} s'}"
                      for n, v in dz["settling_times"].items())  # fmt: skip
    return (
        f"Robust K_I = {dz['K_I']:.4g}: the shortest worst-case predicted settling into "
        f"{dz['band_deg']:g} deg within {dz['horizon']:g} s after the turn ({times}).\n\n"
    )


def _markdown(ident, st, turns, s, L, quick, t_turn, t_final) -> str:
    f = ident.fit
    sf = st["foil"]
    md = (
        f"### Foil -> surrogate -> controller -> foil ({'quick' if quick else 'full'})\n\n"
        f"Foil mean speed {ident.foil_mean_speed / L:.4f} BL/s, surrogate sleigh "
        f"{ident.sleigh_mean_speed / L:.4f} BL/s ({100 * ident.speed_error:+.3f}%; paper 0.18%);"
        f" surrogate (per metre of span, SI) m = {f.m:.4g}, b = {f.b:.4g}, c = {f.c:.4g}, "
        f"alpha = {f.alpha:.4g}; limit-cycle mismatch {100 * ident.orbit_mismatch:.2f}%.\n\n"
        f"Steering response (torque offset {sf['offset']:g} N m from t = {sf['t_on']:g} s at "
        f"A = {sf['A']:.4g}): the foil turns {sf['gain_rad_per_s_per_Nm']:.4g} rad/s per N m "
        f"(fit residual {100 * sf['relative_residual']:.1f}%), the surrogate "
        f"{st['surrogate_same_experiment']['gain_rad_per_s_per_Nm']:.4g} in the same experiment "
        f"and {st['surrogate_averaged_model_gain']:.4g} by its averaged model: ratio foil / "
        f"surrogate {st['ratio_foil_to_surrogate_experiment']:.3f} (experiment), "
        f"{st['ratio_foil_to_surrogate_averaged_model']:.3f} (averaged model)."
        + (
            f" With its slow mode, the foil's early gain is "
            f"{sf['gain_initial_rad_per_s_per_Nm']:.4g}"
            f" rad/s per N m (the surrogate's, nearly), relaxing to the steady "
            f"{sf['gain_rad_per_s_per_Nm']:.4g} in {sf['slow_time_s']:.3g} s: the slow creep of "
            "the foil's heading into the band after a turn."
            if sf.get("slow_time_s")
            else ""
        )
        + "\n\n"
        + _robust_line(turns)
        + f"Turn by {s.turn_deg:g} deg at t = {t_turn:g} s, state at t = {t_final:g} s:\n\n"
        "| torque law | K_I | foil heading [deg] | sleigh [deg] | foil - target [deg] | "
        "foil - sleigh [deg] | foil speed [BL/s] | speed error |\n"
        "|---|---|---|---|---|---|---|---|\n"
    )
    for key, turn in turns.items():
        m = turn.metrics()
        k = turn.stats.get("K_I")
        md += (
            f"| {_LABELS[key]} | {'-' if k is None else f'{k:.4g}'} | "
            f"{m['foil_heading_deg']:.2f} | {m['sleigh_heading_deg']:.2f} | "
            f"{m['foil_minus_target_heading_deg']:+.2f} | "
            f"{m['foil_minus_sleigh_heading_deg']:+.2f} | {m['foil_speed_m_s'] / L:.4f} | "
            f"{100 * m['foil_speed_error']:+.2f}% |\n"
        )
    if "rti" in turns:
        md += "\n" + _rti_line(turns["rti"])
    return md


def straight_headings(turn, *, settle: float = 0.5) -> dict[str, float]:
    """The period-averaged foil heading on the two straights of a turn, against their
    references [deg]: before the turn (from half the time to it, when the start from rest
    is over, to the MPC's preview of the turn, its horizon before it) and after it (its
    last ``settle`` fraction, the heading held). ``*_max_abs_deg`` is the largest
    ``|mean heading - reference|``: chatter of the torque law would show in it."""
    av = turn.averages()["foil"]
    t, h = av["t"], np.degrees(av["heading"])
    t_turn, t_end = turn.schedule.times[-1], float(t[-1])
    c = turn.controller
    preview = getattr(c, "horizon_periods", 0) * 2 * np.pi / c.Omega
    before = (t > 0.5 * t_turn) & (t <= t_turn - preview + 1e-9)
    after = t > t_turn + (1.0 - settle) * (t_end - t_turn)
    target = float(np.degrees(turn.schedule.final))
    return {
        "before_mean_deg": float(h[before].mean()),
        "before_max_abs_deg": float(np.max(np.abs(h[before]))),
        "after_mean_minus_target_deg": float(h[after].mean() - target),
        "after_max_abs_deg": float(np.max(np.abs(h[after] - target))),
    }


def c_export_check(turn, folder: Path) -> dict:
    """The RTI of ``turn`` exported to C, built, and driven through ctypes with the
    measured states of its foil run (at the sample instants): the largest torque
    difference from the Python controller's, and the QP outcomes' agreement."""
    import ctypes

    from ...controllers.export import build_shared, export_controller

    rti = turn.controller
    exported = export_controller(rti, folder)
    lib_path, build_s = build_shared(exported.folder)
    lib = ctypes.CDLL(str(lib_path))
    lib.swimopt_rti_size.restype = ctypes.c_ulong
    lib.swimopt_rti_step.argtypes = [ctypes.c_void_p, ctypes.c_double,
                                     ctypes.POINTER(ctypes.c_double),
                                     ctypes.POINTER(ctypes.c_double)]  # fmt: skip
    mem = ctypes.create_string_buffer(lib.swimopt_rti_size())
    lib.swimopt_rti_reset(mem)
    st, run = rti.stats, turn.foil  # the last run of the controller: the foil's
    index = np.searchsorted(run.t, st.t - 1e-9 * max(1.0, float(run.t[-1])))
    tau, out, status = ctypes.c_double(), [], []
    for k, i in enumerate(index):
        s = (ctypes.c_double * 5)(run.u_x[i], run.omega[i], run.x[i], run.y[i], run.theta[i])
        status.append(lib.swimopt_rti_step(mem, ctypes.c_double(st.t[k]), s, ctypes.byref(tau)))
        out.append(tau.value)
    diff = np.abs(np.array(out) - st.tau)
    return {"steps": int(diff.size), "max_abs_torque_difference": float(diff.max()),
            "same_qp_outcomes": status == [0 if ok else 1 for ok in st.success],
            "build_seconds": build_s, "folder": str(exported.folder)}  # fmt: skip


def _rti_line(turn) -> str:
    """The real-time MPC's figures against issue 21's: the final heading, the straights,
    the torque limit, the C export."""
    m, sh = turn.metrics(), straight_headings(turn)
    st = turn.stats["rti"]
    bound = turn.controller._tau_bound  # tau_max (mpc_tau_max_factor A) or the safety bound
    line = (
        f"Real-time MPC (one QP per sample, {st['steps']} samples on the foil, feedback median "
        f"{st['feedback_time_median_ms']:.3g} ms, {st['failed_qps']} failed QPs): foil "
        f"{m['foil_minus_target_heading_deg']:+.3f} deg from the target at the end; mean "
        f"heading on the straights {sh['before_mean_deg']:+.3f} deg before the turn (largest "
        f"period mean {sh['before_max_abs_deg']:.3f} deg), "
        f"{sh['after_mean_minus_target_deg']:+.3f} deg from the target after it (largest "
        f"{sh['after_max_abs_deg']:.3f} deg); peak torque {st['peak_abs_tau']:.4g} of the "
        f"limit {bound:.4g} N m."
    )
    c = turn.stats.get("c_export")
    if c:
        line += (
            f" The exported C controller through ctypes, on the foil run's measured states: "
            f"largest torque difference {c['max_abs_torque_difference']:.3g} N m over "
            f"{c['steps']} samples (same QP outcomes: {c['same_qp_outcomes']})."
        )
    return line + "\n"


class FoilPipelineRunner(Runner):
    """Kind ``foil_pipeline``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("forcing",)
    PAPER_KEYS: ClassVar[dict[str, str]] = dict.fromkeys(
        ("speed_difference_percent", "heading_difference_deg", "v_ref_bl"), "finite"
    )

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return run(problem, out_dir, quick=quick, progress=progress, resume=resume)
