"""Benchmark: the quick foil sweep (3 x 3 foil identifications) on a LocalCluster of 2 worker
processes against the same sweep on 1 worker process.

Baseline: the 1-worker LocalCluster, the same tasks, the same store, in the same process (what
a user has without a second worker). Timed the same way in both runs: the cluster is started
(:func:`swimopt.app.sweeps.local_cluster`) and its workers warmed
(:func:`swimopt.app.sweeps.warm_workers`: the imports a point needs) BEFORE the clock starts;
the clock covers :func:`~swimopt.app.sweeps.run_sweep` on a fresh store: submitting, computing,
committing every point and the final merge. Both excluded costs are printed.

Acceptance (issue 13): 2 workers in at most 0.6 of the 1-worker time on a 2-core machine. Nine
points on two workers take at least the longest-processing-time schedule of the measured point
times (about 5/9 = 0.556 of their sum for equal points); the benchmark prints that bound and
where the rest goes: the delay until the first point starts, the idle time of each worker
between points, the tail after the last point (commits and the merge), and how much longer a
point takes when two run at once (the sum of the point times of the 2-worker run over that of
the 1-worker run: shared caches, memory bandwidth, other load). The CPU time of each point is
printed too: on a loaded machine it stays near the quiet machine's point time while the wall
times do not.

The runs alternate (2, 1, 1, 2, 2, 1, ...) so that a drift of the machine's speed falls on both
sides alike. Printed: every pair's ratio, the ratio of the best times (the ``timeit``
convention: the best of repeats is the least disturbed measurement of a deterministic job) and
the ratio of the median times. On this shared virtual machine the CPU time of the same nine
points varies from run to run by up to 1.7x (measured 22.5-38.2 s): the machine's own speed
drifts, so single pairs scatter and only repeats say something. Run:
``python benchmarks/bench_sweep.py [--repeats N]``
"""

from __future__ import annotations

import argparse
import heapq
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from swimopt.app.sweeps import load_sweep, local_cluster, run_sweep, warm_workers

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "foil_sweep.toml"


def lpt_makespan(times, n_workers: int) -> float:
    """The makespan of the longest-processing-time-first schedule of ``times``."""
    loads = [0.0] * n_workers
    for t in sorted(times, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + t)
    return max(loads)


def timed_sweep(spec, n_workers: int) -> dict:
    """One sweep on a fresh, warmed LocalCluster: its wall time and overhead breakdown."""
    t0 = time.perf_counter()
    with local_cluster(n_workers) as client:
        t_cluster = time.perf_counter() - t0
        t0 = time.perf_counter()
        warm = warm_workers(client, spec)
        t_warm = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as d:
            clock0 = time.time()
            start = time.perf_counter()
            result = run_sweep(spec, Path(d) / "store", client=client, progress=False)
            wall = time.perf_counter() - start
        assert result.stats["n_ok"] == spec.n_points, result.stats
    ds = result.dataset
    began = ds["started"].values.ravel() - clock0
    compute = ds["wall_time_s"].values.ravel()
    cpu = ds["cpu_time_s"].values.ravel()
    ended = began + compute
    workers = ds["worker"].values.ravel()
    idle = {}
    for w in sorted(set(workers)):
        mine = workers == w
        # from the clock's start to the last point's end, minus computing
        idle[w] = float(ended[mine].max() - compute[mine].sum())
    return {
        "wall": wall,
        "cluster_start": t_cluster,
        "warm": t_warm,
        "warm_per_worker": sorted(warm.values()),
        "compute": compute,
        "cpu": cpu,
        "first_start": float(began.min()),
        "idle": idle,
        "last_end": float(ended.max()),
        "tail": wall - float(ended.max()),
        "lpt": lpt_makespan(compute, n_workers),
    }


def report(label: str, r: dict) -> None:
    c = r["compute"]
    print(f"  {label}: {r['wall']:7.1f} s  (excluded: cluster start {r['cluster_start']:.1f} s,"
          f" warm-up {r['warm']:.1f} s)")  # fmt: skip
    print(f"    point compute: sum {c.sum():.1f} s, min {c.min():.2f}, median {np.median(c):.2f},"
          f" max {c.max():.2f} s; per point {np.array2string(c, precision=2)}")  # fmt: skip
    print(f"    point CPU time: sum {r['cpu'].sum():.1f} s; per point "
          f"{np.array2string(r['cpu'], precision=2)}")  # fmt: skip
    idle = ", ".join(f"{v:.2f}" for v in r["idle"].values())
    print(f"    first point starts at {r['first_start']:.2f} s; worker idle (s) {idle}; last "
          f"point ends at {r['last_end']:.1f} s; tail (commits, merge) {r['tail']:.2f} s; LPT "
          f"bound of these point times {r['lpt']:.1f} s")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=1, help="pairs of runs")
    args = ap.parse_args()
    spec = load_sweep(PROBLEM, quick=True)
    print(f"quick foil sweep, {spec.n_points} points ({' x '.join(map(str, spec.shape))})")
    walls: dict[int, list[float]] = {1: [], 2: []}
    for k in range(args.repeats):
        pair = {}
        for n_workers in (2, 1) if k % 2 == 0 else (1, 2):
            pair[n_workers] = r = timed_sweep(spec, n_workers)
            report("2 workers" if n_workers == 2 else "1 worker (baseline)", r)
            walls[n_workers].append(r["wall"])
        bound = lpt_makespan(pair[1]["compute"], 2) / pair[1]["wall"]
        slowdown = pair[2]["compute"].sum() / pair[1]["compute"].sum()
        print(f"  ratio 2/1: {pair[2]['wall'] / pair[1]['wall']:.3f} (acceptance <= 0.6; the LPT "
              f"bound of the 1-worker point times on 2 workers: {bound:.3f}; a point is "
              f"{slowdown:.3f} x as long when two run at once)", flush=True)  # fmt: skip
    best = {n: min(w) for n, w in walls.items()}
    median = {n: float(np.median(w)) for n, w in walls.items()}
    print(f"  2 workers: best {best[2]:.1f} s, median {median[2]:.1f} s; 1 worker: best "
          f"{best[1]:.1f} s, median {median[1]:.1f} s ({args.repeats} runs each)")  # fmt: skip
    print(f"  RATIO (best 2 / best 1): {best[2] / best[1]:.3f}; ratio of medians: "
          f"{median[2] / median[1]:.3f} (acceptance <= 0.6)")  # fmt: skip
    print(f"  load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
