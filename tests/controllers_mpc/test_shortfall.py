"""Issue 19: an MPC that cannot reach its target says so. With tau_max = 0.8 A (the
square-wave bound's fundamental barely exceeds A) the loop settles below v_ref = 0.2; the
controller warns a TargetShortfallWarning with the reached and target speeds, and its
stats report the reached speed, checked against the CVODES trajectory's own period
averages (an independent measurement of the same run)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from swimopt.controllers.mpc import MPCController
from swimopt.errors import AccuracyWarning, InvalidParameterError, TargetShortfallWarning
from swimopt.sleigh import simulate
from swimopt.torque import CosineTorque


def _mpc(fig3, **kw) -> MPCController:
    return MPCController(
        fig3["params"], CosineTorque(A=fig3["A"], Omega=1.0), v_ref=0.2, slip=fig3["slip"], **kw
    )


def test_an_unreachable_target_is_reported(fig3):
    mpc = _mpc(fig3, tau_max=0.8 * fig3["A"], schedule=0.0)
    with pytest.warns(
        TargetShortfallWarning, match=r"settled at mean speed 0\.19\d+, target v_ref=0\.2"
    ):
        traj = simulate(fig3["params"], mpc, 80.0, slip=fig3["slip"])
    pa = traj.period_averages()
    reached = float(pa.mean_speed[-1])
    assert reached < 0.2 * (1 - 0.005)  # the truth: it does fall short
    summary = mpc.stats.summary()
    assert summary["reached_speed"] == pytest.approx(reached, rel=1e-3)
    assert summary["speed_shortfall"] == pytest.approx((0.2 - reached) / 0.2, rel=0.05)
    assert issubclass(TargetShortfallWarning, AccuracyWarning)  # the app layer lists it


def test_a_reachable_target_is_not_reported(fig3):
    mpc = _mpc(fig3, tau_max=1.1 * fig3["A"], schedule=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", TargetShortfallWarning)
        traj = simulate(fig3["params"], mpc, 60.0, slip=fig3["slip"])
    reached = float(traj.period_averages().mean_speed[-1])
    assert abs(reached - 0.2) < 1e-3
    assert mpc.stats.summary()["reached_speed"] == pytest.approx(reached, rel=1e-3)
    assert np.isfinite(mpc.stats.period_speed).all()


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.1, float("nan")])
def test_speed_tol_is_validated(fig3, bad):
    with pytest.raises(InvalidParameterError, match="speed_tol"):
        _mpc(fig3, speed_tol=bad)
