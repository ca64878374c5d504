"""Unsteady solver against thin-airfoil theory, added mass and conservation laws."""

from __future__ import annotations

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError, SimulationError
from swimopt.foil import (
    BodyKinematics,
    PanelSolver,
    Pitch,
    PitchPlunge,
    Plunge,
    RigidMotion,
    Steady,
    ellipse_foil,
    joukowski_foil,
    naca4,
    simulate_prescribed,
    solve_steady,
)
from swimopt.foil.theory import (
    conformal_added_mass,
    ellipse_added_mass,
    garrick_heave_thrust,
    jones_wagner,
    theodorsen_heave_lift,
    wagner,
)


def harmonic(t, y, omega):
    """Least-squares ``y = c0 + Re(C e^{i omega t})``: returns ``(c0, C)``."""
    A = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return c[0], c[1] - 1j * c[2]


def test_wagner_reference_itself():
    """The numerical Wagner function: Phi(0+) = 1/2, Phi -> 1, and within 0.01 of R. T. Jones'
    approximation (quoted accurate to about 1%)."""
    s = np.array([0.5, 1, 2, 5, 10, 20, 50])
    assert np.max(np.abs(wagner(s) - jones_wagner(s))) < 0.01
    assert wagner(1e-4) == pytest.approx(0.5, abs=2e-3)
    assert wagner(400.0) == pytest.approx(1.0, abs=5e-3)


def test_kelvin_every_step():
    """Bound plus shed circulation stays zero to round-off at every step of a large motion."""
    f = naca4("0012", n_panels=80)
    motion = PitchPlunge(plunge_amplitude=0.3, pitch_amplitude=0.35, frequency=0.4, pivot=0.3)
    run = simulate_prescribed(f, motion, 2.5, 0.025)
    scale = np.max(np.abs(run.bound_circulation))
    assert scale > 0.1  # a real test: strong shedding
    assert np.max(np.abs(run.kelvin_residual)) < 1e-13 * max(1.0, scale)
    assert run.stats["kutta_fallbacks"] == 0


def test_wagner_lift():
    """Impulsive start of a thin section (NACA 0002, where thin-airfoil theory applies): the lift
    over the steady lift follows Wagner's function within 0.03 for 1 <= s <= 20 half chords."""
    f = naca4("0002", n_panels=160)
    alpha = np.radians(1.0)
    steady = solve_steady(f, alpha=alpha)
    run = simulate_prescribed(f, Steady(alpha=alpha), 10.0, 0.02)
    s = 2 * run.t  # half chords travelled (c = 1, U = 1)
    window = (s >= 1) & (s <= 20)
    err = run.cl[window] / steady.cl - wagner(s[window])
    assert np.max(np.abs(err)) < 0.03
    # the impulse cross-check of the pressure force after the start
    late = s > 1
    assert np.max(np.abs(run.force_impulse[late] - run.force[late])) < 0.02 * abs(steady.cl) / 2


@pytest.mark.parametrize("k", [0.5, 1.0])
def test_heave_theodorsen_garrick(k):
    """Small-amplitude heave of NACA 0006: lift amplitude within 5% and phase within 5 degrees of
    Theodorsen, mean thrust within 10% of Garrick (fitted over cycles 3-4)."""
    f = naca4("0006", n_panels=160)
    h0 = 0.05  # chord = 1, b = 0.5
    omega = 2 * k  # k = omega c / (2 U)
    period = 2 * np.pi / omega
    run = simulate_prescribed(
        f, Plunge(amplitude=h0, frequency=1 / period), 4 * period, period / 80
    )
    m = run.t > 2 * period
    _, C = harmonic(run.t[m], run.cl[m], omega)
    ref = theodorsen_heave_lift(k, h0 / 0.5) * (-1j)  # h = h0 sin(w t) = Re(-i h0 e^{iwt})
    assert abs(C) == pytest.approx(abs(ref), rel=0.05)
    assert abs(np.degrees(np.angle(C / ref))) < 5.0
    thrust = -np.mean(run.cd[m])
    assert thrust == pytest.approx(garrick_heave_thrust(k, h0), rel=0.10)


