"""Benchmark: 1,000 sleighs x 100 forcing periods, :func:`swimopt.sleigh.simulate_batch`
(compiled fixed-step RK8, open loop) against ONE scipy ``solve_ivp`` (DOP853) of all 1,000
sleighs stacked into one 6,000-state system with a numpy-vectorized right-hand side, at the
same accuracy of the mean speed (18). A Python loop of 1,000 DOP853 solves (one per sleigh)
is timed too, labelled as a loop (it measures vectorization, not the method).

The sleighs are drawn within +-20% of Fig. 3's (m=1, b=1, c=0.5, I=1; seeded), forced by
``cos t`` with Fig. 3's slip, from rest. Accuracy is the largest error of the per-period
mean speed (18), over all 100 periods of a sample of sets, relative to the set's final
mean speed, against a tight reference (DOP853 at rtol 1e-13, one solve per sampled set).
Each baseline gets the loosest rtol (atol = rtol/1000) of a ladder whose error on the sample
is at most the batch's. Timing: ``--repeats`` rounds, each round running every contender
once in turn (interleaved), medians of CPU and wall time; BLAS is not involved. The machine
is shared: the load average is printed with the figures; ratios are of the medians.

``--casadi`` adds the older measurement behind the numpy march (RK4 as a CasADi map, VM/JIT).

Measured 2026-12-23 (2 shared cores, load 4.2, ``--repeats 5 --loop 20``): batch 0.129 s CPU
(0.159 s wall), mean-speed error 2.1e-7; ONE stacked DOP853 at rtol 3e-7 (error 1.3e-7) 1.44 s
CPU (2.15 s wall): 11.2x CPU, 13.5x wall; the loop of scalar solves 0.18 s CPU per set.

Run: python benchmarks/bench_batch.py [--repeats R] [--loop N] [--casadi]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate_batch
from swimopt.sleigh.model import pose_rhs, velocity_rhs

N_SETS = 1000
PERIODS = 100
N_CHECK = 10
TORQUE = CosineTorque(A=1.0, Omega=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
T = TORQUE.period
RTOL_LADDER = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10)


def draw_sets(n: int, seed: int = 0) -> list[SleighParams]:
    rng = np.random.default_rng(seed)
    u = 1.0 + 0.2 * rng.uniform(-1.0, 1.0, size=(n, 4))
    return [SleighParams(m=a, b=b, c=0.5 * c, I=i) for a, b, c, i in u]


def speeds_from(X: np.ndarray) -> np.ndarray:
    """Eq. (18) per period from states (6, ..., PERIODS + 1) with the theta quadrature."""
    heading = np.diff(X[5], axis=-1) / T
    return (np.diff(X[2], axis=-1) * np.cos(heading) + np.diff(X[3], axis=-1) * np.sin(heading)) / T


def stacked_dop853(sets: list[SleighParams], rtol: float) -> tuple[np.ndarray, int]:
    """ONE solve_ivp(DOP853) of all sets stacked; numpy RHS over the set axis.
    Returns the mean speeds (n, PERIODS) and the number of evaluations."""
    n = len(sets)
    m, b, c, alpha = (np.array([getattr(p, k) for p in sets]) for k in ("m", "b", "c", "alpha"))
    A, Om, Ay, By = TORQUE.A, TORQUE.Omega, SLIP.A_y, SLIP.B_y

    def rhs(t, y):
        s = y.reshape(6, n)
        wt = Om * t
        u_y = Ay * math.sin(wt) + By * math.cos(wt)
        du_y = Om * (Ay * math.cos(wt) - By * math.sin(wt))
        du_x, domega = velocity_rhs(
            s[0], s[1], A * math.cos(wt), u_y, du_y, m=m, b=b, c=c, alpha=alpha
        )
        dx, dy, dth = pose_rhs(s[0], s[1], s[4], u_y, b=b)
        return np.concatenate([du_x, domega, dx, dy, dth, s[4]])

    sol = solve_ivp(
        rhs,
        (0.0, PERIODS * T),
        np.zeros(6 * n),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-3,
        t_eval=T * np.arange(PERIODS + 1),
    )
    return speeds_from(sol.y.reshape(6, n, -1)), sol.nfev


def loop_dop853(sets: list[SleighParams], rtol: float) -> np.ndarray:
    """A Python loop of one solve_ivp(DOP853) per set, with a scalar ``math`` RHS (the fast
    way to write one sleigh; numpy on 1-element arrays is slower)."""
    return np.vstack([scalar_dop853(p, rtol) for p in sets])


def scalar_dop853(p: SleighParams, rtol: float) -> np.ndarray:
    m, b, c, alpha = p.m, p.b, p.c, p.alpha
    A, Om, Ay, By = TORQUE.A, TORQUE.Omega, SLIP.A_y, SLIP.B_y
    cos, sin = math.cos, math.sin

    def rhs(t, s):
        wt = Om * t
        u_y = Ay * sin(wt) + By * cos(wt)
        du_y = Om * (Ay * cos(wt) - By * sin(wt))
        du_x, domega = velocity_rhs(s[0], s[1], A * cos(wt), u_y, du_y, m=m, b=b, c=c, alpha=alpha)
        return [du_x, domega, *pose_rhs(s[0], s[1], s[4], u_y, b=b, cos=cos, sin=sin), s[4]]

    sol = solve_ivp(
        rhs,
        (0.0, PERIODS * T),
        np.zeros(6),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-3,
        t_eval=T * np.arange(PERIODS + 1),
    )
    return speeds_from(sol.y)


def error(speeds: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(speeds - ref) / np.abs(ref[:, -1:])))


def timed(fn):
    cpu, wall = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - cpu, time.perf_counter() - wall


def loosest(run, ref, target):
    """The loosest ladder rtol whose error on the sample is <= target, and that error."""
    for rtol in RTOL_LADDER:
        err = error(run(rtol), ref)
        if err <= target:
            return rtol, err
    return RTOL_LADDER[-1], err


def casadi_comparison(sets: list[SleighParams], spp: int = 64) -> None:
    import casadi as ca

    from swimopt.sleigh import sleigh_functions

    f = sleigh_functions().forced
    s, q = ca.SX.sym("s", 7), ca.SX.sym("q", 9)
    h = T / spp

    def F(t, x):
        return ca.vertcat(f(t, x[:5], q), x[4])

    t, x = s[6], s[:6]
    k1 = F(t, x)
    k2 = F(t + h / 2, x + h / 2 * k1)
    k3 = F(t + h / 2, x + h / 2 * k2)
    k4 = F(t + h, x + h * k3)
    nxt = ca.vertcat(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h)
    Q = np.array([[p.m, p.b, p.c, p.alpha, SLIP.A_y, SLIP.B_y, 1.0, 1.0, 0.0] for p in sets]).T
    X, Qm = ca.MX.sym("X", 7), ca.MX.sym("Q", 9)
    jit = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"]}}
    for label, opts in (("CasADi VM", {}), ("CasADi JIT (gcc -O2)", jit)):
        step = ca.Function("step", [s, q], [nxt], opts)
        acc = step.mapaccum("acc", spp)
        period = ca.Function("period", [X, Qm], [acc(X, Qm)[:, -1]]).map(len(sets))

        def run(period=period):
            Z = np.zeros((7, len(sets)))
            for _ in range(PERIODS):
                Z = period(Z, Q)
            return Z

        _, cpu, wall = timed(run)
        print(f"  {label:<24s} RK4 x {spp}/period: cpu {cpu:7.2f} s  wall {wall:7.2f} s")
    _, cpu, wall = timed(
        lambda: simulate_batch(sets, TORQUE, PERIODS, slip=SLIP, steps_per_period=spp, method="rk4")
    )
    print(
        f"  {'numpy (simulate_batch)':<24s} RK4 x {spp}/period: "
        f"cpu {cpu:7.2f} s  wall {wall:7.2f} s"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--loop", type=int, default=100, help="sets timed in the loop (scaled)")
    ap.add_argument("--steps", type=int, default=8, help="RK8 steps per period of the batch")
    ap.add_argument("--casadi", action="store_true", help="also time CasADi map variants")
    args = ap.parse_args()
    sets = draw_sets(N_SETS)
    check = sets[:N_CHECK]
    print(f"{N_SETS} sleighs within +-20% of Fig. 3's, {PERIODS} periods, slip (0.03, 0.03)")
    ref = loop_dop853(check, 1e-13)

    def batch():
        return simulate_batch(sets, TORQUE, PERIODS, slip=SLIP, steps_per_period=args.steps)

    res = batch()  # builds / loads the compiled code once
    err_b = error(res.mean_speed[:N_CHECK], ref)
    print(f"batch {res.stats['method']} x {args.steps}/period: mean-speed error {err_b:.2e}")
    rtol_s, err_s = loosest(lambda r: stacked_dop853(check, r)[0], ref, err_b)
    rtol_l, err_l = loosest(lambda r: loop_dop853(check, r), ref, err_b)
    print(f"stacked DOP853 loosest rtol: {rtol_s:g} (error {err_s:.2e} on the sample)")
    print(f"loop    DOP853 loosest rtol: {rtol_l:g} (error {err_l:.2e} on the sample)")
    n_loop = min(args.loop, N_SETS)
    contenders = {
        "batch (compiled RK8)": batch,
        "ONE stacked DOP853": lambda: stacked_dop853(sets, rtol_s),
        f"loop of DOP853 ({n_loop} sets, x{N_SETS / n_loop:g})": lambda: loop_dop853(
            sets[:n_loop], rtol_l
        ),
    }
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in contenders}
    for _ in range(args.repeats):  # interleaved rounds
        for name, fn in contenders.items():
            _, cpu, wall = timed(fn)
            scale = N_SETS / n_loop if name.startswith("loop") else 1.0
            times[name].append((scale * cpu, scale * wall))
    load = os.getloadavg()
    med = {k: tuple(statistics.median(x[i] for x in v) for i in (0, 1)) for k, v in times.items()}
    for name, (cpu, wall) in med.items():
        print(f"  {name:<34s} cpu {cpu:8.3f} s  wall {wall:8.3f} s (median of {args.repeats})")
    b_cpu, b_wall = med["batch (compiled RK8)"]
    for name, (cpu, wall) in med.items():
        if not name.startswith("batch"):
            print(f"RATIO {name} / batch: cpu {cpu / b_cpu:.1f}x, wall {wall / b_wall:.1f}x")
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")
    if args.casadi:
        print("CasADi map against numpy, same RK4 step (the older measurement):")
        casadi_comparison(sets)


if __name__ == "__main__":
    main()
