"""Benchmark: one maximum-speed gait optimization against the cosine grid search it replaces.

The question a user asks: "which torque swims fastest under |tau| <= tau_max?" (Fig. 2
sleigh, Omega = 1, tau_max = 1, homogeneous and affine slip).

* Baseline (what a careful user would do without swimopt.optimal): a grid search over
  pure cosines ``A cos(Omega t)``, ``0 < A <= tau_max``, by the batched harmonic-balance
  grid (``harmonic_balance_grid``, 6 harmonics, 41 amplitudes), taking the fastest
  point whose accuracy estimate passes: at the fixed frequency Omega = 1 ("fixed"), and
  over 13 frequencies in [1/4, 4] too ("free period").
* swimopt: ``optimize_gait(..., compare=False)`` (collocation with a piecewise-constant
  torque on 32 intervals, degree 4, IPOPT), warm (the NLP is built once per process; its
  start is a collocated cosine orbit), with the same freedom (``free_period=True`` for
  the second row).

Printed, per case: the GAIN, the optimized gait's mean speed over the best cosine's
(``RATIO`` lines: what the optimization is for; > 1: faster swimming), the optimized speed
replayed by direct simulation (an independent check of the optimum's level), and the wall
times of both, medians over ``--repeats`` interleaved rounds (each round runs the
optimization and the grid once). The time ratio is NOT a speed-up: the grid searches
cosines only, the optimization a larger space (it finds a faster gait than any cosine).

Usage: ``python benchmarks/bench_gait.py [--quick]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from swimopt.optimal import optimize_gait, simulate_gait
from swimopt.periodic.grid import harmonic_balance_grid
from swimopt.sleigh import SleighParams, Slip

P = SleighParams(m=1, b=1, c=0.5, I=1)
AFFINE = Slip(A_y=0.03, B_y=0.03)


def grid_search(slip, free):
    A = np.linspace(1 / 41, 1.0, 41)
    W = np.geomspace(0.25, 4.0, 13) if free else np.array([1.0])
    ds = harmonic_balance_grid(P, A, W, slip=slip, harmonics=6, accuracy="ignore")
    # only the points whose accuracy estimate passes (a flagged speed may be wrong)
    v = np.where(ds["accurate"].values, ds["mean_speed"].values, -np.inf)
    i, j = np.unravel_index(np.argmax(v), v.shape)
    return float(v[i, j]), float(A[i]), float(W[j])


def main(quick: bool = False) -> dict:
    repeats = 2 if quick else 5
    results = {}
    cases = [(n, s, f) for n, s in (("homogeneous", None), ("affine", AFFINE)) for f in (0, 1)]
    for name, slip, free in cases:
        label = f"{name}, {'free period' if free else 'fixed Omega'}"

        def opt(slip=slip, free=free):
            return optimize_gait(
                P, Omega=1.0, tau_max=1.0, slip=slip, free_period=bool(free), compare=False
            )

        opt()  # warm-up: builds the NLP once per process
        grid_search(slip, free)
        t_opt, t_grid = [], []
        for _ in range(repeats):  # interleaved: one of each a round
            t0 = time.perf_counter()
            gait = opt()
            t_opt.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            v_grid, A, W = grid_search(slip, free)
            t_grid.append(time.perf_counter() - t0)
        t_o, t_g = statistics.median(t_opt), statistics.median(t_grid)
        v_sim = simulate_gait(gait).mean_speed
        gain = gait.mean_speed / v_grid
        results[label] = {"t_opt": t_o, "t_grid": t_g, "v_opt": gait.mean_speed, "gain": gain}
        print(
            f"{label}:\n"
            f"  RATIO gain: optimized / best cosine mean speed = {gain:.4f} ({gain - 1:+.1%})\n"
            f"  speed: optimized {gait.mean_speed:.6f} at Omega={gait.Omega:.3f} (replayed by "
            f"simulation {v_sim:.6f}); best cosine on the grid {v_grid:.6f} (A={A:.3f}, "
            f"Omega={W:.3f})\n"
            f"  time (medians of {repeats}, interleaved): optimize_gait {t_o * 1e3:.1f} ms, "
            f"cosine grid {t_g * 1e3:.1f} ms (not a speed-up: another search space)"
        )
    load = os.getloadavg()
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")
    return results


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
