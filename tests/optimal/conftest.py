"""Shared fixtures of the optimal-control tests."""

import math

import pytest

from swimopt.optimal.turn import optimal_turn
from swimopt.sleigh import SleighParams, Slip


@pytest.fixture(scope="session")
def fig2_fastest_turn():
    """The minimum-time 90 degree turn of the Fig. 3 sleigh (affine slip, v = 0.2, |tau| <= 1),
    solved once for the files that use it."""
    return optimal_turn(
        SleighParams(m=1, b=1, c=0.5, I=1),
        1.0,
        angle=math.pi / 2,
        v_ref=0.2,
        tau_max=1.0,
        slip=Slip(A_y=0.03, B_y=0.03),
    )
