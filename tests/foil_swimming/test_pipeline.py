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


def test_runner_settings_validation():
    s = foil_runner.settings_from_table({"n_panels": 48, "periods": 20}, "x.toml")
    assert s.n_panels == 48 and s.periods == 20
    with pytest.raises(ProblemFileError, match=r"foil\.colour"):
        foil_runner.settings_from_table({"colour": 1}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil\.n_panels"):
        foil_runner.settings_from_table({"n_panels": 4}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil\.quick_periods"):
        foil_runner.settings_from_table({"quick_periods": 3}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil_pipeline\.samples_per_period"):
        pipe_runner.settings_from_table({"samples_per_period": 5}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil_pipeline\.slip"):
        pipe_runner.settings_from_table({"slip": "maybe"}, "x.toml")
    with pytest.raises(ProblemFileError, match=r"foil_pipeline\.quick_t_turn"):
        pipe_runner.settings_from_table({"quick_t_turn": 30.0}, "x.toml")


def test_problem_files_load():
    from swimopt.app.problems import load_problem

    root = Path(__file__).resolve().parents[2] / "problems"
    p = load_problem(root / "foil_swimmer.toml")
    assert p.kind == "foil" and p.reproduce and p.forcing.Omega == pytest.approx(OMEGA)
    q = load_problem(root / "foil_pipeline.toml")
    assert q.kind == "foil_pipeline" and q.reproduce
    assert q.settings.t_final == 70.0 and q.settings.v_ref_bl == 0.385


@pytest.mark.slow
def test_foil_runner_quick_with_resume(tmp_path):
    """The kind's run on a small swimmer; then --resume continues from its checkpoint."""
    from dataclasses import replace

    from swimopt.app.problems import load_problem

    root = Path(__file__).resolve().parents[2] / "problems"
    p = load_problem(root / "foil_swimmer.toml")
    p = replace(p, settings=replace(p.settings, n_panels=32, quick_periods=8, checkpoint_every=2.0))
    out = foil_runner.run(p, tmp_path, quick=True, progress=False)
    for f in out.figures.values():
        assert Path(f).is_file()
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
    p = replace(p, settings=replace(
        p.settings, n_panels=24, quick_periods=8, steps_per_period=16, samples_per_period=8,
        quick_steering_t_on=5.0, quick_steering_t_final=9.0, quick_t_turn=4.0,
        quick_t_final=7.0, checkpoint_every=2.0, steering_gain="steering",
        steering_slow_mode=False))  # fmt: skip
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
