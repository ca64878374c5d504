"""Collocation of the periodic orbit and its Floquet multipliers against independent
references: a scipy (DOP853) integration of the variational equations, Liouville's
formula, long-simulation and paper values, many-harmonic balance."""

from __future__ import annotations

import numpy as np
import pytest
from periodic_references import PARAMETER_SETS, scipy_monodromy

from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.periodic import harmonic_balance
from swimopt.periodic.collocation import CollocationSettings, PeriodicOrbit, periodic_orbit
from swimopt.periodic.floquet import multiplier_distance
from swimopt.periodic.hb_accuracy import hb_accuracy, orbit_distance
from swimopt.sleigh import CosineTorque, Slip


@pytest.mark.parametrize("case", range(len(PARAMETER_SETS)))
def test_multipliers_match_scipy_variational_equations(case):
    params, torque, slip = PARAMETER_SETS[case]
    orbit = periodic_orbit(params, torque, slip=slip)
    assert orbit.stats["status"] == "converged"
    xT, M_ref = scipy_monodromy(params, torque, slip, orbit.mesh_states[0])
    # the collocation's initial state is periodic for a different integrator too
    assert np.max(np.abs(xT - orbit.mesh_states[0])) < 1e-8
    mu_ref = np.linalg.eigvals(M_ref)
    assert multiplier_distance(orbit.multipliers, mu_ref) < 1e-6
    assert np.max(np.abs(orbit.monodromy - M_ref)) < 1e-6


@pytest.mark.parametrize("case", [0, 1, 3, 6])
def test_liouville_determinant(case):
    params, torque, slip = PARAMETER_SETS[case]
    orbit = periodic_orbit(params, torque, slip=slip)
    closed = np.exp(-torque.period * (params.c / params.m + params.mb * orbit.u_c / params.alpha))
    assert abs(np.linalg.det(orbit.monodromy) - closed) < 1e-9 * max(1.0, closed)


def test_fig2_mean_speeds_match_simulation_and_paper(fig2):
    torque = CosineTorque(A=1.0, Omega=1.0)
    homogeneous = periodic_orbit(fig2, torque)
    affine = periodic_orbit(fig2, torque, slip=Slip(A_y=0.03, B_y=0.03))
    # long direct simulations (CVODES, verified): 0.2532158 and 0.2543917
    assert abs(homogeneous.u_c - 0.2532158) < 1e-7
    assert abs(affine.u_c - 0.2543917) < 1e-7
    # the paper's printed u_0 (4 digits)
    assert abs(homogeneous.u_c - 0.2533) < 2e-4
    assert abs(affine.u_c - 0.2545) < 2e-4
    assert homogeneous.is_stable and affine.is_stable


@pytest.mark.parametrize("slip", [None, Slip(A_y=0.03, B_y=0.03)])
def test_heading_system_trivial_multiplier_and_drift(fig2, slip):
    torque = CosineTorque(A=1.0, Omega=1.0)
    planar = periodic_orbit(fig2, torque, slip=slip)
    orbit = periodic_orbit(fig2, torque, slip=slip, heading=True)
    assert orbit.dimension == 3
    assert orbit.trivial_multiplier_error < 1e-9
    assert abs(orbit.heading_drift) < 1e-9
    assert multiplier_distance(orbit.nontrivial_multipliers, planar.multipliers) < 1e-9
    xT, M_ref = scipy_monodromy(fig2, torque, slip, orbit.mesh_states[0], heading=True)
    assert np.max(np.abs(orbit.monodromy - M_ref)) < 1e-6
    # theta(T) - theta(0) from scipy: the heading returns, the orbit is closed
    assert abs(xT[2] - orbit.mesh_states[0, 2]) < 1e-8


