"""SleighEKF and EstimatedMPC on a plant whose b and c are 20% off the model: the filter
must recover the plant's parameters (the reference: the plant's own values) and both MPCs
must then hold the Fig. 3 targets (90 degrees, 0.2)."""

import numpy as np
import pytest

from swimopt.controllers.estimator import EstimatedMPC, SleighEKF
from swimopt.controllers.mpc import MPCController
from swimopt.controllers.realtime import RealTimeMPC
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.sleigh import SleighParams, simulate
from swimopt.torque import CosineTorque, PlantState, TorqueCommand

PLANT = SleighParams(m=1.0, b=1.2, c=0.6, I=1.0)  # the model: b = 1, c = 0.5


def _kw(fig3):
    return {
        "v_ref": 0.2,
        "schedule": fig3["schedule"],
        "slip": fig3["slip"],
        "tau_max": 1.1 * fig3["A"],
    }


def _final_errors(traj):
    pa = traj.period_averages()
    heading = np.max(np.abs(np.degrees(pa.mean_heading[-5:]) - 90.0))
    speed = np.max(np.abs(pa.mean_speed[-5:] / 0.2 - 1.0))
    return heading, speed


@pytest.mark.parametrize("kind", [RealTimeMPC, MPCController])
def test_estimated_mpc_recovers_b_and_c_and_holds_the_targets(fig3, kind):
    ctrl = kind(fig3["params"], CosineTorque(A=fig3["A"], Omega=1.0), **_kw(fig3))
    est = EstimatedMPC(ctrl, SleighEKF(fig3["params"], slip=fig3["slip"]))
    traj = simulate(PLANT, est, 150.0, slip=fig3["slip"])
    m, b, c, alpha = est.estimator.theta
    assert b == pytest.approx(PLANT.b, rel=1e-3)
    assert c == pytest.approx(PLANT.c, rel=2e-3)
    assert m == pytest.approx(PLANT.m, rel=2e-3)
    assert alpha == pytest.approx(PLANT.alpha, rel=1e-3)
    heading, speed = _final_errors(traj)
    assert heading < 0.01
    assert speed < 0.01
    assert np.max(np.abs(traj.tau)) <= 1.1 * fig3["A"]
    # (the nominal model's miss on this plant is small for the converged MPCs: the
    # default RealTimeMPC measured 0.0034 deg / 0.41%, so it is not compared here)


def test_ekf_identifies_the_plant_from_held_random_torques(fig3):
    # open loop, held random torques: the EKF alone against the plant's parameters
    ekf = SleighEKF(fig3["params"], slip=fig3["slip"])
    rng = np.random.default_rng(3)
    taus = rng.uniform(-1.0, 1.0, 80)

    class Held:
        Omega, sample_time = 1.0, ekf.sample_time

        def reset(self):
            self.k, self.last = 0, None

        def command(self, state):
            ekf.update(
                self.last[0] if self.last else state.t, self.last[1] if self.last else 0.0, state
            )
            u = float(taus[min(self.k, taus.size - 1)])
            self.k, self.last = self.k + 1, (state.t, u)
            return TorqueCommand(0.0, 1.0, u)

    simulate(PLANT, Held(), 79 * ekf.sample_time, slip=fig3["slip"])
    np.testing.assert_allclose(ekf.theta, [PLANT.m, PLANT.b, PLANT.c, PLANT.alpha], rtol=5e-3)


def test_bad_inputs_raise(fig3):
    ekf = SleighEKF(fig3["params"], slip=fig3["slip"])
    with pytest.raises(InvalidParameterError):
        SleighEKF(fig3["params"], param_std=0.0)
    with pytest.raises(InvalidParameterError):
        EstimatedMPC("mpc", ekf)  # type: ignore[arg-type]
    rti = RealTimeMPC(
        fig3["params"], CosineTorque(A=fig3["A"], Omega=1.0), v_ref=0.2, samples_per_period=16
    )
    with pytest.raises(InvalidParameterError):
        EstimatedMPC(rti, ekf)  # 8 samples per period against 16
    ekf.update(0.0, 0.0, PlantState(t=0.0, u_x=0.0, omega=0.0, x=0.0, y=0.0, theta=0.0))
    with pytest.raises(InvalidParameterError):  # not one sample later
        ekf.update(0.0, 0.0, PlantState(t=0.3, u_x=0.0, omega=0.0, x=0.0, y=0.0, theta=0.0))


def test_a_diverged_filter_raises_instead_of_handing_on_nan(fig3):
    # a measurement that is no sleigh's (an overflowing state) must not become a model of
    # NaN for the controller: the filter names its divergence and a hint
    ekf = SleighEKF(fig3["params"], slip=fig3["slip"])
    h = ekf.sample_time
    ekf.update(0.0, 0.0, PlantState(t=0.0, u_x=0.1, omega=0.0, x=0.0, y=0.0, theta=0.0))
    with pytest.raises(ConvergenceError, match="diverged") as err:  # the model's products
        for k in range(1, 4):  # of 1e300 states overflow at the second prediction
            huge = PlantState(t=k * h, u_x=1e300, omega=-1e300, x=1e300, y=0.0, theta=0.0)
            ekf.update((k - 1) * h, 0.0, huge)
    assert err.value.hint and "measurement_std" in err.value.hint
