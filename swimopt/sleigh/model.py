"""The symbolic CasADi model of the sleigh, eqs. (7)-(11) of the paper.

The equations are written once, in :mod:`swimopt._symbolic` (the CasADi boundary),
with every physical quantity a symbolic input in the named layout
:data:`~swimopt._symbolic.SLEIGH`, so each CasADi Function is built once per process
and reused for any parameter values (grids, sweeps, identification) without
rebuilding. This module binds them to a sleigh.

State ``s = (u_x, omega, x, y, theta)``:

* (7)  ``du_x/dt   = b omega^2 + omega u_y - (c/m) u_x``
* (8)  ``domega/dt = (tau - m b omega u_x - m b du_y/dt) / alpha``,  ``alpha = I + m b^2``
* (9)  ``dx/dt     = u_x cos(theta) - (u_y + b omega) sin(theta)``
* (10) ``dy/dt     = u_x sin(theta) + (u_y + b omega) cos(theta)``
* (11) ``dtheta/dt = omega`` (printed as ``theta = omega``: a dot is missing)

(7)-(8) were checked against a re-derivation from (2)-(6): eliminating the constraint
force ``F_y`` between (5) and (6) gives exactly (8).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._symbolic import (
    SLEIGH,
    SleighFunctions,
    pose_rhs,
    sleigh_functions,
    sleigh_parameters,
    velocity_rhs,
)
from ..torque import check_frequency
from .params import CosineTorque, SleighParams, Slip, require, resolve_slip

__all__ = [
    "SLEIGH",
    "STATE_NAMES",
    "SleighFunctions",
    "SleighModel",
    "parameter_vector",
    "pose_rhs",
    "sleigh_functions",
    "to_iosystem",
    "velocity_rhs",
]

STATE_NAMES = ("u_x", "omega", "x", "y", "theta")


def parameter_vector(
    params: SleighParams,
    slip: Slip | None,
    Omega: float,
    *,
    A: float = 0.0,
    offset: float = 0.0,
) -> np.ndarray:
    """The :data:`~swimopt._symbolic.SLEIGH` vector ``p`` of :class:`SleighFunctions`."""
    return sleigh_parameters(params, resolve_slip(slip), A=A, Omega=float(Omega), offset=offset)


class SleighModel:
    """The sleigh with its parameters bound: fast numeric callables of eqs. (7)-(11).

    Parameters
    ----------
    params
        The sleigh.
    slip
        The prescribed slip (12), or ``None`` for ``u_y = 0``.
    Omega
        The frequency of the slip [rad/time] (the forcing frequency). Irrelevant, and
        may be left at 1, for the homogeneous constraint.

    Examples
    --------
    >>> model = SleighModel(SleighParams(m=1, b=1, c=0.5, I=1))
    >>> model.rhs(0.0, [0.2, 0.1, 0, 0, 0], tau=1.0)  # doctest: +SKIP
    """

    def __init__(self, params: SleighParams, *, slip: Slip | None = None, Omega: float = 1.0):
        require("params", params, SleighParams)
        self.params = params
        self.slip = resolve_slip(slip)
        self.Omega = check_frequency("Omega", Omega)
        self.functions = sleigh_functions()
        self.p = parameter_vector(params, self.slip, self.Omega)

    def rhs(self, t: float, state, tau: float) -> np.ndarray:
        """``ds/dt`` of the full state ``(u_x, omega, x, y, theta)``, eqs. (7)-(11)."""
        return np.asarray(self.functions.full(t, state, tau, self.p)).ravel()

    def velocity_rhs(self, t: float, velocity, tau: float) -> np.ndarray:
        """``d(u_x, omega)/dt``, eqs. (7)-(8)."""
        return np.asarray(self.functions.velocity(t, velocity, tau, self.p)).ravel()

    def numpy_rhs(self, torque: Callable[[float], float] | CosineTorque) -> Callable:
        """A pure-numpy right-hand side ``f(t, s)`` for scipy integrators (baselines)."""
        P, slip, Omega = self.params, self.slip, self.Omega

        def f(t: float, s: np.ndarray) -> list[float]:
            u_y, du_y = slip.velocity(t, Omega)
            du_x, domega = velocity_rhs(
                s[0], s[1], torque(t), u_y, du_y, m=P.m, b=P.b, c=P.c, alpha=P.alpha
            )
            return [du_x, domega, *pose_rhs(s[0], s[1], s[4], u_y, b=P.b)]

        return f


def to_iosystem(
    params: SleighParams, *, slip: Slip | None = None, Omega: float = 1.0, name: str = "sleigh"
):
    """The sleigh as a python-control :class:`control.NonlinearIOSystem`.

    Input: the torque ``tau``. States and outputs: ``(u_x, omega, x, y, theta)``.
    The right-hand side evaluates the CasADi model, so it is the same equations.

    Parameters
    ----------
    params
        The sleigh.
    slip
        The prescribed slip (12) at frequency ``Omega``, or ``None``.
    Omega
        Slip frequency [rad/time].
    name
        The system's name in python-control.
    """
    import control

    model = SleighModel(params, slip=slip, Omega=Omega)

    def updfcn(t: float, x: np.ndarray, u: np.ndarray, _params: object = None) -> np.ndarray:
        return model.rhs(t, x, float(np.atleast_1d(u)[0]))

    def outfcn(t: float, x: np.ndarray, u: np.ndarray, _params: object = None) -> np.ndarray:
        return np.asarray(x)

    return control.NonlinearIOSystem(
        updfcn,
        outfcn,
        inputs=["tau"],
        outputs=list(STATE_NAMES),
        states=list(STATE_NAMES),
        name=name,
    )
