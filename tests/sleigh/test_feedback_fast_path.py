"""The per-sample fast path of generic feedback (issue 22): ``TorqueLimit`` on floats, the
scalar window of the integral law (19), the one-instant reference lookup and the float
``TorqueCommand``. Each is checked against the array code it replaces, and a saturated
closed loop against a replica of the former numpy controller, sample by sample."""

import math

import numpy as np
import pytest

from swimopt.controllers import IntegralHeading
from swimopt.controllers.heading import HeadingSchedule
from swimopt.controllers.saturation import TorqueLimit
from swimopt.errors import InvalidParameterError
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate
from swimopt.torque import HeadingErrorWindow, PlantState, TorqueCommand, reference_heading

FIG3 = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
TORQUE = CosineTorque(A=1.0, Omega=1.0)


def test_scalar_window_sums_as_the_array_window():
    rng = np.random.default_rng(3)
    h = 2 * math.pi / 16
    scalar = HeadingErrorWindow(16, h)
    array = HeadingErrorWindow(16, np.array([h]))  # one sample time per loop: the array path
    assert scalar.integral()[0] == array.integral()[0] == 0.0
    for e in rng.normal(scale=0.3, size=60).tolist():
        scalar.push(e)
        array.push(np.array([e]))
        # the same sum in the same order: equal to the last bit
        assert scalar.integral()[0] == array.integral()[0]
        assert scalar.torque(0.7)[0] == array.torque(0.7)[0]
    scalar.push(np.float64(0.25))  # a non-float error moves the window into the array
    array.push(np.array([0.25]))
    assert scalar.integral()[0] == array.integral()[0]
    scalar.reset()
    assert scalar.integral()[0] == 0.0


def test_one_instant_reference_is_the_array_lookup():
    times, headings = (0.0, 5.0, 7.5), (0.1, -0.4, 1.2)
    grid = [-1.0, 0.0, 2.0, 5.0, 5.0 + 1e-15, 7.4999, 7.5, 100.0, math.inf]
    expected = reference_heading(times, headings, np.array(grid))
    for t, want in zip(grid, expected, strict=True):
        got = reference_heading(times, headings, t)
        assert isinstance(got, np.float64) and got == want
    # NaN is not an instant: numpy's path (searchsorted puts it after the last time)
    assert reference_heading(times, headings, math.nan) == headings[-1]


def test_float_command_is_the_array_formula():
    cmd = TorqueCommand(0.8, 1.3, -0.05)
    t = np.linspace(-3.0, 40.0, 2001)
    by_float = np.array([cmd(float(x)) for x in t])
    np.testing.assert_allclose(by_float, cmd(t), rtol=0, atol=4e-16)
    for bad in (math.nan, math.inf):
        with pytest.raises(InvalidParameterError, match="offset"):
            TorqueCommand(0.8, 1.3, bad)
    with pytest.raises(InvalidParameterError, match="Omega"):
        TorqueCommand(0.8, -1.0, 0.0)
    assert TorqueCommand.trusted(0.8, 1.3, -0.05) == cmd


class _NumpySaturation:
    """The saturation as it was written before the fast path: numpy on every instant, the
    law's window on arrays, every command through the checking constructor."""

    def __init__(self, law: IntegralHeading, tau_max: float, subdivisions: int) -> None:
        self.law, self.tau_max, self.subdivisions = law, tau_max, subdivisions
        self.Omega = law.Omega
        self.sample_time = law.sample_time / subdivisions
        self.reset()

    def reset(self) -> None:
        self._window = HeadingErrorWindow(
            self.law.samples_per_period, np.array([self.law.sample_time])
        )
        self._k, self._cmd = 0, None

    def _inner(self, state: PlantState) -> TorqueCommand:
        ref = self.law.schedule(np.array([state.t]))[0]
        self._window.push(np.array([state.theta - ref]))
        tau_I = float(self._window.torque(np.array([self.law.K_I]))[0])
        return TorqueCommand(self.law.A, self.law.Omega, tau_I)

    def command(self, state: PlantState) -> TorqueCommand:
        if self._k % self.subdivisions == 0:
            self._cmd = self._inner(state)
        self._k += 1
        cmd = self._cmd

        def at(t: float) -> float:
            return float(cmd.amplitude * np.cos(cmd.Omega * np.asarray(t)) + cmd.offset)

        t0, t1 = state.t, state.t + self.sample_time
        vals = [abs(at(t0)), abs(at(t1))]
        for k in range(
            math.ceil(cmd.Omega * t0 / math.pi), math.floor(cmd.Omega * t1 / math.pi) + 1
        ):
            vals.append(abs(at(k * math.pi / cmd.Omega)))
        if max(vals) <= self.tau_max:
            return cmd
        mid = at(0.5 * (t0 + t1))
        return TorqueCommand(0.0, self.Omega, min(max(mid, -self.tau_max), self.tau_max))


@pytest.mark.parametrize("subdivisions", [1, 4])
def test_saturated_loop_is_the_former_numpy_loop(subdivisions):
    """20 periods of the benchmark's saturated integral law (a turn at t = 30, |tau| <= 1.1,
    a third of the sub-samples clipped): the same trajectory as the numpy replica."""
    schedule = HeadingSchedule(times=(0.0, 30.0), headings=(0.3, 1.0))

    def law() -> IntegralHeading:
        return IntegralHeading(TORQUE, K_I=0.5, schedule=schedule, samples_per_period=32)

    fast = TorqueLimit(law(), 1.1, subdivisions=subdivisions)
    t_final = 20 * TORQUE.period
    a = simulate(FIG3, fast, t_final, slip=SLIP)
    b = simulate(FIG3, _NumpySaturation(law(), 1.1, subdivisions), t_final, slip=SLIP)
    assert fast.clipped_steps > 0.1 * a.stats["feedback_steps"]  # the clipping is exercised
    for name in ("u_x", "omega", "x", "y", "theta", "tau"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-13)
