"""The free swimmer: stability of the strong coupling for a neutrally buoyant body, convergence
in the time step, Kelvin's theorem, momentum balance, resume, and the error paths.

References are independent of the coupling code: Kelvin's theorem (bound + shed circulation
stays zero), the linear-momentum balance of body + fluid (impulse from the flow), convergence
of the same quantity as dt is halved, and the divergence of the explicit scheme that the
added-mass argument predicts.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swimopt._checkpoint import DirectoryStore, MemoryStore
from swimopt.controllers import IntegralHeading, OpenLoop
from swimopt.errors import InvalidParameterError, SimulationError
from swimopt.foil import BodyInfluence, RigidMotion, joukowski_foil, simulate_prescribed
from swimopt.foil.free_swimming import (
    DEFAULT_TORQUE,
    STRONG_TOL,
    FreeSwimmer,
    FreeSwimSettings,
    body_frame_foil,
    default_swimmer,
    simulate_free,
)
from swimopt.foil.influence import panel_velocity
from swimopt.foil.wake import direct_velocity
from swimopt.torque import CosineTorque

OMEGA = 2 * math.pi


@pytest.fixture(scope="module")
def swimmer():
    return default_swimmer(n_panels=48)


@pytest.fixture(scope="module")
def short_run(swimmer):
    return simulate_free(swimmer, OpenLoop(A=DEFAULT_TORQUE, Omega=OMEGA), 3.0, steps_per_period=32)


def test_body_frame_and_mass_properties():
    foil = joukowski_foil(epsilon=0.445, n_panels=64, chord=0.36)
    body = body_frame_foil(foil)
    assert body.centroid == pytest.approx((0.0, 0.0), abs=1e-12)
    assert body.leading_edge.real > 0 > body.trailing_edge.real  # LE ahead along +x
    assert body.area == pytest.approx(foil.area, rel=1e-12)
    sw = FreeSwimmer(foil=foil)
    assert sw.buoyancy_ratio == pytest.approx(1.0)
    assert sw.mass == pytest.approx(1000.0 * foil.area)
    # the polar moment of an ellipse of the same semi-axes is the right order (a ~ l/2)
    a, b = 0.18, 0.07
    assert 0.5 < sw.inertia / (sw.mass * (a * a + b * b) / 4) < 1.5
    # polar moment of a 48-gon circle of radius 1 against pi r^4 / 2
    from swimopt.foil import circle_foil

    circ = FreeSwimmer(foil=circle_foil(radius=1.0, n_panels=400), mass=1.0)
    assert circ.inertia == pytest.approx(0.5, rel=1e-3)


def test_neutrally_buoyant_from_rest_is_stable_and_converged(short_run, swimmer):
    run = short_run
    assert swimmer.buoyancy_ratio == pytest.approx(1.0)
    assert np.all(np.isfinite(run.u_x)) and np.all(np.isfinite(run.omega))
    # every step converged (the last Newton correction below the tolerance), except at most a
    # few start-up steps at a kink of the flow step (flagged, correction still below 1e-2)
    exact = run.inexact[1:] == 0
    assert np.all(run.correction[1:][exact] <= run.stats["tol"])
    assert np.all(run.correction[1:] <= 1e-2)
    assert run.inexact.sum() <= 3 and not run.inexact[-64:].any()
    assert run.stats["mean_iterations"] < 10
    # the body rotates against the torque's sense with an amplitude of the right order:
    # tau / ((I + I_a) Omega) with I_a between 0 and 3 I
    I = swimmer.inertia
    amp = 0.5 * np.ptp(run.omega[-32:])
    assert DEFAULT_TORQUE / (4 * I * OMEGA) < amp < DEFAULT_TORQUE / (I * OMEGA)
    # it swims forward (towards the leading edge) after a few periods
    assert run.period_averages().mean_u_x[-1] > 0.01


@pytest.mark.parametrize("spp", [32, 128])
def test_explicit_coupling_is_unstable_for_a_neutrally_buoyant_body(swimmer, spp):
    """Added mass > body mass: the loosely coupled scheme diverges within a few steps, and a
    smaller time step does not help (the amplification per step is about m_a / m)."""
    with pytest.raises(SimulationError, match="diverged"):
        simulate_free(
            swimmer,
            OpenLoop(A=DEFAULT_TORQUE, Omega=OMEGA),
            3.0,
            steps_per_period=spp,
            coupling="explicit",
        )


def test_kelvin_theorem_every_step(short_run):
    """Bound circulation + the vortices shed so far = 0 (start from rest) after every step.

    The vortices are shed one a step in order and keep their circulation (pushing one out of
    the body moves it only), so the first ``n_vortices[k]`` of the final wake are those of
    step ``k``."""
    run = short_run
    shed = np.concatenate([[0.0], np.cumsum(run.wake_gamma)])[run.n_vortices]
    total = run.circulation + shed
    scale = max(1.0, np.abs(run.wake_gamma).sum())
    assert run.n_vortices[0] == 0 and np.all(np.diff(run.n_vortices) == 1)
    assert np.max(np.abs(total)) < 1e-12 * scale
    assert np.max(np.abs(run.circulation)) > 1e-3  # a real test: the body sheds


def _fluid_impulse(swimmer, run) -> complex:
    """The vortical impulse ``P = rho sum Gamma (y, -x)`` at the end of ``run`` (inertial
    components), from the vorticity alone: the free vortices, the body's surface sheet and the
    rigidly rotating interior (``2 omega`` over the area).

    The sheet is rebuilt here from the boundary condition, not taken from the solver: with the
    last vortex still the wake panel it was during the step (the panel from the TE through the
    vortex, of the vortex's circulation), the bound circulation of the record and the final body
    velocities, the source densities solve the normal condition; the sheet's strength is the
    jump of the tangential velocity from the rigid interior to the flow outside. The midpoint
    rule's error in its total circulation is spread over the surface (Kelvin).
    """
    body = swimmer.body
    infl = BodyInfluence.build(body)
    e = np.exp(1j * run.theta[-1])
    zc = complex(run.x[-1], run.y[-1])
    zwb = (run.wake_z - zc) / e
    mid, n, t, lengths = body.midpoints, body.normals, body.tangents, body.panel_lengths
    z_te = body.trailing_edge
    wp = 2 * (zwb[-1] - z_te)
    panel = panel_velocity(mid, np.array([z_te, z_te + wp]), np.zeros(1),
                           run.wake_gamma[-1] / abs(wp))  # fmt: skip
    cw = direct_velocity(mid, zwb[:-1], run.wake_gamma[:-1], swimmer.core_radius) + panel
    omega = run.omega[-1]
    vb = complex(run.u_x[-1], run.v[-1]) + 1j * omega * mid
    gamma = run.circulation[-1] / body.perimeter
    rhs = (vb * np.conj(n)).real - (cw * np.conj(n)).real - gamma * infl.Bn
    sigma = np.linalg.solve(infl.An, rhs)
    q = infl.At @ sigma + gamma * infl.Bt + (cw * np.conj(t)).real - (vb * np.conj(t)).real
    g = q * lengths
    area = body.area
    g = g - (g.sum() + 2 * omega * area + run.wake_gamma.sum()) * lengths / body.perimeter
    vorticity_moment = np.sum(g * (mid * e + zc)) + np.sum(run.wake_gamma * run.wake_z)
    return -1j * swimmer.density * (vorticity_moment + 2 * omega * area * zc)


def _momentum_residual(n_panels: int) -> float:
    """``|(m - rho A) V_c + P - int D dt| / |int D dt|`` at 3 s from rest (see the test below)."""
    foil = joukowski_foil(epsilon=0.445, n_panels=n_panels, chord=0.36)
    area = FreeSwimmer(foil=foil).body.area
    sw = FreeSwimmer(foil=foil, mass=1.5 * 1000.0 * area, drag_linear=20.0)
    run = simulate_free(sw, OpenLoop(A=DEFAULT_TORQUE, Omega=OMEGA), 3.0, steps_per_period=32)
    dt = run.t[1] - run.t[0]
    drag_impulse = np.sum(sw.drag(run.u_x[1:]) * np.exp(1j * run.theta[1:])) * dt
    v_c = complex(run.u_x[-1], run.v[-1]) * np.exp(1j * run.theta[-1])
    balance = (sw.mass - sw.density * area) * v_c + _fluid_impulse(sw, run)
    return abs(balance - drag_impulse) / abs(drag_impulse)


def test_momentum_balance_body_plus_fluid_impulse_converges_with_panels():
    """Linear momentum: the torque is internal, so body momentum plus fluid impulse change only
    by the external drag, ``(m - rho A) V_c(t) + P(t) = int_0^t D dt`` from rest (Wu's
    ``F = -dP/dt + rho A dV_c/dt`` for the fluid force with the interior counted as fluid).
    A body 1.5 times as dense as water, so that its momentum is not cancelled by the interior's.
    Independent of the solver's force: ``P`` from the vorticity (:func:`_fluid_impulse`), ``D``
    from the recorded chordwise velocity.

    The balance holds only in the limit of fine panels, approached slowly on this cusped foil:
    the surface sheet's moment ``sum q_t l z`` is a poor quadrature where ``q_t`` is large at
    the cusp, far from the centroid (in acyclic flow it overestimates the sway-yaw added mass
    by a factor 2.1 at 48 panels and 1.6 at 768, the sway added mass by 27% at 48 panels), and
    the pressure force has the first-order error of its integrated surface potential (see
    :func:`test_pressure_force_and_impulse_force_converge_together`). Measured residual over
    ``|int D dt|`` (3 s, 32 steps per period): 1.03, 0.71, 0.53, 0.43 at 48, 96, 192, 384 panels,
    hardly changed by the time step (0.96 at 128 steps per period on 48 panels). With the drag's
    sign flipped in the coupling residual they are 1.52 and 1.75 (measured): both asserts fail."""
    coarse, fine = _momentum_residual(48), _momentum_residual(192)
    assert fine < 0.65 * coarse, (coarse, fine)
    assert fine < 0.7, (coarse, fine)


def _force_gap(n_panels: int, pose, velocity) -> float:
    """``|F - F_impulse| / |F|`` at the end of a prescribed 0.4 s motion from rest, with
    shedding: the pressure force against the rate of change of the vortical impulse."""
    body = body_frame_foil(joukowski_foil(epsilon=0.445, n_panels=n_panels, chord=0.36))
    run = simulate_prescribed(body, RigidMotion(pose=pose, velocity=velocity), 0.4, 0.02,
                              freestream=0.0, density=1000.0, core_radius=0.018)  # fmt: skip
    return abs(run.force[-1] - run.force_impulse[-1]) / abs(run.force[-1])


@pytest.mark.parametrize(
    ("pose", "velocity", "ratio"),
    [
        # yaw from rest at 2 rad/s^2 about the centroid; measured gaps 0.114, 0.056, 0.017
        (lambda t: (0.0, 0.0, t * t), lambda t: (0.0, 0.0, 2 * t), 0.6),
        # sway from rest at 0.5 m/s^2; measured gaps 0.078, 0.036, 0.018
        (lambda t: (0.0, 0.25 * t * t, 0.0), lambda t: (0.0, 0.5 * t, 0.0), 0.6),
    ],
    ids=["yaw", "sway"],
)
def test_pressure_force_and_impulse_force_converge_together(pose, velocity, ratio):
    """No missing term in the pressure force: on the thick cusped foil with shedding, the
    pressure force and ``-dP/dt + rho A dV_c/dt`` differ by 11% (yaw) and 8% (sway) at 48
    panels, and the gap shrinks by about half for each fourfold refinement (to 1.7% at 768
    panels); at 0.4 s the impulsive start's acyclic flow round the cusp still dominates it."""
    gaps = [_force_gap(n, pose, velocity) for n in (48, 192, 768)]
    assert gaps[1] < ratio * gaps[0], gaps
    assert gaps[2] < ratio * gaps[1], gaps
    assert gaps[2] < 0.025, gaps


def test_pressure_force_matches_impulse_force_in_combined_sway_and_yaw():
    """Sway and yaw together (the free swimmer's motion): the rigid-motion term ``|V|^2/2`` of
    the body-frame Bernoulli equation now loads the body (it integrates to zero for pure sway
    or pure yaw about the centroid). Measured gaps 1.3%, 2.1% at 48, 192 panels (2.0% at 768
    panels, then 0.76%, 0.29% as dt is halved twice: the remainder is first order in dt); with
    that term dropped from the pressure 10.9% and 11.6%."""
    pose = lambda t: (0.0, 0.25 * t * t, t * t)  # noqa: E731
    velocity = lambda t: (0.0, 0.5 * t, 2 * t)  # noqa: E731
    gaps = [_force_gap(n, pose, velocity) for n in (48, 192)]
    assert max(gaps) < 0.035, gaps


@pytest.mark.slow
def test_converges_in_the_time_step(swimmer):
    """Halving dt: the mean u_x over the 8th period and omega's amplitude change by less each
    time (first order is a ratio of 1/2: backward Euler and the backward-difference d(phi)/dt;
    measured at 10 s on 48 panels: 0.386, 0.363, 0.353 BL/s, a ratio of 0.44)."""
    means, amps = [], []
    for spp in (16, 32, 64):
        r = simulate_free(
            swimmer, OpenLoop(A=DEFAULT_TORQUE, Omega=OMEGA), 8.0, steps_per_period=spp
        )
        last = slice(r.t.size - 1 - spp, r.t.size - 1)
        means.append(float(np.mean(r.u_x[last])))
        amps.append(0.5 * float(np.ptp(r.omega[last])))
    d1, d2 = abs(means[1] - means[0]), abs(means[2] - means[1])
    assert d2 < 0.7 * d1, means
    assert d2 < 0.05 * means[2]
    # omega's amplitude is already within a few percent at 16 steps per period (measured 1.903,
    # 1.906, 1.863 rad/s: not monotone, so no ratio test)
    assert abs(amps[2] - amps[1]) < 0.03 * amps[2], amps
    assert abs(amps[1] - amps[0]) < 0.03 * amps[2], amps


def test_resume_equals_uninterrupted(tmp_path, swimmer):
    ctrl = IntegralHeading(
        CosineTorque(A=DEFAULT_TORQUE, Omega=OMEGA), K_I=0.5, schedule=0.2, samples_per_period=8
    )
    full = simulate_free(swimmer, ctrl, 1.5, steps_per_period=16)
    store = DirectoryStore(tmp_path / "ck")
    settings = FreeSwimSettings(steps_per_period=16, checkpoint_every=0.25)
    part = simulate_free(swimmer, ctrl, 1.5, settings, store=store, stop_after=13)
    assert not part.stats["complete"] and part.t.size == 13 + 1
    assert (tmp_path / "ck" / "free_swim_checkpoint.npz").is_file()  # the store's file
    # an interruption after the last checkpoint loses at most one interval: checkpoint at step 12
    # (0.25 s = 4 steps) and the stop itself writes one at 13
    resumed = simulate_free(swimmer, ctrl, 1.5, settings, store=store, resume=True)
    assert resumed.stats["resumed_from_step"] == 13
    for name in ("u_x", "v", "omega", "x", "y", "theta", "tau", "circulation"):
        np.testing.assert_array_equal(getattr(resumed, name), getattr(full, name), err_msg=name)
    np.testing.assert_array_equal(resumed.wake_z, full.wake_z)


def test_memory_store_resumes_and_the_old_checkpoint_dir_keyword_warns(tmp_path, swimmer):
    """A MemoryStore resumes like a folder; ``checkpoint_dir=`` (deprecated) still writes the
    folder's checkpoint, with a DeprecationWarning, and resumes from it."""
    ctrl = OpenLoop(A=DEFAULT_TORQUE, Omega=OMEGA)
    full = simulate_free(swimmer, ctrl, 0.5, steps_per_period=16)
    mem = MemoryStore()
    simulate_free(swimmer, ctrl, 0.5, steps_per_period=16, store=mem, stop_after=3)
    assert set(mem.blobs) == {"free_swim_checkpoint.npz"}
    resumed = simulate_free(swimmer, ctrl, 0.5, steps_per_period=16, store=mem, resume=True)
    assert resumed.stats["resumed_from_step"] == 3
    np.testing.assert_array_equal(resumed.u_x, full.u_x)
    d = tmp_path / "old"
    with pytest.warns(DeprecationWarning, match="store"):
        simulate_free(swimmer, ctrl, 0.5, steps_per_period=16, checkpoint_dir=d, stop_after=5)
    assert (d / "free_swim_checkpoint.npz").is_file()
    again = simulate_free(
        swimmer, ctrl, 0.5, steps_per_period=16, store=DirectoryStore(d), resume=True
    )
    assert again.stats["resumed_from_step"] == 5
    np.testing.assert_array_equal(again.u_x, full.u_x)


def test_resume_rejects_a_foreign_checkpoint(swimmer):
    store = MemoryStore()
    simulate_free(
        swimmer, OpenLoop(A=1.0, Omega=OMEGA), 0.5, steps_per_period=16, store=store, stop_after=3
    )
    with pytest.raises(InvalidParameterError, match="settings differ"):
        simulate_free(
            swimmer,
            OpenLoop(A=2.0, Omega=OMEGA),
            0.5,
            steps_per_period=16,
            store=store,
            resume=True,
        )


def test_settings_object_and_keyword_shorthand_are_one_call(swimmer):
    """``settings=FreeSwimSettings(...)`` and its fields as keywords run the same simulation;
    an unknown keyword is a TypeError naming the fields."""
    ctrl = OpenLoop(A=DEFAULT_TORQUE, Omega=OMEGA)
    a = simulate_free(swimmer, ctrl, 0.25, FreeSwimSettings(steps_per_period=16, tol=1e-9))
    b = simulate_free(swimmer, ctrl, 0.25, steps_per_period=16, tol=1e-9)
    np.testing.assert_array_equal(a.u_x, b.u_x)
    assert a.stats["tol"] == 1e-9 and FreeSwimSettings().coupling_tol == STRONG_TOL
    assert FreeSwimSettings(coupling="legacy").coupling_tol == 1e-8
    with pytest.raises(TypeError, match="far_wake_every"):
        simulate_free(swimmer, ctrl, 0.25, step_per_period=16)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"steps_per_period": 4}, "steps_per_period"),
        ({"coupling": "loose"}, "coupling"),
        ({"tol": 0.0}, "tol"),
        ({"resume": True}, "store"),
        ({"max_iterations": 1}, "max_iterations"),
        ({"far_wake_every": 0}, "far_wake_every"),
        ({"checkpoint_every": -1.0}, "checkpoint_every"),
        ({"stop_after": 0}, "stop_after"),
    ],
)
def test_bad_arguments(swimmer, kwargs, name):
    with pytest.raises(InvalidParameterError) as exc:
        simulate_free(swimmer, OpenLoop(A=1.0, Omega=OMEGA), 1.0, **kwargs)
    assert exc.value.name == name


