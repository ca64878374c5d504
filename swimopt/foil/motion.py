"""Body kinematics and prescribed rigid motions.

:class:`BodyKinematics` is the state of the body at one instant: the pose of the body frame in the
inertial frame (the fluid at rest at infinity) and its velocities and accelerations, the
velocities given in **body-frame components**. It is what the solver step
(:meth:`swimopt.foil.solver.PanelSolver.advance`) takes, whether it comes from a prescribed motion
(here) or, for the free swimmer, from trial values of unknown velocities iterated within a step.

Prescribed motions are objects with a method ``kinematics(t) -> BodyKinematics``. The aerodynamic
motions (:class:`Pitch`, :class:`Plunge`, :class:`PitchRamp`, :class:`PitchPlunge`) are stated
relative to a frame translating at the free-stream speed: the body moves at ``-U`` along the
inertial x-axis, so the relative flow comes from the left, and its motion is described by the
angle of attack ``alpha(t)`` (nose up positive, rad) about a pivot on the chord and a plunge
``h(t)`` (upwards positive, m). The body frame is then rotated by ``theta = -alpha``.
:class:`RigidMotion` takes arbitrary pose functions of time.

Units: SI (m, s, rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import check_positive, check_real
from ..errors import InvalidParameterError

__all__ = [
    "BodyKinematics",
    "Pitch",
    "PitchPlunge",
    "PitchRamp",
    "Plunge",
    "PrescribedMotion",
    "RigidMotion",
    "Steady",
]


@dataclass(frozen=True, kw_only=True)
class BodyKinematics:
    """Pose, velocity and acceleration of the body frame at one instant.

    Parameters
    ----------
    t
        Time (s).
    x, y
        Inertial position of the body-frame origin (m).
    theta
        Heading: angle from the inertial x-axis to the body x-axis, counter-clockwise (rad).
    u, v
        Velocity of the body-frame origin in body-frame components (m/s).
    omega
        Angular velocity, counter-clockwise (rad/s).
    du, dv, domega
        Time derivatives of ``u``, ``v`` (m/s^2, body components) and ``omega`` (rad/s^2). Not used
        by the prescribed-motion solver (it takes d(phi)/dt by backward difference), kept for the
        free swimmer's added-mass coupling.
    """

    t: float
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    u: float = 0.0
    v: float = 0.0
    omega: float = 0.0
    du: float = 0.0
    dv: float = 0.0
    domega: float = 0.0

    def __post_init__(self) -> None:
        for name in ("t", "x", "y", "theta", "u", "v", "omega", "du", "dv", "domega"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))

    @classmethod
    def trusted(
        cls,
        *,
        t: float,
        x: float,
        y: float,
        theta: float,
        u: float,
        v: float,
        omega: float,
        du: float,
        dv: float,
        domega: float,
    ) -> BodyKinematics:
        """The same without the validation of each field: for values a solver computed itself
        (Python floats, finite: the free swimmer's trial kinematics, checked by its residual),
        several times per time step, where the ten checks cost a tenth of a flow solve."""
        kin = object.__new__(cls)
        values = {
            "t": t,
            "x": x,
            "y": y,
            "theta": theta,
            "u": u,
            "v": v,
            "omega": omega,
            "du": du,
            "dv": dv,
            "domega": domega,
        }
        for name, value in values.items():
            object.__setattr__(kin, name, float(value))
        return kin

    def point_velocity(self, z_body: np.ndarray | complex) -> np.ndarray:
        """Velocity (complex, body components) of body points ``z_body`` (complex, body frame)."""
        return (self.u + 1j * self.v) + 1j * self.omega * np.asarray(z_body)

    def to_body(self, z_inertial: np.ndarray) -> np.ndarray:
        """Inertial points (complex) to body-frame coordinates."""
        return (np.asarray(z_inertial) - (self.x + 1j * self.y)) * np.exp(-1j * self.theta)

    def to_inertial(self, z_body: np.ndarray | complex) -> np.ndarray:
        """Body-frame points (complex) to inertial coordinates."""
        return np.asarray(z_body) * np.exp(1j * self.theta) + (self.x + 1j * self.y)

    def rotate_to_inertial(self, v_body: np.ndarray) -> np.ndarray:
        """Body-frame vector components (complex) to inertial components."""
        return np.asarray(v_body) * np.exp(1j * self.theta)


class PrescribedMotion:
    """Base class of prescribed motions: subclasses give ``kinematics(t)``.

    Subclasses defined by ``alpha(t)`` and ``h(t)`` implement :meth:`_alpha_h`, returning
    ``(alpha, dalpha, ddalpha, h, dh, ddh)``; the pivot is at body point ``pivot`` (m).
    """

    pivot: float = 0.0

    def _alpha_h(self, t: float) -> tuple[float, float, float, float, float, float]:
        raise NotImplementedError

    def kinematics(self, t: float, *, freestream: float = 1.0) -> BodyKinematics:
        """Body kinematics at time ``t`` (s) with the body advancing at ``freestream`` (m/s)."""
        a, da, dda, h, dh, ddh = self._alpha_h(t)
        theta, w, dw = -a, -da, -dda
        # the pivot moves at (-U, dh); the origin is at pivot - R(theta) p
        p = complex(self.pivot, 0.0)
        e = np.exp(1j * theta)
        zp = complex(-freestream * t, h)
        vp = complex(-freestream, dh)
        ap = complex(0.0, ddh)
        zo = zp - e * p
        vo = vp - 1j * w * e * p
        ao = ap - (1j * dw - w**2) * e * p
        # body components of the origin velocity, and d/dt of those components
        vb = vo * np.conj(e)
        ab = ao * np.conj(e) - 1j * w * vb
        return BodyKinematics(
            t=float(t),
            x=zo.real,
            y=zo.imag,
            theta=theta,
            u=vb.real,
            v=vb.imag,
            omega=w,
            du=ab.real,
            dv=ab.imag,
            domega=dw,
        )


@dataclass(frozen=True, kw_only=True)
class Steady(PrescribedMotion):
    """Constant angle of attack ``alpha`` (rad) from the start (an impulsive start)."""

    alpha: float = 0.0
    pivot: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", check_real("alpha", self.alpha, low=-1.6, high=1.6))
        object.__setattr__(self, "pivot", check_real("pivot", self.pivot))

    def _alpha_h(self, t: float) -> tuple[float, float, float, float, float, float]:
        return self.alpha, 0.0, 0.0, 0.0, 0.0, 0.0


@dataclass(frozen=True, kw_only=True)
class Pitch(PrescribedMotion):
    """Pitch ``alpha(t) = mean + amplitude sin(2 pi frequency t + phase)`` (rad) about ``pivot``.

    Parameters
    ----------
    amplitude
        Pitch amplitude (rad), >= 0.
    frequency
        Frequency (Hz), > 0.
    pivot
        Pivot position on the body x-axis (m).
    mean, phase
        Mean angle (rad) and phase (rad).
    """

    amplitude: float
    frequency: float
    pivot: float = 0.0
    mean: float = 0.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "amplitude", check_real("amplitude", self.amplitude, low=0.0, high=1.6)
        )
        object.__setattr__(self, "frequency", check_positive("frequency", self.frequency))
        for name in ("pivot", "mean", "phase"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))

    def _alpha_h(self, t: float) -> tuple[float, float, float, float, float, float]:
        w = 2 * math.pi * self.frequency
        s, c = math.sin(w * t + self.phase), math.cos(w * t + self.phase)
        A = self.amplitude
        return self.mean + A * s, A * w * c, -A * w**2 * s, 0.0, 0.0, 0.0


@dataclass(frozen=True, kw_only=True)
class Plunge(PrescribedMotion):
    """Plunge ``h(t) = amplitude sin(2 pi frequency t + phase)`` (m, up positive) at ``alpha``."""

    amplitude: float
    frequency: float
    alpha: float = 0.0
    phase: float = 0.0
    pivot: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", check_real("amplitude", self.amplitude))
        object.__setattr__(self, "frequency", check_positive("frequency", self.frequency))
        for name in ("alpha", "phase", "pivot"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))

    def _alpha_h(self, t: float) -> tuple[float, float, float, float, float, float]:
        w = 2 * math.pi * self.frequency
        s, c = math.sin(w * t + self.phase), math.cos(w * t + self.phase)
        A = self.amplitude
        return self.alpha, 0.0, 0.0, A * s, A * w * c, -A * w**2 * s


@dataclass(frozen=True, kw_only=True)
class PitchPlunge(PrescribedMotion):
    """Combined pitch (about ``pivot``) and plunge at one frequency (Hz).

    ``alpha = pitch_amplitude sin(w t + pitch_phase)``, ``h = plunge_amplitude sin(w t)``.
    """

    plunge_amplitude: float
    pitch_amplitude: float
    frequency: float
    pitch_phase: float = math.pi / 2
    pivot: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "plunge_amplitude", check_real("plunge_amplitude", self.plunge_amplitude)
        )
        object.__setattr__(
            self,
            "pitch_amplitude",
            check_real("pitch_amplitude", self.pitch_amplitude, low=0.0, high=1.6),
        )
        object.__setattr__(self, "frequency", check_positive("frequency", self.frequency))
        for name in ("pitch_phase", "pivot"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))

    def _alpha_h(self, t: float) -> tuple[float, float, float, float, float, float]:
        w = 2 * math.pi * self.frequency
        sp, cp = math.sin(w * t + self.pitch_phase), math.cos(w * t + self.pitch_phase)
        sh, ch = math.sin(w * t), math.cos(w * t)
        A, H = self.pitch_amplitude, self.plunge_amplitude
        return A * sp, A * w * cp, -A * w**2 * sp, H * sh, H * w * ch, -H * w**2 * sh


@dataclass(frozen=True, kw_only=True)
class PitchRamp(PrescribedMotion):
    """Smooth pitch ramp ``alpha = delta_alpha (3 - 2 s) s^2`` with ``s = t/ramp_time`` for
    ``t <= ramp_time``, then ``delta_alpha`` (the U2DIIF ramp case), about ``pivot`` (m).
    """

    delta_alpha: float
    ramp_time: float
    pivot: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "delta_alpha", check_real("delta_alpha", self.delta_alpha, low=-1.6, high=1.6)
        )
        object.__setattr__(self, "ramp_time", check_positive("ramp_time", self.ramp_time))
        object.__setattr__(self, "pivot", check_real("pivot", self.pivot))

    def _alpha_h(self, t: float) -> tuple[float, float, float, float, float, float]:
        T, da = self.ramp_time, self.delta_alpha
        if t >= T:
            return da, 0.0, 0.0, 0.0, 0.0, 0.0
        s = max(t, 0.0) / T
        return (
            da * (3 - 2 * s) * s**2,
            da * 6 * s * (1 - s) / T,
            da * 6 * (1 - 2 * s) / T**2,
            0.0,
            0.0,
            0.0,
        )


@dataclass(frozen=True, kw_only=True)
class RigidMotion(PrescribedMotion):
    """An arbitrary rigid motion from pose functions of time (inertial frame, fluid at rest).

    Parameters
    ----------
    pose
        ``pose(t) -> (x, y, theta)`` of the body-frame origin (m, m, rad). The free stream of
        :func:`~swimopt.foil.simulate.simulate_prescribed` is *not* added: give the full motion.
    step
        Step (s) of the central differences for velocities and accelerations, unless
        ``velocity`` is given.
    velocity
        Optional ``velocity(t) -> (dx, dy, dtheta)`` (inertial rates) for exact velocities.
    """

    pose: Callable[[float], tuple[float, float, float]]
    step: float = 1e-5
    velocity: Callable[[float], tuple[float, float, float]] | None = None

    def __post_init__(self) -> None:
        if not callable(self.pose):
            raise InvalidParameterError("pose", self.pose, "a callable t -> (x, y, theta)")
        if self.velocity is not None and not callable(self.velocity):
            raise InvalidParameterError("velocity", self.velocity, "None or a callable")
        object.__setattr__(self, "step", check_positive("step", self.step))

    def _pose(self, t: float) -> np.ndarray:
        try:
            p = np.asarray(self.pose(t), dtype=float)
        except Exception as exc:
            raise InvalidParameterError(
                "pose", self.pose, f"a callable that works at t={t}: {exc}"
            ) from exc
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidParameterError("pose", f"pose({t}) = {p!r}", "three finite numbers")
        return p

    def kinematics(self, t: float, *, freestream: float = 0.0) -> BodyKinematics:
        """Kinematics at ``t`` (s); ``freestream`` is ignored (the pose is the whole motion)."""
        h = self.step
        p0 = self._pose(t)
        pm, pp = self._pose(t - h), self._pose(t + h)
        vel = (pp - pm) / (2 * h) if self.velocity is None else np.asarray(self.velocity(t), float)
        acc = (pp - 2 * p0 + pm) / h**2
        e = np.exp(1j * p0[2])
        vo = complex(vel[0], vel[1])
        ao = complex(acc[0], acc[1])
        vb = vo * np.conj(e)
        ab = ao * np.conj(e) - 1j * vel[2] * vb
        return BodyKinematics(
            t=float(t),
            x=p0[0],
            y=p0[1],
            theta=p0[2],
            u=vb.real,
            v=vb.imag,
            omega=vel[2],
            du=ab.real,
            dv=ab.imag,
            domega=acc[2],
        )


def check_motion(motion: object) -> None:
    """Raise :class:`InvalidParameterError` unless ``motion`` has a ``kinematics(t)`` method."""
    if not callable(getattr(motion, "kinematics", None)):
        raise InvalidParameterError("motion", motion, "an object with a kinematics(t) method")
