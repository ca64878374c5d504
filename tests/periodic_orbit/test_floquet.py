"""The Floquet analysis: CVODES cross-check, refinement indicator, outputs, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from periodic_references import PARAMETER_SETS, scipy_monodromy

from swimopt.errors import InvalidParameterError
from swimopt.periodic.collocation import periodic_orbit
from swimopt.periodic.floquet import (
    FloquetAnalysis,
    floquet_analysis,
    floquet_multipliers,
    multiplier_distance,
    split_trivial,
    variational_monodromy,
)
from swimopt.sleigh import CosineTorque, Slip


@pytest.mark.parametrize("case", [0, 1, 3, 6, 8])
def test_cvodes_crosscheck_agrees_with_collocation_and_scipy(case):
    params, torque, slip = PARAMETER_SETS[case]
    orbit = periodic_orbit(params, torque, slip=slip)
    fa = floquet_analysis(orbit)
    assert isinstance(fa, FloquetAnalysis)
    assert fa.crosscheck_difference < 1e-8
    assert fa.crosscheck_monodromy_difference < 1e-8
    assert fa.refinement_change < 1e-8
    assert fa.liouville_error < 1e-9
    assert fa.stats["variational_return_gap"] < 1e-8
    # the library's CVODES check against the test's own scipy integration
    _, M_ref = scipy_monodromy(params, torque, slip, orbit.mesh_states[0])
    var = variational_monodromy(orbit)
    assert np.max(np.abs(var.monodromy - M_ref)) < 1e-8


def test_heading_analysis(fig2):
    orbit = periodic_orbit(
        fig2, CosineTorque(A=1.0, Omega=1.0), slip=Slip(A_y=0.03, B_y=0.03), heading=True
    )
    fa = floquet_analysis(orbit, refine_factor=3)
    assert fa.trivial_multiplier_error < 1e-9
    assert len(fa.nontrivial) == 2
    assert fa.crosscheck_difference < 1e-8
    assert fa.is_stable and 0 < fa.spectral_radius < 1
    assert np.all(fa.floquet_exponents.real < 0)
    assert fa.stats["refined_intervals"] == 3 * orbit.intervals


def test_weakly_resolved_mesh_shows_in_refinement_change(fig2):
    orbit = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0), intervals=8, degree=1)
    fa = floquet_analysis(orbit, crosscheck=False)
    assert fa.variational_multipliers is None and fa.crosscheck_difference is None
    # second-order method on 8 intervals: the multipliers move by ~1e-2 on refinement
    assert fa.refinement_change > 1e-3


def test_outputs(fig2, tmp_path):
    orbit = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0))
    fa = floquet_analysis(orbit, refine=False)
    assert fa.refined_multipliers is None
    fa.save(tmp_path)
    data = json.loads((tmp_path / "floquet.json").read_text())
    assert data["is_stable"] is True and len(data["multipliers"]) == 2
    assert fa.plot().axes


def test_helpers():
    M = np.diag([0.1, -2.0, 0.5])
    mu = floquet_multipliers(M)
    assert np.allclose(mu, [-2.0, 0.5, 0.1])
    rest, trivial = split_trivial(np.array([0.3, 1.0 + 1e-12, 0.1]), True)
    assert abs(trivial - 1) < 1e-11 and len(rest) == 2
    assert split_trivial(mu, False)[1] is None
    assert multiplier_distance([1j, -1j], [-1j, 1j]) == 0.0
    with pytest.raises(InvalidParameterError):
        multiplier_distance([1.0], [1.0, 2.0])


def test_bad_input(fig2):
    orbit = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0))
    with pytest.raises(InvalidParameterError) as err:
        floquet_analysis("orbit")
    assert err.value.name == "orbit"
    with pytest.raises(InvalidParameterError) as err:
        floquet_analysis(orbit, refine_factor=1)
    assert err.value.name == "refine_factor"
    with pytest.raises(InvalidParameterError) as err:
        floquet_analysis(orbit, crosscheck="no")
    assert err.value.name == "crosscheck"
    with pytest.raises(InvalidParameterError) as err:
        variational_monodromy(orbit, rtol=0.1)
    assert err.value.name == "rtol"
    with pytest.raises(InvalidParameterError) as err:
        variational_monodromy(None)
    assert err.value.name == "orbit"


@pytest.mark.parametrize("method", ["DOP853", "Radau"])
def test_scipy_variational_helper(fig2, method):
    from swimopt.periodic.floquet import scipy_variational_monodromy

    orbit = periodic_orbit(fig2, CosineTorque(A=1.0, Omega=1.0), slip=Slip(A_y=0.03, B_y=0.03))
    out = scipy_variational_monodromy(orbit, method=method, rtol=1e-11, atol=1e-12)
    _, M_ref = scipy_monodromy(fig2, orbit.torque, orbit.slip, orbit.mesh_states[0])
    assert np.max(np.abs(out.monodromy - M_ref)) < 1e-7
    assert multiplier_distance(out.multipliers, orbit.multipliers) < 1e-7
    with pytest.raises(InvalidParameterError) as err:
        scipy_variational_monodromy(orbit, method="Euler")
    assert err.value.name == "method"
