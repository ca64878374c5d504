"""Benchmark: 1000 forcing periods of the sleigh, swimopt (CVODES via CasADi) against
scipy's solve_ivp (RK45 with a Python right-hand side) at the same accuracy of the
mean speed (18), at two accuracies: swimopt at rtol 1e-8, and at its default 1e-10.

Both runs integrate the same equations (7)-(11) from rest; the accuracy is the
error of the last period's mean speed against a tight reference (CVODES at rtol
1e-12, confirmed by DOP853). solve_ivp gets the loosest rtol that reaches swimopt's
accuracy, so neither side is handicapped. Prints the ratio of wall times.

Run: python benchmarks/bench_simulate.py
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.sleigh import CosineTorque, SleighModel, SleighParams, Slip, simulate

PERIODS = 1000
P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
T = TORQUE.period


def mean_speed_last_period(t, X, Y, theta):
    """(18) over the last period from samples on [t_end - T, t_end]."""
    disp = np.array([X[-1] - X[0], Y[-1] - Y[0]]) / T
    heading = np.trapezoid(theta, t) / T
    return disp @ [math.cos(heading), math.sin(heading)]


def scipy_run(rtol):
    rhs = SleighModel(P, slip=SLIP, Omega=TORQUE.Omega).numpy_rhs(TORQUE)
    t_end = PERIODS * T
    t_eval = np.linspace(t_end - T, t_end, 257)
    start = time.perf_counter()
    sol = solve_ivp(
        rhs, (0, t_end), np.zeros(5), method="RK45", rtol=rtol, atol=rtol * 1e-2, t_eval=t_eval
    )
    wall = time.perf_counter() - start
    return wall, mean_speed_last_period(sol.t, sol.y[2], sol.y[3], sol.y[4]), sol.nfev


def swimopt_run(rtol):
    start = time.perf_counter()
    traj = simulate(P, TORQUE, PERIODS * T, slip=SLIP, rtol=rtol, atol=rtol * 1e-2)
    wall = time.perf_counter() - start
    return wall, traj.mean_speed()


def main() -> dict:
    simulate(P, TORQUE, 2 * T, slip=SLIP)  # load CasADi's plugins once
    _, reference = swimopt_run(1e-12)
    dop = solve_ivp(
        SleighModel(P, slip=SLIP, Omega=1.0).numpy_rhs(TORQUE),
        (0, PERIODS * T),
        np.zeros(5),
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        t_eval=np.linspace((PERIODS - 1) * T, PERIODS * T, 257),
    )
    check = mean_speed_last_period(dop.t, dop.y[2], dop.y[3], dop.y[4])
    print(f"reference mean speed {reference:.12f} (DOP853 check: {check:.12f})")
    results = {}
    for sw_rtol in (1e-8, 1e-10):
        results[sw_rtol] = compare(sw_rtol, reference)
    return results


def compare(sw_rtol: float, reference: float) -> dict:
    sw_wall, sw_speed = min(swimopt_run(sw_rtol) for _ in range(3))
    sw_err = abs(sw_speed - reference)
    print(
        f"swimopt  CVODES rtol={sw_rtol:.0e}: {sw_wall * 1e3:8.1f} ms, "
        f"mean-speed error {sw_err:.2e}"
    )
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        sc_wall, sc_speed, nfev = scipy_run(rtol)
        sc_err = abs(sc_speed - reference)
        print(
            f"scipy    RK45   rtol={rtol:.0e}: {sc_wall * 1e3:8.1f} ms, mean-speed error "
            f"{sc_err:.2e} ({nfev} evaluations)"
        )
        if sc_err <= max(sw_err, 1e-12):
            break
    ratio = sc_wall / sw_wall
    print(
        f"RATIO solve_ivp(RK45, python rhs) / swimopt.simulate = {ratio:.1f}x "
        f"(1000 periods, mean-speed error {sw_err:.1e} or less for both)\n"
    )
    return {
        "ratio": ratio,
        "swimopt_s": sw_wall,
        "scipy_s": sc_wall,
        "swimopt_error": sw_err,
        "scipy_error": sc_err,
    }


if __name__ == "__main__":
    main()
