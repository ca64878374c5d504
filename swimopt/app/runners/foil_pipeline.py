"""Kind ``foil_pipeline``: foil -> surrogate sleigh -> controller -> foil (paper, Sects. 5-6,
Figs. 12-13).

1. The free foil (the ``[swimmer]`` table, as in kind ``foil``) from rest under
   ``[forcing]``; its limit cycle is fitted and the surrogate sleigh identified by (39)
   (:func:`swimopt.pipeline.identify_foil`, the ``[identify]`` table); the sleigh is simulated
   under the same torque and compared (Fig. 12a-c).
2. The foil's steering response (:mod:`swimopt.steering`, the ``[steering]`` table): a short
   foil run at the turn's amplitude with a torque offset ``offset`` from ``t_on`` to
   ``t_final``; its mean turning rate per unit offset against the surrogate's (the
   same experiment on the surrogate, and the averaged model's closed form).
3. The turn (:func:`swimopt.pipeline.turn_foil`, the ``[turn]`` table): swim at ``v_ref_bl``
   body lengths per second at heading 0, then turn by ``turn_deg`` at ``t_turn`` (the paper:
   50 s of 70 s). The cases of :func:`swimopt.pipeline.pipeline_turns`: the integral heading
   law with ``K_I`` designed on the surrogate (the paper's method as printed) and with ``K_I``
   designed on the foil's identified steering response, both applied to sleigh and foil
   (Fig. 13); with ``mpc = true`` (full runs) also the MPC alternative, with ``rti = true``
   (quick and full runs) the real-time iteration MPC under the same torque limit, and with
   ``rti_c = true`` its C export (``export_controller``, built with ``cc``) driven through
   ctypes with the foil run's measured states: the torques of the same run from the C
   controller.

The ``[foil_pipeline]`` table is :class:`swimopt.pipeline.FoilPipelineSettings`. Quick run: the
identification over at most 14 periods, the steering experiment from at most 8 s for at most
8 s, the turn at most at 10 s with the same time after it (the paper's 20 s, 40 s earlier),
no NMPC.

Checkpoints of the foil runs go to ``out_dir/checkpoints*``; ``--resume`` continues them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ...pipeline import FoilPipelineSettings, FoilTurnSettings, IdentifyFoilSettings
from ...steering import SteeringSettings
from ...torque import CosineTorque
from ..io import write_json
from ..plotting import save_figure
from .base import Comparison, ProblemLike, Runner, RunOutput, pyplot, run_folder
from .foil import SWIMMER_TABLES, checkpoint_store

KIND = "foil_pipeline"
#: The quick run at most: identification periods, steering onset and response (s), turn time (s).
QUICK_PERIODS, QUICK_STEERING_T_ON, QUICK_STEERING_RESPONSE, QUICK_T_TURN = 14, 8.0, 8.0, 10.0
#: the steering experiment of a file without a ``[steering]`` table (the shipped file's)
DEFAULT_STEERING = SteeringSettings(
    offset=0.5, t_on=12.0, t_final=24.0, slow_mode=True, steps_per_period=32, checkpoint_every=5.0
)


def _tables(problem: ProblemLike) -> tuple[IdentifyFoilSettings, FoilTurnSettings]:
    """The identification's and the turn's settings (their defaults without the tables)."""
    ident = problem.tables.get("identify") or IdentifyFoilSettings()
    turn = problem.tables.get("turn") or FoilTurnSettings()
    return ident, turn


def _steering(
    sw: Any,
    ident: Any,
    slip: Any,
    *,
    A_turn: float,
    settings: SteeringSettings,
    out_dir: Path,
    quick: bool,
    resume: bool,
    progress: bool,
) -> dict[str, Any]:
    """The foil's steering response at the turn's amplitude, and the surrogate's."""
    from ...steering import identify_steering

    torque = CosineTorque(A=A_turn, Omega=ident.Omega)
    store = checkpoint_store(out_dir, "checkpoints_steering", quick=quick)
    foil = identify_steering(sw, torque, settings, store=store, resume=resume, progress=progress)
    sleigh = identify_steering(ident.params, torque, settings.for_sleigh(), slip=slip)
    foil.save(out_dir / "steering", "steering_foil")
    sleigh.save(out_dir / "steering", "steering_surrogate")
    return {"foil": foil, "surrogate": sleigh}


