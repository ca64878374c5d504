"""Benchmark: 1000 forcing periods of the sleigh, swimopt.simulate (CVODES via CasADi) against
scipy's solve_ivp (Python right-hand side) at matched accuracy of the mean speed (18).

Two accuracies: swimopt at rtol 1e-8 and at its default 1e-10 (mean-speed errors of about 1e-9
and 1e-11 against the reference). The reference is CVODES at rtol 1e-12, confirmed by DOP853 at
rtol 1e-13. For each accuracy and each of scipy's explicit methods RK45 and DOP853, the rtol
(atol = rtol/100) is the loosest that reaches swimopt's error, found by bisection in log10(rtol)
on the achieved error (so neither side is over-tightened); the faster of the two methods is the
baseline at that accuracy. A method whose single run takes more than ``--cap`` times swimopt's
is not bisected further (its ratio is then a lower bound, and says so). Both sides are timed the
same way: the median of ``--repeats`` runs. Prints, per accuracy, both errors, both times and
the ratios against each scipy method.

Run: ``python benchmarks/bench_simulate.py [--periods P] [--repeats R]``
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.sleigh import CosineTorque, SleighModel, SleighParams, Slip, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
T = TORQUE.period


def mean_speed_last_period(t, X, Y, theta):
    """(18) over the last period from samples on [t_end - T, t_end]."""
    disp = np.array([X[-1] - X[0], Y[-1] - Y[0]]) / T
    heading = np.trapezoid(theta, t) / T
    return disp @ [math.cos(heading), math.sin(heading)]


def scipy_run(method: str, rtol: float, periods: int) -> tuple[float, float]:
    """``(wall time s, mean speed)`` of solve_ivp with a Python right-hand side."""
    rhs = SleighModel(P, slip=SLIP, Omega=TORQUE.Omega).numpy_rhs(TORQUE)
    t_end = periods * T
    t_eval = np.linspace(t_end - T, t_end, 257)
    start = time.perf_counter()
    sol = solve_ivp(
        rhs, (0, t_end), np.zeros(5), method=method, rtol=rtol, atol=rtol * 1e-2, t_eval=t_eval
    )
    wall = time.perf_counter() - start
    return wall, mean_speed_last_period(sol.t, sol.y[2], sol.y[3], sol.y[4])


def swimopt_run(rtol: float, periods: int) -> tuple[float, float]:
    start = time.perf_counter()
    traj = simulate(P, TORQUE, periods * T, slip=SLIP, rtol=rtol, atol=rtol * 1e-2)
    wall = time.perf_counter() - start
    return wall, traj.mean_speed()


def median_time(fn, repeats: int) -> tuple[float, float]:
    """Median wall time of ``repeats`` calls of ``fn() -> (wall, value)``, and the value."""
    runs = [fn() for _ in range(repeats)]
    return statistics.median(r[0] for r in runs), runs[-1][1]


def loosest_rtol(method, target, reference, periods, *, cap_s, iters=6):
    """Largest rtol whose mean-speed error is <= ``target``: bisection in log10(rtol) on
    ``[target/1000, 1000 target]``, starting at ``rtol = target``. Returns
    ``(rtol, error, wall of one run, capped)``; ``capped`` if a run took longer than ``cap_s``."""
    lo, hi = math.log10(target * 1e-3), math.log10(target * 1e3)
    best = None
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        wall, speed = scipy_run(method, 10**mid, periods)
        err = abs(speed - reference)
        if err <= target:
            lo, best = mid, (10**mid, err, wall)
        else:
            hi = mid
        if wall > cap_s:
            return 10**mid, err, wall, True
    if best is None:  # pragma: no cover - only if even target/1000 misses
        wall, speed = scipy_run(method, 10**lo, periods)
        best = (10**lo, abs(speed - reference), wall)
    return (*best, False)


def compare(sw_rtol, reference, periods, repeats, cap) -> dict:
    sw_wall, sw_speed = median_time(lambda: swimopt_run(sw_rtol, periods), repeats)
    sw_err = abs(sw_speed - reference)
    print(
        f"swimopt CVODES rtol={sw_rtol:.0e}: {sw_wall * 1e3:9.1f} ms (median of {repeats}), "
        f"mean-speed error {sw_err:.2e}"
    )
    out = {"swimopt_rtol": sw_rtol, "swimopt_s": sw_wall, "swimopt_error": sw_err}
    for method in ("RK45", "DOP853"):
        rtol, err, wall1, capped = loosest_rtol(
            method, max(sw_err, 1e-13), reference, periods, cap_s=cap * sw_wall
        )
        if capped:
            print(
                f"scipy   {method:6s} rtol={rtol:.1e}: one run {wall1:8.1f} s > {cap}x swimopt, "
                f"not bisected; ratio > {wall1 / sw_wall:.0f}x"
            )
            out[method] = {"ratio_lower_bound": wall1 / sw_wall, "rtol": rtol}
            continue
        wall, speed = median_time(lambda m=method, r=rtol: scipy_run(m, r, periods), repeats)
        err = abs(speed - reference)
        print(
            f"scipy   {method:6s} rtol={rtol:.1e}: {wall * 1e3:9.1f} ms (median of {repeats}), "
            f"mean-speed error {err:.2e}; ratio {method}/swimopt = {wall / sw_wall:.1f}x"
        )
        out[method] = {"ratio": wall / sw_wall, "rtol": rtol, "s": wall, "error": err}
    timed = {m: out[m]["ratio"] for m in ("RK45", "DOP853") if "ratio" in out[m]}
    if timed:
        fastest = min(timed, key=timed.get)
        print(
            f"RATIO fastest scipy ({fastest}) / swimopt.simulate = {timed[fastest]:.1f}x at "
            f"mean-speed error <= {sw_err:.1e} ({periods} periods)\n"
        )
        out["fastest_scipy"] = fastest
    return out


def main(periods: int = 1000, repeats: int = 5, cap: float = 100.0) -> dict:
    simulate(P, TORQUE, 2 * T, slip=SLIP)  # load CasADi's plugins once
    _, reference = swimopt_run(1e-12, periods)
    _, check = scipy_run("DOP853", 1e-13, periods)
    print(f"reference mean speed {reference:.13f} (DOP853 rtol 1e-13: {check:.13f})")
    return {rt: compare(rt, reference, periods, repeats, cap) for rt in (1e-8, 1e-10)}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cap", type=float, default=100.0, help="stop bisecting a method slower "
                    "than this many times swimopt")  # fmt: skip
    a = ap.parse_args()
    main(a.periods, a.repeats, a.cap)
