"""Benchmark: the 70-second free-swimming maneuver (about 70 forcing periods at 1 Hz).

The default swimmer (36 cm x 14 cm neutrally buoyant Joukowski foil, 64 panels, 32 steps per
period) swims from rest under the integral heading law: heading 0, a 90 degree turn at
t = 50 s, end at t = 70 s (the paper's maneuver, Fig. 13), strongly coupled.

Baseline (named, run in the same process): ``one_pass_replay``, the same 2240 steps with one
flow solve each, replaying the body kinematics and wake panels of the coupled run (the cost of
a prescribed-motion run of the same trajectory and wake). The ratio is the price of the strong
coupling (flow solves per step plus the occasional finite-difference Jacobian).

Prints the wall (and CPU) time of both, their ratio, the mean flow solves per step and the
peak resident memory (``ru_maxrss``) of the process. Acceptance: under 10 minutes, below 2 GiB.
Run: ``python benchmarks/bench_foil_swimming.py [--t-final 70] [--panels 64]``.
"""

from __future__ import annotations

import argparse
import math
import resource
import time
from dataclasses import replace

import numpy as np

from swimopt.controllers import HeadingSchedule, IntegralHeading
from swimopt.foil._blas import single_threaded_blas
from swimopt.foil.free_swimming import default_swimmer, simulate_free
from swimopt.foil.motion import BodyKinematics
from swimopt.torque import CosineTorque


def one_pass_replay(swimmer, run) -> float:
    """Wall time of one flow solve per step along the coupled run's kinematics."""
    solver = swimmer.solver()
    flow = solver.initial_state(BodyKinematics(t=0.0))
    dt = run.t[1] - run.t[0]
    wall = time.perf_counter()
    with single_threaded_blas():
        wp = swimmer.body.te_bisector * 1e-4
        for k in range(1, run.t.size):
            kin = BodyKinematics(t=float(run.t[k]), x=float(run.x[k]), y=float(run.y[k]),
                                 theta=float(run.theta[k]), u=float(run.u_x[k]),
                                 v=float(run.v[k]), omega=float(run.omega[k]))  # fmt: skip
            flow = replace(flow, wake_panel=flow.wake_panel if flow.wake_panel != 0 else wp)
            try:
                flow, _ = solver.advance(flow, kin, dt)
            except Exception:  # a replayed vortex entering the body: keep timing the rest
                flow = replace(flow, wake_velocity=np.zeros_like(flow.wake_velocity))
    return time.perf_counter() - wall


def main() -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=70.0)
    ap.add_argument("--t-turn", type=float, default=50.0)
    ap.add_argument("--panels", type=int, default=64)
    ap.add_argument("--A", type=float, default=8.0)
    args = ap.parse_args()
    sw = default_swimmer(n_panels=args.panels)
    Om = 2 * math.pi
    ctrl = IntegralHeading(
        CosineTorque(A=args.A, Omega=Om),
        K_I=0.25,
        samples_per_period=16,
        schedule=HeadingSchedule.from_degrees([(0.0, 0.0), (args.t_turn, 90.0)]),
    )
    wall = time.perf_counter()
    cpu = time.process_time()
    run = simulate_free(sw, ctrl, args.t_final, steps_per_period=32, progress=True)
    wall = time.perf_counter() - wall
    cpu = time.process_time() - cpu
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    base = one_pass_replay(sw, run)
    pa = run.period_averages()
    out = {
        "t_final_s": args.t_final, "steps": run.t.size - 1, "panels": args.panels,
        "final_vortices": int(run.n_vortices[-1]), "wall_time_s": wall, "cpu_time_s": cpu,
        "baseline_one_pass_replay_s": base, "ratio_coupled_over_one_pass": wall / base,
        "flow_solves_per_step": run.stats["solver_calls"] / (run.t.size - 1),
        "jacobian_evaluations": run.stats["jacobian_evaluations"],
        "peak_rss_MiB": peak_mib,
        "final_mean_heading_deg": math.degrees(float(pa["mean_heading"][-1])),
    }  # fmt: skip
    print(
        f"free swimmer, {out['steps']} steps, {args.panels} panels, "
        f"{out['final_vortices']} vortices at the end"
    )
    print(
        f"  coupled run:         {wall:8.1f} s wall, {cpu:.1f} s CPU  "
        f"({out['flow_solves_per_step']:.2f} flow solves per step, "
        f"{out['jacobian_evaluations']} Jacobians)"
    )
    print(f"  baseline one-pass:   {base:8.1f} s")
    print(f"  ratio:               {wall / base:8.2f}")
    print(f"  peak memory (RSS):   {peak_mib:8.0f} MiB   (limit 2048)")
    print(f"  within 10 minutes:   {wall < 600}")
    return out


if __name__ == "__main__":
    main()
