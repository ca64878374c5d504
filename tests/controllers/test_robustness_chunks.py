"""A Monte Carlo in chunks (``sleigh_range``), joined by ``RobustnessResult.merge``, against
the same draw run in one piece (one batch of all sleighs: a different vectorization)."""

import math

import numpy as np
import pytest

from swimopt.controllers import HeadingSchedule
from swimopt.controllers.robustness import RobustnessResult, draw_sleighs, turn_robustness
from swimopt.errors import InvalidParameterError
from swimopt.sleigh import SleighParams, Slip

NOMINAL = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
KW = dict(
    Omega=1.0,
    schedule=HeadingSchedule.from_degrees([(0.0, 0.0), (40.0, 90.0)]),
    t_final=20 * 2 * math.pi,
    slip=Slip(A_y=0.03, B_y=0.03),
    n=11,
    controllers=("integral",),
)


@pytest.mark.slow  # four designs of the turn: ~40 s on a quiet machine, minutes under load
def test_chunks_joined_equal_the_whole_draw():
    whole = turn_robustness(NOMINAL, 0.2, **KW)
    parts = [turn_robustness(NOMINAL, 0.2, **KW, sleigh_range=r) for r in ((4, 8), (0, 4), (8, 11))]
    joined = RobustnessResult.merge(parts)
    draw = draw_sleighs(NOMINAL, 11, spread=0.2, seed=0)
    np.testing.assert_array_equal(joined.samples[:, 0], [p.m for p in draw])
    np.testing.assert_array_equal(parts[0].samples[:, 3], [p.I for p in draw[4:8]])
    for name, values in whole.metrics["integral"].items():
        # one batch of 11 and batches of 4, 4, 3: the same arithmetic per sleigh
        np.testing.assert_allclose(
            joined.metrics["integral"][name], values, rtol=1e-10, atol=1e-12, err_msg=name
        )
    assert joined.settings["sleigh_range"] == [0, 11]
    assert joined.summary() == whole.summary()


@pytest.mark.slow
def test_chunks_that_do_not_tile_the_draw_are_refused():
    a = turn_robustness(NOMINAL, 0.2, **KW, sleigh_range=(0, 4))
    c = turn_robustness(NOMINAL, 0.2, **KW, sleigh_range=(5, 11))
    with pytest.raises(InvalidParameterError, match="tiling"):
        RobustnessResult.merge([a, c])
    other = turn_robustness(NOMINAL, 0.2, **(KW | {"seed": 3}), sleigh_range=(4, 11))
    with pytest.raises(InvalidParameterError, match="parts"):
        RobustnessResult.merge([a, other])


@pytest.mark.parametrize("bad", [(0, 0), (3, 2), (0, 12), (-1, 4), (1, 2, 3), "0:4"])
def test_sleigh_range_validation(bad):
    with pytest.raises(InvalidParameterError, match="sleigh_range"):
        turn_robustness(NOMINAL, 0.2, **KW, sleigh_range=bad)
