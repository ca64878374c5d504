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

Measured 2026-12-24 (``--repeats 7``, load 0.3): default call 32.9 ms, coefficients only
26.6 ms, the estimate alone 12.7 ms (39 %; goal 20 %: not met), fsolve loop 1.234 s: 37.6x.
``--profile`` (four runs, load 0.2-0.3): the floor of the estimate's method (each reference
solve stopped after one Newton iteration, its mean speed (18) and ODE residual, the
one-term ODE residual of all points, nothing else) 5.29-6.31 ms, with the references
converged 8.5-9.4 ms, against the allowance of a 20 % share (a quarter of the call's other
19.5-24.3 ms) 4.87-6.08 ms (each run's floor 3-9 % above its allowance): this method
cannot meet 20 % on this grid (see ``benchmarks/README.md``).

Earlier the same day (2 shared cores, ``--repeats 7``, load 1.9-2.0): default call 38.8 ms,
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

Run: python benchmarks/bench_hb_grid.py [--repeats R] [--profile]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import timeit
import warnings
from contextlib import contextmanager

import numpy as np
from scipy.optimize import fsolve

import swimopt.periodic.grid as grid_module
from swimopt.periodic import hb_error
from swimopt.periodic._hb_kernel import newton_batch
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


#: the parts of the default call the profile times: (module, function)
_PARTS = [
    (grid_module, "initial_guess_batch"),
    (grid_module, "newton_batch"),
    (grid_module, "mean_speed_rows"),
    (grid_module, "_dataset"),
    (grid_module, "_estimates"),
    (grid_module, "ode_residual_exact"),  # the grid's own (the one-term residuals), added
    (hb_error, "ode_residual_exact"),
    (hb_error, "_one_term_certified"),
    (hb_error, "_newton_reference"),
    (hb_error, "_reference_speed"),
    (hb_error, "_turning_exponent"),
]


@contextmanager
def _timed_parts(totals: dict[str, float], calls: list[tuple]):
    """Wrap the parts of ``_PARTS`` to add their wall times to ``totals``; the reference
    solves' inputs are appended to ``calls`` (for the floor below). Restored on exit."""
    saved = [(mod, name, getattr(mod, name)) for mod, name in _PARTS]

    def wrapper(name, fn):
        def timed(*args, **kw):
            if name == "_newton_reference":
                calls.append(args)
            t0 = time.perf_counter()
            out = fn(*args, **kw)
            totals[name] = totals.get(name, 0.0) + time.perf_counter() - t0
            return out

        return timed

    for mod, name, fn in saved:
        setattr(mod, name, wrapper(name, fn))
    try:
        yield
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)


def _best(fn, *args, **kw) -> float:
    """The best of 5 x 5 calls of ``fn(*args, **kw)`` [s]."""
    return min(timeit.repeat(lambda: fn(*args, **kw), number=5, repeat=5)) / 5


def profile(repeats: int = 20) -> dict:
    """Where the default call's time goes (each part's mean over ``repeats`` calls; the
    wrappers add a few microseconds a call), and the floor of the estimate's method: each
    reference solve stopped after ONE Newton iteration, its mean speed (18) and ODE
    residual, nothing else (no ladder bookkeeping), against the share's allowance (a
    quarter of the rest of the call)."""
    grid()  # compiled kernels loaded
    totals: dict[str, float] = {}
    calls: list[tuple] = []
    with _timed_parts(totals, calls):
        t0 = time.perf_counter()
        for _ in range(repeats):
            ds = grid()
        call = (time.perf_counter() - t0) / repeats
    part = {k: v / repeats for k, v in totals.items()}
    print(f"the default call, {repeats} calls instrumented: {call * 1e3:.2f} ms a call")
    for name, t in sorted(part.items(), key=lambda kv: -kv[1]):
        print(f"  {name:<22s} {t * 1e3:7.3f} ms")
    # the floor: the last call's reference solves (their rungs, points and starts)
    x = P.as_vector()
    floor: dict[str, float] = {}
    converged_excess = 0.0
    for args in calls[-len(calls) // repeats :]:
        params, slip, R, z0, A, Om = args
        f = np.column_stack([A, Om, np.full(A.size, slip.A_y), np.full(A.size, slip.B_y)])
        zR = newton_batch(z0, x, f, R, max_iter=1)[0]
        floor[f"R={R}, {A.size} points: one Newton iteration"] = _best(
            newton_batch, z0, x, f, R, max_iter=1
        )
        floor[f"R={R}: mean speed (18)"] = _best(hb_error._reference_speed, params, slip, R, zR, Om)
        floor[f"R={R}: ODE residual"] = _best(
            hb_error.ode_residual_exact, params, slip, R, zR, A, Om
        )
        # what solving the references to convergence (as the estimate does) adds
        one = floor[f"R={R}, {A.size} points: one Newton iteration"]
        converged_excess += _best(hb_error._newton_reference, *args) - one
    AA, WW = np.meshgrid(A_VALUES, OMEGA_VALUES, indexing="ij")
    z1 = ds.coefficients.values.reshape(-1, 5)
    floor["K=1 ODE residual, 10^4 points"] = _best(
        hb_error.ode_residual_exact, P, SLIP, 1, z1, AA.ravel(), WW.ravel()
    )
    print("the estimate's floor (best of 5 x 5 each):")
    for name, t in floor.items():
        print(f"  {name:<46s} {t * 1e3:7.3f} ms")
    total = sum(floor.values())
    rest = call - part["_estimates"]
    allowance = 0.25 * rest
    print(
        f"floor {total * 1e3:.2f} ms; with the references converged (as the estimate solves "
        f"them) {(total + converged_excess) * 1e3:.2f} ms; the allowance of a 20 % share "
        f"{allowance * 1e3:.2f} ms (a quarter of the call's other {rest * 1e3:.2f} ms)"
    )
    load = os.getloadavg()
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")
    return {"call": call, "parts": part, "floor": floor, "allowance": allowance}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--profile", action="store_true", help="where the call's time goes, and the floor"
    )
    args = ap.parse_args()
    if args.profile:
        profile()
    else:
        main(args.repeats)