@pytest.mark.parametrize(
    ("scheme", "degree", "order"),
    [("legendre", 2, 4), ("legendre", 3, 6), ("radau", 2, 3), ("radau", 3, 5)],
)
def test_mesh_refinement_rate(fig2, scheme, degree, order):
    """Error at the mesh points against 12-harmonic balance (exponentially accurate here)
    and multiplier error against scipy: log-log slope = the method's order."""
    torque = CosineTorque(A=1.0, Omega=1.0)
    reference = harmonic_balance(fig2, torque, harmonics=12)
    Ns = [8, 16, 32] if degree == 3 else [16, 32, 64]
    state_err, mult_err, speed_err = [], [], []
    for N in Ns:
        orbit = periodic_orbit(fig2, torque, intervals=N, degree=degree, scheme=scheme)
        assert orbit.order == order
        state_err.append(orbit_distance(orbit, reference))
        speed_err.append(abs(orbit.mean_speed - reference.mean_speed))
        _, M_ref = scipy_monodromy(fig2, torque, None, orbit.mesh_states[0])
        mult_err.append(multiplier_distance(orbit.multipliers, np.linalg.eigvals(M_ref)))
    slope = -np.polyfit(np.log(Ns), np.log(state_err), 1)[0]
    mslope = -np.polyfit(np.log(Ns), np.log(mult_err), 1)[0]
    assert abs(slope - order) < 0.3, (state_err, slope)
    assert mslope > order - 0.5, (mult_err, mslope)
    # the mean speed (18) by the collocation's quadrature converges at the same order
    sslope = -np.polyfit(np.log(Ns), np.log(speed_err), 1)[0]
    assert sslope > order - 0.5, (speed_err, sslope)


@pytest.mark.parametrize(
    ("A", "Omega", "slip", "K"),
    [
        (1.0, 1.0, None, 5),
        (1.0, 1.0, Slip(A_y=0.03, B_y=0.03), 5),
        (0.5, 2.0, None, 5),
        (2.0, 1.5, Slip(A_y=0.1, B_y=-0.05), 6),
        (3.0, 0.5, None, 12),
    ],
)
def test_many_harmonic_balance_agrees_with_collocation(fig2, A, Omega, slip, K):
    torque = CosineTorque(A=A, Omega=Omega)
    orbit = periodic_orbit(fig2, torque, slip=slip, intervals=64, degree=5)
    acc = hb_accuracy(orbit, harmonics=(1, K))
    assert acc[K]["orbit_error"] < 1e-6
    assert acc[K]["u_c_error"] < 1e-6
    assert acc[K]["mean_speed_error"] < 1e-6
    # and the one-term balance is visibly worse (it is an approximation)
    assert acc[1]["orbit_error"] > 10 * acc[K]["orbit_error"]


def test_guess_continuation_and_heading_conversion(fig2):
    a = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0))
    b = periodic_orbit(fig2, CosineTorque(A=1.1, Omega=1.05), guess=a, intervals=50, heading=True)
    c = periodic_orbit(
        fig2, CosineTorque(A=1.1, Omega=1.05), guess=b.unknowns, intervals=50, heading=True
    )
    assert b.stats["iterations"] <= 6
    assert c.stats["iterations"] <= 1
    assert np.allclose(b.mesh_states, c.mesh_states, atol=1e-10)


def test_state_interpolation_and_outputs(fig2, tmp_path):
    orbit = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0), heading=True)
    t = orbit.mesh_times
    assert np.allclose(orbit.state(t[:-1]), orbit.mesh_states[:-1], atol=1e-12)
    assert np.allclose(orbit.u_x(t[:-1] + orbit.period), orbit.mesh_states[:-1, 0], atol=1e-12)
    assert orbit.stats["defect"] < 1e-5
    assert orbit.floquet_exponents.real.max() < 0
    d = orbit.to_dict()
    assert d["is_stable"] and len(d["multipliers_real"]) == 3
    orbit.save(tmp_path)
    assert (tmp_path / "periodic_orbit.json").exists()
    assert (tmp_path / "periodic_orbit.csv").read_text().startswith("t,u_x,omega,theta")
    fig = orbit.plot()
    assert fig.axes
    with pytest.raises(AttributeError):
        periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0)).heading_drift  # noqa: B018


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"intervals": 2}, "intervals"),
        ({"intervals": 4.5}, "intervals"),
        ({"degree": 0}, "degree"),
        ({"degree": 12}, "degree"),
        ({"scheme": "lobatto"}, "scheme"),
        ({"heading": 1}, "heading"),
        ({"tol": 0.0}, "tol"),
        ({"tol": 1.0}, "tol"),
        ({"robust": "yes"}, "robust"),
        ({"guess": np.zeros(7)}, "guess"),
        ({"guess": "hb"}, "guess"),
        ({"slip": (0.1, 0.1)}, "slip"),
    ],
)
def test_bad_input_names_the_parameter(fig2, kwargs, name):
    with pytest.raises(InvalidParameterError) as err:
        periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0), **kwargs)
    assert err.value.name == name


