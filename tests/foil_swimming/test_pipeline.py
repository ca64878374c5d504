"""The foil's limit cycle, the identified surrogate against the foil, the runners' settings.

The references: the foil's own period-to-period repeatability and spectrum (figure-8
features), and the surrogate sleigh's *independent* simulation from rest (CVODES) against the
foil's simulated mean speed (18).
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from swimopt.app.runners import foil as foil_runner
from swimopt.app.runners import foil_pipeline as pipe_runner
from swimopt.controllers import OpenLoop
from swimopt.errors import InvalidParameterError, ProblemFileError
from swimopt.foil.analysis import figure_eight_checks
from swimopt.foil.free_swimming import default_swimmer, simulate_free
from swimopt.torque import CosineTorque

OMEGA = 2 * math.pi
A = 8.1
TORQUE = CosineTorque(A=A, Omega=OMEGA)


@pytest.fixture(scope="module")
def lc_run():
    return simulate_free(
        default_swimmer(n_panels=48), OpenLoop(A=A, Omega=OMEGA), 16.0, steps_per_period=32
    )


@pytest.mark.slow
def test_from_rest_to_a_figure_eight_limit_cycle(lc_run):
    ch = figure_eight_checks(lc_run)
    assert ch["omega_dominant_harmonic"] == 1
    assert ch["omega_mean_over_amplitude"] < 0.02
    assert ch["u_x_dominant_harmonic"] == 2
    assert ch["u_x_mean_m_s"] > 0.05
    assert ch["orbit_repeatability"] < 0.01
    # the mean speed has settled: last two periods within 0.5%
    v = lc_run.period_averages().mean_speed
    assert abs(v[-1] / v[-2] - 1) < 5e-3


@pytest.mark.slow
def test_identified_surrogate_swims_at_the_foils_mean_speed(lc_run):
    from swimopt.pipeline import identify_foil

    ident = identify_foil(
        default_swimmer(n_panels=48), TORQUE, periods=16, run=lc_run, sleigh_periods=300
    )
    assert ident.fit.status == "optimal"
    assert abs(ident.speed_error) < 5e-3
    # the knife edge is the trailing edge: b is of the order of its distance to the centroid
    d_te = abs(default_swimmer(n_panels=48).body.trailing_edge)
    assert 0.5 * d_te < ident.fit.b < 1.5 * d_te
    d = ident.to_dict()
    assert d["foil_mean_speed_bl_per_s"] == pytest.approx(ident.foil_mean_speed / 0.36)


def test_identify_foil_bad_arguments():
    from swimopt.pipeline import identify_foil

    sw = default_swimmer(n_panels=24)
    lc_run = simulate_free(sw, OpenLoop(A=A, Omega=OMEGA), 0.5, steps_per_period=16)
    with pytest.raises(InvalidParameterError) as exc:
        identify_foil(sw, TORQUE, run=lc_run, slip_model="te")
    assert exc.value.name == "slip_model"
    with pytest.raises(InvalidParameterError) as exc:
        identify_foil(sw, TORQUE, run=lc_run, weights="ones")
    assert exc.value.name == "weights"
    with pytest.raises(InvalidParameterError) as exc:
        identify_foil(sw, TORQUE, run="a run")
    assert exc.value.name == "run"
    with pytest.raises(InvalidParameterError) as exc:
        identify_foil(sw, TORQUE, periods=3, fit_periods=4)
    assert exc.value.name == "periods"
    with pytest.raises(InvalidParameterError) as exc:
        identify_foil(sw, A, run=lc_run)  # the forcing is a CosineTorque
    assert exc.value.name == "torque"


def test_failed_identification_raises_convergence_error(monkeypatch):
    """(39) without an identifiable surrogate is a failed solve, not a bad argument."""
    import swimopt.identify as identify
    from swimopt.errors import ConvergenceError
    from swimopt.pipeline import identify_foil

    sw = default_swimmer(n_panels=24)
    lc_run = simulate_free(sw, OpenLoop(A=A, Omega=OMEGA), 0.5, steps_per_period=16)
    monkeypatch.setattr(identify, "fit_limit_cycle", lambda *a, **k: SimpleNamespace())
    monkeypatch.setattr(
        identify,
        "identify_surrogate",
        lambda *a, **k: SimpleNamespace(params=None, status="degenerate"),
    )
    with pytest.raises(ConvergenceError) as exc:
        identify_foil(sw, TORQUE, run=lc_run)
    assert exc.value.status == "degenerate"


def test_turn_foil_bad_arguments():
    from swimopt.pipeline import turn_foil

    sw = default_swimmer(n_panels=48)
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(sw, "sleigh", 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0)
    assert exc.value.name == "surrogate"
    from swimopt.sleigh import SleighParams

    p = SleighParams(m=30.0, b=0.25, c=20.0, I=0.1)
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=3.0, t_final=2.0)
    assert exc.value.name == "t_turn"
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, gain="foil")
    assert exc.value.name == "gain"
    with pytest.raises(InvalidParameterError) as exc:  # the steering gain needs a response
        turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, gain="steering")
    assert exc.value.name == "steering"
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, gain="steering",
                  method="mpc")  # fmt: skip
    assert exc.value.name == "gain"
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, steering="r")
    assert exc.value.name == "steering"
    fake = SimpleNamespace()  # not a SteeringResponse
    with pytest.raises(InvalidParameterError) as exc:
        turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, gain="steering",
                  steering=fake)  # fmt: skip
    assert exc.value.name == "steering"


def test_turn_settings_validation_and_shorthand():
    """FoilTurnSettings names the field of a bad value; turn_foil's keywords that are not its
    fields join design_options (the old **design_options), the same settings as written
    out; identify_foil's shorthand is its settings object."""
    from swimopt.pipeline import FoilTurnSettings, IdentifyFoilSettings, turn_foil

    for kwargs, name in (
        ({"t_turn": 3.0, "t_final": 2.0}, "t_turn"),
        ({"method": "nlp"}, "method"),
        ({"samples_per_period": 5}, "samples_per_period"),  # not a divisor of 32
        ({"criterion": "fast"}, "criterion"),
        ({"phase_margin": 10.0}, "phase_margin"),
        ({"tau_max": 0.0}, "tau_max"),
        ({"steps_per_period": 4}, "steps_per_period"),  # FreeSwimSettings' own check
    ):
        with pytest.raises(InvalidParameterError) as exc:
            FoilTurnSettings(**kwargs)
        assert exc.value.name == name, kwargs
    s = FoilTurnSettings(tau_max=2.0, design_options={"compiled": True})
    assert s.design_keywords() == {"tau_max": 2.0, "compiled": True}
    assert FoilTurnSettings(method="mpc").samples == 8 and FoilTurnSettings().samples == 16
    sw = default_swimmer(n_panels=24)
    from swimopt.sleigh import SleighParams

    p = SleighParams(m=30.0, b=0.25, c=20.0, I=0.1)
    seen = []

    def capture(settings, steering):
        seen.append(settings)
        raise KeyboardInterrupt  # stop before any computation

    import swimopt.pipeline as pipeline

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "_check_turn_gain", capture)
        with pytest.raises(KeyboardInterrupt):
            turn_foil(sw, p, 0.1, Omega=OMEGA, t_turn=1.0, t_final=2.0, method="rti",
                      tau_max=2.0, compiled=True)  # fmt: skip
        with pytest.raises(KeyboardInterrupt):
            base = FoilTurnSettings(t_turn=1.0, t_final=2.0, design_options={"compiled": True})
            turn_foil(sw, p, 0.1, base, Omega=OMEGA, method="rti", tau_max=2.0)
    written = FoilTurnSettings(t_turn=1.0, t_final=2.0, method="rti", tau_max=2.0,
                               design_options={"compiled": True})  # fmt: skip
    assert seen == [written, written]
    assert IdentifyFoilSettings(slip_model="none").surrogate_periods == 200
    with pytest.raises(TypeError, match="sleigh_periods"):
        from swimopt.pipeline import identify_foil

        identify_foil(sw, TORQUE, sleigh_period=3)


