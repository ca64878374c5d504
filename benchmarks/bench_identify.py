"""Benchmark: the surrogate QP (39) in cvxpy/Clarabel against scipy's lsq_linear.

Prints the time per solve of
* ``identify_surrogate`` (whole call: balance matrix, Clarabel on the cached DPP problem,
  the active-set polish, the BVLS cross-check, the SVD and the sensitivities),
* the cached cvxpy problem alone (parameter update + Clarabel),
* a cvxpy problem rebuilt for every solve (what building once saves),
* the baseline, scipy.optimize.lsq_linear (BVLS) on the same scaled matrix,
for the paper's example (K = 1, 5 x 4) and a K = 5 limit cycle (21 x 4), and the ratios
baseline / contender (> 1: faster than the baseline), all in one process, interleaved
(``--rounds`` rounds, each running every contender ``--number`` times; medians).

Run: ``python benchmarks/bench_identify.py [--rounds 7] [--number 20]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import cvxpy as cp
import numpy as np
from scipy.optimize import lsq_linear

from swimopt.identify import identify_surrogate
from swimopt.identify.surrogate import CLARABEL_OPTIONS, _qp, _solve_scaled
from swimopt.periodic import HarmonicLayout, LimitCycle, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip


def interleaved(contenders: dict, rounds: int, number: int) -> dict[str, float]:
    """Median over ``rounds`` of each contender's mean time over ``number`` calls [s]; each
    round runs every contender once, in turn (a drift of the shared machine falls on all)."""
    for fn in contenders.values():
        fn()  # warm-up (canonicalization, imports)
    times: dict[str, list[float]] = {k: [] for k in contenders}
    for _ in range(rounds):
        for name, fn in contenders.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            times[name].append((time.perf_counter() - t0) / number)
    return {k: statistics.median(v) for k, v in times.items()}


def cases():
    tq = CosineTorque(A=12.0, Omega=2 * math.pi)
    z = HarmonicLayout(1).join(0.434879, [0.001779], [-0.000932], [0.115531], [0.699560])
    yield "paper example, K=1", LimitCycle(coefficients=z, harmonics=1, torque=tq, slip=Slip())
    P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    yield "sleigh HB, K=5", harmonic_balance(P, CosineTorque(A=1.0, Omega=1.0), harmonics=5)


def main(rounds: int = 7, number: int = 20) -> None:
    for name, lc in cases():
        bench_case(name, lc, rounds, number)


def bench_case(name: str, lc: LimitCycle, rounds: int, number: int) -> None:
    fit = identify_surrogate(lc)
    G = fit.weights[:, None] * fit.C
    G = G / np.linalg.norm(G, axis=0)
    h = fit.weights * fit.d

    def rebuilt():
        y = cp.Variable(4, nonneg=True)
        cp.Problem(cp.Minimize(0.5 * cp.sum_squares(G @ y - h))).solve(
            solver=cp.CLARABEL, **CLARABEL_OPTIONS
        )

    def cached():
        problem, Gp, hp, _ = _qp(G.shape[0])
        Gp.value, hp.value = G, h
        problem.solve(solver=cp.CLARABEL, **CLARABEL_OPTIONS)

    base = "baseline scipy lsq_linear (bvls)"
    med = interleaved(
        {
            base: lambda: lsq_linear(G, h, bounds=(0, np.inf), method="bvls"),
            "cvxpy/Clarabel, cached DPP problem": cached,
            "... + active-set polish": lambda: _solve_scaled(G, h),
            "cvxpy/Clarabel, rebuilt every solve": rebuilt,
            "identify_surrogate (whole call)": lambda: identify_surrogate(lc),
        },
        rounds,
        number,
    )
    # the answers agree: the QP's minimizer against BVLS's
    y_bvls = lsq_linear(G, h, bounds=(0, np.inf), method="bvls").x
    y_ours = _solve_scaled(G, h)[0]
    print(f"{name} ({G.shape[0]} x 4), medians of {rounds} interleaved rounds x {number} calls:")
    print(f"  |y_clarabel+polish - y_bvls|_max = {np.max(np.abs(y_ours - y_bvls)):.1e}")
    for label, t in med.items():
        ratio = "" if label == base else f"   RATIO baseline / this {med[base] / t:6.3f}x"
        print(f"  {label:<38s} {t * 1e3:8.3f} ms{ratio}")
    load = os.getloadavg()
    print(f"  load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--number", type=int, default=20, help="calls per contender per round")
    args = ap.parse_args()
    main(args.rounds, args.number)