def test_settings_object_and_shorthand_are_one_call(fig2):
    torque, slip = CosineTorque(A=1.0, Omega=1.0), Slip(A_y=0.03, B_y=0.03)
    settings = CollocationSettings(intervals=24, degree=3, scheme="radau")
    a = periodic_orbit(fig2, torque, settings, slip=slip)
    b = periodic_orbit(fig2, torque, slip=slip, intervals=24, degree=3, scheme="radau")
    c = periodic_orbit(
        fig2, torque, CollocationSettings(), slip=slip, intervals=24, degree=3, scheme="radau"
    )
    assert (a.intervals, a.degree, a.scheme) == (24, 3, "radau")
    assert np.array_equal(a.unknowns, b.unknowns) and np.array_equal(a.unknowns, c.unknowns)
    # the long direct simulation's mean u_x (CVODES, as above), to the coarse mesh's accuracy
    assert abs(a.u_c - 0.2543917) < 1e-5
    with pytest.raises(TypeError, match="intervalls"):
        periodic_orbit(fig2, torque, intervalls=24)  # a typo is no silent default
    with pytest.raises(InvalidParameterError) as err:
        periodic_orbit(fig2, torque, {"intervals": 24})
    assert err.value.name == "settings"
    with pytest.raises(InvalidParameterError) as err:
        CollocationSettings(solver="lm")
    assert err.value.name == "solver"
    with pytest.raises(InvalidParameterError) as err:
        CollocationSettings(accuracy="loud")
    assert err.value.name == "accuracy"


def test_bad_main_arguments(fig2):
    with pytest.raises(InvalidParameterError) as err:
        periodic_orbit({"m": 1}, CosineTorque(A=1.0, Omega=1.0))
    assert err.value.name == "params"
    with pytest.raises(InvalidParameterError) as err:
        periodic_orbit(fig2, (1.0, 1.0))
    assert err.value.name == "torque"


def test_failed_solve_raises_convergence_error(fig2):
    # a tolerance below round-off cannot be met by Newton or IPOPT: a genuine failure
    with pytest.raises(ConvergenceError) as err:
        periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0), intervals=8, degree=2, tol=1e-30)
    assert "ipopt" in err.value.status
    with pytest.raises(ConvergenceError) as err:
        periodic_orbit(
            fig2, CosineTorque(A=1.0, Omega=1.0), intervals=8, degree=2, tol=1e-30, robust=False
        )
    assert err.value.status.startswith("newton")


def test_result_is_frozen(fig2):
    orbit = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0))
    assert isinstance(orbit, PeriodicOrbit)
    with pytest.raises(AttributeError):
        orbit.degree = 3


@pytest.mark.parametrize("heading", [False, True])
def test_ipopt_path_gives_the_same_orbit(fig2, heading):
    torque, slip = CosineTorque(A=1.0, Omega=1.0), Slip(A_y=0.03, B_y=0.03)
    newton = periodic_orbit(fig2, torque, slip=slip, heading=heading, intervals=20)
    ipopt = periodic_orbit(fig2, torque, slip=slip, heading=heading, intervals=20, solver="ipopt")
    assert ipopt.stats["solver"] == "ipopt" and newton.stats["solver"] == "newton"
    assert np.max(np.abs(ipopt.mesh_states - newton.mesh_states)) < 1e-10
    assert multiplier_distance(ipopt.multipliers, newton.multipliers) < 1e-10
    with pytest.raises(InvalidParameterError) as err:
        periodic_orbit(fig2, torque, solver="kinsol")
    assert err.value.name == "solver"


def test_ipopt_rescues_a_poor_start(fig2):
    # a start far from the orbit (the orbit of a 20x weaker torque, scaled up): Newton
    # alone may wander; the robust path must still land on the same orbit
    torque = CosineTorque(A=4.0, Omega=0.4)
    reference = periodic_orbit(fig2, torque, intervals=60, degree=5)
    poor = periodic_orbit(fig2, CosineTorque(A=0.2, Omega=0.4), intervals=60, degree=5)
    orbit = periodic_orbit(fig2, torque, intervals=60, degree=5, guess=poor.unknowns * 5)
    assert np.max(np.abs(orbit.mesh_states - reference.mesh_states)) < 1e-8
