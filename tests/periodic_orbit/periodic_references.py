"""Shared references for the periodic-orbit tests: a scipy integration of the
variational equations written out by hand here, independent of swimopt's CasADi model."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.sleigh import CosineTorque, SleighParams, Slip

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)

# ten parameter sets: homogeneous and affine constraint, various sleighs and forcings
PARAMETER_SETS = [
    (FIG2, CosineTorque(A=1.0, Omega=1.0), None),
    (FIG2, CosineTorque(A=1.0, Omega=1.0), Slip(A_y=0.03, B_y=0.03)),
    (FIG2, CosineTorque(A=0.3, Omega=2.0), None),
    (FIG2, CosineTorque(A=2.0, Omega=1.5), Slip(A_y=0.1, B_y=-0.05)),
    (FIG2, CosineTorque(A=0.5, Omega=0.5), None),
    (SleighParams(m=2.0, b=0.5, c=1.0, I=0.5), CosineTorque(A=1.5, Omega=1.2), None),
    (
        SleighParams(m=0.7, b=1.3, c=0.3, I=2.0),
        CosineTorque(A=0.8, Omega=0.8),
        Slip(A_y=-0.05, B_y=0.02),
    ),
    (SleighParams(m=1.0, b=0.2, c=0.1, I=0.3), CosineTorque(A=0.4, Omega=3.0), None),
    (
        SleighParams(m=1.5, b=1.0, c=2.0, alpha=4.0),
        CosineTorque(A=3.0, Omega=2.5),
        Slip(A_y=0.2, B_y=0.1),
    ),
    (FIG2, CosineTorque(A=-1.2, Omega=0.7), Slip(A_y=0.0, B_y=0.08)),
]


def scipy_monodromy(params, torque, slip, x0, *, heading=False):
    """(x(T), M) by DOP853 on the state and the variational equations, eqs. (7)-(8)
    (and theta' = omega), with the Jacobian written by hand."""
    m, b, c, al = params.m, params.b, params.c, params.alpha
    mb = m * b
    A, W = torque.A, torque.Omega
    Ay, By = (0.0, 0.0) if slip is None else (slip.A_y, slip.B_y)
    n = 3 if heading else 2

    def rhs(t, y):
        u, w = y[0], y[1]
        uy = Ay * np.sin(W * t) + By * np.cos(W * t)
        duy = W * (Ay * np.cos(W * t) - By * np.sin(W * t))
        f = [b * w**2 + w * uy - c / m * u, (A * np.cos(W * t) - mb * w * u - mb * duy) / al]
        J = np.zeros((n, n))
        J[0, 0], J[0, 1] = -c / m, 2 * b * w + uy
        J[1, 0], J[1, 1] = -mb * w / al, -mb * u / al
        if heading:
            f.append(w)
            J[2, 1] = 1.0
        Phi = y[n:].reshape(n, n)
        return np.concatenate([f, (J @ Phi).ravel()])

    y0 = np.concatenate([np.asarray(x0, float)[:n], np.eye(n).ravel()])
    sol = solve_ivp(rhs, (0.0, torque.period), y0, method="DOP853", rtol=1e-13, atol=1e-14)
    assert sol.success
    yT = sol.y[:, -1]
    return yT[:n], yT[n:].reshape(n, n)
