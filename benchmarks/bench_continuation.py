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

Measured 2026-12-24 with ``--auto`` (load 0.4-0.5, two runs): swimopt N = 40 wall 0.506 and
0.517 s min, N = 100 0.852 and 0.919 s, AUTO 0.403 and 0.408 s (242 points): swimopt / AUTO
per point 1.25x and 1.26x on the default mesh, 2.11x and 2.24x on AUTO's.

Earlier (2 shared cores, load average 6.9; 5 repeats), against AUTO's record of
the auto-ref commit d2cf339 (EPSL = EPSU = 1e-10): swimopt N = 40: 243 points, wall
1.410 s min (1.503 median), CPU 0.488 s; N = 100: wall 2.024 s (2.424), CPU 0.812 s;
AUTO-07p: 242 points, wall 1.225 s (1.595), user CPU 0.428 s. Per point, swimopt / AUTO:
1.15x wall, 1.14x CPU on swimopt's default mesh; 1.65x wall, 1.89x CPU on AUTO's. (Against
AUTO's earlier EPSL = 1e-8 record, 0.711 s wall and 0.301 s CPU: 1.25x / 1.47x on the
default mesh, 2.32x / 2.71x on AUTO's.)

With ``--auto`` (the Debian packages ``auto-07p`` and ``gfortran``) AUTO runs here too,
built in a scratch folder as ``run.sh`` builds it and timed by ``bench.py``'s ``once``,
interleaved with swimopt's branches (each round: N = 40, N = 100, AUTO).

Usage: ``python benchmarks/bench_continuation.py [--quick] [--auto]``
"""

from __future__ import annotations

import argparse
import gzip
import importlib.util
import json
import os
import shutil
import statistics
import subprocess
import tempfile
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


def auto_runner(build: Path):
    """AUTO-07p on the benchmark run, built in ``build`` (a scratch folder) the way
    ``tests/data/auto07p/run.sh`` builds it, timed by that folder's ``bench.py``: a
    function returning ``(wall s, user CPU s, points)`` of one run, or None without the
    Debian package ``auto-07p`` or ``gfortran``."""
    auto_lib = Path(os.environ.get("AUTO_DIR", "/usr/lib/auto-07p")) / "lib"
    if shutil.which("gfortran") is None or not auto_lib.is_dir():
        return None
    here = BENCH.parent
    for f in [here / "sleigh.f90", here / f"c.{AUTO_RUN}"]:
        shutil.copy(f, build)
    for f in (here / "starts").glob("*.dat.gz"):
        (build / f.name[: -len(".gz")]).write_bytes(gzip.decompress(f.read_bytes()))
    flags = ["-g", "-O2", "-fopenmp"]
    subprocess.run(
        ["gfortran", *flags, "-fPIC", "-std=legacy", "-c", "sleigh.f90", "-o", "sleigh.o"],
        cwd=build,
        check=True,
    )
    objects = sorted(str(p) for p in auto_lib.glob("*.o"))
    subprocess.run(
        ["gfortran", *flags, "sleigh.o", *objects, "-o", "sleigh.exe"], cwd=build, check=True
    )
    spec = importlib.util.spec_from_file_location("auto_bench", here / "bench.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    bench.BUILD = build  # its runs in the scratch folder, not in the data folder

    def run() -> tuple[float, float, int]:
        wall, user = bench.once(AUTO_RUN)
        return wall, user, bench.points(AUTO_RUN)

    return run


def main(quick: bool = False, run_auto: bool = False) -> dict:
    out = {}
    repeats = 3 if quick else 5
    with tempfile.TemporaryDirectory() as scratch:
        auto = auto_runner(Path(scratch)) if run_auto else None
        if run_auto and auto is None:
            print("AUTO-07p: not found (the Debian packages auto-07p and gfortran)")
        contenders = {N: (lambda N=N: branch(N)) for N in (40, 100)}
        for fn in contenders.values():
            fn()  # warm-up: builds the CasADi functions of this mesh
        wall: dict = {k: [] for k in [*contenders, "auto"]}
        cpu: dict = {k: [] for k in [*contenders, "auto"]}
        points: dict = {}
        status = {}
        for _ in range(repeats):  # interleaved: every contender once a round
            for N, fn in contenders.items():
                t, c = time.perf_counter(), time.process_time()
                b = fn()
                wall[N].append(time.perf_counter() - t)
                cpu[N].append(time.process_time() - c)
                points[N], status[N] = len(b), b.status
            if auto is not None:
                w, u, n = auto()
                wall["auto"].append(w)
                cpu["auto"].append(u)
                points["auto"] = n
    for N in contenders:
        out[N] = {
            "points": points[N],
            "wall_min_s": min(wall[N]),
            "wall_median_s": statistics.median(wall[N]),
            "cpu_min_s": min(cpu[N]),
        }
        print(
            f"swimopt N={N:3d} d=4: {points[N]} points, wall {min(wall[N]):.3f} s min "
            f"({statistics.median(wall[N]):.3f} median), CPU {min(cpu[N]):.3f} s min; "
            f"status: {status[N]}"
        )
    if auto is not None:
        ref = {
            "points": points["auto"],
            "wall_min_s": min(wall["auto"]),
            "wall_median_s": statistics.median(wall["auto"]),
            "user_min_s": min(cpu["auto"]),
        }
        source = f"run here, interleaved, {repeats} repeats"
    else:
        ref = auto_time()
        source = "recorded by tests/data/auto07p/bench.py, not run here"
    if ref is None:
        print("AUTO-07p: no recorded time (tests/data/auto07p/bench_result.json is missing)")
    else:
        print(
            f"AUTO-07p NTST=100 NCOL=4 ({source}): {ref['points']} points, wall "
            f"{ref['wall_min_s']:.3f} s min ({ref['wall_median_s']:.3f} median), user CPU "
            f"{ref['user_min_s']:.3f} s min"
        )
        for N, r in out.items():
            per = (r["wall_min_s"] / r["points"]) / (ref["wall_min_s"] / ref["points"])
            cpu_ratio = (r["cpu_min_s"] / r["points"]) / (ref["user_min_s"] / ref["points"])
            print(f"  RATIO swimopt N={N} / AUTO per point: wall {per:.2f}x, CPU {cpu_ratio:.2f}x")
    print(f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return {"swimopt": out, "auto": ref}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--auto",
        action="store_true",
        help="also run AUTO-07p here, interleaved (needs the Debian auto-07p and gfortran)",
    )
    args = ap.parse_args()
    main(quick=args.quick, run_auto=args.auto)
