"""The symbolic CasADi model of the sleigh, eqs. (7)-(11) of the paper.

The equations are written once, here, with every physical quantity a symbolic input,
so each CasADi Function is built once per process and reused for any parameter
values (grids, sweeps, identification) without rebuilding.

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
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .._validation import check_positive
from .params import CosineTorque, SleighParams, Slip, require, resolve_slip

__all__ = [
    "STATE_NAMES",
    "SleighModel",
    "pose_rhs",
    "sleigh_functions",
    "to_iosystem",
    "velocity_rhs",
]

STATE_NAMES = ("u_x", "omega", "x", "y", "theta")


def velocity_rhs(u_x, omega, tau, u_y, du_y, m, b, c, alpha):
    """Eqs. (7)-(8): the velocity dynamics. Works on CasADi symbols and on numbers."""
    du_x = b * omega**2 + omega * u_y - (c / m) * u_x
    domega = (tau - m * b * omega * u_x - m * b * du_y) / alpha
    return du_x, domega


def pose_rhs(u_x, omega, theta, u_y, b, cos=np.cos, sin=np.sin):
    """Eqs. (9)-(11): the motion of the centre of mass in the plane."""
    transverse = u_y + b * omega
    return (
        u_x * cos(theta) - transverse * sin(theta),
        u_x * sin(theta) + transverse * cos(theta),
        omega,
    )


@dataclass(frozen=True)
class SleighFunctions:
    """The CasADi Functions of the sleigh model (built once, see :func:`sleigh_functions`).

    Attributes
    ----------
    velocity
        ``(t, v[2], tau, p[7]) -> dv[2]``: eqs. (7)-(8) with the harmonic slip (12).
    full
        ``(t, s[5], tau, p[7]) -> ds[5]``: eqs. (7)-(11).
    forced
        ``(t, s[5], q[9]) -> ds[5]`` with the torque ``A cos(Omega t) + offset``;
        ``q = (m, b, c, alpha, A_y, B_y, A, Omega, offset)``. This is what the
        simulator integrates.
    param_names
        The names of ``p``: ``(m, b, c, alpha, A_y, B_y, Omega)``.
    """

    velocity: ca.Function
    full: ca.Function
    forced: ca.Function
    param_names: tuple[str, ...] = ("m", "b", "c", "alpha", "A_y", "B_y", "Omega")
    forced_param_names: tuple[str, ...] = (
        "m",
        "b",
        "c",
        "alpha",
        "A_y",
        "B_y",
        "A",
        "Omega",
        "offset",
    )


@lru_cache(maxsize=1)
def sleigh_functions() -> SleighFunctions:
    """Build (once per process) the CasADi Functions of eqs. (7)-(11)."""
    t = ca.SX.sym("t")
    s = ca.SX.sym("s", 5)
    tau = ca.SX.sym("tau")
    m, b, c, alpha, A_y, B_y, Omega = (ca.SX.sym(n) for n in SleighFunctions.param_names)
    p = ca.vertcat(m, b, c, alpha, A_y, B_y, Omega)
    u_y = A_y * ca.sin(Omega * t) + B_y * ca.cos(Omega * t)  # eq. (12)
    du_y = Omega * (A_y * ca.cos(Omega * t) - B_y * ca.sin(Omega * t))
    du_x, domega = velocity_rhs(s[0], s[1], tau, u_y, du_y, m, b, c, alpha)
    dx, dy, dtheta = pose_rhs(s[0], s[1], s[4], u_y, b, cos=ca.cos, sin=ca.sin)
    ds = ca.vertcat(du_x, domega, dx, dy, dtheta)
    # velocity depends only on s[0:2]; build it on its own symbols for clean inputs
    v = ca.SX.sym("v", 2)
    velocity = ca.Function(
        "sleigh_velocity",
        [t, v, tau, p],
        [ca.substitute(ca.vertcat(du_x, domega), s[:2], v)],
        ["t", "v", "tau", "p"],
        ["dv"],
    )
    full = ca.Function("sleigh_full", [t, s, tau, p], [ds], ["t", "s", "tau", "p"], ["ds"])
    A, offset = ca.SX.sym("A"), ca.SX.sym("offset")
    q = ca.vertcat(m, b, c, alpha, A_y, B_y, A, Omega, offset)
    forced_tau = A * ca.cos(Omega * t) + offset
    forced = ca.Function(
        "sleigh_forced", [t, s, q], [ca.substitute(ds, tau, forced_tau)], ["t", "s", "q"], ["ds"]
    )
    return SleighFunctions(velocity=velocity, full=full, forced=forced)


def parameter_vector(params: SleighParams, slip: Slip | None, Omega: float) -> np.ndarray:
    """The parameter vector ``p`` of :class:`SleighFunctions`."""
    slip = resolve_slip(slip)
    return np.array([params.m, params.b, params.c, params.alpha, slip.A_y, slip.B_y, float(Omega)])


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

    def __init__(self, params: SleighParams, slip: Slip | None = None, Omega: float = 1.0):
        require("params", params, SleighParams)
        self.params = params
        self.slip = resolve_slip(slip)
        self.Omega = check_positive("Omega", Omega)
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
            u_y, du_y = slip.u_y(t, Omega), slip.du_y(t, Omega)
            du_x, domega = velocity_rhs(s[0], s[1], torque(t), u_y, du_y, P.m, P.b, P.c, P.alpha)
            return [du_x, domega, *pose_rhs(s[0], s[1], s[4], u_y, P.b)]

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

    model = SleighModel(params, slip, Omega)

    def updfcn(t, x, u, _params=None):
        return model.rhs(t, x, float(np.atleast_1d(u)[0]))

    def outfcn(t, x, u, _params=None):
        return np.asarray(x)

    return control.NonlinearIOSystem(
        updfcn,
        outfcn,
        inputs=["tau"],
        outputs=list(STATE_NAMES),
        states=list(STATE_NAMES),
        name=name,
    )
