"""Benchmark: 1,000 sleighs x 100 forcing periods, :func:`swimopt.sleigh.simulate_batch`
(vectorized fixed-step RK8, numpy) against a loop of scipy ``solve_ivp`` (DOP853, the fastest
scipy method at this accuracy) at the same accuracy of the mean speed (18).

The sleighs are drawn within +-20% of Fig. 3's (m=1, b=1, c=0.5, I=1; seeded), forced by
``cos t`` with Fig. 3's slip, from rest. Accuracy is the largest error of the per-period
mean speed (18), over all 100 periods of a sample of sets, relative to the set's final
mean speed, against a tight reference (DOP853 at rtol 1e-13). The baseline gets the
loosest rtol (from a ladder) whose error on the sample is at most the batch's error,
and a fast right-hand side (the same :func:`velocity_rhs`/:func:`pose_rhs` on Python
floats with ``math.cos``). Each side is run once (same repeats). Times are CPU times of
this process (BLAS pinned to one thread; the machine is shared, so wall times are noisy
and are printed too). The loop's cost is linear in the number of trajectories; by default
it is timed on ``--loop 100`` of them and scaled to 1,000 (``--loop 1000`` runs all).

``--casadi`` adds the measurement behind the choice of numpy: the same RK4 step as a
CasADi SX Function mapped over the 1,000 sets (VM and JIT), against the numpy RK4.

Measured (2 shared cores, default settings): quiet (load ~1, 2026-12-15): batch RK8 x 8
steps/period 4.00 s CPU, mean-speed error 1.1e-7; DOP853 needs rtol 1e-7 (error 5.7e-8),
14,863 evaluations and 0.295 s CPU per trajectory (100 timed); ratio 73.9x CPU. Under load
(~20): 4.75 s against 0.51 s per trajectory, 108x CPU (the scalar loop suffers more).

Run: PYTHONPATH=. python benchmarks/bench_batch.py [--loop N] [--casadi]
"""

from __future__ import annotations

import argparse
import math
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
RTOL_LADDER = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9)


def draw_sets(n: int, seed: int = 0) -> list[SleighParams]:
    rng = np.random.default_rng(seed)
    u = 1.0 + 0.2 * rng.uniform(-1.0, 1.0, size=(n, 4))
    return [SleighParams(m=a, b=b, c=0.5 * c, I=i) for a, b, c, i in u]


def dop853_mean_speed(p: SleighParams, rtol: float) -> tuple[np.ndarray, int]:
    """Eq. (18) per period from one solve_ivp run (with the quadrature of theta)."""
    m, b, c, alpha = p.m, p.b, p.c, p.alpha
    A, Om, Ay, By = TORQUE.A, TORQUE.Omega, SLIP.A_y, SLIP.B_y
    cos, sin = math.cos, math.sin

    def rhs(t, s):
        wt = Om * t
        u_y = Ay * sin(wt) + By * cos(wt)
        du_y = Om * (Ay * cos(wt) - By * sin(wt))
        du_x, domega = velocity_rhs(s[0], s[1], A * cos(wt), u_y, du_y, m, b, c, alpha)
        return [du_x, domega, *pose_rhs(s[0], s[1], s[4], u_y, b, cos=cos, sin=sin), s[4]]

    sol = solve_ivp(
        rhs,
        (0.0, PERIODS * T),
        np.zeros(6),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-3,
        t_eval=T * np.arange(PERIODS + 1),
    )
    X = sol.y
    heading = np.diff(X[5]) / T
    return (np.diff(X[2]) * np.cos(heading) + np.diff(X[3]) * np.sin(heading)) / T, sol.nfev


def error(speeds: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(speeds - ref) / np.abs(ref[:, -1:])))


def timed(fn):
    cpu, wall = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - cpu, time.perf_counter() - wall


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
    ap.add_argument("--loop", type=int, default=100, help="trajectories timed in the loop")
    ap.add_argument("--steps", type=int, default=8, help="RK8 steps per period of the batch")
    ap.add_argument("--casadi", action="store_true", help="also time CasADi map variants")
    args = ap.parse_args()
    sets = draw_sets(N_SETS)
    check = sets[:N_CHECK]
    print(f"{N_SETS} sleighs within +-20% of Fig. 3's, {PERIODS} periods, slip (0.03, 0.03)")
    ref = np.array([dop853_mean_speed(p, 1e-13)[0] for p in check])

    batch, cpu_b, wall_b = timed(
        lambda: simulate_batch(sets, TORQUE, PERIODS, slip=SLIP, steps_per_period=args.steps)
    )
    err_b = error(batch.mean_speed[:N_CHECK], ref)
    print(
        f"batch  RK8 x {args.steps}/period: cpu {cpu_b:.2f} s, wall {wall_b:.2f} s, "
        f"mean-speed error {err_b:.2e}"
    )

    for rtol in RTOL_LADDER:
        err_d = error(np.array([dop853_mean_speed(p, rtol)[0] for p in check]), ref)
        if err_d <= err_b:
            break
    print(f"DOP853 loosest rtol reaching it: {rtol:g} (error {err_d:.2e} on the sample)")

    n_loop = min(args.loop, N_SETS)
    out, cpu_l, wall_l = timed(lambda: [dop853_mean_speed(p, rtol) for p in sets[:n_loop]])
    nfev = np.mean([o[1] for o in out])
    scale = N_SETS / n_loop
    print(
        f"loop   DOP853 rtol {rtol:g}: {n_loop} trajectories cpu {cpu_l:.2f} s, wall "
        f"{wall_l:.2f} s ({nfev:.0f} evaluations each)"
        + (f"; x{scale:g} for {N_SETS}" if scale != 1 else "")
    )
    print(
        f"RATIO (loop / batch, {N_SETS} trajectories): cpu {scale * cpu_l / cpu_b:.1f}x, "
        f"wall {scale * wall_l / wall_b:.1f}x  (accuracy: batch {err_b:.2e}, loop {err_d:.2e})"
    )
    if args.casadi:
        print("CasADi map against numpy, same RK4 step:")
        casadi_comparison(sets)


if __name__ == "__main__":
    main()
