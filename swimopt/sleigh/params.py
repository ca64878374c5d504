"""Parameter objects of the dissipative Chaplygin sleigh and its slip (the torque,
:class:`~swimopt.torque.CosineTorque`, is re-exported from the ground module).

All are frozen, keyword-only dataclasses that validate themselves on creation and
raise :class:`~swimopt.errors.InvalidParameterError` naming the field, the value and
the allowed range. The sleigh is unit-agnostic: use any consistent set of units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._symbolic import slip_velocity
from .._validation import check_magnitude, check_real
from ..errors import InvalidParameterError
from ..torque import CosineTorque

__all__ = ["MAX_SLIP", "PARAM_RANGE", "CosineTorque", "SleighParams", "Slip"]

#: the largest accepted slip amplitude ``|A_y|``, ``|B_y|`` [length/time]. The paper's slip is
#: 0.03 (a few percent of the swimming speed); the time CVODES needs grows in proportion
#: (0.1 s a period at 300 on the Fig. 2 sleigh, so B_y = 30000 ran for hours). Raise it
#: (``swimopt.sleigh.params.MAX_SLIP = ...``) for a legitimately larger slip.
MAX_SLIP = 10.0

#: the accepted magnitudes of the sleigh's parameters (m, c, alpha in this range; b and
#: ``|I|`` at most its upper end): beyond it ``I + m b^2`` and the ratios ``c/m``, ``m b /
#: alpha`` of (7)-(8) overflow or lose all precision in double arithmetic
PARAM_RANGE = (1e-12, 1e12)


@dataclass(frozen=True, kw_only=True)
class SleighParams:
    """The dissipative Chaplygin sleigh of Sect. 2 of the paper.

    Give either the moment of inertia about the centre of mass ``I`` or the moment of
    inertia about the contact point ``alpha = I + m b**2``; the other is derived. Only
    ``alpha`` enters the equations of motion (7)-(8), so an identified surrogate may
    imply ``I < 0``: that is allowed, ``alpha <= 0`` is not.

    Parameters
    ----------
    m
        Mass, > 0 [mass].
    b
        Distance from the contact point P (the knife edge) forward to the centre of
        mass, >= 0 [length].
    c
        Viscous friction coefficient in the allowed direction, ``F_x = -c u_x``, > 0
        [mass/time].
    I
        Moment of inertia about the centre of mass [mass length^2]; any finite value
        with ``I + m b^2 > 0``.
    alpha
        Moment of inertia about the contact point, ``I + m b^2``, > 0.

    ``m``, ``c`` and a given ``alpha`` lie in :data:`PARAM_RANGE` ``[1e-12, 1e12]``,
    ``b`` and ``|I|`` at most ``1e12`` (rescale the units beyond it).
    """

    m: float
    b: float
    c: float
    # None means "derive me from the other one"; __post_init__ always sets both to floats,
    # so readers see ``float`` (typing both as Optional would force a None check at every use)
    I: float = None  # type: ignore[assignment]
    alpha: float = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        lo, hi = PARAM_RANGE
        set_(self, "m", check_real("m", self.m, low=lo, high=hi))
        set_(self, "b", check_real("b", self.b, low=0.0, high=hi))
        set_(self, "c", check_real("c", self.c, low=lo, high=hi))
        if (self.I is None) == (self.alpha is None):
            raise InvalidParameterError(
                "I/alpha", (self.I, self.alpha), "exactly one of I and alpha given"
            )
        mb2 = self.m * self.b**2
        if self.alpha is None:
            inertia = check_real("I", self.I, low=-hi, high=hi)
            if inertia + mb2 <= 0:
                raise InvalidParameterError("I", inertia, f"> -m b^2 = {-mb2:.6g} (alpha > 0)")
            set_(self, "I", inertia)
            set_(self, "alpha", inertia + mb2)
        else:
            alpha = check_real("alpha", self.alpha, low=lo, high=hi)
            set_(self, "alpha", alpha)
            set_(self, "I", alpha - mb2)

    @property
    def mb(self) -> float:
        """The product ``m b``, the coupling coefficient of eq. (8)."""
        return self.m * self.b

    def as_vector(self) -> np.ndarray:
        """The linear-in-the-equations parameter vector ``(m b, m, c, alpha)`` of eq. (39)."""
        return np.array([self.mb, self.m, self.c, self.alpha])

    def to_dict(self) -> dict[str, float]:
        return {"m": self.m, "b": self.b, "c": self.c, "I": self.I, "alpha": self.alpha}


@dataclass(frozen=True, kw_only=True)
class Slip:
    """A prescribed periodic slip of the knife edge, eq. (12).

    ``u_y(t) = A_y sin(Omega t) + B_y cos(Omega t)``, at the forcing frequency
    ``Omega`` of the torque it is used with. ``Slip()`` (both zero) is the
    homogeneous constraint ``u_y = 0``.

    Parameters
    ----------
    A_y, B_y
        Sine and cosine amplitudes [length/time]; finite.
    """

    A_y: float = 0.0
    B_y: float = 0.0

    def __post_init__(self) -> None:
        for key in ("A_y", "B_y"):
            value = check_magnitude(
                key, getattr(self, key), limit=MAX_SLIP, setting="swimopt.sleigh.params.MAX_SLIP"
            )
            object.__setattr__(self, key, value)

    @property
    def is_homogeneous(self) -> bool:
        return self.A_y == 0.0 and self.B_y == 0.0

    def velocity(
        self, t: float | np.ndarray, Omega: float
    ) -> tuple[float | np.ndarray, float | np.ndarray]:
        """The slip velocity (12) at time ``t`` [length/time] and its time derivative
        [length/time^2], at the forcing frequency ``Omega`` [rad/time]."""
        wt = Omega * np.asarray(t)
        return slip_velocity(self.A_y, self.B_y, np.sin(wt), np.cos(wt), Omega)

    def u_y(self, t: float | np.ndarray, Omega: float) -> float | np.ndarray:
        """The slip velocity at time ``t`` [length/time]."""
        return self.velocity(t, Omega)[0]

    def du_y(self, t: float | np.ndarray, Omega: float) -> float | np.ndarray:
        """The time derivative of the slip velocity [length/time^2]."""
        return self.velocity(t, Omega)[1]

    def to_dict(self) -> dict[str, float]:
        return {"A_y": self.A_y, "B_y": self.B_y}


NO_SLIP = Slip()


def resolve_slip(slip: Slip | None) -> Slip:
    """``None`` means the homogeneous constraint."""
    if slip is None:
        return NO_SLIP
    if not isinstance(slip, Slip):
        raise InvalidParameterError("slip", slip, "a swimopt.Slip or None")
    return slip


def require(name: str, value: object, kind: type) -> None:
    """Raise if ``value`` is not an instance of ``kind``."""
    if not isinstance(value, kind):
        raise InvalidParameterError(name, value, f"a {kind.__name__}")
