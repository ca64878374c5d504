"""Benchmark: the surrogate QP (39) in cvxpy/Clarabel against scipy's lsq_linear.

Prints the time per solve of
* ``identify_surrogate`` (whole call: balance matrix, Clarabel on the cached DPP problem,
  the active-set polish, the BVLS cross-check, the SVD and the sensitivities),
* the cached cvxpy problem alone (parameter update + Clarabel),
* a cvxpy problem rebuilt for every solve (what building once saves),
* the baseline, scipy.optimize.lsq_linear (BVLS) on the same scaled matrix,
for the paper's example (K = 1, 5 x 4) and a K = 5 limit cycle (21 x 4), and the ratios
against the baseline, all in one process.
"""

from __future__ import annotations

import math
import time

import cvxpy as cp
import numpy as np
from scipy.optimize import lsq_linear

from swimopt.identify import identify_surrogate
from swimopt.identify.surrogate import CLARABEL_OPTIONS, _qp, _solve_scaled
from swimopt.periodic import HarmonicLayout, LimitCycle, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip


def timeit(fn, repeat: int) -> float:
    fn()  # warm-up (canonicalization, imports)
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t0) / repeat


def cases():
    tq = CosineTorque(A=12.0, Omega=2 * math.pi)
    z = HarmonicLayout(1).join(0.434879, [0.001779], [-0.000932], [0.115531], [0.699560])
    yield "paper example, K=1", LimitCycle(coefficients=z, harmonics=1, torque=tq, slip=Slip())
    P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    yield "sleigh HB, K=5", harmonic_balance(P, CosineTorque(A=1.0, Omega=1.0), harmonics=5)


def main(repeat: int = 200) -> None:
    for name, lc in cases():
        bench_case(name, lc, repeat)


def bench_case(name: str, lc: LimitCycle, repeat: int) -> None:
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

    t_base = timeit(lambda: lsq_linear(G, h, bounds=(0, np.inf), method="bvls"), repeat)
    t_full = timeit(lambda: identify_surrogate(lc), max(20, repeat // 10))
    t_cached = timeit(cached, repeat)
    t_polish = timeit(lambda: _solve_scaled(G, h), repeat)
    t_rebuilt = timeit(rebuilt, max(20, repeat // 10))
    print(f"{name} ({G.shape[0]} x 4):")
    print(f"  baseline scipy lsq_linear (bvls)      {t_base * 1e3:8.3f} ms")
    print(
        f"  cvxpy/Clarabel, cached DPP problem    {t_cached * 1e3:8.3f} ms"
        f"   ratio {t_cached / t_base:6.1f}"
    )
    print(
        f"  ... + active-set polish               {t_polish * 1e3:8.3f} ms"
        f"   ratio {t_polish / t_base:6.1f}"
    )
    print(
        f"  cvxpy/Clarabel, rebuilt every solve   {t_rebuilt * 1e3:8.3f} ms"
        f"   ratio {t_rebuilt / t_base:6.1f}"
    )
    print(
        f"  identify_surrogate (whole call)       {t_full * 1e3:8.3f} ms"
        f"   ratio {t_full / t_base:6.1f}"
    )


if __name__ == "__main__":
    main()
