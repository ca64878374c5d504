"""Benchmark: a whole branch of a few hundred points, swimopt beside AUTO-07p.

The branch is AUTO's benchmark run ``slip_W1_up`` (tests/data/auto07p): the Fig. 2
sleigh with the Fig. 2c slip at Omega = 1, the symmetric orbit continued in A from 1 up
to 5 (AUTO: NTST = 100, NCOL = 4, DSMAX = 0.02, 242 points). swimopt continues the same
branch with the same largest step (its own branch metric), once on the default mesh
(N = 40 Legendre intervals of degree 4, order 8 at mesh points) and once on AUTO's
(N = 100, d = 4), with special-point detection on; the CasADi functions are built by a
warm-up branch first (a one-off per mesh and process), so the times are of the stepping.

AUTO's times are read from the auto-ref data (``tests/data/auto07p/bench_result.json``,
written by its ``bench.py``: 5 repeats on this machine, wall and user CPU): this script
does not run AUTO (it needs the Debian package, gfortran and the system python; see that
folder's README), it says which time it used. Both sides are printed as the minimum over
repeats (the machine is shared: the median moves with its load) and as CPU time.

Measured here (2 shared cores, load average 6.9; 5 repeats), against AUTO's record of
the auto-ref commit d2cf339 (EPSL = EPSU = 1e-10): swimopt N = 40: 243 points, wall
1.410 s min (1.503 median), CPU 0.488 s; N = 100: wall 2.024 s (2.424), CPU 0.812 s;
AUTO-07p: 242 points, wall 1.225 s (1.595), user CPU 0.428 s. Per point, swimopt / AUTO:
1.15x wall, 1.14x CPU on swimopt's default mesh; 1.65x wall, 1.89x CPU on AUTO's. (Against
AUTO's earlier EPSL = 1e-8 record, 0.711 s wall and 0.301 s CPU: 1.25x / 1.47x on the
default mesh, 2.32x / 2.71x on AUTO's.)

Usage: ``python benchmarks/bench_continuation.py [--quick]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import swimopt as so

P = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = so.Slip(A_y=0.03, B_y=0.03)
BENCH = Path(__file__).resolve().parents[1] / "tests/data/auto07p/bench_result.json"
AUTO_RUN = "slip_W1_up"


def auto_time() -> dict | None:
    """AUTO's recorded timing of the benchmark run (its ``bench.py``: 5 repeats, wall and
    user CPU seconds, min and median), or None."""
    if not BENCH.exists():
        return None
    return json.loads(BENCH.read_text()).get(AUTO_RUN)


def branch(intervals: int):
    settings = so.ContinuationSettings(step=0.01, max_step=0.02, max_points=2000)
    return so.continuation(
        P,
        so.CosineTorque(A=1.0, Omega=1.0),
        "A",
        (1.0, 5.0),
        slip=SLIP,
        settings=settings,
        intervals=intervals,
    )


def main(quick: bool = False) -> dict:
    out = {}
    repeats = 3 if quick else 5
    for N in (40, 100):
        branch(N)  # warm-up: builds the CasADi functions of this mesh
        wall, cpu, points = [], [], 0
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            b = branch(N)
            wall.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
            points = len(b)
        out[N] = {
            "points": points,
            "wall_min_s": min(wall),
            "wall_median_s": statistics.median(wall),
            "cpu_min_s": min(cpu),
        }
        print(
            f"swimopt N={N:3d} d=4: {points} points, wall {min(wall):.3f} s min "
            f"({statistics.median(wall):.3f} median), CPU {min(cpu):.3f} s min; "
            f"status: {b.status}"
        )
    ref = auto_time()
    if ref is None:
        print("AUTO-07p: no recorded time (tests/data/auto07p/bench_result.json is missing)")
    else:
        print(
            f"AUTO-07p NTST=100 NCOL=4 (recorded by tests/data/auto07p/bench.py, not run "
            f"here): {ref['points']} points, wall {ref['wall_min_s']:.3f} s min "
            f"({ref['wall_median_s']:.3f} median), user CPU {ref['user_min_s']:.3f} s min"
        )
        for N, r in out.items():
            per = (r["wall_min_s"] / r["points"]) / (ref["wall_min_s"] / ref["points"])
            cpu = (r["cpu_min_s"] / r["points"]) / (ref["user_min_s"] / ref["points"])
            print(f"  swimopt N={N} / AUTO per point: wall {per:.2f}x, CPU {cpu:.2f}x")
    print(f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return {"swimopt": out, "auto": ref}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