def test_bad_swimmer_and_controller(swimmer):
    with pytest.raises(InvalidParameterError):
        simulate_free("foil", OpenLoop(A=1.0, Omega=OMEGA), 1.0)
    with pytest.raises(InvalidParameterError) as exc:
        simulate_free(swimmer, object(), 1.0)
    assert exc.value.name == "controller"
    with pytest.raises(InvalidParameterError) as exc:  # 10 samples/period on 16 steps/period
        simulate_free(
            swimmer,
            IntegralHeading(CosineTorque(A=1.0, Omega=OMEGA), K_I=0.1, samples_per_period=10),
            1.0,
            steps_per_period=16,
        )
    assert exc.value.name == "controller.sample_time"
    with pytest.raises(InvalidParameterError) as exc:
        FreeSwimmer(foil=swimmer.foil, mass=-1.0)
    assert exc.value.name == "mass"
    with pytest.raises(InvalidParameterError) as exc:
        FreeSwimmer(foil=swimmer.foil, wake_method="tree")
    assert exc.value.name == "wake_method"
    with pytest.raises(InvalidParameterError) as exc:
        FreeSwimmer(foil=swimmer.foil, drag_linear=-1)
    assert exc.value.name == "drag_linear"


def test_period_averages_are_the_sleighs_type(short_run):
    """One period-averages type: the foil's record returns the sleigh's PeriodAverages (its
    former dict keys still read, with a DeprecationWarning, for one round), and its mean
    heading is the trapezoid mean of theta over each whole period."""
    from swimopt.sleigh import PeriodAverages

    pa = short_run.period_averages()
    assert type(pa) is PeriodAverages
    N = short_run.steps_per_period
    th = short_run.theta[: N + 1]
    assert pa.mean_heading[0] == pytest.approx((th.sum() - 0.5 * (th[0] + th[-1])) / N, rel=1e-12)
    assert pa.t_end[0] == pytest.approx(short_run.period)
    with pytest.warns(DeprecationWarning, match="mean_speed"):
        np.testing.assert_array_equal(pa["mean_speed"], pa.mean_speed)
    with pytest.raises(KeyError):
        pa["mean_speed_bl"]  # now pa.mean_speed / run.chord
