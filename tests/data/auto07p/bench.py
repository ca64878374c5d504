"""Time AUTO-07p on the branches of this folder (for the swimopt continuation
benchmark, same machine): runs each given run REPEATS times in build/ (made by
run.sh) with OMP_NUM_THREADS=1 and prints wall and user CPU seconds (min and median)
and the number of points. Standard library only.

    python3 bench.py [--repeats 5] [RUN ...]     (default: slip_W1_up)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BUILD = HERE / "build"


def once(run: str) -> tuple[float, float]:
    text = (BUILD / f"c.{run}").read_text().replace(f"sv='{run}'", "sv='bench'")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    t0 = time.perf_counter()
    subprocess.run(
        ["./sleigh.exe"],
        input=text,
        text=True,
        cwd=BUILD,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    return wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before


def points(run: str) -> int:
    n = 0
    for line in (BUILD / "b.bench").read_text().splitlines():
        tok = line.split()
        if len(tok) > 4 and tok[0] != "0":
            n += 1
    return n


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("runs", nargs="*", default=["slip_W1_up"])
    a = ap.parse_args()
    out = {}
    for run in a.runs:
        t = [once(run) for _ in range(a.repeats)]
        wall, user = [x[0] for x in t], [x[1] for x in t]
        out[run] = {
            "points": points(run),
            "wall_min_s": round(min(wall), 3),
            "wall_median_s": round(statistics.median(wall), 3),
            "user_min_s": round(min(user), 3),
            "user_median_s": round(statistics.median(user), 3),
            "repeats": a.repeats,
        }
        print(run, out[run], flush=True)
    out["load_average"] = os.getloadavg()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
