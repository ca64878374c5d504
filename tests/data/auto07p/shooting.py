"""Periodic orbits of the forced sleigh by single shooting with the variational
equations (scipy only; the ODE of sleigh_ode.py). Used by make_start.py (AUTO's
starting orbit) and crosscheck_scipy.py."""

from __future__ import annotations

import numpy as np
import sleigh_ode
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-12, 1e-13


def flow(v0, P, *, t0=0.0, dense=False):
    """Integrate state + monodromy over one forcing period from t0."""
    T = 2 * np.pi / P["Omega"]

    def f(t, z):
        v = z[:2]
        Phi = z[2:].reshape(2, 2)
        return np.concatenate(
            [sleigh_ode.rhs(t, v, **P), (sleigh_ode.jac(t, v, **P) @ Phi).ravel()]
        )

    z0 = np.concatenate([v0, np.eye(2).ravel()])
    sol = solve_ivp(f, (t0, t0 + T), z0, method="DOP853", rtol=RTOL, atol=ATOL, dense_output=dense)
    return sol.y[:2, -1], sol.y[2:, -1].reshape(2, 2), sol


def periodic_orbit(P, v0=(0.0, 0.0), *, transient_periods=0, tol=1e-12, maxit=30):
    """Newton on v(T; v0) - v0 = 0; returns (v0, monodromy, multipliers)."""
    v = np.array(v0, float)
    for _ in range(transient_periods):
        v, _, _ = flow(v, P)
    for _ in range(maxit):
        vT, M, _ = flow(v, P)
        r = vT - v
        dv = np.linalg.solve(M - np.eye(2), -r)
        v = v + dv
        if np.max(np.abs(dv)) < tol:
            break
    else:
        raise RuntimeError(f"shooting did not converge at {P}")
    vT, M, _ = flow(v, P)
    mu = np.linalg.eigvals(M)
    return v, M, mu[np.argsort(-np.abs(mu))]


S = np.diag([1.0, -1.0])


def flow_span(v0, P, t0, t1):
    """State and state-transition matrix from t0 to t1."""

    def f(t, z):
        v = z[:2]
        Phi = z[2:].reshape(2, 2)
        return np.concatenate(
            [sleigh_ode.rhs(t, v, **P), (sleigh_ode.jac(t, v, **P) @ Phi).ravel()]
        )

    z0 = np.concatenate([v0, np.eye(2).ravel()])
    sol = solve_ivp(f, (t0, t1), z0, method="DOP853", rtol=RTOL, atol=ATOL)
    return sol.y[:2, -1], sol.y[2:, -1].reshape(2, 2)


def symmetric_orbit(P, v0, *, tol=1e-13, maxit=40):
    """The symmetric orbit, u_x(t + T/2) = u_x(t), omega(t + T/2) = -omega(t), by
    shooting over half a period: G(v) = S v(T/2; v) = v with S = diag(1, -1).

    The system is equivariant under (t, u_x, omega) -> (t + T/2, u_x, -omega) (torque
    and harmonic slip change sign over half a period), so the full monodromy is
    M = (S M_h)^2, M_h the half-period transition matrix. The half map's eigenvalue
    -1 (full multiplier +1) is the symmetry-breaking pitchfork; S M_h - I stays
    regular there, so this Newton converges quadratically through it.
    Returns (v0, M, multipliers sorted by decreasing |mu|, eigenvalues of S M_h)."""
    Th = np.pi / P["Omega"]
    v = np.array(v0, float)
    for _ in range(maxit):
        vh, Mh = flow_span(v, P, 0.0, Th)
        G = S @ vh - v
        dv = np.linalg.solve(S @ Mh - np.eye(2), -G)
        v = v + dv
        if np.max(np.abs(dv)) < tol:
            break
    else:
        raise RuntimeError(f"symmetric shooting did not converge at {P}")
    vh, Mh = flow_span(v, P, 0.0, Th)
    H = S @ Mh
    M = H @ H
    mu = np.linalg.eigvals(M)
    return v, M, mu[np.argsort(-np.abs(mu))], np.linalg.eigvals(H)
