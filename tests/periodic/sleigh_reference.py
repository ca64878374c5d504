"""An independent scipy reference for the forced sleigh's periodic orbits (tests only).

Eqs. (7)-(11) written out again in numpy (not through swimopt's CasADi model), integrated
by DOP853 with their variational equations:

* :func:`monodromy`: the monodromy matrix from an initial state;
* :func:`symmetric_orbit`: the symmetric orbit by shooting on the half-period map
  ``H(x) = S phi_{T/2}(x)`` (``S = diag(1, -1)``): regular at the symmetry-breaking
  pitchfork, where ``DH`` has the eigenvalue -1 and ``M = DH^2`` the eigenvalue +1;
* :func:`pitchfork`: the forcing amplitude where ``det(DH + I) = 0``, by brentq;
* :func:`simulate`: the full state ``(u_x, omega, x, y, theta)`` over a time span.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

RTOL, ATOL = 1e-12, 1e-13


def _rhs(t, y, P, A, W, Ay, By, offset):
    m, b, c, alpha = P
    u, w = y[0], y[1]
    s, co = np.sin(W * t), np.cos(W * t)
    uy, duy = Ay * s + By * co, W * (Ay * co - By * s)
    tau = A * co + offset
    du = b * w * w + w * uy - (c / m) * u
    dw = (tau - m * b * w * u - m * b * duy) / alpha
    J = np.array([[-c / m, 2 * b * w + uy], [-m * b * w / alpha, -m * b * u / alpha]])
    Phi = y[2:].reshape(2, 2)
    return np.concatenate([[du, dw], (J @ Phi).ravel()])


def _flow(x0, t1, P, A, W, Ay, By, offset=0.0):
    y0 = np.concatenate([x0, np.eye(2).ravel()])
    sol = solve_ivp(
        _rhs, (0.0, t1), y0, method="DOP853", rtol=RTOL, atol=ATOL, args=(P, A, W, Ay, By, offset)
    )
    return sol.y[:2, -1], sol.y[2:, -1].reshape(2, 2)


def monodromy(x0, P, A, W, Ay=0.0, By=0.0, offset=0.0) -> np.ndarray:
    """``M`` of the orbit through ``x0`` (one period ``2 pi / W``)."""
    return _flow(np.asarray(x0, float), 2 * np.pi / W, P, A, W, Ay, By, offset)[1]


def symmetric_orbit(x0, P, A, W, Ay=0.0, By=0.0):
    """``(x0, DH)`` of the symmetric orbit by Newton on ``S phi_{T/2}(x) = x``."""
    S = np.diag([1.0, -1.0])
    x = np.asarray(x0, float)
    for _ in range(30):
        xe, Phi = _flow(x, np.pi / W, P, A, W, Ay, By)
        r = S @ xe - x
        DH = S @ Phi
        if np.max(np.abs(r)) < 1e-13:
            return x, DH
        x = x - np.linalg.solve(DH - np.eye(2), r)
    raise RuntimeError("symmetric shooting did not converge")


def pitchfork(x0, P, bracket, W, Ay, By) -> tuple[float, np.ndarray, np.ndarray]:
    """``(A_c, x0, M)`` where the symmetric orbit's half-map has the eigenvalue -1."""
    state = {"x": np.asarray(x0, float)}

    def f(A):
        x, DH = symmetric_orbit(state["x"], P, A, W, Ay, By)
        state["x"] = x
        return float(np.linalg.det(DH + np.eye(2)))

    A_c = brentq(f, *bracket, xtol=1e-14, rtol=1e-14)
    x, DH = symmetric_orbit(state["x"], P, A_c, W, Ay, By)
    return A_c, x, DH @ DH


def simulate(x0, t_end, P, A, W, Ay=0.0, By=0.0, t_eval=None):
    """The full state from ``(u_x, omega) = x0`` at the pose origin."""
    m, b, c, alpha = P

    def f(t, s):
        u, w, _, _, th = s
        sn, co = np.sin(W * t), np.cos(W * t)
        uy, duy = Ay * sn + By * co, W * (Ay * co - By * sn)
        du = b * w * w + w * uy - (c / m) * u
        dw = (A * co - m * b * w * u - m * b * duy) / alpha
        v = uy + b * w
        return [du, dw, u * np.cos(th) - v * np.sin(th), u * np.sin(th) + v * np.cos(th), w]

    s0 = np.concatenate([x0, [0.0, 0.0, 0.0]])
    return solve_ivp(f, (0.0, t_end), s0, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=t_eval)