def _added_mass_run(foil, pose, component):
    omega, amp = 2.0, 0.1
    period = 2 * np.pi / omega
    motion = RigidMotion(pose=lambda t: pose(amp * np.sin(omega * t)))
    run = simulate_prescribed(
        foil, motion, 2 * period, period / 400, freestream=0.0, shedding=False
    )
    y = {"fx": run.force.real, "fy": run.force.imag, "m": run.moment}[component]
    _, C = harmonic(run.t, y, omega)
    # F = -m a = m amp omega^2 sin(omega t): the sine part, -Im(C), over amp omega^2
    return -C.imag / (amp * omega**2), run


@pytest.mark.parametrize(
    ("pose", "component", "key"),
    [
        (lambda s: (0.0, s, 0.0), "fy", "m_yy"),
        (lambda s: (s, 0.0, 0.0), "fx", "m_xx"),
        (lambda s: (0.0, 0.0, s), "m", "I_rr"),
    ],
)
def test_added_mass_ellipse(pose, component, key):
    f = ellipse_foil(semi_major=1.0, semi_minor=0.4, n_panels=200)
    m, run = _added_mass_run(f, pose, component)
    assert m == pytest.approx(ellipse_added_mass(1.0, 0.4)[key], rel=0.02)
    assert np.max(np.abs(run.bound_circulation)) == 0.0


@pytest.mark.parametrize(
    ("pose", "component", "key"),
    [(lambda s: (0.0, s, 0.0), "fy", "m_yy"), (lambda s: (s, 0.0, 0.0), "fx", "m_xx")],
)
def test_added_mass_joukowski(pose, component, key):
    f = joukowski_foil(epsilon=0.1, kappa=0.05, n_panels=200)
    m, run = _added_mass_run(f, pose, component)
    assert m == pytest.approx(conformal_added_mass(f.conformal)[key], rel=0.02)
    # the impulse cross-check
    n = run.t.size // 4
    y = run.force_impulse.imag if component == "fy" else run.force_impulse.real
    ref = run.force.imag if component == "fy" else run.force.real
    assert np.max(np.abs(y[n:] - ref[n:])) < 0.02 * np.max(np.abs(ref))


def test_conformal_added_mass_reference():
    """The spectral reference against closed forms: an ellipse (circle at the origin) and the
    Joukowski series ``m = rho pi ((a -/+ 1/a)^2 + (1/a^2)(1/(1 - |mu|^2/a^2)^2 - 1))``."""
    from swimopt.foil.geometry import ConformalMap

    cm = ConformalMap(mu=0j, a=1.3, b=1.0, n=2.0, scale=1.0, shift=0j)
    ref = ellipse_added_mass(1.3 + 1 / 1.3, 1.3 - 1 / 1.3)
    got = conformal_added_mass(cm)
    assert got["m_xx"] == pytest.approx(ref["m_xx"], rel=1e-10)
    assert got["m_yy"] == pytest.approx(ref["m_yy"], rel=1e-10)
    mu = complex(-0.1, 0.05)
    a = abs(1 - mu)
    cm = ConformalMap(mu=mu, a=a, b=1.0, n=2.0, scale=1.0, shift=0j)
    x = abs(mu) ** 2 / a**2
    series = (1 / (1 - x) ** 2 - 1) / a**2
    got = conformal_added_mass(cm)
    assert got["m_xx"] == pytest.approx(np.pi * ((a - 1 / a) ** 2 + series), rel=1e-6)
    assert got["m_yy"] == pytest.approx(np.pi * ((a + 1 / a) ** 2 + series), rel=1e-6)


def test_advance_is_pure_and_repeatable():
    """advance() never mutates its input state: trial kinematics can be re-evaluated."""
    f = naca4("0012", n_panels=60)
    solver = PanelSolver(f)
    motion = Pitch(amplitude=0.1, frequency=0.5, pivot=0.25)
    state = solver.initial_state(motion.kinematics(0.0))
    for k in range(1, 30):
        state, _ = solver.advance(state, motion.kinematics(0.02 * k), 0.02)
    snapshot = {k: np.copy(v) for k, v in vars(state).items() if isinstance(v, np.ndarray)}
    kin = motion.kinematics(0.6)
    trial = BodyKinematics(t=kin.t, x=kin.x, y=kin.y, theta=kin.theta, u=kin.u, v=kin.v + 0.3)
    _, l1 = solver.advance(state, trial, 0.02)
    s2, l2 = solver.advance(state, kin, 0.02)
    s3, l3 = solver.advance(state, kin, 0.02)
    for key, arr in snapshot.items():
        assert np.array_equal(getattr(state, key), arr), key
    assert l1.force != l2.force
    assert l2.force == l3.force and s2.gamma == s3.gamma
    assert np.array_equal(s2.wake_z, s3.wake_z)


