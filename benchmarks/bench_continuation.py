"""Benchmark: a whole branch of a few hundred points, swimopt beside AUTO-07p.

The branch is AUTO's benchmark run ``slip_W1_up`` (tests/data/auto07p): the Fig. 2
sleigh with the Fig. 2c slip at Omega = 1, the symmetric orbit continued in A from 1 up
to 5 (AUTO: NTST = 100, NCOL = 4, DSMAX = 0.02, 241 points). swimopt continues the same
branch with the same largest step (its own branch metric), once on the default mesh
(N = 40 Legendre intervals of degree 4, order 8 at mesh points) and once on AUTO's
(N = 100, d = 4), with special-point detection on; the CasADi functions are built by a
warm-up branch first (a one-off per mesh and process), so the times are of the stepping.

AUTO's wall time is read from the auto-ref data (``tests/data/auto07p/raw/times.txt``,
written by its ``run.sh``): this script does not run AUTO (it needs the Debian package,
gfortran and the system python; see that folder's README), it says which time it used.

Usage: ``python benchmarks/bench_continuation.py [--quick]``
"""

from __future__ import annotations

import argparse
import re
import statistics
import time
from pathlib import Path

import swimopt as so

P = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = so.Slip(A_y=0.03, B_y=0.03)
TIMES = Path(__file__).resolve().parents[1] / "tests/data/auto07p/raw/times.txt"
AUTO_RUN = "slip_W1_up"


def auto_time() -> tuple[float, int] | None:
    """AUTO's recorded ``(wall_s, points)`` of the benchmark run, or None."""
    if not TIMES.exists():
        return None
    for line in TIMES.read_text().splitlines():
        m = re.match(rf"{AUTO_RUN} wall_s=([0-9.eE+-]+) points=(\d+)", line)
        if m:
            return float(m.group(1)), int(m.group(2))
    return None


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
    for N in (40, 100):
        branch(N)  # warm-up: builds the CasADi functions of this mesh
        times, points = [], 0
        for _ in range(1 if quick else 3):
            t = time.perf_counter()
            b = branch(N)
            times.append(time.perf_counter() - t)
            points = len(b)
        out[N] = (statistics.median(times), points)
        print(
            f"swimopt N={N:3d} d=4: {points} points in {out[N][0]:.3f} s "
            f"({1e3 * out[N][0] / points:.2f} ms/point), status: {b.status}"
        )
    ref = auto_time()
    if ref is None:
        print("AUTO-07p: no recorded time (tests/data/auto07p/raw/times.txt is missing)")
    else:
        t, n = ref
        print(
            f"AUTO-07p NTST=100 NCOL=4 (recorded by tests/data/auto07p/run.sh, not run "
            f"here): {n} points in {t:.3f} s ({1e3 * t / n:.2f} ms/point)"
        )
        for N, (ts, pts) in out.items():
            print(f"  swimopt N={N} / AUTO, per point: {(ts / pts) / (t / n):.2f}x")
    return {"swimopt": out, "auto": ref}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