def test_tracking_settings():
    """TrackingSettings bound the fixed-point iteration on A (a slip identified at 8 N m
    but a target speed that needs about 5.7 N m: one iteration cannot be a fixed point)."""
    from swimopt.errors import ConvergenceError
    from swimopt.pipeline import TrackingSettings, tracking_limit_cycle
    from swimopt.sleigh import SleighParams, Slip

    for kwargs, name in (({"max_iterations": 0}, "max_iterations"), ({"rtol": 0.0}, "rtol")):
        with pytest.raises(InvalidParameterError) as exc:
            TrackingSettings(**kwargs)
        assert exc.value.name == name
    p = SleighParams(m=30.0, b=0.1, c=20.0, I=0.5)
    with pytest.raises(ConvergenceError, match="after 1 iterations"):
        tracking_limit_cycle(
            p, 0.1, OMEGA, slip=Slip(A_y=0.02, B_y=0.01), slip_reference_A=8.0, max_iterations=1
        )


def test_runner_settings_validation(tmp_path):
    """The kinds' tables map onto the library's settings by field name (``foil``:
    FoilRunSettings; ``foil_pipeline``: FoilPipelineSettings and the [swimmer], [identify] and
    [turn] tables); bad keys and values name ``table.key``."""
    from swimopt.app.problems import load_problem
    from swimopt.foil.free_swimming import FoilRunSettings, JoukowskiSwimmer
    from swimopt.pipeline import FoilPipelineSettings

    s = foil_runner.settings_from_table({"periods": 20, "steps_per_period": 16}, "x.toml")
    assert s == FoilRunSettings(periods=20, steps_per_period=16)
    assert foil_runner.FoilRunner.Settings is FoilRunSettings
    assert pipe_runner.FoilPipelineRunner.Settings is FoilPipelineSettings
    with pytest.raises(ProblemFileError, match=r"foil\.colour"):
        foil_runner.settings_from_table({"colour": 1}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil\.periods"):  # < fit_periods + 2
        foil_runner.settings_from_table({"periods": 5}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil\.quick_periods"):  # a transform now
        foil_runner.settings_from_table({"quick_periods": 3}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil_pipeline\.rti_c"):
        pipe_runner.settings_from_table({"rti_c": True}, "x.toml")
    root = Path(__file__).resolve().parents[2] / "problems"
    text = (root / "foil_pipeline.toml").read_text()
    for old, new, key in (
        ("samples_per_period = 16", "samples_per_period = 5", r"turn\.samples_per_period"),
        ('slip_model = "trailing_edge"', 'slip_model = "te"', r"identify\.slip_model"),
        ("n_panels = 64", "n_panels = 4", r"swimmer\.n_panels"),
        ("t_turn = 50.0", "quick_t_turn = 10.0", r"turn\.quick_t_turn"),
    ):
        path = tmp_path / "p.toml"
        path.write_text(text.replace(old, new))
        with pytest.raises(ProblemFileError, match=key):
            load_problem(path)
    spec = load_problem(root / "foil_swimmer.toml").tables["swimmer"]
    assert spec == JoukowskiSwimmer()  # the file writes the default robot's numbers
    sw = spec.build()
    assert sw.mass == pytest.approx(1000.0 * sw.body.area) and sw.core_radius == 0.05 * 0.36


def test_problem_files_load():
    from swimopt.app.problems import load_problem

    root = Path(__file__).resolve().parents[2] / "problems"
    p = load_problem(root / "foil_swimmer.toml")
    assert p.kind == "foil" and p.reproduce and p.forcing.Omega == pytest.approx(OMEGA)
    q = load_problem(root / "foil_pipeline.toml")
    assert q.kind == "foil_pipeline" and q.reproduce
    assert q.tables["turn"].t_final == 70.0 and q.settings.v_ref_bl == 0.385


def test_quick_runs_are_settings_transforms():
    """--quick is each kind's settings transform, the printed quick timeline of the files:
    foil 14 periods; foil_identify 8 periods, 2 fitted, 32 panels; foil_pipeline the
    identification over 14 periods, steering from 8 s to 16 s, the turn at 10 s of 30 s."""
    from swimopt.app.problems import load_problem

    root = Path(__file__).resolve().parents[2] / "problems"
    p = load_problem(root / "foil_swimmer.toml")
    assert p.runner.quick(p.settings).periods == 14
    q = load_problem(root / "foil_identify.toml")
    qs, qt = q.runner.quick(q.settings), q.runner.quick_tables(q.tables)
    assert (qs.periods, qs.fit_periods, qt["swimmer"].n_panels) == (8, 2, 32)
    r = load_problem(root / "foil_pipeline.toml")
    rs, rt = r.runner.quick(r.settings), r.runner.quick_tables(r.tables)
    assert (rt["steering"].t_on, rt["steering"].t_final, rs.mpc) == (8.0, 16.0, False)
    assert r.tables["steering"].offset == 0.5 and r.tables["steering"].slow_mode
    assert rt["identify"].periods == 14
    assert (rt["turn"].t_turn, rt["turn"].t_final) == (10.0, 30.0)
    assert r.settings.mpc and r.tables["identify"].periods == 30  # the full run's


def test_pipeline_turn_cases():
    """The cases of the turn: the surrogate's K_I with the [turn] criterion, the robust K_I
    with its own (none given), the MPCs under mpc_tau_max_factor * A, the NMPC at 8 samples."""
    from swimopt.pipeline import FoilPipelineSettings, FoilTurnSettings, pipeline_turns

    turn = FoilTurnSettings(samples_per_period=16, criterion="phase_margin", phase_margin=45.0)
    cases = pipeline_turns(turn, FoilPipelineSettings(mpc=True, rti=True), A=8.0)
    assert list(cases) == ["integral_surrogate", "integral_robust", "mpc", "rti"]
    assert cases["integral_surrogate"].design_keywords() == {
        "criterion": "phase_margin",
        "phase_margin": 45.0,
    }
    assert cases["integral_robust"].design_keywords() == {}
    assert cases["mpc"].design_keywords() == {"tau_max": 10.0} and cases["mpc"].samples == 8
    assert cases["rti"].samples == 16 and cases["rti"].method == "rti"
    steer = pipeline_turns(turn, FoilPipelineSettings(steering_gain="steering"), A=8.0)
    assert steer["integral_steering"].design_keywords() == {
        "criterion": "settling",
        "phase_margin": 60.0,
    }


@pytest.mark.slow
def test_foil_runner_quick_with_resume(tmp_path):
    """The kind's run on a small swimmer; then --resume continues from its checkpoint."""
    from dataclasses import replace

    from swimopt.app.problems import load_problem

    root = Path(__file__).resolve().parents[2] / "problems"
    p = load_problem(root / "foil_swimmer.toml")
    swimmer = replace(p.tables["swimmer"], n_panels=32)
    p = replace(
        p,
        settings=replace(p.settings, periods=8, checkpoint_every=2.0),
        tables={"swimmer": swimmer},
    )
    out = foil_runner.run(p, tmp_path, quick=True, progress=False)
    for f in out.figures.values():
        assert Path(f).is_file()
    assert (tmp_path / "checkpoints_quick" / "free_swim_checkpoint.npz").is_file()
    assert {c.quantity: c.swimopt for c in out.comparisons}[
        "Fig. 12b: dominant harmonic of u_x / Omega"
    ] == 2.0
    again = foil_runner.run(p, tmp_path, quick=True, progress=False, resume=True)
    assert again.summary["coupling"]["resumed_from_step"] == 8 * 32
    assert again.summary["mean_speed_m_s"] == out.summary["mean_speed_m_s"]
    np.testing.assert_allclose(
        again.summary["fit"]["u_c"], out.summary["fit"]["u_c"], rtol=0, atol=0
    )


@pytest.mark.slow
def test_foil_pipeline_runner_reports_both_gains(tmp_path):
    """The kind's quick run on a small swimmer and a short timeline: the steering response,
    both designs of K_I, their rows in the report (the acceptance figures are the full run's,
    test_steering_timeline.py)."""
    from dataclasses import replace

    from swimopt.app.problems import load_problem

    root = Path(__file__).resolve().parents[2] / "problems"
    p = load_problem(root / "foil_pipeline.toml")
    t = p.tables
    tables = {
        "swimmer": replace(t["swimmer"], n_panels=24),
        "identify": replace(t["identify"], periods=8, steps_per_period=16, checkpoint_every=2.0),
        "steering": replace(
            t["steering"], t_on=5.0, t_final=9.0, slow_mode=False, steps_per_period=16
        ),
        "turn": replace(
            t["turn"], steps_per_period=16, samples_per_period=8, t_turn=4.0, t_final=7.0
        ),
    }
    settings = replace(p.settings, steering_gain="steering")
    p = replace(p, settings=settings, tables=tables)
    # (the default steering_gain = "robust" needs a horizon the plants can settle in:
    # test_steering_timeline.py runs it on the paper's timeline)
    out = pipe_runner.run(p, tmp_path, quick=True, progress=False)
    st = out.summary["steering"]
    assert st["foil"]["gain_rad_per_s_per_Nm"] > 0
    assert st["ratio_foil_to_surrogate_experiment"] == pytest.approx(
        st["foil"]["gain_rad_per_s_per_Nm"]
        / st["surrogate_same_experiment"]["gain_rad_per_s_per_Nm"]
    )
    t = out.summary["turns"]
    assert set(t) == {"integral_surrogate", "integral_steering"}
    assert t["integral_steering"]["gain"] == "steering"
    # the steering turn's K_I is designed on the identified response, not the surrogate's
    ks = t["integral_steering"]["stats"]
    assert ks["K_I"] > 0 and ks["K_I"] != t["integral_surrogate"]["stats"]["K_I"]
    assert ks["design"]["damping"] == pytest.approx(1 / st["foil"]["gain_rad_per_s_per_Nm"])
    assert "K_I on the foil's steering response" in out.markdown
    rows = {c.quantity for c in out.comparisons}
    assert "Fig. 13a (steering K_I): final mean heading, foil minus sleigh [deg]" in rows
    for f in out.figures.values():
        assert Path(f).is_file()


@pytest.mark.slow
def test_limit_cycle_sweep_study_quick(monkeypatch, tmp_path):
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "studies" / "foil_limit_cycle_sweep.py"
    spec = importlib.util.spec_from_file_location("foil_limit_cycle_sweep", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(mod, "OUT", tmp_path / "sweep")
    res = mod.main(quick=True)
    assert res["all_have_limit_cycles"]
    assert (tmp_path / "sweep" / "results.json").is_file()


@pytest.mark.slow
def test_turn_designed_on_the_surrogate_steers_the_foil(lc_run):
    """A short turn: the same torque law holds the foil's heading, tracks the target speed
    before the turn, and turns the foil towards the new heading (the full 70 s maneuver, with
    the acceptance figures, is the reproduce --full run and the benchmark)."""
    from swimopt.pipeline import identify_foil, turn_foil

    sw = default_swimmer(n_panels=48)
    ident = identify_foil(sw, TORQUE, periods=16, run=lc_run, sleigh_periods=200)
    v_ref = 0.38 * sw.chord
    turn = turn_foil(
        sw,
        ident.params,
        v_ref,
        Omega=OMEGA,
        slip=ident.fit.slip,
        slip_reference_A=A,
        t_turn=10.0,
        t_final=18.0,
        criterion="phase_margin",
        phase_margin=45.0,
    )
    av = turn.averages()["foil"]
    before = av["t"] <= 10.0 + 1e-9
    # heading held near 0 before the turn (after the start-up), speed near the target
    assert np.max(np.abs(np.degrees(av["heading"][before][4:]))) < 3.0
    assert abs(av["speed"][before][-1] / v_ref - 1) < 0.03
    # after the turn the foil heads towards 90 degrees
    assert np.degrees(av["heading"][-1]) > 45.0
    m = turn.metrics()
    assert m["target_heading_deg"] == pytest.approx(90.0)
    assert turn.stats["K_I"] > 0