def test_run_results_roundtrip(tmp_path):
    f = naca4("0012", n_panels=40)
    run = simulate_prescribed(f, Pitch(amplitude=0.05, frequency=1.0), 0.5, 0.05, wake_every=5)
    d = run.save(tmp_path / "run")
    assert {p.name for p in d.iterdir()} == {"summary.json", "series.npz", "coefficients.csv"}
    assert run.to_dict()["n_steps"] == 10
    assert [s[4].size for s in run.wake_snapshots] == [5, 10]
    with np.load(d / "series.npz") as z:
        assert z["snapshot_wake_z"].size == 15 and np.array_equal(z["cl"], run.cl)
    assert run.plot(kind="wake", snapshot=0).axes
    for kind in ("coefficients", "wake", "pressure", "trailing_edge"):
        assert run.plot(kind=kind).axes
    with pytest.raises(InvalidParameterError, match="kind"):
        run.plot(kind="nope")


def test_bad_runs():
    f = naca4("0012", n_panels=40)
    m = Steady(alpha=0.05)
    with pytest.raises(InvalidParameterError, match="dt"):
        simulate_prescribed(f, m, 1.0, 0.3)  # not a divisor
    with pytest.raises(InvalidParameterError, match="dt"):
        simulate_prescribed(f, m, 1.0, -0.1)
    with pytest.raises(InvalidParameterError, match="dt"):
        simulate_prescribed(f, m, 4.0, 2.0)  # longer than chord/U
    with pytest.raises(InvalidParameterError, match="t_final"):
        simulate_prescribed(f, m, float("inf"), 0.1)
    with pytest.raises(InvalidParameterError, match="motion"):
        simulate_prescribed(f, "pitch", 1.0, 0.1)

    class NotKinematics:
        def kinematics(self, t):
            return (t, 0.0, 0.0)

    with pytest.raises(InvalidParameterError, match="motion"):
        simulate_prescribed(f, NotKinematics(), 1.0, 0.1)

    class UserMotion:  # kinematics(t) without the freestream keyword is accepted
        def kinematics(self, t):
            return BodyKinematics(t=t, x=-t, u=-1.0)

    assert simulate_prescribed(f, UserMotion(), 0.2, 0.1).t.size == 2
    with pytest.raises(InvalidParameterError, match="frequency"):
        Pitch(amplitude=0.1, frequency=0.0)
    with pytest.raises(InvalidParameterError, match="amplitude"):
        Pitch(amplitude=float("nan"), frequency=1.0)
    with pytest.raises(InvalidParameterError, match="pose"):
        simulate_prescribed(f, RigidMotion(pose=lambda t: (0.0, float("nan"), 0.0)), 1.0, 0.1)
    with pytest.raises(InvalidParameterError, match="theta"):
        BodyKinematics(t=0.0, theta=float("nan"))
    with pytest.raises(InvalidParameterError, match="core_radius"):
        PanelSolver(f, core_radius=0.0)
    with pytest.raises(InvalidParameterError, match="wake_method"):
        PanelSolver(f, wake_method="tree")


def test_vortex_entering_body_is_reported():
    """A free vortex convected into the body raises SimulationError naming the step."""
    f = naca4("0012", n_panels=40)
    solver = PanelSolver(f)
    state = solver.initial_state(BodyKinematics(t=0.0, u=-1.0))
    # a vortex just above the foil, moving down into it
    bad = type(state)(
        **{
            **vars(state),
            "wake_z": np.array([0.5 + 0.2j]),
            "wake_gamma": np.array([0.01]),
            "wake_velocity": np.array([-4.0j]),
        }
    )
    with pytest.raises(SimulationError, match="entered the body") as err:
        solver.advance(bad, BodyKinematics(t=0.05, u=-1.0, x=-0.05), 0.05)
    assert err.value.step == 1


