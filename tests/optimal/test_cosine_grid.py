"""optimize_gait's cosine grid (issue 22: without xarray) has the numbers of
``harmonic_balance_grid``, the public grid it replaced, point for point."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import swimopt as so

OPT = importlib.import_module("swimopt.optimal.optimize")
P = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


@pytest.mark.parametrize("slip", [so.Slip(), so.Slip(A_y=0.03, B_y=0.03)])
def test_balance_grid_is_harmonic_balance_grid(slip):
    pb = OPT._problem(
        P, 1.0, 1.0, "max_speed", "piecewise", 1, slip=slip, v_target=None, turn_rate=0.0,
        free_period=True, anchor_phase=False, rotor_inertia=None, rotor_speed_max=None,
        stability_margin=None, negative_power="counts", intervals=32, degree=4,
        scheme="legendre",
    )  # fmt: skip
    A = np.linspace(1 / 41, 1.0, 41)
    W = np.geomspace(1 / OPT.PERIOD_RANGE, OPT.PERIOD_RANGE, 13)
    ds = so.harmonic_balance_grid(P, A, W, slip=slip, harmonics=6, accuracy="ignore")
    speed, B_w = OPT._balance_grid(pb, A, W, 6)
    # to round-off: the public grid's Newton and (18) run in compiled C (periodic/_hb_kernel),
    # in another order of summation (measured: 5e-16 absolute, 4e-14 relative)
    np.testing.assert_allclose(speed, ds["mean_speed"].values, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(B_w, ds["B_w"].values, rtol=1e-12, atol=1e-15)
