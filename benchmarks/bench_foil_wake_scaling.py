"""Benchmark: cost of a panel-method step against the wake size, 1e2 to 1e4 vortices.

For each wake size M, a step of the 100-panel foil with a synthetic wake of M vortices (a
wavy vortex street behind the TE) is timed with the default summation (``"auto"``: direct
below ``FMM_THRESHOLD`` vortices, pyfmmlib's FMM above) and with the named baseline, direct
O(M^2) summation in the same process, interleaved (three repeats, each timing both; the
best of each). Prints ms per step, the ratio direct/auto, and the
log-log slope of the auto cost (1 = linear). Then a run that reaches 1e4 vortices (by default:
200 steps continuing a 9,800-vortex wake; ``--full`` simulates all 1e4 steps from rest) is
measured for its peak memory (tracemalloc, and the process's maximum resident set size).

Run: ``python benchmarks/bench_foil_wake_scaling.py [--sizes 100 300 ...] [--full]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402

import numpy as np  # noqa: E402

from swimopt.foil import BodyKinematics, PanelSolver, Plunge, naca4, simulate_prescribed  # noqa: E402
from swimopt.foil.solver import FlowState  # noqa: E402


def synthetic_state(solver: PanelSolver, m: int, dt: float) -> FlowState:
    """A state at t = m dt with m vortices of a plunging foil's street, spacing U dt."""
    rng = np.random.default_rng(0)
    x = 1.0 + 0.5 * dt + dt * np.arange(m)  # body frame; body at x = -U t in the inertial frame
    t = m * dt
    y = 0.05 * np.sin(2 * np.pi * 0.5 * (t - (x - 1.0))) + 1e-3 * rng.standard_normal(m)
    gam = 0.01 * np.cos(2 * np.pi * 0.5 * (t - (x - 1.0))) * dt
    gam -= gam.mean()  # Kelvin: the bound circulation is zero here
    zin = (x - t) + 1j * y
    n = solver.n_panels
    kin = BodyKinematics(t=t, x=-t, u=-1.0)
    return FlowState(
        t=t,
        step=m,
        wake_z=zin,
        wake_gamma=gam,
        wake_velocity=np.zeros(m, complex),
        gamma=0.0,
        sigma=np.zeros(n),
        phi=np.zeros(n),
        kutta_jump=0.0,
        wake_panel=complex(dt, 0.0),
        kinematics=kin,
    )


def time_steps(solvers: dict, state, dt, numbers: dict, repeats: int = 3) -> dict:
    """The best over ``repeats`` of each solver's mean step time [s] on ``state``,
    interleaved (each repeat times every solver once, ``numbers[name]`` steps)."""
    kin = BodyKinematics(t=state.t + dt, x=-(state.t + dt), u=-1.0)
    best = dict.fromkeys(solvers, math.inf)
    for _ in range(repeats):
        for name, solver in solvers.items():
            t0 = time.perf_counter()
            for _ in range(numbers[name]):
                solver.advance(state, kin, dt)
            best[name] = min(best[name], (time.perf_counter() - t0) / numbers[name])
    return best


def main(sizes=(100, 300, 1000, 3000, 10000), full: bool = False) -> dict:
    foil = naca4("0012", n_panels=100)
    dt = 0.01
    auto = PanelSolver(foil, wake_method="auto")
    direct = PanelSolver(foil, wake_method="direct")
    rows = []
    print("wake size   auto ms/step   direct ms/step   direct/auto")
    for m in sizes:
        st = synthetic_state(auto, m, dt)
        number = max(1, int(2000 / m))
        t = time_steps(
            {"auto": auto, "direct": direct},
            st,
            dt,
            {"auto": number, "direct": max(1, number // 4)},
        )
        ta, td = t["auto"], t["direct"]
        rows.append((m, ta, td))
        print(f"{m:9d}   {1e3 * ta:12.2f}   {1e3 * td:14.2f}   {td / ta:11.1f}")
    ms = np.array([r[0] for r in rows], float)
    ta = np.array([r[1] for r in rows])
    big = ms >= 1000
    slope = (
        float(np.polyfit(np.log(ms[big]), np.log(ta[big]), 1)[0]) if big.sum() >= 2 else math.nan
    )
    print(f"log-log slope of the auto cost for M >= 1000: {slope:.2f} (1 = linear)")

    # peak memory of a run that reaches 1e4 vortices
    tracemalloc.start()
    t0 = time.perf_counter()
    if full:
        run = simulate_prescribed(foil, Plunge(amplitude=0.05, frequency=0.5), 100.0, dt)
        n_final = run.wake_z.size
    else:
        solver = PanelSolver(foil)
        state = synthetic_state(solver, 9800, dt)
        for _ in range(200):
            t = state.t + dt
            state, _ = solver.advance(state, BodyKinematics(t=t, x=-t, u=-1.0), dt)
        n_final = state.n_vortices
    wall = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB -> MiB on Linux
    print(
        f"run reaching {n_final} vortices ({'full' if full else '200-step continuation'}): "
        f"{wall:.1f} s, tracemalloc peak {peak / 2**20:.1f} MiB, max RSS {rss:.0f} MiB (< 1024)"
    )
    return {
        "sizes": ms.tolist(),
        "auto_ms": (1e3 * ta).tolist(),
        "direct_ms": [1e3 * r[2] for r in rows],
        "slope": slope,
        "peak_MiB": peak / 2**20,
        "max_rss_MiB": rss,
        "final_vortices": n_final,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 300, 1000, 3000, 10000])
    parser.add_argument("--full", action="store_true", help="simulate all 1e4 steps from rest")
    args = parser.parse_args()
    main(tuple(args.sizes), args.full)
