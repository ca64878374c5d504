"""Benchmark: one-term harmonic balance on a 100 x 100 grid of (A, Omega), swimopt's
vectorized Newton (harmonic_balance_grid, coefficients only, as fsolve computes)
against a loop of scipy fsolve calls on
the same equations (15), both with the same continuation along A (each point starts
from the solution at the previous amplitude). Checks that the answers agree to 1e-9
and prints the ratio of wall times.

Run: python benchmarks/bench_hb_grid.py
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import fsolve

from swimopt.periodic.grid import harmonic_balance_grid
from swimopt.periodic.harmonic_balance import initial_guess
from swimopt.sleigh import CosineTorque, SleighParams, Slip

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip()
A_VALUES = np.linspace(0.1, 5.0, 100)
OMEGA_VALUES = np.linspace(0.2, 5.0, 100)


def balance_15(z, A, Om, m, mb, c, alpha):
    """(15a)-(15e) for u_y = 0, the forcing in (15e) (corrected), in plain numpy."""
    uc, Ax, Bx, Aw, Bw = z
    return [
        Aw**2 * mb + Bw**2 * mb - 2 * c * uc,
        2 * Aw * Bw * mb - 2 * Ax * c + 4 * m * Om * Bx,
        -(Aw**2) * mb + Bw**2 * mb - 2 * Bx * c - 4 * m * Om * Ax,
        -Ax * Bw * mb + Aw * Bx * mb - 2 * Aw * mb * uc + 2 * alpha * Om * Bw,
        -Ax * Aw * mb - Bx * Bw * mb - 2 * Bw * mb * uc - 2 * alpha * Om * Aw + 2 * A,
    ]


def fsolve_loop():
    out = np.empty((A_VALUES.size, OMEGA_VALUES.size, 5))
    for j, W in enumerate(OMEGA_VALUES):
        z = initial_guess(P, CosineTorque(A=A_VALUES[0], Omega=W), SLIP)
        for i, A in enumerate(A_VALUES):
            z = fsolve(balance_15, z, args=(A, W, P.m, P.mb, P.c, P.alpha), xtol=1e-13)
            out[i, j] = z
    return out


def main() -> dict:
    harmonic_balance_grid(P, A_VALUES[:2], OMEGA_VALUES)  # build the mapped functions once
    t0 = time.perf_counter()
    ds = harmonic_balance_grid(P, A_VALUES, OMEGA_VALUES, mean_speed=False)
    t_swimopt = time.perf_counter() - t0
    t0 = time.perf_counter()
    harmonic_balance_grid(P, A_VALUES, OMEGA_VALUES)
    t_with_speed = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = fsolve_loop()
    t_fsolve = time.perf_counter() - t0
    diff = float(np.max(np.abs(ds.coefficients.values - ref)))
    print(
        f"swimopt harmonic_balance_grid : {t_swimopt:7.3f} s "
        f"({int(ds.converged.sum())}/10000 converged, "
        f"max residual {float(ds.residual.max()):.1e})"
    )
    print(f"  (with the mean speed (18) of every point as well: {t_with_speed:.3f} s)")
    print(f"scipy fsolve loop             : {t_fsolve:7.3f} s")
    print(f"max |difference| of the coefficients: {diff:.2e} (required <= 1e-9)")
    ratio = t_fsolve / t_swimopt
    print(f"RATIO fsolve loop / swimopt grid = {ratio:.1f}x (100 x 100 one-term HB)")
    return {
        "ratio": ratio,
        "with_speed_s": t_with_speed,
        "max_difference": diff,
        "swimopt_s": t_swimopt,
        "fsolve_s": t_fsolve,
    }


if __name__ == "__main__":
    main()
