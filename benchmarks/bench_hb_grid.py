"""Benchmark: one-term harmonic balance on a 100 x 100 grid of (A, Omega).

swimopt's *default* call, ``harmonic_balance_grid(P, A, Omega)``: the vectorized Newton
solve, the mean speed (18) of every point and its calibrated accuracy estimate (issue 19:
a balance of more harmonics continued by Newton, :mod:`swimopt.periodic.hb_error`; since
issue 22 a one-term point certified by its ODE residual needs none, and the grid stops the
reference ladder at a point already shown above its tolerance), against the baseline a
careful user would write: a loop of scipy ``fsolve`` calls on the same equations (15)
(coefficients only), continued along A (each point starts from the solution at the
previous amplitude). Checks that the coefficients agree to 1e-9.

Timing: ``--repeats`` interleaved rounds (each contender once per round: the default call,
the coefficients-only call ``mean_speed=False``, the accuracy estimate alone on the
default call's answer (with the call's tolerance), the fsolve loop), medians of wall time,
the load average printed with the ratios. The estimate's share is its median over the
default call's median.

Measured 2026-12-24 (2 shared cores, ``--repeats 7``, load 1.9-2.0): default call 38.8 ms,
coefficients only 33.1 ms, the estimate alone 15.9 ms (41 % of the call; goal 20 %: not
met), fsolve loop 1.55 s: 39.9x the default call (another run, load 2.0: 40.7 ms, 16.4 ms,
40 %, 39.2x). Main at 94fc01b (its package copied under another name) against this version,
interleaved in one process (9 rounds, load 2.0): the estimate 40.6 -> 16.3 ms (0.40x), the
default call 79.2 -> 40.9 ms (0.52x: its one-term solve and mean speed run in the same
kernels, so the share fell only from 51 % to 40 %), the same 1,625 flags, the estimates
within 2e-10 relative. The kernels (``_hb_kernel``): the Jacobian gathered from tables, the
residual from it, four points at once in vector lanes, block elimination from K = 3. Where
the estimate's time goes (instrumented, load 2.0, 13.6 ms that run): Newton on the
references 6.3 ms (R = 3 at 1,801 points 3.6 ms, R = 8 at 257 points 2.7 ms), their mean
speeds (18) 1.7 ms (libm's sin and cos), ODE residuals 0.8 ms, numpy bookkeeping of the
ladder and the certificate about 4.7 ms. Earlier (2026-12-23, load 8.2-9.9): 294 ms, 151 ms
(51 %), 22.4x; before the one-term certificate (load 5.8): 12.9x, the estimate 75 % of the
call.

Run: python benchmarks/bench_hb_grid.py [--repeats R]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import warnings

import numpy as np
from scipy.optimize import fsolve

from swimopt.periodic.grid import _estimates, harmonic_balance_grid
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


def grid(**kw):
    return harmonic_balance_grid(P, A_VALUES, OMEGA_VALUES, accuracy="ignore", **kw)


def estimate_alone(ds) -> None:
    """The accuracy estimate of the default call, on its own answer (what the call adds
    to the solve and the mean speed)."""
    AA, WW = np.meshgrid(A_VALUES, OMEGA_VALUES, indexing="ij")
    f = np.column_stack([AA.ravel(), WW.ravel(), np.zeros(AA.size), np.zeros(AA.size)])
    _estimates(
        P,
        SLIP,
        1,
        ds.coefficients.values,
        f,
        converged=ds.converged.values,
        speed=ds.mean_speed.values,
        tolerance=ds.attrs["max_residual"],
    )


def main(repeats: int = 5) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the default call warns: its count is checked below
        try:
            harmonic_balance_grid(P, A_VALUES, OMEGA_VALUES)
        except Warning as w:
            print(f"default call warns: {w}")
    ds = grid()  # compiled kernels built / loaded once
    ref = fsolve_loop()
    diff = float(np.max(np.abs(ds.coefficients.values - ref)))
    contenders = {
        "default call (solve + mean speed + estimate)": lambda: grid(),
        "coefficients only (mean_speed=False)": lambda: grid(mean_speed=False),
        "the accuracy estimate alone": lambda: estimate_alone(ds),
        "scipy fsolve loop with continuation": fsolve_loop,
    }
    times: dict[str, list[float]] = {k: [] for k in contenders}
    for _ in range(repeats):
        for name, fn in contenders.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    load = os.getloadavg()
    print(
        f"{int(ds.converged.sum())}/10000 converged, max residual {float(ds.residual.max()):.1e}, "
        f"{int((~ds.accurate).sum())} flagged; max |coefficients - fsolve| {diff:.2e} "
        "(required <= 1e-9)"
    )
    for name, t in med.items():
        print(f"  {name:<46s} {t * 1e3:9.1f} ms (median of {repeats})")
    base = med["scipy fsolve loop with continuation"]
    call = med["default call (solve + mean speed + estimate)"]
    share = med["the accuracy estimate alone"] / call
    print(f"RATIO fsolve loop / default call = {base / call:.1f}x")
    coefficients = med["coefficients only (mean_speed=False)"]
    print(f"RATIO fsolve loop / coefficients only = {base / coefficients:.1f}x")
    print(f"the estimate's share of the default call: {100 * share:.0f} %")
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")
    assert diff <= 1e-9
    return {"ratio": base / call, "estimate_share": share, "max_difference": diff, **med}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    main(ap.parse_args().repeats)
