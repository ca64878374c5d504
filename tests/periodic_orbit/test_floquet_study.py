"""The Floquet study as a library call (:func:`~swimopt.periodic.floquet_study.floquet_study`):
one settings object or the keyword shorthand, its map's checkpoint through a store, the
quick transform, and its numbers against the long-simulation means of Fig. 2."""

from __future__ import annotations

import numpy as np
import pytest

from swimopt import CosineTorque, InvalidParameterError, SleighParams, Slip
from swimopt._checkpoint import MemoryStore
from swimopt.periodic.floquet_study import FloquetSettings, floquet_study, quick_settings
from swimopt.periodic.stability_map import CHECKPOINT_KEY

SLEIGH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
#: long direct simulations of the Fig. 2 orbits (CVODES, verified): mean u_x
U0, U0_SLIP = 0.2532158, 0.2543917
SMALL = {
    "grid": 2,
    "A_range": (0.5, 1.0),
    "Omega_range": (0.8, 1.0),
    "refinement_intervals": (8, 16),
    "crosscheck_sets": 2,
    "hb_harmonics": (5,),
    "continuation": False,
}


def test_study_numbers_settings_and_store():
    torque, slip = CosineTorque(A=1.0, Omega=1.0), Slip(A_y=0.03, B_y=0.03)
    store = MemoryStore()
    study = floquet_study(SLEIGH, torque, slip=slip, progress=False, store=store, **SMALL)
    assert study.settings == FloquetSettings(**SMALL)
    assert abs(study.nominal.orbit.u_c - U0) < 1e-7
    assert abs(study.nominal.orbit_slip.u_c - U0_SLIP) < 1e-7
    # the map: grid x grid points, with and without the slip, all converged
    assert study.msum["points"] == 2 * 2 * 2 == study.msum["converged"]
    assert store.read(CHECKPOINT_KEY) is not None  # its rows went to the store
    # the cross-check rows: collocation against CVODES and scipy integrations
    assert max(r["cvodes_difference"] for r in study.cc_rows) < 1e-6
    assert max(r["scipy_difference"] for r in study.cc_rows) < 1e-6
    assert study.bifurcations is None
    # the same settings as one object (and no store): the same numbers
    again = floquet_study(SLEIGH, torque, FloquetSettings(**SMALL), slip=slip, progress=False)
    np.testing.assert_array_equal(
        again.smap.dataset.spectral_radius.values, study.smap.dataset.spectral_radius.values
    )


def test_quick_settings_and_bad_input():
    q = quick_settings(FloquetSettings())
    assert (q.grid, q.refinement_intervals, q.crosscheck_sets, q.continuation_points) == (
        12,
        (8, 16, 32, 64),
        4,
        80,
    )
    with pytest.raises(TypeError, match="quick_grid"):
        floquet_study(SLEIGH, CosineTorque(A=1.0, Omega=1.0), quick_grid=12)
    with pytest.raises(TypeError, match="quick"):
        floquet_study(SLEIGH, CosineTorque(A=1.0, Omega=1.0), quick=True)
    with pytest.raises(InvalidParameterError) as err:
        FloquetSettings(continuation_points=1)
    assert err.value.name == "continuation_points"
    with pytest.raises(InvalidParameterError) as err:
        floquet_study(SLEIGH, (1.0, 1.0))
    assert err.value.name == "torque"
