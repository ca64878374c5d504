"""Property-based tests of issue 19 over the public entry points not covered before: the
optimal gaits and turns (swimopt.optimal), the batch simulator, the robustness study, the
steering identification, the multi-gait identification, the foil's public API, and the
inputs the audit found generic exceptions or silent acceptance for (evaluation times,
multipliers, schedules, booleans, complex arrays, folders).

Mostly cheap invalid inputs (each argument is often junk, a non-finite or an extreme
value), and small valid ones, so that the ``ci`` profile's 200 examples a test stay within
its time budget. Each case must end as a named error or a result that passes a check
against an independent expectation (see _outcomes.py)."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import swimopt as so
from swimopt.foil import (
    PanelSolver,
    Pitch,
    Steady,
    foil_from_coordinates,
    joukowski_foil,
    karman_trefftz_foil,
    naca4,
    simulate_prescribed,
    solve_steady,
)
from swimopt.optimal import (
    optimal_turn,
    optimize_gait,
    simulate_gait,
    tracked_turn,
    tradeoff_curves,
)

from ._outcomes import OUT_OF_BUDGET, classify
from .test_public_api import P, _finite, anything, junk, number

TORQUE = so.CosineTorque(A=1.0, Omega=1.0)
flag = st.one_of(st.booleans(), st.sampled_from(["yes", "no", "", 0, 1, 2, None, np.bool_(True)]))
small_int = st.one_of(st.integers(-3, 12), st.integers(10**9, 10**12), junk)
array_like = st.one_of(
    junk,
    st.lists(number, max_size=6),
    st.lists(st.complex_numbers(max_magnitude=10), min_size=1, max_size=6),
    st.sampled_from([[], [[1.0, 2.0], [3.0]], "abc", np.zeros((2, 2, 2)), np.array([np.nan])]),
)


@pytest.fixture(scope="module")
def lc():
    return so.harmonic_balance(P, TORQUE)


@pytest.fixture(scope="module")
def orbit():
    return so.periodic_orbit(P, TORQUE)


@pytest.fixture(scope="module")
def gait():
    return optimize_gait(P, Omega=1.0, tau_max=1.0, intervals=8, compare=False)


@pytest.fixture(scope="module")
def foil():
    return naca4("0012", n_panels=40)


# ------------------------------------------------------------------------ optimal/
_TAUS, _VS = [1.0], [0.1]


def _real(value) -> bool:
    """Whether ``value`` is a finite plain int or float (not a bool)."""
    return type(value) in (int, float) and math.isfinite(value)


def _positive_list(values) -> bool:
    """Whether ``values`` is a list of finite positive real numbers."""
    return isinstance(values, list) and all(
        type(v) in (int, float) and math.isfinite(v) and v > 0 for v in values
    )


@given(
    Omega=st.one_of(st.floats(0.5, 2.0), anything),
    tau_max=st.one_of(st.floats(0.5, 2.0), anything),
    objective=st.one_of(st.sampled_from(["max_speed", "min_torque_rms", "x"]), junk),
    intervals=st.one_of(st.sampled_from([8]), small_int),
    compare=flag,
    free_period=flag,
)
def test_optimize_gait(Omega, tau_max, objective, intervals, compare, free_period):
    def call():
        return optimize_gait(P, Omega=Omega, tau_max=tau_max, objective=objective,
                             intervals=intervals, compare=compare, free_period=free_period,
                             v_target=0.1 if objective == "min_torque_rms" else None)  # fmt: skip

    def ok(g) -> bool:
        # an independent replay (DOP853) swims at the collocation's mean speed
        replay = simulate_gait(g, periods=1)
        return abs(replay.mean_speed - g.mean_speed) <= 1e-3 * max(abs(g.mean_speed), 1e-3)

    classify("optimize_gait", call, ok)


@given(
    periods=st.one_of(st.integers(1, 2), small_int),
    rtol=st.one_of(st.just(1e-10), anything),
    atol=st.one_of(st.just(1e-12), anything),
    x0=st.one_of(st.none(), array_like),
)
def test_simulate_gait(gait, periods, rtol, atol, x0):
    def ok(out) -> bool:
        return _finite(out.mean_speed, out.final_state) and out.mean_speed > 0

    classify(
        "simulate_gait",
        lambda: simulate_gait(gait, periods=periods, rtol=rtol, atol=atol, x0=x0),
        ok,
    )


@given(t=st.one_of(number, array_like), which=st.sampled_from(["state", "torque"]))
def test_gait_evaluation(gait, t, which):
    def ok(v) -> bool:
        return _finite(v) and np.asarray(v).shape[0] == np.atleast_1d(t).size

    classify(f"Gait.{which}", lambda: getattr(gait, which)(t), ok)


@given(
    tau_max_values=st.one_of(array_like, st.just(_TAUS)),
    v_targets=st.one_of(array_like, st.just(_VS)),
    intervals=small_int,
    free_period=flag,
)
def test_tradeoff_curves(tau_max_values, v_targets, intervals, free_period):
    def call():
        if _positive_list(tau_max_values) and _positive_list(v_targets):
            # free_period may be numpy's bool: check_bool accepts it as a flag
            if type(intervals) is int and isinstance(free_period, bool | np.bool_):
                return (
                    OUT_OF_BUDGET  # a valid curve takes many solves: out of this test's time budget
                )
        return tradeoff_curves(P, Omega=1.0, tau_max_values=tau_max_values, v_targets=v_targets,
                               intervals=intervals, free_period=free_period)  # fmt: skip

    classify("tradeoff_curves", call, lambda r: False)  # every other case is refused


@given(
    angle=st.one_of(st.floats(-3, 3), anything),
    v_mean=anything,
    Omega=anything,
    tau_max=anything,
    objective=st.one_of(st.sampled_from(["min_time", "x"]), junk),
    samples=small_int,
)
def test_optimal_turn(angle, v_mean, Omega, tau_max, objective, samples):
    def call():
        if all(_real(v) and v > 0 for v in (v_mean, Omega, tau_max)) and _real(angle):
            return OUT_OF_BUDGET  # a plausible turn is an optimization: out of this budget
        return optimal_turn(P, angle=angle, v_ref=v_mean, Omega=Omega, tau_max=tau_max,
                            objective=objective, samples_per_period=samples)  # fmt: skip

    classify("optimal_turn", call, lambda r: False)  # every other case is refused


@given(turn=st.one_of(junk, number), t_start=anything, K_I=anything, subdivisions=small_int)
def test_tracked_turn(turn, t_start, K_I, subdivisions):
    classify(
        "tracked_turn",
        lambda: tracked_turn(
            turn, t_start=t_start, t_final=10.0, K_I=K_I, subdivisions=subdivisions
        ),
        lambda r: False,  # turn is never an OptimalTurn
    )


# ------------------------------------------------------------------------- batch
@given(
    n_periods=st.one_of(st.integers(1, 3), small_int),
    steps=st.one_of(st.none(), st.sampled_from([8, 16]), small_int),
    x0=st.one_of(st.none(), array_like),
    method=st.one_of(st.sampled_from(["rk8", "rk4"]), junk),
    n=st.integers(1, 3),
)
def test_simulate_batch(n_periods, steps, x0, method, n):
    def ok(r) -> bool:
        # identical sleighs from one initial state: every set runs the same
        same = x0 is None or np.shape(x0) == (5,)
        rows = r.period_state
        return _finite(rows) and (not same or np.allclose(rows, rows[:1], rtol=0, atol=1e-12))

    classify(
        "simulate_batch",
        lambda: so.simulate_batch(
            [P] * n, TORQUE, n_periods, x0=x0, steps_per_period=steps, method=method
        ),
        ok,
    )


@given(K_I=st.one_of(st.floats(0, 5), array_like), samples=st.one_of(st.just(32), small_int),
       times=st.one_of(st.just((0.0, 5.0)), array_like))  # fmt: skip
def test_integral_feedback(K_I, samples, times):
    classify(
        "IntegralFeedback",
        lambda: so.IntegralFeedback(
            K_I=K_I, times=times, headings=(0.0, 0.5), samples_per_period=samples
        ),
        lambda f: np.all(np.asarray(f.K_I) >= 0) and f.times[0] == 0.0,
    )


# -------------------------------------------------------------------- robustness
@given(
    n=st.one_of(st.integers(1, 5), small_int),
    spread=st.one_of(st.floats(0, 0.9), anything),
    seed=st.one_of(st.integers(0, 10), small_int),
)
def test_draw_sleighs(n, spread, seed):
    def ok(sleighs) -> bool:
        return len(sleighs) == n and all(
            abs(s.m / P.m - 1) <= spread + 1e-12 and abs(s.c / P.c - 1) <= spread + 1e-12
            for s in sleighs
        )

    classify("draw_sleighs", lambda: so.draw_sleighs(P, n, spread=spread, seed=seed), ok)


@given(
    v_ref=anything,
    n=small_int,
    steps=st.one_of(st.none(), small_int),
    controllers=st.one_of(st.sampled_from([(), ("x",), ("integral",)]), junk),
    t_final=anything,
)
def test_turn_robustness(v_ref, n, steps, controllers, t_final):
    headings = so.HeadingSchedule.from_degrees([(0.0, 0.0), (20.0, 30.0)])

    def call():
        if _real(v_ref) and v_ref > 0 and type(n) is int and 1 <= n < 10**6:
            return OUT_OF_BUDGET  # a plausible run designs and simulates: out of this budget
        return so.turn_robustness(P, v_ref, Omega=1.0, headings=headings, t_final=t_final,
                                  n=n, controllers=controllers,
                                  steps_per_period=steps)  # fmt: skip

    classify("turn_robustness", call, lambda r: False)  # every other case is refused


# ---------------------------------------------------------------------- steering
@given(
    offset=st.one_of(st.just(0.05), anything),
    t_on=st.one_of(st.just(8 * math.pi), anything),
    t_final=st.one_of(st.just(20 * math.pi), anything),
    resume=flag,
    steps=st.one_of(st.just(32), small_int),
    slow_mode=flag,
)
def test_identify_steering(offset, t_on, t_final, resume, steps, slow_mode):
    def ok(r) -> bool:
        # the sleigh turns toward its bias: the identified steering gain is positive
        return math.isfinite(r.gain) and r.gain > 0

    def call():
        if _real(t_final) and t_final > 200.0:
            return OUT_OF_BUDGET  # up to 1e6 time units are accepted: minutes of CVODES
        return so.identify_steering(P, TORQUE, offset=offset, t_on=t_on, t_final=t_final,
                                    resume=resume, steps_per_period=steps,
                                    slow_mode=slow_mode)  # fmt: skip

    classify("identify_steering", call, ok)


@given(responses=st.one_of(junk, st.lists(junk, max_size=2)), slip=st.one_of(st.none(), junk),
       samples=small_int)  # fmt: skip
def test_robust_integral_gain(lc, responses, slip, samples):
    classify(
        "robust_integral_gain",
        lambda: so.robust_integral_gain(lc, responses, slip=slip, samples_per_period=samples),
        lambda r: False,  # responses never hold a SteeringResponse here
    )


# -------------------------------------------------------------------- multi-gait
@given(
    which=st.lists(st.sampled_from([0, 1, 2]), max_size=4),
    torques=st.one_of(st.none(), junk),
    harmonics=st.one_of(st.none(), small_int),
    use_slip=flag,
)
def test_identify_multi_gait(which, torques, harmonics, use_slip):
    cycles = [_CYCLES[i] for i in which]

    def ok(fit) -> bool:
        # the three cycles are of one sleigh: a fit of all their harmonics (the balance
        # equations they satisfy exactly) that says optimal recovers it
        if fit.status != "optimal" or fit.params is None or harmonics not in (None, 3):
            return fit.params is None or _finite(fit.params.m, fit.params.c)
        return abs(fit.params.c / fit.params.m - P.c / P.m) < 1e-3 * P.c / P.m

    classify(
        "identify_multi_gait",
        lambda: so.identify_multi_gait(cycles, torques, harmonics=harmonics, use_slip=use_slip),
        ok,
    )


_CYCLES = [
    so.harmonic_balance(P, so.CosineTorque(A=A, Omega=W), harmonics=3)
    for A, W in ((1.0, 1.0), (1.5, 1.2), (0.7, 0.8))
]


# ------------------------------------------------------------------------- foil
@given(
    code=st.one_of(st.sampled_from(["0012", "2412", "0000", "9999", "12"]), st.text(max_size=5)),
    n_panels=st.one_of(st.sampled_from([16, 40]), small_int),
    chord=st.one_of(st.just(1.0), anything),
    spacing=st.one_of(st.sampled_from(["cosine", "uniform"]), junk),
)
def test_naca4(code, n_panels, chord, spacing):
    def ok(f) -> bool:
        # an independent expectation: the LE-TE distance is the chord asked for (up to 40%
        # thickness: on a 99%-thick, 9%-cambered section the node farthest from the TE is
        # no longer the LE of the formula)
        thick = int(code[2:]) > 40
        return f.n_panels == n_panels and (thick or abs(f.chord - chord) < 1e-6 * chord)

    classify("naca4", lambda: naca4(code, n_panels=n_panels, chord=chord, spacing=spacing), ok)


@given(
    epsilon=st.one_of(st.floats(0.01, 0.3), anything),
    kappa=st.one_of(st.floats(-0.1, 0.1), anything),
    te=st.one_of(st.floats(0, 30), anything),
    n_panels=st.one_of(st.just(32), small_int),
    kind=st.sampled_from(["joukowski", "karman_trefftz"]),
)
def test_conformal_foils(epsilon, kappa, te, n_panels, kind):
    def call():
        if kind == "joukowski":
            return joukowski_foil(epsilon=epsilon, kappa=kappa, n_panels=n_panels)
        return karman_trefftz_foil(epsilon=epsilon, kappa=kappa, te_angle_deg=te,
                                   n_panels=n_panels)  # fmt: skip

    classify(f"{kind}_foil", call, lambda f: f.n_panels == n_panels and _finite(f.nodes))


@given(xy=array_like, n_panels=st.one_of(st.none(), small_int))
def test_foil_from_coordinates(xy, n_panels):
    classify(
        "foil_from_coordinates",
        lambda: foil_from_coordinates(xy, n_panels=n_panels),
        lambda f: f.n_panels >= 8,
    )


@given(
    shedding=flag,
    check_body=flag,
    density=st.one_of(st.just(1.0), anything),
    wake_method=st.one_of(st.sampled_from(["auto", "direct", "fmm"]), junk),
)
def test_panel_solver(foil, shedding, check_body, density, wake_method):
    classify(
        "PanelSolver",
        lambda: PanelSolver(
            foil, shedding=shedding, check_body=check_body, density=density, wake_method=wake_method
        ),
        lambda s: s.shedding is bool(shedding) and s.check_body is bool(check_body),
    )


@given(
    alpha=st.one_of(st.floats(-0.3, 0.3), anything),
    freestream=st.one_of(st.just(1.0), anything),
)
def test_solve_steady(foil, alpha, freestream):
    def ok(sol) -> bool:
        # thin-airfoil theory: the lift slope of a thin symmetric foil is about 2 pi
        cl = getattr(sol, "cl", None)
        return cl is None or abs(cl - 2 * math.pi * math.sin(alpha) * 1.1) < 0.2 + abs(alpha)

    classify("solve_steady", lambda: solve_steady(foil, alpha=alpha, freestream=freestream), ok)


@given(
    foil_arg=st.one_of(st.none(), junk, st.just("foil")),
    t_final=st.one_of(st.just(0.2), anything),
    dt=st.one_of(st.just(0.05), anything),
    freestream=st.one_of(st.just(1.0), anything),
    shedding=flag,
    motion=st.sampled_from(["steady", "pitch", None, "x"]),
)
def test_simulate_prescribed(foil, foil_arg, t_final, dt, freestream, shedding, motion):
    body = foil if foil_arg == "foil" else foil_arg
    motions = {"steady": Steady(alpha=0.05), "pitch": Pitch(amplitude=0.05, frequency=1.0)}

    def call():
        reals = all(type(v) in (int, float) and math.isfinite(v) and v > 0 for v in (t_final, dt))
        if reals and t_final / dt > 40:
            # refused above MAX_STEPS, else a long run (1e7 panel steps are hours): the bound
            # itself is tested in tests/reliability/test_audit_defects.py
            return OUT_OF_BUDGET
        return simulate_prescribed(body, motions.get(motion, motion), t_final, dt,
                                   freestream=freestream, shedding=shedding)  # fmt: skip

    classify("simulate_prescribed", call, lambda run: _finite(run.t) and run.t.size <= 41)


# ------------------------------------------------------- audit: evaluation inputs
@given(t=st.one_of(number, array_like), n=st.one_of(st.just(64), small_int))
def test_limit_cycle_evaluation(lc, t, n):
    classify("LimitCycle.u_x", lambda: lc.u_x(t), lambda v: _finite(v))
    classify("LimitCycle.omega", lambda: lc.omega(t), lambda v: _finite(v))
    # the residual of a converged 5-harmonic balance is small at any sampling
    classify("LimitCycle.ode_residual", lambda: lc.ode_residual(n=n), lambda r: 0 <= r < 0.1)


@given(t=st.one_of(number, array_like))
def test_orbit_state(orbit, t):
    def ok(v) -> bool:
        return _finite(v) and v.shape == (np.atleast_1d(t).size, orbit.dimension)

    classify("PeriodicOrbit.state", lambda: orbit.state(t), ok)


square = st.integers(1, 4).flatmap(
    lambda n: st.lists(st.lists(st.floats(-5, 5), min_size=n, max_size=n), min_size=n, max_size=n)
)


@given(M=st.one_of(square, array_like), mu=array_like)
def test_multipliers_and_flags(M, mu):
    def ok_mu(m) -> bool:
        # the product of the eigenvalues is the determinant
        A = np.asarray(M, dtype=float)
        return np.isclose(np.prod(m), np.linalg.det(A), rtol=1e-6, atol=1e-9)

    classify("floquet_multipliers", lambda: so.floquet_multipliers(M), ok_mu)

    def flags():
        try:
            shape = np.shape(mu)
        except ValueError:  # a ragged nesting: any "ok" will do, mu is refused
            shape = ()
        ok = np.ones(shape[:-1], bool) if len(shape) >= 1 else True
        return so.bifurcation_flags(mu, ok)

    classify("bifurcation_flags", flags, lambda f: set(f) == {"fold", "period_doubling", "torus"})


@given(times=st.one_of(array_like, st.just((0.0, 10.0))), headings=array_like)
def test_heading_schedule(times, headings):
    classify(
        "HeadingSchedule",
        lambda: so.HeadingSchedule(times=times, headings=headings),
        lambda h: h.times[0] == 0.0 and len(h.times) == len(h.headings),
    )


@given(
    v_ref=st.one_of(st.sampled_from([1e-300, 1e-9, -1.0]), anything),
    samples=small_int,
    horizon=small_int,
)
def test_mpc_controller(v_ref, samples, horizon):
    def call():
        number_ok = type(v_ref) in (int, float) and math.isfinite(v_ref) and v_ref >= 1e-8
        sizes_ok = type(samples) is int and 4 <= samples <= 64 and type(horizon) is int
        if number_ok and sizes_ok and 2 <= horizon <= 10:
            return OUT_OF_BUDGET  # a valid controller builds its NLP: out of this time budget
        return so.MPCController(P, TORQUE, v_ref=v_ref, samples_per_period=samples,
                                horizon_periods=horizon)  # fmt: skip

    classify("MPCController", call, lambda r: False)  # every other case is refused


@given(
    directory=st.one_of(
        st.none(), st.integers(), st.floats(), st.binary(max_size=3),
        st.sampled_from(["/dev/null", "/proc/x/y", "", "FILE", "FILE/sub", "sub", "a/b"]),
    )
)  # fmt: skip
def test_saves_into_a_folder(directory):
    with tempfile.TemporaryDirectory() as d:
        blocker = Path(d) / "FILE"
        blocker.write_text("x")
        # relative names are made inside the temporary folder, never the working directory
        target = (
            str(Path(d) / directory)
            if directory in ("FILE", "FILE/sub", "sub", "a/b")
            else directory
        )

        def ok(folder) -> bool:
            return (Path(folder) / "trajectory.json").is_file() and directory in ("sub", "a/b")

        classify("Trajectory.save", lambda: _TRAJ.save(target), ok)


_TRAJ = so.simulate(P, TORQUE, 1.0)


# ------------------------------------------------------- free swimming, round trips
_SWIMMER = None


def _swimmer():
    global _SWIMMER
    if _SWIMMER is None:
        from swimopt.foil.free_swimming import default_swimmer

        _SWIMMER = default_swimmer(n_panels=32)
    return _SWIMMER


@given(
    t_final=anything,
    steps=st.one_of(st.just(32), small_int),
    resume=flag,
    coupling=st.one_of(st.sampled_from(["strong", "x"]), junk),
    tol=anything,
)
def test_simulate_free(t_final, steps, resume, coupling, tol):
    from swimopt.foil.free_swimming import simulate_free

    def call():
        short = type(t_final) in (int, float) and 0 < t_final <= 1e6
        if short and type(steps) is int and steps >= 8 and resume is False and coupling == "strong":
            return OUT_OF_BUDGET  # a valid run: seconds per period
        return simulate_free(_swimmer(), so.OpenLoop(A=1.0, Omega=2 * math.pi), t_final,
                             steps_per_period=steps, resume=resume, coupling=coupling,
                             tol=tol)  # fmt: skip

    classify("simulate_free", call, lambda r: False)  # every other case is refused


@given(track=st.one_of(junk, number), A=anything, Omega=anything,
       trajectory=st.one_of(number, junk).filter(lambda v: v is not None))  # fmt: skip
def test_marker_identification_and_round_trip(track, A, Omega, trajectory):
    classify(
        "identify_from_markers", lambda: so.identify_from_markers(track, A, Omega), lambda r: False
    )  # fmt: skip  (track is never a MarkerTrack)
    classify(
        "round_trip", lambda: so.round_trip(P, TORQUE, trajectory=trajectory), lambda r: False
    )  # fmt: skip  (trajectory is never a Trajectory)
