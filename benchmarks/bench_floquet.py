"""Benchmark: one periodic orbit with its Floquet multipliers, and a 50 x 50 stability map.

Baseline (same process): scipy ``solve_ivp`` (DOP853, rtol 1e-10) integrating the
state and the variational equations over one period, with a pure-numpy right-hand side
and hand-written Jacobian: the monodromy of an orbit whose initial state is already
known. swimopt's figure includes finding the orbit (harmonic-balance start, Newton on
the collocation equations) and its monodromy. Printed: medians over repetitions and
the ratio baseline / swimopt (> 1: swimopt faster). A second baseline finds the orbit
too, the scipy way: Newton shooting with the same variational integration.

Usage: ``python benchmarks/bench_floquet.py [--quick]``
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.periodic.collocation import periodic_orbit
from swimopt.periodic.floquet import scipy_variational_monodromy
from swimopt.periodic.stability_map import stability_map
from swimopt.sleigh import CosineTorque, SleighParams

P = SleighParams(m=1, b=1, c=0.5, I=1)


def numpy_variational(params, torque, x0, rtol=1e-10, atol=1e-12, *, full=False):
    m, b, c, al, A, W = params.m, params.b, params.c, params.alpha, torque.A, torque.Omega
    mb = m * b

    def rhs(t, y):
        u, w = y[0], y[1]
        J = np.array([[-c / m, 2 * b * w], [-mb * w / al, -mb * u / al]])
        Phi = y[2:].reshape(2, 2)
        f = [b * w * w - c / m * u, (A * np.cos(W * t) - mb * w * u) / al]
        return np.concatenate([f, (J @ Phi).ravel()])

    sol = solve_ivp(
        rhs,
        (0, torque.period),
        np.concatenate([x0, np.eye(2).ravel()]),
        method="DOP853",
        rtol=rtol,
        atol=atol,
    )
    M = sol.y[2:, -1].reshape(2, 2)
    if full:
        return sol.y[:2, -1], M
    return np.linalg.eigvals(M)


def scipy_shooting(params, torque, tol=1e-10):
    """The orbit and its multipliers the scipy way: Newton shooting on x(T) = x(0) with
    the variational monodromy, from the one-term harmonic balance."""
    from swimopt.periodic import harmonic_balance

    lc = harmonic_balance(params, torque)
    x0 = np.array([lc.u_x(0.0)[0], lc.omega(0.0)[0]])
    for _ in range(20):
        xT, M = numpy_variational(params, torque, x0, full=True)
        gap = xT - x0
        if np.max(np.abs(gap)) < tol:
            break
        x0 = x0 - np.linalg.solve(M - np.eye(2), gap)
    return np.linalg.eigvals(M)


def timed(fn, reps):
    out, times = None, []
    for k in range(reps):
        t = time.perf_counter()
        out = fn(k)
        times.append(time.perf_counter() - t)
    return out, statistics.median(times)


def main(quick: bool = False) -> dict:
    reps = 10 if quick else 40
    amplitudes = 1.0 + 0.01 * np.arange(reps)
    torques = [CosineTorque(A=a, Omega=1.0) for a in amplitudes]
    t_build = time.perf_counter()
    first = periodic_orbit(P, torques[0])
    t_build = time.perf_counter() - t_build

    orbit, t_orbit = timed(lambda k: periodic_orbit(P, torques[k]), reps)
    mu = orbit.multipliers
    _, t_warm = timed(lambda k: periodic_orbit(P, torques[k], guess=first), reps)
    x0s = [periodic_orbit(P, tq).mesh_states[0] for tq in torques]
    mu_ref, t_scipy = timed(lambda k: numpy_variational(P, torques[k], x0s[k]), reps)
    _, t_scipy_casadi = timed(
        lambda k: scipy_variational_monodromy(
            periodic_orbit(P, torques[k]), rtol=1e-10, atol=1e-12
        ),
        max(3, reps // 4),
    )
    _, t_shoot = timed(lambda k: scipy_shooting(P, torques[k]), reps)
    diff = float(np.max(np.abs(np.sort(np.abs(mu)) - np.sort(np.abs(mu_ref)))))

    print(f"solver build + first orbit:                    {1e3 * t_build:8.1f} ms")
    print(
        f"orbit + multipliers (HB start), median of {reps}: {1e3 * t_orbit:8.2f} ms "
        f"(acceptance: <= 50 ms)"
    )
    print(f"orbit + multipliers (warm start from neighbour): {1e3 * t_warm:6.2f} ms")
    print(f"baseline scipy DOP853 variational eqs (numpy):   {1e3 * t_scipy:6.2f} ms")
    print(f"  ratio baseline / swimopt (HB start):           {t_scipy / t_orbit:6.2f}")
    print(f"  ratio baseline / swimopt (warm start):         {t_scipy / t_warm:6.2f}")
    print(f"baseline scipy shooting (HB start, orbit + multipliers): {1e3 * t_shoot:6.2f} ms")
    print(f"  ratio shooting / swimopt (HB start):           {t_shoot / t_orbit:6.2f}")
    print(f"scipy DOP853 variational eqs (CasADi rhs) + orbit: {1e3 * t_scipy_casadi:6.2f} ms")
    print(f"multiplier difference swimopt vs scipy:          {diff:.2e}")

    n = 12 if quick else 50
    A_values, Omega_values = np.linspace(0.1, 5, n), np.linspace(0.2, 5, n)
    t = time.perf_counter()
    smap = stability_map(P, A_values, Omega_values, progress=False)
    t_map = time.perf_counter() - t
    baseline_map = n * n * t_scipy
    print(
        f"{n} x {n} stability map (continuation):          {t_map:8.2f} s "
        f"({1e3 * t_map / n**2:.2f} ms per point, {smap.n_converged}/{n * n} converged)"
    )
    print(
        f"  {n * n} scipy variational integrations (baseline): {baseline_map:8.2f} s; "
        f"ratio {baseline_map / t_map:.2f}"
    )
    return {
        "build_s": t_build,
        "orbit_s": t_orbit,
        "orbit_warm_s": t_warm,
        "scipy_s": t_scipy,
        "shooting_s": t_shoot,
        "ratio_shooting": t_shoot / t_orbit,
        "ratio": t_scipy / t_orbit,
        "ratio_warm": t_scipy / t_warm,
        "map_s": t_map,
        "map_points": n * n,
        "multiplier_difference": diff,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    main(quick=parser.parse_args().quick)
