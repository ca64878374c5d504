"""The velocity ODE of the forced sleigh exactly as swimopt integrates it
(swimopt/_symbolic.py: velocity_rhs and sleigh_functions().forced), in plain numpy.

State v = (u_x, omega); parameters m, b, c, alpha = I + m b^2; torque
tau(t) = A cos(Omega t); slip u_y(t) = A_y sin(Omega t) + B_y cos(Omega t):

    du_x/dt   = b omega^2 + omega u_y - (c/m) u_x
    domega/dt = (A cos(Omega t) - m b omega u_x - m b du_y/dt) / alpha
    du_y/dt   = Omega (A_y cos(Omega t) - B_y sin(Omega t))

The AUTO equation file sleigh.f90 is the same ODE with sin(Omega t), cos(Omega t)
replaced by the components X, Y of the appended oscillator (X = sin, Y = cos).
No swimopt import here: this file is used by the scipy cross-check.
"""

from __future__ import annotations

import numpy as np

#: Figs. 2-3 sleigh and forcing; Fig. 2c slip
FIG2 = dict(m=1.0, b=1.0, c=0.5, I=1.0, A=1.0, Omega=1.0, A_y=0.0, B_y=0.0)
FIG2C_SLIP = dict(A_y=0.03, B_y=0.03)


def rhs(t, v, *, m, b, c, I, A, Omega, A_y, B_y):
    """d(u_x, omega)/dt of the forced sleigh."""
    alpha = I + m * b * b
    u_x, omega = v[0], v[1]
    s, co = np.sin(Omega * t), np.cos(Omega * t)
    u_y = A_y * s + B_y * co
    du_y = Omega * (A_y * co - B_y * s)
    tau = A * co
    return np.array(
        [
            b * omega**2 + omega * u_y - (c / m) * u_x,
            (tau - m * b * omega * u_x - m * b * du_y) / alpha,
        ]
    )


def jac(t, v, *, m, b, c, I, A, Omega, A_y, B_y):
    """d rhs / d(u_x, omega)."""
    alpha = I + m * b * b
    u_x, omega = v[0], v[1]
    u_y = A_y * np.sin(Omega * t) + B_y * np.cos(Omega * t)
    return np.array(
        [
            [-c / m, 2 * b * omega + u_y],
            [-m * b * omega / alpha, -m * b * u_x / alpha],
        ]
    )


def auto_rhs(U, *, m, b, c, I, A, Omega, A_y, B_y):
    """The autonomous 4-dim system of sleigh.f90 (before AUTO's scaling by the period):
    U = (u_x, omega, X, Y) with the oscillator X' = X + Omega Y - X (X^2 + Y^2),
    Y' = -Omega X + Y - Y (X^2 + Y^2), whose attracting orbit is X = sin(Omega t),
    Y = cos(Omega t)."""
    alpha = I + m * b * b
    u_x, omega, X, Y = U
    r2 = X * X + Y * Y
    u_y = A_y * X + B_y * Y
    du_y = Omega * (A_y * Y - B_y * X)
    return np.array(
        [
            b * omega**2 + omega * u_y - (c / m) * u_x,
            (A * Y - m * b * omega * u_x - m * b * du_y) / alpha,
            X + Omega * Y - X * r2,
            -Omega * X + Y - Y * r2,
        ]
    )
