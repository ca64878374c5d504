"""An actuator torque limit wrapped around any controller: ``tau = sat(command(t))``.

The integral law (19)-(20) knows nothing of a motor's torque limit; a real motor clips
what it is asked for. :class:`TorqueLimit` models that actuator: it passes the inner
controller's command through unchanged wherever ``|A cos(Omega t) + offset| <=
tau_max`` on a whole sub-interval (so the oscillating part stays exact), and on a
sub-interval where the command crosses the limit it holds the clipped value at the
sub-interval's midpoint. Either way ``|tau| <= tau_max`` at every instant.
"""

from __future__ import annotations

import math
from typing import Any

from .._validation import check_int, check_positive, check_real
from ..errors import InvalidParameterError
from ..torque import Controller, PlantState, TorqueCommand

__all__ = ["TorqueLimit"]


def _interval_peak(cmd: TorqueCommand, t0: float, t1: float) -> float:
    """``max |A cos(Omega t) + offset|`` over ``[t0, t1]``: endpoints and interior extrema.

    On the command's floats with :func:`math.cos` (numpy's scalar path was a third of a
    saturated run, profiled); the values are those of ``cmd(t)``.
    """
    A, Omega, offset = cmd.amplitude, cmd.Omega, cmd.offset
    cos = math.cos
    peak = max(abs(A * cos(Omega * t0) + offset), abs(A * cos(Omega * t1) + offset))
    if A != 0.0:
        pi = math.pi
        for k in range(math.ceil(Omega * t0 / pi), math.floor(Omega * t1 / pi) + 1):
            peak = max(peak, abs(A * cos(Omega * (k * pi / Omega)) + offset))
    return peak


class TorqueLimit:
    """Saturate an inner controller's torque at ``|tau| <= tau_max``.

    Parameters
    ----------
    controller
        Any feedback controller (``sample_time`` not ``None``).
    tau_max
        The actuator limit [torque], > 0.
    subdivisions
        Sub-intervals per inner sample, in [1, 64]: the resolution of the clipping.
    """

    def __init__(self, controller: Controller, tau_max: float, *, subdivisions: int = 4) -> None:
        if not isinstance(controller, Controller):  # the runtime-checkable protocol
            raise InvalidParameterError(
                "controller", controller, "an object with the Controller interface"
            )
        if controller.sample_time is None:
            raise InvalidParameterError(
                "controller.sample_time", None, "a feedback controller (not open loop)"
            )
        self.inner = controller
        self.tau_max = check_positive("tau_max", tau_max)
        self.subdivisions = check_int("subdivisions", subdivisions, low=1, high=64)
        self.Omega = controller.Omega
        self._Omega = check_real("controller.Omega", controller.Omega, low=0.0)
        self.sample_time = controller.sample_time / self.subdivisions
        self.reset()

    def reset(self) -> None:
        self.inner.reset()
        self._k = 0
        self._cmd: TorqueCommand | None = None
        self.clipped_steps = 0

    def command(self, state: PlantState) -> TorqueCommand:
        if self._k % self.subdivisions == 0:
            self._cmd = self.inner.command(state)
        self._k += 1
        cmd = self._cmd
        assert cmd is not None  # set above on the first call after reset (_k == 0)
        t0 = float(state.t)
        t1 = t0 + self.sample_time
        tau_max = self.tau_max
        if _interval_peak(cmd, t0, t1) <= tau_max:
            return cmd
        self.clipped_steps += 1
        mid = cmd.amplitude * math.cos(cmd.Omega * (0.5 * (t0 + t1))) + cmd.offset
        # finite floats (the inner command was checked, tau_max at construction): unchecked
        return TorqueCommand.trusted(0.0, self._Omega, min(max(mid, -tau_max), tau_max))

    def __getattr__(self, name: str) -> Any:
        # settings of the inner law (A, K_I, schedule) read through
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def __repr__(self) -> str:
        return f"TorqueLimit({self.inner!r}, tau_max={self.tau_max:.6g})"
