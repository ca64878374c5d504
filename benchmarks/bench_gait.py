"""Benchmark: one maximum-speed gait optimization against the cosine grid search it replaces.

The question a user asks: "which torque swims fastest under |tau| <= tau_max?" (Fig. 2
sleigh, Omega = 1, tau_max = 1, homogeneous and affine slip).

* Baseline (what a careful user would do without swimopt.optimal): a grid search over
  pure cosines ``A cos(Omega t)``, ``0 < A <= tau_max``, by the batched harmonic-balance
  grid (``harmonic_balance_grid``, 6 harmonics, 41 amplitudes), taking the fastest
  converged point: at the fixed frequency Omega = 1 ("fixed"), and over 13 frequencies
  in [1/4, 4] too ("free period").
* swimopt: ``optimize_gait(..., compare=False)`` (collocation with a piecewise-constant
  torque on 32 intervals, degree 4, IPOPT), warm (the NLP is built once per process; its
  start is a collocated cosine orbit), with the same freedom (``free_period=True`` for
  the second row).

Printed: medians over repetitions, the ratio baseline / swimopt (> 1: the optimization
is faster than the grid), and both objective values (mean speed): the optimization
also finds a faster gait than any cosine.

Usage: ``python benchmarks/bench_gait.py [--quick]``
"""

from __future__ import annotations

import argparse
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
    ds = harmonic_balance_grid(P, A, W, slip=slip, harmonics=6)
    v = np.nan_to_num(ds["mean_speed"].values, nan=-np.inf)
    i, j = np.unravel_index(np.argmax(v), v.shape)
    return float(v[i, j]), float(A[i]), float(W[j])


def timed(f, repeats):
    out, times = None, []
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return out, statistics.median(times)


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
        gait, t_opt = timed(opt, repeats)
        (v_grid, A, W), t_grid = timed(
            lambda slip=slip, free=free: grid_search(slip, free), repeats
        )
        v_sim = simulate_gait(gait).mean_speed
        results[label] = {"t_opt": t_opt, "t_grid": t_grid, "v_opt": gait.mean_speed}
        print(
            f"{label:28s} optimize_gait {t_opt * 1e3:8.1f} ms  cosine grid {t_grid * 1e3:8.1f} ms"
            f"  ratio grid/opt {t_grid / t_opt:6.2f}\n"
            f"{'':28s} speed: optimized {gait.mean_speed:.6f} at Omega={gait.Omega:.3f} "
            f"(replayed {v_sim:.6f}); best cosine on the grid {v_grid:.6f} "
            f"(A={A:.3f}, Omega={W:.3f}); gain {gait.mean_speed / v_grid - 1:+.1%}"
        )
    return results


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