def test_nan_is_reported_not_propagated():
    f = naca4("0012", n_panels=40)
    solver = PanelSolver(f)
    state = solver.initial_state(BodyKinematics(t=0.0, u=-1.0))
    bad = type(state)(
        **{
            **vars(state),
            "wake_z": np.array([3.0 + np.nan * 1j]),
            "wake_gamma": np.array([0.01]),
            "wake_velocity": np.array([0j]),
        }
    )
    with pytest.raises(SimulationError, match="non-finite") as err:
        solver.advance(bad, BodyKinematics(t=0.05, u=-1.0, x=-0.05), 0.05)
    assert err.value.step == 1
    # a motion that blows up mid-run
    motion = RigidMotion(pose=lambda t: (-t, 0.0, 0.0 if t < 0.3 else float("nan")))
    with pytest.raises(InvalidParameterError, match="pose"):
        simulate_prescribed(f, motion, 1.0, 0.1)


def test_bdf2_option_runs_and_conserves():
    """The second-order backward difference: Kelvin still exact, lift close to the default."""
    f = naca4("0006", n_panels=80)
    motion = Plunge(amplitude=0.05, frequency=1 / np.pi)
    a = simulate_prescribed(f, motion, 2 * np.pi, np.pi / 40)
    b = simulate_prescribed(f, motion, 2 * np.pi, np.pi / 40, time_derivative="bdf2")
    assert np.max(np.abs(b.kelvin_residual)) < 1e-14
    m = a.t > np.pi
    assert np.max(np.abs(b.cl[m] - a.cl[m])) < 0.1 * np.max(np.abs(a.cl[m]))
    with pytest.raises(InvalidParameterError, match="time_derivative"):
        PanelSolver(f, time_derivative="rk4")


def test_added_mass_matrix():
    """PanelSolver.added_mass (for implicit coupling) against the analytic added masses."""
    e = ellipse_foil(semi_major=1.0, semi_minor=0.4, n_panels=200)
    M = PanelSolver(e, shedding=False, density=2.0).added_mass()
    ref = ellipse_added_mass(1.0, 0.4, density=2.0)
    assert np.diag(M) == pytest.approx([ref["m_xx"], ref["m_yy"], ref["I_rr"]], rel=0.01)
    assert np.max(np.abs(M - np.diag(np.diag(M)))) < 1e-10
    j = joukowski_foil(epsilon=0.1, kappa=0.05, n_panels=200)
    Mj = PanelSolver(j).added_mass()
    refj = conformal_added_mass(j.conformal)
    assert Mj[0, 0] == pytest.approx(refj["m_xx"], rel=0.02)
    assert Mj[1, 1] == pytest.approx(refj["m_yy"], rel=0.02)
    assert abs(Mj[0, 1]) < 0.01 * Mj[1, 1]  # exactly 0 for any Joukowski foil


def test_unsteady_pressure_matches_steady_without_shedding_vorticity():
    """A symmetric foil started at zero incidence sheds nothing: after the start the unsteady
    Bernoulli pressures (with d(phi)/dt, |q|^2/2 and |V|^2/2 in the body frame) must equal the
    steady Cp = 1 - (q/U)^2 at every control point."""
    f = naca4("0012", n_panels=80)
    run = simulate_prescribed(f, Steady(alpha=0.0), 0.5, 0.05)
    steady = solve_steady(f, alpha=0.0)
    assert np.max(np.abs(run.wake_gamma)) < 1e-12
    assert np.max(np.abs(run.cp[2:] - steady.cp[None, :])) < 1e-9


def test_kutta_condition_equal_te_pressures():
    """The unsteady Kutta condition: equal pressure on the two TE panels at every step."""
    f = naca4("0012", n_panels=80)
    run = simulate_prescribed(f, Pitch(amplitude=0.2, frequency=0.5, pivot=0.25), 2.0, 0.02)
    scale = np.max(np.abs(run.cp))
    assert np.max(np.abs(run.cp[:, 0] - run.cp[:, -1])) < 1e-9 * scale


def test_a_step_too_short_for_a_wake_panel_is_a_simulation_error():
    """A property case (``dt = 5e-324``, no freestream): the first wake panel's length
    ``dt`` times the trailing edge's speed underflowed to zero and its unit vector divided
    by it (a bare ZeroDivisionError). Now a SimulationError naming the step."""
    f = naca4("0012", n_panels=40)
    with pytest.raises(SimulationError, match="zero length") as err:
        simulate_prescribed(f, Steady(alpha=0.05), 5e-324, 5e-324, freestream=0.0)
    assert err.value.step == 1
