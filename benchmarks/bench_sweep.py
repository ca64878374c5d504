"""Benchmark: the quick foil sweep (3 x 3 foil identifications) on a LocalCluster of 2 worker
processes against the same sweep on 1 worker process.

Baseline: the 1-worker LocalCluster, the same tasks, the same store, in the same process (what
a user has without a second worker). Each cluster is started and warmed (swimopt imported on
every worker) before the clock starts; each sweep writes a fresh store. Acceptance (issue 13):
2 workers in at most 0.6 of the 1-worker time on a 2-core machine. Nine equal points on two
workers take at least 5 of 9 point-times (0.56), so the acceptance leaves ~7% for overheads
and an unquiet machine. Run: ``python benchmarks/bench_sweep.py``
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

from swimopt.app.sweeps import load_sweep, run_sweep

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "foil_sweep.toml"


def _warm() -> int:
    import swimopt.app.runners.foil_identify
    import swimopt.pipeline  # noqa: F401

    return os.getpid()


def timed_sweep(spec, n_workers: int) -> float:
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:  # fmt: skip
        client.run(_warm)
        with tempfile.TemporaryDirectory() as d:
            start = time.perf_counter()
            result = run_sweep(spec, Path(d) / "store", client=client, progress=False)
            wall = time.perf_counter() - start
        assert result.stats["n_ok"] == spec.n_points, result.stats
    return wall


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n")[0]).parse_args()
    spec = load_sweep(PROBLEM, quick=True)
    print(f"quick foil sweep, {spec.n_points} points ({' x '.join(map(str, spec.shape))})")
    t2 = timed_sweep(spec, 2)
    print(f"  2 workers: {t2:8.1f} s", flush=True)
    t1 = timed_sweep(spec, 1)
    print(f"  1 worker : {t1:8.1f} s (baseline)")
    print(f"  ratio 2/1: {t2 / t1:8.3f} (acceptance <= 0.6; ideal for 9 equal points 5/9 = 0.556)")
    print(f"  load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