def _run(
    problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
) -> RunOutput:
    """The pipeline of ``problem`` (its quick transform already applied) into ``out_dir``."""
    pyplot()  # the Agg backend before the library's plots import pyplot

    from ...pipeline import identify_foil, pipeline_turns, tracking_limit_cycle
    from ...steering import averaged_steering_gain
    from .foil import swimmer_of

    s: FoilPipelineSettings = problem.settings
    si, st = _tables(problem)
    out_dir = run_folder(problem, out_dir, needs=("forcing",))
    torque = problem.forcing
    assert isinstance(torque, CosineTorque)  # NEEDS forcing: load_problem checked A
    A, Omega = torque.A, torque.Omega
    sw = swimmer_of(problem)
    store = checkpoint_store(out_dir, "checkpoints_identify", quick=quick)
    ident = identify_foil(sw, torque, si, store=store, resume=resume, progress=progress)
    ident.save(out_dir / "identification")
    figures = {}
    fig = ident.plot()
    figures["fig12_identification"] = out_dir / "fig12_identification.png"
    save_figure(fig, figures["fig12_identification"], dpi=120, tight=False)

    L = sw.chord
    v_ref = s.v_ref_bl * L
    slip_ref = A if si.slip_model == "trailing_edge" else None
    lc, slip_turn, _ = tracking_limit_cycle(
        ident.params, v_ref, Omega, slip=ident.fit.slip, slip_reference_A=slip_ref
    )
    assert lc.torque is not None  # amplitude_for_speed's cycle, with its torque
    steer = _steering(
        sw,
        ident,
        slip_turn,
        A_turn=float(lc.torque.A),
        settings=problem.tables.get("steering") or DEFAULT_STEERING,
        out_dir=out_dir,
        quick=quick,
        resume=resume,
        progress=progress,
    )
    fig = steer["foil"].plot(label="foil")
    steer["surrogate"].plot(ax=fig.axes[0], label="surrogate")
    figures["steering_response"] = out_dir / "steering_response.png"
    save_figure(fig, figures["steering_response"], dpi=120, tight=False)
    g_closed = averaged_steering_gain(lc)

    turns = _turns(
        problem,
        sw,
        ident,
        pipeline_turns(st, s, A=A),
        steering=steer["foil"],
        v_ref=v_ref,
        out_dir=out_dir,
        figures=figures,
        quick=quick,
        resume=resume,
        progress=progress,
    )
    if s.rti_c:
        turns["rti"].stats["c_export"] = c_export_check(turns["rti"], out_dir / "rti_c")

    steering_summary = {
        "foil": steer["foil"].to_dict(),
        "surrogate_same_experiment": steer["surrogate"].to_dict(),
        "surrogate_averaged_model_gain": g_closed,
        "ratio_foil_to_surrogate_experiment": steer["foil"].gain / steer["surrogate"].gain,
        "ratio_foil_to_surrogate_averaged_model": steer["foil"].gain / g_closed,
    }
    summary = {
        "quick": quick,
        "identification": ident.to_dict(),
        "steering": steering_summary,
        "turns": {m: t.to_dict() for m, t in turns.items()},
    }
    write_json(out_dir / "summary_pipeline.json", summary)
    return RunOutput(
        summary=summary,
        figures=figures,
        comparisons=_comparisons(ident, turns, L=L, v_ref_bl=s.v_ref_bl, t_final=st.t_final),
        markdown=_markdown(ident, steering_summary, turns, L=L, quick=quick, turn=st),
    )


def _turns(
    problem: ProblemLike,
    sw: Any,
    ident: Any,
    cases: Mapping[str, FoilTurnSettings],
    *,
    steering: Any,
    v_ref: float,
    out_dir: Path,
    figures: dict[str, Path],
    quick: bool,
    resume: bool,
    progress: bool,
) -> dict[str, Any]:
    """Each case of the turn, on sleigh and foil (Fig. 13), by label; their figures join
    ``figures``."""
    from ...pipeline import turn_foil

    A = problem.forcing.A  # type: ignore[union-attr]  # run() checked the CosineTorque
    slip_ref = A if ident.stats["slip_model"] == "trailing_edge" else None
    turns = {}
    for key, case in cases.items():
        turn = turn_foil(
            sw,
            ident.params,
            v_ref,
            case,
            Omega=ident.Omega,
            slip=ident.fit.slip,
            slip_reference_A=slip_ref,
            steering=steering if case.gain != "surrogate" else None,
            store=checkpoint_store(out_dir, f"checkpoints_turn_{key}", quick=quick),
            resume=resume,
            progress=progress,
        )
        turn.save(out_dir / "turn")
        fig = turn.plot()
        figures[f"fig13_turn_{key}"] = out_dir / f"fig13_turn_{key}.png"
        save_figure(fig, figures[f"fig13_turn_{key}"], dpi=120, tight=False)
        turns[key] = turn
    return turns


