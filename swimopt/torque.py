"""The controller interface: how any torque law talks to any plant.

A plant (the sleigh simulator, the free-swimming foil) asks its controller for a
:class:`TorqueCommand` at the controller's sampling instants, passing the measured
:class:`PlantState`, and applies ``command(t)`` until the next instant. A command is
``A cos(Omega t) + offset``: the oscillating part stays exact between samples, and
the feedback part (the integral heading term, an MPC move) is held (zero-order hold).

The periodic forcing :class:`CosineTorque` and the open-loop law :class:`OpenLoop`
live here too. This module is at the ground of the package (it imports only the
ground-level validation helpers), so the foil can be driven by a sleigh-designed
controller, and take a ``CosineTorque``, without knowing of sleighs.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass
from typing import Protocol, overload, runtime_checkable

import numpy as np

from ._validation import check_array, check_int, check_real
from .errors import InvalidParameterError

__all__ = [
    "MAX_AMPLITUDE",
    "MAX_OMEGA",
    "Controller",
    "CosineTorque",
    "HeadingErrorWindow",
    "OpenLoop",
    "PlantState",
    "TorqueCommand",
    "check_amplitude",
    "check_frequency",
    "reference_heading",
]

#: the largest accepted forcing frequency [rad/time]. The paper's maps stop at
#: Omega = 5 and a robot swims at a few Hz; at 1e4 one simulated second is already
#: ~1,600 periods (seconds of CVODES per second of motion), and beyond ~1e150 the
#: balance equations overflow. Raise it (``swimopt.torque.MAX_OMEGA = ...``) for a
#: legitimately faster forcing.
MAX_OMEGA = 1e4

#: the largest accepted torque amplitude ``|A|`` [torque]. The time CVODES needs grows with
#: ``|A|`` (0.6 s for 5 s of motion at ``|A| = 1e7`` on the reference sleigh, minutes at 1e70)
#: and the balance overflows near 1e150. Raise it (``swimopt.torque.MAX_AMPLITUDE =
#: ...``) for a legitimately stronger forcing.
MAX_AMPLITUDE = 1e8


def check_frequency(name: str, value: object) -> float:
    """``value`` as a forcing frequency in ``(0, MAX_OMEGA]``, or
    :class:`~swimopt.errors.InvalidParameterError` stating the bound."""
    Omega = check_real(name, value, low=0.0, low_open=True)
    if Omega > MAX_OMEGA:
        raise InvalidParameterError(
            name, value, f"in (0, {MAX_OMEGA:g}] (raise swimopt.torque.MAX_OMEGA for more)"
        )
    return Omega


def check_amplitude(name: str, value: object) -> float:
    """``value`` as a torque amplitude in ``[-MAX_AMPLITUDE, MAX_AMPLITUDE]``, or
    :class:`~swimopt.errors.InvalidParameterError` stating the bound."""
    A = check_real(name, value)
    if abs(A) > MAX_AMPLITUDE:
        raise InvalidParameterError(
            name,
            value,
            f"in [-{MAX_AMPLITUDE:g}, {MAX_AMPLITUDE:g}] "
            "(raise swimopt.torque.MAX_AMPLITUDE for more)",
        )
    return A


@dataclass(frozen=True, kw_only=True)
class CosineTorque:
    """The periodic torque of the reaction wheel, ``tau(t) = A cos(Omega t)``.

    Parameters
    ----------
    A
        Amplitude [torque]; finite, ``|A| <= MAX_AMPLITUDE`` (``A -> -A`` mirrors the motion).
    Omega
        Angular frequency [rad/time], in ``(0, MAX_OMEGA]``.
    """

    A: float
    Omega: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "A", check_amplitude("A", self.A))
        object.__setattr__(self, "Omega", check_frequency("Omega", self.Omega))

    @property
    def period(self) -> float:
        """The forcing period ``T = 2 pi / Omega``."""
        return 2.0 * math.pi / self.Omega

    def __call__(self, t: float | np.ndarray) -> float | np.ndarray:
        return self.A * np.cos(self.Omega * np.asarray(t))

    def to_dict(self) -> dict[str, float]:
        return {"A": self.A, "Omega": self.Omega}


@dataclass(frozen=True, slots=True)
class PlantState:
    """The measured state handed to a controller.

    Attributes
    ----------
    t
        Time [time].
    u_x
        Longitudinal body velocity [length/time].
    omega
        Angular velocity [rad/time].
    x, y
        Position in the plane [length].
    theta
        Heading, unwrapped [rad].
    """

    t: float
    u_x: float
    omega: float
    x: float
    y: float
    theta: float

    def __post_init__(self) -> None:
        # a NaN state handed to a controller would come back as a NaN torque
        for name in ("t", "u_x", "omega", "x", "y", "theta"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))

    @classmethod
    def from_vector(cls, t: float, s) -> PlantState:
        """From ``(u_x, omega, x, y, theta)``."""
        return cls(float(t), float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(s[4]))


@dataclass(frozen=True, slots=True)
class TorqueCommand:
    """The torque ``tau(t) = amplitude cos(Omega t) + offset``, held until the next sample.

    Attributes
    ----------
    amplitude
        The oscillating amplitude ``A`` [torque].
    Omega
        Its angular frequency [rad/time].
    offset
        The held feedback part [torque].
    """

    amplitude: float
    Omega: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        # a controller's NaN (a failed solve) stops here, not in the integrator. Three finite
        # floats (what the controllers hand over, several times per sample) need no
        # conversion: checked inline, the three calls below were a tenth of a saturated
        # feedback sample (profiled)
        a, w, off = self.amplitude, self.Omega, self.offset
        if type(a) is float and type(w) is float and type(off) is float:
            if _isfinite(a) and _isfinite(w) and _isfinite(off) and w >= 0.0:
                return
        object.__setattr__(self, "amplitude", check_real("amplitude", self.amplitude))
        object.__setattr__(self, "Omega", check_real("Omega", self.Omega, low=0.0))
        object.__setattr__(self, "offset", check_real("offset", self.offset))

    @overload
    def __call__(self, t: float) -> float: ...
    @overload
    def __call__(self, t: np.ndarray) -> np.ndarray: ...
    def __call__(self, t: float | np.ndarray) -> float | np.ndarray:
        # one instant gives a number (the saturation's peak search), a grid an array; a
        # float instant on floats (numpy's scalar path cost 20 us a call, profiled)
        if type(t) is float:
            return self.amplitude * math.cos(self.Omega * t) + self.offset
        return self.amplitude * np.cos(self.Omega * np.asarray(t)) + self.offset

    @classmethod
    def trusted(cls, amplitude: float, Omega: float, offset: float) -> TorqueCommand:
        """A command from three finite floats a caller has already checked (a controller's
        per-sample fast path: no checks, no conversion). Anything else: the constructor."""
        cmd = object.__new__(cls)
        _SET_AMPLITUDE(cmd, amplitude)
        _SET_OMEGA(cmd, Omega)
        _SET_OFFSET(cmd, offset)
        return cmd


_isfinite = math.isfinite
# the slots' own setters (a frozen dataclass refuses setattr; its slots do not)
_SET_AMPLITUDE, _SET_OMEGA, _SET_OFFSET = (
    TorqueCommand.__dict__[name].__set__ for name in ("amplitude", "Omega", "offset")
)


@runtime_checkable
class Controller(Protocol):
    """What a torque law implements to drive a plant.

    Attributes
    ----------
    Omega
        The forcing frequency [rad/time]; a prescribed slip oscillates at it too.
    sample_time
        The interval between feedback updates [time], or ``None`` for a law that
        never changes (open loop).
    """

    # read-only protocol members, so frozen dataclasses (OpenLoop) conform too
    @property
    def Omega(self) -> float: ...

    @property
    def sample_time(self) -> float | None: ...

    def reset(self) -> None:
        """Forget all history, ready for a new run from ``t = 0``."""

    def command(self, state: PlantState) -> TorqueCommand:
        """The torque to hold from ``state.t`` until the next sample."""


@dataclass(frozen=True, kw_only=True)
class OpenLoop:
    """The periodic torque ``tau(t) = A cos(Omega t)`` with no feedback.

    Parameters
    ----------
    A
        Amplitude [torque], finite, ``|A| <= MAX_AMPLITUDE``.
    Omega
        Angular frequency [rad/time], in ``(0, MAX_OMEGA]``.
    sample_time
        Always ``None``: an open loop never samples.
    """

    A: float
    Omega: float
    sample_time: None = None

    def __post_init__(self) -> None:
        if self.sample_time is not None:
            raise InvalidParameterError(
                "sample_time", self.sample_time, "None (an open loop never samples)"
            )
        object.__setattr__(self, "A", check_amplitude("A", self.A))
        object.__setattr__(self, "Omega", check_frequency("Omega", self.Omega))

    @classmethod
    def from_torque(cls, torque: CosineTorque) -> OpenLoop:
        """From a :class:`CosineTorque`."""
        return cls(A=torque.A, Omega=torque.Omega)

    def reset(self) -> None:
        """Nothing to forget."""

    def command(self, state: PlantState) -> TorqueCommand:
        return TorqueCommand(self.A, self.Omega, 0.0)


def period(Omega: float) -> float:
    """``2 pi / Omega``."""
    return 2.0 * math.pi / Omega


def reference_heading(
    times: tuple[float, ...], headings: tuple[float, ...], t: float | np.ndarray
) -> np.ndarray | np.float64:
    """The piecewise-constant reference heading ``theta_r(t)`` [rad] of a schedule (a numpy
    scalar for one instant, as numpy's indexing gives).

    ``headings[i]`` from ``times[i]`` on (``times`` increasing, the first 0 [time]); before
    ``times[0]`` the first heading. The one lookup of
    :class:`~swimopt.controllers.heading.HeadingSchedule` and of the batch simulator's
    :class:`~swimopt.sleigh.IntegralFeedback`.
    """
    if type(t) is float and t == t:  # one instant (a controller's sample): no arrays
        # bisect_right is searchsorted(side="right") on the increasing times
        return np.float64(headings[max(bisect.bisect_right(times, t) - 1, 0)])
    idx = np.searchsorted(times, np.asarray(t), side="right") - 1
    return np.asarray(headings)[np.clip(idx, 0, None)]


class HeadingErrorWindow:
    """The integral heading law (19), ``tau_I = -K_I int_{t-T}^{t} (theta - theta_r) ds``,
    on sampled errors: the one definition of the scalar controller
    (:class:`~swimopt.controllers.IntegralHeading`) and of the batch simulator
    (:func:`~swimopt.sleigh.simulate_batch`).

    It keeps the last ``samples_per_period + 1`` heading errors (one whole period, both
    ends) of ``n`` independent loops and integrates them with the trapezoidal rule, which
    is spectrally accurate here because the window is one whole period of a periodic
    signal; with fewer than two samples the integral is 0 (the window is filling).

    Parameters
    ----------
    samples_per_period
        Samples per forcing period ``N``, >= 1.
    sample_time
        ``T / N`` [time], > 0: one number, or one per loop, shape ``(n,)``.
    n
        Independent loops (one column each), >= 1.
    """

    def __init__(
        self, samples_per_period: int, sample_time: float | np.ndarray, n: int = 1
    ) -> None:
        self.samples_per_period = check_int("samples_per_period", samples_per_period, low=1)
        n = check_int("n", n, low=1)
        self.sample_time: float | np.ndarray
        if np.ndim(sample_time) == 0:
            self.sample_time = check_real("sample_time", sample_time, low=0.0, low_open=True)
        else:  # one per loop (the batch's sets each have their own period)
            h = check_array("sample_time", sample_time, ndim=1)
            if h.size != n or np.any(h <= 0):
                raise InvalidParameterError("sample_time", sample_time, f"{n} numbers > 0")
            self.sample_time = h
        self._errors = np.zeros((self.samples_per_period + 1, n))
        self._count = 0
        # one loop with one sample time (a scalar controller): the window as a deque of
        # floats, the same sums in the same order without numpy's per-call cost (the
        # array operations were a third of a saturated integral law's sample, profiled)
        self._scalar: deque[float] | None = None
        if n == 1 and isinstance(self.sample_time, float):
            self._scalar = deque(maxlen=self.samples_per_period + 1)

    def reset(self) -> None:
        """Forget every sample."""
        self._errors[:] = 0.0
        self._count = 0
        if self._scalar is not None:
            self._scalar.clear()

    def push(self, error: float | np.ndarray) -> None:
        """Add the heading errors ``theta - theta_r`` [rad] of the ``n`` loops at one sample."""
        if self._scalar is not None and type(error) is float:
            self._scalar.append(error)
            return
        if self._scalar is not None:  # a non-float error: the array path from here on
            self._to_array()
        e = self._errors
        e[:-1] = e[1:]  # oldest first; numpy copies overlapping slices safely
        e[-1] = error
        self._count = min(self._count + 1, e.shape[0])

    def _to_array(self) -> None:
        """Move the scalar window into the array (which then holds every sample)."""
        assert self._scalar is not None
        filled = list(self._scalar)
        self._scalar = None
        self._count = len(filled)
        if filled:
            self._errors[-len(filled) :, 0] = filled

    def _scalar_integral(self, e: deque[float]) -> float:
        """The integral of a scalar window: the array path's sum, term by term."""
        total = 0.0
        for i, x in enumerate(e):
            total = x if i == 0 else total + x  # cumsum's order: e0 + e1 + ... (no 0.0 +)
        assert isinstance(self.sample_time, float)
        return (total - 0.5 * (e[0] + e[-1])) * self.sample_time

    def integral(self) -> np.ndarray:
        """``(n,)``: the trapezoidal integral of the errors over the last period [rad time]."""
        if self._scalar is not None:
            e_s = self._scalar
            return np.array([self._scalar_integral(e_s) if len(e_s) >= 2 else 0.0])
        if self._count < 2:
            return np.zeros(self._errors.shape[1])
        e = self._errors[-self._count :]
        # cumsum: the sum in sample order for every n (e.sum is pairwise for n = 1), so the
        # scalar and the batch loops add in the same order, as the two copies of (19) did
        total = np.cumsum(e, axis=0)[-1]
        return (total - 0.5 * (e[0] + e[-1])) * self.sample_time

    def torque(self, K_I: float | np.ndarray) -> np.ndarray:
        """``(n,)``: the held feedback torque ``tau_I = -K_I * integral`` of eq. (19) [torque]."""
        e_s = self._scalar
        if e_s is not None and type(K_I) is float:
            return np.array([-K_I * (self._scalar_integral(e_s) if len(e_s) >= 2 else 0.0)])
        return -np.asarray(K_I, dtype=float) * self.integral()
