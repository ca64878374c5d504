"""The audit's defects of issue 19 (its paragraphs "Exit codes and hangs", "Generic
exceptions" and "Accepted silently"): each input that hung, ran out of memory, raised a
generic exception or was silently accepted is now a named InvalidParameterError (or a
ProblemFileError through the command line) that names the parameter, the value and the
allowed range, and comes at once (each case here is timed). The sweep exit codes are in
tests/app/test_sweeps.py."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

import swimopt as so
from swimopt import InvalidParameterError, ProblemFileError
from swimopt.app.cli import main
from swimopt.app.problems import load_problem

ROOT = Path(__file__).resolve().parents[2]
P = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = so.CosineTorque(A=1.0, Omega=1.0)
#: seconds a refused input may take, imports included (the hangs ran for minutes)
PROMPT = 10.0


@pytest.fixture(scope="module")
def lc():
    return so.harmonic_balance(P, TORQUE)


@pytest.fixture(scope="module")
def orbit():
    return so.periodic_orbit(P, TORQUE)


@pytest.fixture(scope="module")
def gait():
    from swimopt.optimal import optimize_gait

    return optimize_gait(P, Omega=1.0, tau_max=1.0, intervals=8, compare=False)


def _refused(call, name: str, allowed: str = "", *, error=InvalidParameterError):
    """``call()`` raises ``error`` naming ``name`` (and ``allowed``) within PROMPT s."""
    start = time.perf_counter()
    with pytest.raises(error) as err:
        call()
    took = time.perf_counter() - start
    assert took < PROMPT, f"{name}: took {took:.1f} s"
    if error is InvalidParameterError:
        assert err.value.name == name, (err.value.name, name)
        assert allowed in err.value.allowed, (err.value.allowed, allowed)
    else:
        assert name in str(err.value) and allowed in str(err.value), str(err.value)
    return err.value


# ----------------------------------------------------------------- hangs and memory
def test_integrator_tolerances_are_bounded(gait, orbit):
    from swimopt.optimal import simulate_gait

    _refused(lambda: simulate_gait(gait, rtol=math.nan), "rtol", "finite")  # it hung
    _refused(lambda: simulate_gait(gait, rtol=-1.0), "rtol", "[1e-16, 0.001]")
    _refused(lambda: so.variational_monodromy(orbit, atol=1e-300), "atol", "[1e-16")  # 64 s
    _refused(lambda: so.scipy_variational_monodromy(orbit, rtol=0.0), "rtol", "[1e-16")
    # the bound's own end still works and agrees with the default
    tight = so.variational_monodromy(orbit, atol=1e-16)
    np.testing.assert_allclose(tight.monodromy, so.variational_monodromy(orbit).monodromy,
                               atol=1e-8)  # fmt: skip


def test_steps_per_period_and_sizes_are_bounded():
    from swimopt.sleigh import batch

    _refused(lambda: so.simulate_batch(P, TORQUE, 2, steps_per_period=10**9),
             "steps_per_period", "raise swimopt.sleigh.batch.MAX_STEPS_PER_PERIOD")  # fmt: skip
    _refused(lambda: so.simulate_batch(P, TORQUE, 10**8), "n_periods", "MAX_BATCH_STEPS")
    _refused(lambda: so.simulate_batch([P] * 1000, TORQUE, 20_000), "n_periods",
             "MAX_BATCH_STATES")  # fmt: skip
    _refused(lambda: so.IntegralFeedback(K_I=0.1, samples_per_period=10**9),
             "samples_per_period", "MAX_STEPS_PER_PERIOD")  # fmt: skip
    headings = so.HeadingSchedule.from_degrees([(0.0, 0.0), (20.0, 30.0)])
    args = {"Omega": 1.0, "headings": headings, "t_final": 60.0}
    _refused(lambda: so.turn_robustness(P, 0.2, **args, steps_per_period=10**9, n=2),
             "steps_per_period", "MAX_STEPS_PER_PERIOD")  # fmt: skip
    _refused(lambda: so.turn_robustness(P, 0.2, **args, n=10**12), "n", "MAX_SLEIGHS")
    _refused(lambda: so.draw_sleighs(P, 10**12), "n", "MAX_SLEIGHS")
    # a bound can be raised, and the bounded simulation is the unbounded one
    small = so.simulate_batch(P, TORQUE, 3, steps_per_period=16)
    old = batch.MAX_STEPS_PER_PERIOD
    try:
        batch.MAX_STEPS_PER_PERIOD = 8
        _refused(lambda: so.simulate_batch(P, TORQUE, 3, steps_per_period=16),
                 "steps_per_period", "in [4, 8]")  # fmt: skip
    finally:
        batch.MAX_STEPS_PER_PERIOD = old
    assert small.stats["steps_per_period"] == 16


def test_evaluation_sizes_are_bounded(lc, gait):
    from swimopt.foil import naca4
    from swimopt.optimal import simulate_gait

    _refused(lambda: naca4("0012", n_panels=10**8), "n_panels", "MAX_PANELS")
    _refused(lambda: simulate_gait(gait, periods=10**9), "periods", "MAX_REPLAY_PERIODS")
    _refused(lambda: lc.ode_residual(n=10**12), "n", "MAX_EVALUATION_POINTS")


def test_slip_is_bounded_in_the_library_and_the_problem_file(tmp_path, capsys):
    _refused(lambda: so.Slip(B_y=30000.0), "B_y", "raise swimopt.sleigh.params.MAX_SLIP")
    text = (ROOT / "problems/fig2_affine.toml").read_text().replace("B_y = 0.03", "B_y = 30000.0")
    path = tmp_path / "fig2_affine.toml"
    path.write_text(text)
    start = time.perf_counter()
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2  # it ran > 200 s
    assert time.perf_counter() - start < 10
    assert "slip.B_y" in capsys.readouterr().err


def test_deeply_nested_problem_file_is_a_problem_file_error(tmp_path):
    for depth, opener, closer in ((5000, "[", "]"), (5000, "{a=", "}"), (30, "[", "]")):
        path = tmp_path / "deep.toml"
        inner = "1" if opener == "{a=" else ""
        path.write_text(f'name = "d"\nkind = "limit_cycle"\nx = {opener * depth}{inner}'
                        f"{closer * depth}\n")  # fmt: skip
        _refused(lambda p=path: load_problem(p), "deep.toml", "nested deeper than 20",
                 error=ProblemFileError)  # fmt: skip


def test_paper_values_are_checked(tmp_path, capsys):
    src = (ROOT / "problems/identify_paper_example.toml").read_text()
    path = tmp_path / "ipe.toml"
    path.write_text(src.replace("alpha = 0.4450", "alpha = 0"))
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--quick"]) == 2  # was 1
    assert "paper.alpha" in capsys.readouterr().err
    path.write_text(src.replace("u_c = 0.434879", "u_c = 0.434879\nU_c = 1.0"))
    _refused(lambda: load_problem(path), "paper.U_c", "u_c", error=ProblemFileError)


# ------------------------------------------------------------ generic exceptions
def test_arrays_and_times(lc, orbit, gait):
    from swimopt.optimal import simulate_gait

    _refused(lambda: simulate_gait(gait, x0=[]), "x0", "5 numbers")  # IndexError
    _refused(lambda: lc.ode_residual(n="3"), "n", "integer")  # TypeError
    _refused(lambda: lc.ode_residual(n=0), "n", "in [8")  # NaN
    _refused(lambda: orbit.state(math.nan), "t", "finite")  # IndexError
    _refused(lambda: lc.u_x(math.nan), "t", "finite")  # NaN
    _refused(lambda: lc.u_x(9e307), "t", "MAX_TIME")  # NaN (found by the property suite)
    _refused(lambda: gait.state([0.0, math.inf]), "t", "finite")
    _refused(lambda: so.bifurcation_flags("abc", np.ones(1, bool)), "mu", "numbers")
    _refused(lambda: so.floquet_multipliers([]), "monodromy", "")  # LinAlgError
    _refused(lambda: so.floquet_multipliers(np.ones((2, 3))), "monodromy", "square")
    # a valid call still answers: the multipliers of diag(2, 0.5)
    np.testing.assert_allclose(so.floquet_multipliers(np.diag([0.5, 2.0])), [2.0, 0.5])
    np.testing.assert_allclose(lc.u_x(0.0), lc.u_x(np.array([0.0])))


@pytest.mark.parametrize(
    "make",
    [
        lambda: so.IntegralFeedback(K_I=[0.1 + 1e-3j]),
        lambda: so.simulate_batch(P, TORQUE, 2, x0=np.zeros(5) + 0.1j),
        lambda: so.fit_limit_cycle(np.arange(10.0), np.ones(10) * 1j, np.ones(10), 1.0),
        lambda: so.floquet_multipliers(np.eye(2) * (1 + 1j)),
        lambda: so.simulate(P, TORQUE, 1.0, x0=[0.1j, 0, 0, 0, 0]),
    ],
)
def test_complex_arrays_are_refused(make):
    with pytest.raises(InvalidParameterError, match="real"):
        make()


def test_foil_inputs():
    from swimopt.foil import PanelSolver, Steady, foil_from_coordinates, naca4, simulate_prescribed

    foil = naca4("0012", n_panels=40)
    _refused(lambda: simulate_prescribed(None, Steady(), 0.1, 0.05), "foil", "Foil")
    _refused(
        lambda: simulate_prescribed(foil, Steady(), 0.1, 0.05, freestream=1e-300),
        "freestream",
        "0 or in [1e-09",
    )  # fmt: skip  (ZeroDivisionError)
    _refused(lambda: PanelSolver(foil, shedding="yes"), "shedding", "True or False")
    _refused(lambda: PanelSolver(foil, check_body=2), "check_body", "True or False")
    _refused(lambda: foil_from_coordinates(foil.nodes * (1 + 0j)), "xy", "real")
    _refused(lambda: so.Foil(nodes=foil.nodes + 0j), "nodes", "real")


def test_controller_and_design_inputs(lc):
    _refused(lambda: so.HeadingSchedule(times=None, headings=(0.0,)), "times", "list")
    _refused(lambda: so.IntegralFeedback(K_I="1.0"), "K_I", "real numbers")
    _refused(lambda: so.robust_integral_gain(lc, None), "responses", "list")
    _refused(lambda: so.robust_integral_gain(lc, [], slip="x", surrogate=P), "slip", "Slip")
    _refused(lambda: so.fit_limit_cycle(None, [1.0], [1.0], 1.0), "t", "real")  # KeyError
    _refused(lambda: so.MPCController(P, TORQUE, v_ref=1e-300), "v_ref", ">= 1e-08")


def test_booleans_are_booleans():
    from swimopt.optimal import optimize_gait

    _refused(lambda: optimize_gait(P, Omega=1.0, tau_max=1.0, compare="yes"), "compare",
             "True or False")  # fmt: skip
    args = {"offset": 0.05, "t_on": 2 * math.pi * 4, "t_final": 2 * math.pi * 10}
    _refused(lambda: so.identify_steering(P, TORQUE, **args, resume="yes"), "resume", "True")
    # the foil's options on a sleigh are refused, not ignored
    _refused(lambda: so.identify_steering(P, TORQUE, **args, resume=True), "resume", "foil")
    _refused(lambda: so.identify_steering(P, TORQUE, **args, steps_per_period=64),
             "steps_per_period", "foil only")  # fmt: skip
    _refused(lambda: so.identify_steering(P, TORQUE, **args, checkpoint_dir="c"),
             "checkpoint_dir", "foil only")  # fmt: skip


def test_save_onto_a_file_is_named(tmp_path, lc):
    traj = so.simulate(P, TORQUE, 2.0)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    _refused(lambda: traj.save("/dev/null"), "directory", "a file is in the way")
    _refused(lambda: lc.save(blocker / "sub"), "directory", "folder")
    assert traj.save(tmp_path / "ok").joinpath("trajectory.json").is_file()


# ----------------------------------------------------------- problem files, reads
def test_problem_kind_is_a_known_kind():
    from swimopt.app.problems import Problem

    _refused(lambda: Problem(name="p", kind="../../x", description="", path="p.toml"), "kind",
             "limit_cycle")  # fmt: skip


def test_tradeoff_lists_are_lists(tmp_path):
    src = (ROOT / "problems/gait_max_speed.toml").read_text()
    path = tmp_path / "g.toml"
    path.write_text(src + '\n[tradeoff]\ntau_max_values = ""\nv_targets = [0.1]\n')
    _refused(lambda: load_problem(path), "tradeoff.tau_max_values", "a list",
             error=ProblemFileError)  # fmt: skip


def test_sweep_base_reads_stay_in_the_sweep_folder(tmp_path):
    outside = tmp_path / "outside.toml"
    outside.write_text((ROOT / "problems/fig2_homogeneous.toml").read_text())
    inner = tmp_path / "sweeps"
    inner.mkdir()
    (inner / "link.toml").symlink_to(outside)
    for base in ("../outside.toml", str(outside), "link.toml"):
        path = inner / "sw.toml"
        path.write_text(f'name = "sw"\nkind = "sweep"\n[sweep]\nbase = {json.dumps(base)}\n'
                        '[sweep.grid]\n"forcing.A" = [1.0]\n')  # fmt: skip
        _refused(lambda p=path: load_problem(p), "sweep.base", "", error=ProblemFileError)
    # a file of its own folder and a shipped problem are read
    (inner / "base.toml").write_text(outside.read_text())
    for base in ("base.toml", "fig2_homogeneous"):
        path.write_text(f'name = "sw"\nkind = "sweep"\n[sweep]\nbase = "{base}"\n'
                        '[sweep.grid]\n"forcing.A" = [1.0, 2.0]\n')  # fmt: skip
        assert load_problem(path).settings.spec().n_points == 2


def test_objects_where_objects_are_expected():
    """Found by a fuzz of every public callable with one junk argument: AttributeErrors
    and a CasADi RuntimeError before."""
    import dataclasses

    _refused(lambda: so.identify_from_markers(None, 1.0, 1.0), "track", "MarkerTrack")
    _refused(lambda: so.round_trip(P, TORQUE, trajectory=1.0), "trajectory", "Trajectory")
    _refused(lambda: so.MPCController(P, TORQUE, v_ref=0.2, max_iter=10**12), "max_iter",
             "1000000")  # fmt: skip
    _refused(lambda: so.MPCController(P, TORQUE, v_ref=0.2, solver_options=1.0),
             "solver_options", "dict")  # fmt: skip
    from swimopt.identify.roundtrip import settling_periods
    from swimopt.identify.surrogate import equation_names
    from swimopt.periodic.multipliers import multiplier_distance
    from swimopt.robust_gain import sleigh_step_settling

    _refused(lambda: sleigh_step_settling(P, None, 0.1), "limit_cycle", "LimitCycle")
    _refused(lambda: settling_periods(P, TORQUE, decades=math.nan), "decades", "finite")
    _refused(lambda: equation_names(10**12), "K", "in [1, 1000]")  # it never returned
    _refused(lambda: multiplier_distance("x", [1.0]), "a", "numbers")  # a ValueError
    assert len(equation_names(2)) == 9 and multiplier_distance([1j, 2], [2, 1j]) == 0.0
    batch = so.simulate_batch(P, TORQUE, 2)
    _refused(lambda: dataclasses.replace(batch, A=None), "A", "float numpy array")
    _refused(lambda: dataclasses.replace(batch, stats=[]), "stats", "dict")
    assert dataclasses.replace(batch).mean_speed.shape == (1, 2)


def test_foil_runs_are_bounded_in_steps():
    """A prescribed run without shedding (no max_vortices guard) and a free-swimming run of
    1e12 steps asked for terabytes (MemoryError); resume="no" was read as True."""
    from swimopt.foil import Steady, naca4, simulate_prescribed
    from swimopt.foil.free_swimming import default_swimmer, simulate_free

    foil = naca4("0012", n_panels=40)
    _refused(lambda: simulate_prescribed(foil, Steady(), 1e9, 1e-3, shedding=False),
             "t_final", "raise swimopt.foil.stepping.MAX_STEPS")  # fmt: skip
    _refused(
        lambda: simulate_prescribed(foil, Steady(), 1.8e8, 1e-300, shedding=False),
        "t_final",
        "MAX_STEPS",
    )  # fmt: skip  (t_final/dt = inf: an OverflowError)
    swimmer = default_swimmer(n_panels=32)
    ctrl = so.OpenLoop(A=1.0, Omega=2 * math.pi)
    _refused(lambda: simulate_free(swimmer, ctrl, 1e12), "t_final", "MAX_STEPS")
    _refused(lambda: simulate_free(swimmer, ctrl, 1.0, resume="no"), "resume", "True or False")
    # within the bound a run is made: 4 steps of dt
    assert simulate_prescribed(foil, Steady(), 0.2, 0.05, shedding=False).t.size >= 4