_LABELS = {
    "integral_surrogate": "integral law, K_I on the surrogate (as printed)",
    "integral_steering": "integral law, K_I on the foil's steering response",
    "integral_robust": "integral law, one K_I for foil and sleigh (minimax settling)",
    "mpc": "MPC",
    "rti": "real-time MPC (RTI)",
}


def _comparisons(
    ident: Any, turns: Mapping[str, Any], *, L: float, v_ref_bl: float, t_final: float
) -> list[Comparison]:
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
        name = {
            "integral_surrogate": "",
            "integral_steering": " (steering K_I)",
            "integral_robust": " (robust K_I)",
            "mpc": " (MPC)",
            "rti": " (RTI)",
        }[key]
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


def _robust_line(turns: Mapping[str, Any]) -> str:
    """The robust design's choice and its predicted settling times, or nothing."""
    robust = turns.get("integral_robust")
    if robust is None:
        return ""
    dz = robust.stats["design"]
    times = ", ".join(
        f"{n} {'not within' if v is None else f'{v:.1f} s'}"
        for n, v in dz["settling_times"].items()
    )
    return (
        f"Robust K_I = {dz['K_I']:.4g}: the shortest worst-case predicted settling into "
        f"{dz['band_deg']:g} deg within {dz['horizon']:g} s after the turn ({times}).\n\n"
    )


def _markdown(
    ident: Any,
    st: Mapping[str, Any],
    turns: Mapping[str, Any],
    *,
    L: float,
    quick: bool,
    turn: FoilTurnSettings,
) -> str:
    t_turn, t_final = turn.t_turn, turn.t_final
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
        + f"Turn by {turn.turn_deg:g} deg at t = {t_turn:g} s, state at t = {t_final:g} s:\n\n"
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


def straight_headings(turn: Any, *, settle: float = 0.5) -> dict[str, float]:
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


def c_export_check(turn: Any, folder: Path) -> dict[str, Any]:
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
    lib.swimopt_rti_step.argtypes = [
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.POINTER(ctypes.c_double),
        ctypes.POINTER(ctypes.c_double),
    ]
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
    return {
        "steps": int(diff.size),
        "max_abs_torque_difference": float(diff.max()),
        "same_qp_outcomes": status == [0 if ok else 1 for ok in st.success],
        "build_seconds": build_s,
        "folder": str(exported.folder),
    }


def _rti_line(turn: Any) -> str:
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
    Settings = FoilPipelineSettings
    TABLES: ClassVar[Mapping[str, type[Any]]] = {
        **SWIMMER_TABLES,
        "identify": IdentifyFoilSettings,
        "steering": SteeringSettings,
        "turn": FoilTurnSettings,
    }
    NEEDS = ("forcing",)
    PAPER_KEYS: ClassVar[dict[str, str]] = dict.fromkeys(
        ("speed_difference_percent", "heading_difference_deg", "v_ref_bl"), "finite"
    )

    def quick(self, settings: FoilPipelineSettings) -> FoilPipelineSettings:
        """The ``--quick`` run: no NMPC (it is slow)."""
        return dataclasses.replace(settings, mpc=False)

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The quick identification (at most :data:`QUICK_PERIODS` periods), steering
        experiment (from at most :data:`QUICK_STEERING_T_ON` for at most
        :data:`QUICK_STEERING_RESPONSE` seconds) and turn (at most at :data:`QUICK_T_TURN`, the
        same time after it)."""
        ident = tables.get("identify") or IdentifyFoilSettings()
        steer = tables.get("steering") or DEFAULT_STEERING
        turn = tables.get("turn") or FoilTurnSettings()
        t_turn = min(turn.t_turn, QUICK_T_TURN)
        t_on = min(steer.t_on, QUICK_STEERING_T_ON)
        response = min(steer.t_final - steer.t_on, QUICK_STEERING_RESPONSE)
        return {
            **tables,
            "steering": dataclasses.replace(steer, t_on=t_on, t_final=t_on + response),
            "identify": dataclasses.replace(ident, periods=min(ident.periods, QUICK_PERIODS)),
            "turn": dataclasses.replace(
                turn, t_turn=t_turn, t_final=t_turn + (turn.t_final - turn.t_turn)
            ),
        }

    def execute(
        self, problem: ProblemLike, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress, resume=resume)


settings_from_table = FoilPipelineRunner.settings_from_table
#: ``run(problem, out_dir, *, quick=False, progress=True, resume=False)``: the quick variant applied
run = FoilPipelineRunner().run
