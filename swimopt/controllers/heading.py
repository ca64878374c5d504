"""Heading schedules and the integral heading law of eqs. (19)-(20)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validation import check_int, check_real, check_sequence
from ..errors import InvalidParameterError
from ..torque import (
    CosineTorque,
    HeadingErrorWindow,
    PlantState,
    TorqueCommand,
    reference_heading,
)

__all__ = ["HeadingSchedule", "IntegralHeading"]


@dataclass(frozen=True, kw_only=True)
class HeadingSchedule:
    """A piecewise-constant reference heading ``theta_r(t)``.

    Parameters
    ----------
    times
        Switching times, increasing, the first 0 [time].
    headings
        The reference heading from each switching time on [rad].

    Examples
    --------
    Hold 0 degrees, then turn to 90 degrees at t = 60:

    >>> schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (60.0, 90.0)])
    """

    times: tuple[float, ...]
    headings: tuple[float, ...]

    def __post_init__(self) -> None:
        raw_t = check_sequence("times", self.times)
        raw_h = check_sequence("headings", self.headings)
        times = tuple(check_real(f"times[{i}]", t, low=0.0) for i, t in enumerate(raw_t))
        headings = tuple(check_real(f"headings[{i}]", h) for i, h in enumerate(raw_h))
        if not times:
            raise InvalidParameterError("times", self.times, "at least one switching time")
        if len(times) != len(headings):
            raise InvalidParameterError(
                "headings", self.headings, f"as many entries as times ({len(times)})"
            )
        if times[0] != 0.0:
            raise InvalidParameterError("times[0]", times[0], "0 (the schedule starts at t=0)")
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise InvalidParameterError("times", times, "strictly increasing")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "headings", headings)

    @classmethod
    def constant(cls, heading: float = 0.0) -> HeadingSchedule:
        """A single reference heading [rad] for all time."""
        return cls(times=(0.0,), headings=(heading,))

    @staticmethod
    def validate_steps(steps, name: str = "headings") -> tuple[tuple[float, float], ...]:
        """``[[time, heading_deg], ...]`` (a problem file's form) as validated float pairs."""
        try:
            pairs = tuple((float(t), float(h)) for t, h in steps)
        except (TypeError, ValueError):
            allowed = "a list of [time, heading_deg] pairs"
            raise InvalidParameterError(name, steps, allowed) from None
        HeadingSchedule.from_degrees(pairs)  # checks times and headings
        return pairs

    @classmethod
    def of(cls, value: object, name: str = "schedule") -> HeadingSchedule:
        """``value`` as a schedule: a :class:`HeadingSchedule` as it is, or
        ``[[time, heading_deg], ...]`` (a problem file's form) converted; errors name
        ``name``."""
        if isinstance(value, HeadingSchedule):
            return value
        return cls.from_degrees(cls.validate_steps(value, name))

    @classmethod
    def from_degrees(cls, steps: Sequence[tuple[float, float]]) -> HeadingSchedule:
        """From ``[(time, heading_in_degrees), ...]``."""
        return cls(
            times=tuple(float(t) for t, _ in steps),
            headings=tuple(math.radians(h) for _, h in steps),
        )

    def __call__(self, t: float | np.ndarray) -> float | np.ndarray:
        """The reference heading at time(s) ``t`` [rad]."""
        return reference_heading(self.times, self.headings, t)

    @property
    def final(self) -> float:
        """The last reference heading [rad]."""
        return self.headings[-1]

    def to_dict(self) -> dict:
        return {"times": list(self.times), "headings_deg": [math.degrees(h) for h in self.headings]}


class IntegralHeading:
    """The torque law ``tau = A cos(Omega t) + tau_I`` of eqs. (19)-(20).

    ``tau_I(t) = -K_I * integral_{t-T}^{t} (theta(s) - theta_r(s)) ds`` with
    ``T = 2 pi / Omega``: the integral of the heading error over the last forcing
    period, i.e. ``T`` times the error of the period-averaged heading. It is
    evaluated from the controller's own samples of ``theta`` with the trapezoidal
    rule, which is spectrally accurate here because the window is one whole period
    of a periodic signal; ``tau_I`` is held between samples.

    Parameters
    ----------
    torque
        The feedforward ``A cos(Omega t)`` (``A`` from speed tracking); its frequency
        sets the window ``T``.
    K_I
        Integral gain [torque/(rad time)], >= 0.
    schedule
        The reference heading; a number is a constant heading [rad].
    samples_per_period
        Feedback updates per forcing period, >= 4.
    """

    def __init__(
        self,
        torque: CosineTorque,
        *,
        K_I: float,
        schedule: HeadingSchedule | float = 0.0,
        samples_per_period: int = 32,
    ) -> None:
        if not isinstance(torque, CosineTorque):
            raise InvalidParameterError("torque", torque, "a swimopt CosineTorque")
        self.torque = torque
        self.A = torque.A
        self.Omega = torque.Omega
        self.K_I = check_real("K_I", K_I, low=0.0)
        if not isinstance(schedule, HeadingSchedule):
            schedule = HeadingSchedule.constant(check_real("schedule", schedule))
        self.schedule = schedule
        self.samples_per_period = check_int("samples_per_period", samples_per_period, low=4)
        self.period = 2.0 * math.pi / self.Omega
        self.sample_time = self.period / self.samples_per_period
        # eq. (19) itself: the window the batch simulator shares (swimopt.torque)
        self._window = HeadingErrorWindow(self.samples_per_period, self.sample_time)

    def reset(self) -> None:
        self._window.reset()

    def window_integral(self) -> float:
        """The trapezoidal integral of the heading error over the last period [rad time]."""
        return float(self._window.integral()[0])

    def command(self, state: PlantState) -> TorqueCommand:
        self._window.push(state.theta - float(self.schedule(state.t)))
        tau_I = float(self._window.torque(self.K_I)[0])  # eq. (19)
        return TorqueCommand(self.A, self.Omega, tau_I)  # eq. (20)

    def __repr__(self) -> str:
        return (
            f"IntegralHeading(A={self.A:.6g}, Omega={self.Omega:.6g}, K_I={self.K_I:.6g}, "
            f"samples_per_period={self.samples_per_period})"
        )
