"""Benchmark: the 70-second free-swimming maneuver (about 70 forcing periods at 1 Hz).

The default swimmer (36 cm x 14 cm neutrally buoyant Joukowski foil, 64 panels, 32 steps per
period) swims from rest under the integral heading law: heading 0, a 90 degree turn at
t = 50 s, end at t = 70 s (the paper's maneuver, Fig. 13), strongly coupled.

Two baselines, run in the same process on the same maneuver:

* ``coupling="legacy"`` (BEFORE): the strong coupling as it was before issue 14, every trial pass
  of the coupling iteration a full flow step (the free vortices' mutual induction, O(K^2) or an
  FMM, and the body's panels at every vortex, recomputed in each of the ~6 passes a step).
  ``coupling="strong"`` (AFTER, the default) computes those convection velocities once, for
  the accepted pass, and sums the far wake at the body through a local expansion built once a
  step. Printed: wall and CPU time (``time.process_time``) of both, their ratios, and the result
  differences (mean speed over the last period, final mean heading). Acceptance (issue 14):
  AFTER at most 60 s on the 70 s maneuver, speed within 0.1%, heading within 0.1 degree.
* ``one_pass_replay``: the same steps with one flow solve each, replaying the body kinematics
  of the coupled run (the cost of a prescribed-motion run of the same trajectory and wake). The
  ratio is the price of the strong coupling (``--replay``; off by default).

Also the mean flow solves per step and the peak resident memory (``ru_maxrss``).
Run: ``python benchmarks/bench_foil_swimming.py [--t-final 70] [--t-turn 50] [--panels 64]``.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from swimopt.controllers import HeadingSchedule, IntegralHeading
from swimopt.foil._blas import single_threaded_blas
from swimopt.foil.free_swimming import COUPLINGS, default_swimmer, simulate_free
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


def timed_run(sw, args, coupling: str):
    """One maneuver: ``(run, wall s, CPU s)``."""
    ctrl = IntegralHeading(
        CosineTorque(A=args.A, Omega=2 * math.pi),
        K_I=0.25,
        samples_per_period=16,
        schedule=HeadingSchedule.from_degrees([(0.0, 0.0), (args.t_turn, 90.0)]),
    )
    wall = time.perf_counter()
    cpu = time.process_time()
    run = simulate_free(sw, ctrl, args.t_final, steps_per_period=32, coupling=coupling,
                        progress=args.progress)  # fmt: skip
    return run, time.perf_counter() - wall, time.process_time() - cpu


def _summary(run) -> tuple[float, float]:
    pa = run.period_averages()
    return float(pa["mean_speed"][-1]), math.degrees(float(pa["mean_heading"][-1]))


def main() -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=70.0)
    ap.add_argument("--t-turn", type=float, default=50.0)
    ap.add_argument("--panels", type=int, default=64)
    ap.add_argument("--A", type=float, default=8.0)
    ap.add_argument("--replay", action="store_true", help="also time the one-pass replay")
    ap.add_argument("--progress", action="store_true")
    ap.add_argument("--only", choices=COUPLINGS, help="time one coupling only (and write --json)")
    ap.add_argument("--json", help="with --only: write the run's timing and summary here")
    args = ap.parse_args()
    sw = default_swimmer(n_panels=args.panels)
    if args.only:  # for a busy machine: the two halves in parallel processes
        run, wall, cpu = timed_run(sw, args, args.only)
        v, h = _summary(run)
        res = {
            "coupling": args.only,
            "wall_s": wall,
            "cpu_s": cpu,
            "mean_speed_m_s": v,
            "heading_deg": h,
            "solves_per_step": run.stats["solver_calls"] / (run.t.size - 1),
        }
        print(json.dumps(res))
        if args.json:
            Path(args.json).write_text(json.dumps(res))
        return res
    before, wall_b, cpu_b = timed_run(sw, args, "legacy")
    run, wall, cpu = timed_run(sw, args, "strong")
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    (v_b, h_b), (v_a, h_a) = _summary(before), _summary(run)
    out = {
        "t_final_s": args.t_final, "t_turn_s": args.t_turn, "steps": run.t.size - 1,
        "panels": args.panels, "final_vortices": int(run.n_vortices[-1]),
        "before_wall_s": wall_b, "before_cpu_s": cpu_b, "after_wall_s": wall, "after_cpu_s": cpu,
        "ratio_wall": wall_b / wall, "ratio_cpu": cpu_b / cpu,
        "before_solves_per_step": before.stats["solver_calls"] / (before.t.size - 1),
        "after_solves_per_step": run.stats["solver_calls"] / (run.t.size - 1),
        "mean_speed_before_m_s": v_b, "mean_speed_after_m_s": v_a,
        "speed_difference_percent": 100 * (v_a - v_b) / v_b,
        "heading_before_deg": h_b, "heading_after_deg": h_a, "heading_difference_deg": h_a - h_b,
        "peak_rss_MiB": peak_mib,
    }  # fmt: skip
    print(f"free swimmer, {out['steps']} steps, {args.panels} panels, "
          f"{out['final_vortices']} vortices at the end, turn at {args.t_turn:g} s")  # fmt: skip
    rows = (("BEFORE legacy", wall_b, cpu_b, before), ("AFTER strong ", wall, cpu, run))
    for tag, w, c, r in rows:
        print(f"  {tag}: {w:8.1f} s wall, {c:8.1f} s CPU  "
              f"({r.stats['solver_calls'] / (r.t.size - 1):.2f} flow solves per step, "
              f"{r.stats['jacobian_evaluations']} Jacobians)")  # fmt: skip
    print(f"  ratio before/after:  {wall_b / wall:6.2f} wall, {cpu_b / cpu:6.2f} CPU")
    print(f"  mean speed (last period): {v_b:.7f} -> {v_a:.7f} m/s "
          f"({out['speed_difference_percent']:+.2e} %, limit 0.1 %)")  # fmt: skip
    print(f"  final mean heading:       {h_b:.6f} -> {h_a:.6f} deg "
          f"({h_a - h_b:+.2e} deg, limit 0.1 deg)")  # fmt: skip
    print(f"  AFTER within 60 s:   {wall <= 60.0} (wall), {cpu <= 60.0} (CPU)")
    if args.replay:
        base = one_pass_replay(sw, run)
        out["baseline_one_pass_replay_s"] = base
        print(f"  one-pass replay:     {base:8.1f} s   (coupled/replay {wall / base:.2f})")
    print(f"  peak memory (RSS):   {peak_mib:8.0f} MiB   (limit 2048)")
    return out


if __name__ == "__main__":
    main()
