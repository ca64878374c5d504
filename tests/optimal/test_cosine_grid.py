"""optimize_gait's cosine grid (issue 22: without xarray) has the numbers of
``harmonic_balance_grid``, the public grid it replaced, point for point."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import swimopt as so
from swimopt.optimal import GaitSettings

OPT = importlib.import_module("swimopt.optimal.optimize")
P = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


@pytest.mark.parametrize("slip", [so.Slip(), so.Slip(A_y=0.03, B_y=0.03)])
def test_balance_grid_is_harmonic_balance_grid(slip):
    settings = GaitSettings(tau_max=1.0, free_period=True)
    pb = OPT._problem(P, 1.0, settings, slip)
    A = np.linspace(1 / 41, 1.0, 41)
    W = np.geomspace(1 / OPT.PERIOD_RANGE, OPT.PERIOD_RANGE, 13)
    ds = so.harmonic_balance_grid(P, A, W, slip=slip, harmonics=6, accuracy="ignore")
    speed, Z = OPT._balance_grid(pb, A, W, 6)
    # to round-off: the public grid's Newton and (18) run in compiled C (periodic/_hb_kernel),
    # in another order of summation (measured: 5e-16 absolute, 4e-14 relative)
    np.testing.assert_allclose(speed, ds["mean_speed"].values, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(Z, ds["coefficients"].values, rtol=1e-12, atol=1e-15)
