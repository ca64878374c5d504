"""Benchmark: the 70-second free-swimming maneuver (about 70 forcing periods at 1 Hz).

The default swimmer (36 cm x 14 cm neutrally buoyant Joukowski foil, 64 panels, 32 steps per
period) swims from rest under the integral heading law: heading 0, a 90 degree turn at
t = 50 s, end at t = 70 s (the paper's maneuver, Fig. 13), strongly coupled.

Timed in the same process on the same maneuver (issue 14 item 5):

* BEFORE, ``coupling="legacy"``: the strong coupling as it was before issue 14 (every trial
  pass of the coupling iteration a full flow step, with the free vortices' mutual induction,
  O(K^2) or an FMM, and the body's panels at every vortex; a quadratic predictor and the last
  step's quasi-Newton Jacobian; 5.7 flow solves per step).
* AFTER, ``coupling="strong"`` (the default): the trial passes compute the loads only, the far
  wake at the body through a local expansion built once a step; the iteration starts from a
  quartic predictor, from the second period on from the periodic one (the same phase one
  period earlier plus the extrapolated change over a period, issue 22), and the Jacobian of
  the same forcing phase one period earlier (3.0 flow solves per step; 4.0 with the quartic
  predictor alone, issue 14); the body's panels act on distant vortices through their
  far-field series; the old wake's self-induction is summed in full every 8 steps and held in
  between, the last 256 sheddings exact at every step; the vortex sums in compiled C
  (``swimopt.foil._ckernel``; both couplings use it).
* ``--exact-wake`` adds AFTER with ``far_wake_every=1`` (the full convection sum at every step),
  to separate the held far wake's share of the gain and of the result differences.

Printed: wall and CPU time (``time.process_time``; the machine may be shared) of each, their
ratios, the flow solves per step, and the result differences: mean speed over the last period
(and over the last five), final mean heading. Acceptance (issue 14): AFTER at most 60 s on the
70 s maneuver, speed within 0.1%, heading within 0.1 degree; issue 22: at most 20 s wall (the
measured figures, with their load, are in benchmarks/README.md). Since issue 22 AFTER runs at
its default ``tol`` of 1e-10 (``STRONG_TOL``), BEFORE at 1e-8 as before. Note that the coupling
tolerance itself (``tol=1e-8``) moves these results: on the 20 s maneuver the legacy coupling
at 1e-8 and 1e-10 differs by 1e-4 in speed and 0.03 degree in heading (measured), which is the
scale of any AFTER/BEFORE difference there. Over 70 s the wake amplifies such differences to
about the issue's tolerances: against one legacy run, five strong runs that differ only in
round-off or in the held far wake's settings (``far_wake_every`` 1, 4, 8; 256 or 512 exact
sheddings) gave last-period mean speeds -0.14% to +0.03% and final headings -0.04 to +0.11
degree apart, the five-period mean speeds -0.09% to +0.00% (measured), so a single run's
difference is a sample of that scatter, not a bias of the method.

* ``one_pass_replay``: the same steps with one flow solve each, replaying the body kinematics
  of the coupled run (the cost of a prescribed-motion run of the same trajectory and wake). The
  ratio is the price of the strong coupling (``--replay``; off by default).

Also the peak resident memory (``ru_maxrss``).
Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_foil_swimming.py [--t-final 70] [--t-turn 50]``
(``--t-final 20 --t-turn 10`` for a quicker before/after comparison).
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
            kin = BodyKinematics(
                t=float(run.t[k]),
                x=float(run.x[k]),
                y=float(run.y[k]),
                theta=float(run.theta[k]),
                u=float(run.u_x[k]),
                v=float(run.v[k]),
                omega=float(run.omega[k]),
            )
            flow = replace(flow, wake_panel=flow.wake_panel if flow.wake_panel != 0 else wp)
            try:
                flow, _ = solver.advance(flow, kin, dt)
            except Exception:  # a replayed vortex entering the body: keep timing the rest
                flow = replace(flow, wake_velocity=np.zeros_like(flow.wake_velocity))
    return time.perf_counter() - wall


def timed_run(sw, args, coupling: str, **options):
    """One maneuver: ``(run, wall s, CPU s)``; ``options`` go to :func:`simulate_free`."""
    ctrl = IntegralHeading(
        CosineTorque(A=args.A, Omega=2 * math.pi),
        K_I=0.25,
        samples_per_period=16,
        schedule=HeadingSchedule.from_degrees([(0.0, 0.0), (args.t_turn, 90.0)]),
    )
    wall = time.perf_counter()
    cpu = time.process_time()
    run = simulate_free(
        sw,
        ctrl,
        args.t_final,
        steps_per_period=32,
        coupling=coupling,
        progress=args.progress,
        **options,
    )
    return run, time.perf_counter() - wall, time.process_time() - cpu


VARIANTS = {
    "legacy": ("legacy", {}),
    "strong": ("strong", {}),
    "strong-exact-wake": ("strong", {"far_wake_every": 1}),
}


def _summary(run) -> tuple[float, float, float]:
    """Mean speed of the last period and of the last five (m/s), final mean heading (deg)."""
    pa = run.period_averages()
    return (
        float(pa.mean_speed[-1]),
        float(np.mean(pa.mean_speed[-5:])),
        math.degrees(float(pa.mean_heading[-1])),
    )


def _row(tag: str, run, wall: float, cpu: float) -> dict:
    v, v5, h = _summary(run)
    st = run.stats
    return {
        "variant": tag,
        "wall_s": wall,
        "cpu_s": cpu,
        "mean_speed_m_s": v,
        "mean_speed_5_periods_m_s": v5,
        "heading_deg": h,
        "solves_per_step": st["solver_calls"] / (run.t.size - 1),
        "jacobians": st["jacobian_evaluations"],
        "full_wake_sums": st.get("full_wake_sums"),
        "steps": run.t.size - 1,
        "final_vortices": int(run.n_vortices[-1]),
    }


def _report(rows: list[dict], args) -> None:
    before = rows[0]
    r0 = rows[-1]
    print(
        f"free swimmer, {r0['steps']} steps, {args.panels} panels, {r0['final_vortices']} "
        f"vortices at the end, turn at {args.t_turn:g} s"
    )
    for r in rows:
        print(
            f"  {r['variant']:>18}: {r['wall_s']:8.1f} s wall, {r['cpu_s']:8.1f} s CPU  "
            f"({r['solves_per_step']:.2f} flow solves per step, {r['jacobians']} Jacobians, "
            f"full wake sums {r['full_wake_sums']})"
        )
    for r in rows[1:]:
        dv = 100 * (r["mean_speed_m_s"] / before["mean_speed_m_s"] - 1)
        dv5 = 100 * (r["mean_speed_5_periods_m_s"] / before["mean_speed_5_periods_m_s"] - 1)
        dh = r["heading_deg"] - before["heading_deg"]
        r.update(
            ratio_wall=before["wall_s"] / r["wall_s"],
            ratio_cpu=before["cpu_s"] / r["cpu_s"],
            speed_difference_percent=dv,
            speed_5_difference_percent=dv5,
            heading_difference_deg=dh,
        )
        print(
            f"  {r['variant']} vs {before['variant']}: {r['ratio_wall']:6.2f}x wall, "
            f"{r['ratio_cpu']:6.2f}x CPU; mean speed {r['mean_speed_m_s']:.7f} vs "
            f"{before['mean_speed_m_s']:.7f} m/s ({dv:+.2e} %, limit 0.1 %; last five "
            f"periods {dv5:+.2e} %), heading {r['heading_deg']:.5f} vs "
            f"{before['heading_deg']:.5f} deg ({dh:+.2e} deg, limit 0.1 deg)"
        )
    print(
        f"  AFTER within 60 s (issue 14): {r0['wall_s'] <= 60.0} (wall), {r0['cpu_s'] <= 60.0} "
        f"(CPU); within 20 s (issue 22): {r0['wall_s'] <= 20.0} (wall), {r0['cpu_s'] <= 20.0} "
        "(CPU)"
    )


def main() -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=70.0)
    ap.add_argument("--t-turn", type=float, default=50.0)
    ap.add_argument("--panels", type=int, default=64)
    ap.add_argument("--A", type=float, default=8.0)
    ap.add_argument("--replay", action="store_true", help="also time the one-pass replay")
    ap.add_argument(
        "--exact-wake",
        action="store_true",
        help="also time AFTER with the full convection sum at every step",
    )
    ap.add_argument("--progress", action="store_true")
    ap.add_argument(
        "--only", choices=sorted(VARIANTS), help="time one variant only (and write --json)"
    )
    ap.add_argument("--json", help="write the timings and summaries here")
    args = ap.parse_args()
    sw = default_swimmer(n_panels=args.panels)
    names = [args.only] if args.only else ["legacy"]
    if not args.only:
        names += ["strong-exact-wake"] if args.exact_wake else []
        names += ["strong"]
    rows, runs = [], {}
    for name in names:
        coupling, options = VARIANTS[name]
        run, wall, cpu = timed_run(sw, args, coupling, **options)
        runs[name] = run
        rows.append(_row(name, run, wall, cpu))
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if args.only:
        print(json.dumps(rows[0]))
    else:
        _report(rows, args)
    out = {
        "t_final_s": args.t_final,
        "t_turn_s": args.t_turn,
        "panels": args.panels,
        "rows": rows,
        "peak_rss_MiB": peak_mib,
    }
    if args.replay:
        run = runs[names[-1]]
        base = one_pass_replay(sw, run)
        out["baseline_one_pass_replay_s"] = base
        print(
            f"  one-pass replay:     {base:8.1f} s   "
            f"(coupled/replay {rows[-1]['wall_s'] / base:.2f})"
        )
    print(f"  peak memory (RSS):   {peak_mib:8.0f} MiB   (limit 2048)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2, default=float))
    return out


if __name__ == "__main__":
    main()
