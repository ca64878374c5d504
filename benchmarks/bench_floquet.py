"""Benchmark: one periodic orbit with its Floquet multipliers, and a 50 x 50 stability map.

swimopt: ``periodic_orbit`` (its own harmonic-balance start, Newton on the collocation
equations, the monodromy, the accuracy estimate), in a warm process; also from the
neighbouring orbit (``guess=``), as a sweep calls it.

Baseline (same process, interleaved call by call): what a careful scipy user writes for
the same answer, Newton shooting on ``x(T) = x(0)``: each iterate one ``solve_ivp``
(DOP853) of the state and the variational equations over the period, inline numpy
right-hand side with the hand-written Jacobian, the Newton step from the monodromy
``(M - I) dx = -(x(T) - x0)``, started from the same one-term harmonic-balance estimate
(:func:`swimopt.periodic.harmonic_balance.initial_guess`, a closed-form fixed point) and
stopped at ``|x(T) - x0| < 1e-10``. Its ``rtol`` is matched, not guessed: the loosest of
1e-6 ... 1e-12 whose multipliers are as close to a reference (DOP853 at rtol 1e-13 on
swimopt's orbit) as swimopt's are, on the first and the last forcing of the run.
Printed: medians over the repetitions, the ratio baseline / swimopt (> 1: swimopt
faster), the multiplier errors, the load average.

Usage: ``python benchmarks/bench_floquet.py [--quick]``
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.periodic.collocation import periodic_orbit
from swimopt.periodic.floquet import scipy_variational_monodromy
from swimopt.periodic.stability_map import stability_map
from swimopt.sleigh import CosineTorque, SleighParams, Slip

P = SleighParams(m=1, b=1, c=0.5, I=1)
# the module, not the function of the same name that swimopt.periodic exports
_HB = importlib.import_module("swimopt.periodic.harmonic_balance")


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


def scipy_shooting(params, torque, rtol=1e-10, tol=1e-10):
    """The orbit and its multipliers the scipy way: Newton shooting on x(T) = x(0) with
    the variational monodromy, from the one-term harmonic-balance estimate."""
    z = _HB.initial_guess(params, torque, Slip())  # (u_c, A_x, B_x, A_w, B_w)
    x0 = np.array([z[0] + z[2], z[4]])  # u_x(0) = u_c + B_x, omega(0) = B_w
    for _ in range(20):
        xT, M = numpy_variational(params, torque, x0, rtol=rtol, atol=1e-3 * rtol, full=True)
        gap = xT - x0
        if np.max(np.abs(gap)) < tol:
            break
        x0 = x0 - np.linalg.solve(M - np.eye(2), gap)
    return np.linalg.eigvals(M)


def _sorted_abs(mu):
    return np.sort(np.abs(np.asarray(mu)))


def matched_rtol(torques) -> tuple[float, float, float]:
    """The loosest baseline rtol whose multipliers are as accurate as swimopt's.

    Returns ``(rtol, swimopt's error, the baseline's error at rtol)``: max over the
    torques of the max-abs multiplier error against DOP853 at rtol 1e-13.
    """
    refs, err_so = [], 0.0
    for tq in torques:
        orbit = periodic_orbit(P, tq)
        ref = numpy_variational(P, tq, orbit.mesh_states[0], rtol=1e-13, atol=1e-15)
        refs.append(_sorted_abs(ref))
        err_so = max(err_so, float(np.max(np.abs(_sorted_abs(orbit.multipliers) - refs[-1]))))
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        err = max(
            float(np.max(np.abs(_sorted_abs(scipy_shooting(P, tq, rtol)) - ref)))
            for tq, ref in zip(torques, refs, strict=True)
        )
        if err <= err_so:
            return rtol, err_so, err
    return 1e-12, err_so, err


def timed(fn, reps):
    out, times = None, []
    for k in range(reps):
        t = time.perf_counter()
        out = fn(k)
        times.append(time.perf_counter() - t)
    return out, statistics.median(times)


def interleaved(fns: dict, reps: int) -> tuple[dict[str, float], dict[str, float]]:
    """Median wall and CPU (process) time of each ``fn(k)`` over ``k < reps``, called in
    turn, the order alternated each round (no function always runs first). The CPU time
    is the steadier figure on a loaded machine: a few-ms call is often preempted."""
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    names = list(fns)
    for k in range(reps):
        for name in names if k % 2 == 0 else names[::-1]:
            t, c = time.perf_counter(), time.process_time()
            fns[name](k)
            cpu[name].append(time.process_time() - c)
            wall[name].append(time.perf_counter() - t)
    return (
        {name: statistics.median(v) for name, v in wall.items()},
        {name: statistics.median(v) for name, v in cpu.items()},
    )


def main(quick: bool = False) -> dict:
    reps = 10 if quick else 40
    amplitudes = 1.0 + 0.01 * np.arange(reps)
    torques = [CosineTorque(A=a, Omega=1.0) for a in amplitudes]
    load_before = os.getloadavg()[0]
    t_build = time.perf_counter()
    first = periodic_orbit(P, torques[0])
    t_build = time.perf_counter() - t_build
    rtol, err_so, err_scipy = matched_rtol([torques[0], torques[-1]])
    x0s = [periodic_orbit(P, tq).mesh_states[0] for tq in torques]
    neighbours = [first] + [periodic_orbit(P, tq) for tq in torques[:-1]]
    med, cpu = interleaved(
        {
            "orbit": lambda k: periodic_orbit(P, torques[k]),
            "orbit_warm": lambda k: periodic_orbit(P, torques[k], guess=neighbours[k]),
            "shooting": lambda k: scipy_shooting(P, torques[k], rtol),
            "variational": lambda k: numpy_variational(P, torques[k], x0s[k], rtol, 1e-3 * rtol),
        },
        reps,
    )
    t_orbit, t_warm, t_shoot, t_scipy = (
        med[k] for k in ("orbit", "orbit_warm", "shooting", "variational")
    )
    _, t_scipy_casadi = timed(
        lambda k: scipy_variational_monodromy(
            periodic_orbit(P, torques[k]), rtol=1e-10, atol=1e-12
        ),
        max(3, reps // 4),
    )
    mu, mu_ref = first.multipliers, numpy_variational(P, torques[0], x0s[0], rtol=1e-13)
    diff = float(np.max(np.abs(_sorted_abs(mu) - _sorted_abs(mu_ref))))

    print(f"load average before {load_before:.2f}, after {os.getloadavg()[0]:.2f} (2 cores)")
    print(f"solver build + first orbit:                    {1e3 * t_build:8.1f} ms")
    print(
        f"baseline rtol matched to swimopt's multiplier error: {rtol:g} "
        f"(swimopt {err_so:.1e}, scipy {err_scipy:.1e} vs DOP853 rtol 1e-13"
        + (": no rtol down to 1e-12 matches, the baseline is the less accurate)"
           if err_scipy > err_so else ")")
    )  # fmt: skip
    print(f"orbit + multipliers (HB start), median of {reps}: {1e3 * t_orbit:8.2f} ms")
    print(f"orbit + multipliers (warm start from neighbour): {1e3 * t_warm:6.2f} ms")
    print(f"baseline scipy shooting (orbit + multipliers):   {1e3 * t_shoot:6.2f} ms")
    print(f"  ratio shooting / swimopt (HB start):           {t_shoot / t_orbit:6.2f}")
    print(f"  ratio shooting / swimopt (neighbour start):    {t_shoot / t_warm:6.2f}")
    print(
        f"CPU time medians: swimopt {1e3 * cpu['orbit']:.2f} ms (HB start), "
        f"{1e3 * cpu['orbit_warm']:.2f} ms (neighbour), shooting {1e3 * cpu['shooting']:.2f} ms"
    )
    print(f"  CPU ratio shooting / swimopt (HB start):       {cpu['shooting'] / cpu['orbit']:6.2f}")
    print(
        f"  CPU ratio shooting / swimopt (neighbour start): "
        f"{cpu['shooting'] / cpu['orbit_warm']:6.2f}"
    )
    print(f"one variational integration, orbit known (scipy): {1e3 * t_scipy:6.2f} ms")
    print(f"  ratio one integration / swimopt (HB start):    {t_scipy / t_orbit:6.2f}")
    print(f"scipy DOP853 variational eqs (CasADi rhs) + orbit: {1e3 * t_scipy_casadi:6.2f} ms")
    print(f"multiplier difference swimopt vs scipy rtol 1e-13: {diff:.2e}")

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
        "ratio_shooting_warm": t_shoot / t_warm,
        "cpu_ratio_shooting": cpu["shooting"] / cpu["orbit"],
        "cpu_ratio_shooting_warm": cpu["shooting"] / cpu["orbit_warm"],
        "rtol": rtol,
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
