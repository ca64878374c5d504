"""Benchmark: cold starts, each a fresh ``python -c`` subprocess (wall time, import included).

Workloads (the issue-22 budget in brackets, on this machine):

* ``import swimopt``;
* ``periodic_orbit``: ``import swimopt`` and one orbit with its multipliers, the Fig. 2
  sleigh with the affine slip (the README's call) [<= 0.6 s];
* ``gait``: the README's ``optimize_gait`` call (problems/gait_max_speed.toml's setup,
  32 piecewise intervals) [<= 1 s], its two NLPs loaded from the disk cache
  (``swimopt.optimal._nlp.cached_functions``; the untimed warm-up run fills it);
* ``gait, NLPs built``: the same with the disk cache off (a first use, or after a change
  of the code that shapes the NLPs).
* ``harmonic_balance K=40``: ``import swimopt`` and a first balance of 40 harmonics (its
  CasADi functions are built in the call; of MX above 10 harmonics since the SX build took
  over a minute).

Last measured (2026-12-23 23:50 UTC, medians of 7, load 0.85 before and 1.47 after, against
a ``git archive`` of 94fc01b, every run with its bytecode cached): ``gait`` **0.685 s**
[0.589, 0.778] (goal 1 s: met; compare tree 1.264 s: 1.85x), ``gait, NLPs built`` 1.82 s,
``periodic_orbit`` 0.266 s (compare tree 0.275 s), ``harmonic_balance K=40`` 1.43 s
(compare tree 1.44 s), ``import swimopt`` 0.037 s, floors 0.681 s (scipy) and 0.166 s
(casadi). What made the gait's second: the ``"auto"`` phase scan solves every fourth
square-wave phase and then the six about the best (15 starts instead of 33, 16 IPOPT solves
with the cosine baseline instead of 34; the same optimum: ``tests/optimal/test_phase_scan.py``);
the IPOPT solves build no ``nlp_grad`` (the gait NLP's cache entry 8.7 -> 4.1 MB, its
solver deserialized in 52 ms instead of 120 ms); the cosine baseline
starts on its balance (no first ``periodic_orbit``). In one process at load ~0.7: import
0.23 s, the first call 0.52 s, of it the 16 solves (with the metrics and multipliers of
each) ~0.22 s and the two NLPs' deserialization 0.16 s. Before this run the benchmark
inherited ``PYTHONDONTWRITEBYTECODE`` from the shell, which recompiled swimopt's modules in
every run (0.1 s of a cold gait); the figures before it, measured that way: ``gait`` 1.29 s
and 1.56 s (medians of 3 and 7, load 0.8 -> 1.1; compare trees 17d61e3 and 9730a9b),
``harmonic_balance K=40`` 2.16 s against 82.9 s before the MX balance (38.4x),
``periodic_orbit`` 0.303 and 0.408 s. A cold gait imports no scipy (the accuracy check
replays with CVODES).

Baselines, in the same loop: ``import numpy, scipy.integrate`` (what a scipy user pays
before any work: the floor of a script that integrates anything with scipy), ``import
casadi`` (the floor of anything built on CasADi), ``python -c pass``; and, with
``--compare-tree DIR``, the same swimopt workloads run from another source tree (e.g. a
``git archive`` of the commit before, put first on ``PYTHONPATH``). The runs are
interleaved (one of each per round, the order rotated), ``--repeats`` rounds; printed:
the median wall time of each and the ratios, with the load average before and after.

Usage: ``python benchmarks/bench_cold_start.py [--repeats 7] [--compare-tree DIR] [--quick]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

SLEIGH = "so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)"
SLIP = "so.Slip(A_y=0.03, B_y=0.03)"
WORKLOADS = {
    "python -c pass": "pass",
    "import numpy, scipy.integrate": "import numpy, scipy.integrate",
    "import casadi": "import casadi",
    "import swimopt": "import swimopt",
    "periodic_orbit": (
        "import swimopt as so; "
        f"o = so.periodic_orbit({SLEIGH}, so.CosineTorque(A=1.0, Omega=1.0), slip={SLIP}); "
        "assert o.is_stable"
    ),
    "gait": (
        "import swimopt as so; from swimopt.optimal import optimize_gait; "
        f"g = optimize_gait({SLEIGH}, Omega=1.0, tau_max=1.0, slip={SLIP}); "
        "assert g.gain > 0.5"
    ),
    # a first balance of many harmonics: its CasADi functions are built in the call
    "harmonic_balance K=40": (
        "import swimopt as so; "
        f"lc = so.harmonic_balance({SLEIGH}, so.CosineTorque(A=3.0, Omega=1.0), harmonics=40); "
        "assert lc.accuracy < 1e-10"
    ),
    # the same without the disk cache of built NLPs (a first use, or a changed source)
    "gait, NLPs built": (
        "import swimopt as so; from swimopt.optimal import optimize_gait; "
        "import swimopt.optimal._nlp as nlp; nlp.NLP_CACHE = False; "
        f"g = optimize_gait({SLEIGH}, Omega=1.0, tau_max=1.0, slip={SLIP}); "
        "assert g.gain > 0.5"
    ),
}
SWIMOPT = ("import swimopt", "periodic_orbit", "gait", "harmonic_balance K=40")


def run_once(code: str, tree: str | None = None) -> float:
    """Wall time [s] of one fresh interpreter running ``code`` (raises if it fails)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS=os.environ.get("OPENBLAS_NUM_THREADS", "1"))
    # a user's interpreter keeps the compiled bytecode of swimopt's modules (pip compiles an
    # install; an editable one writes __pycache__ on the first import, the untimed warm-up
    # here): a shell with PYTHONDONTWRITEBYTECODE would recompile every module in every run
    # (0.1 s of a cold gait, measured), which no user pays
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if tree is not None:
        env["PYTHONPATH"] = tree + os.pathsep + env.get("PYTHONPATH", "")
    wall = time.perf_counter()
    # cwd "/": ``python -c`` puts the working directory first on sys.path, ahead of PYTHONPATH
    subprocess.run(
        [sys.executable, "-c", code], check=True, env=env, capture_output=True, cwd=os.sep
    )
    return time.perf_counter() - wall


def main(repeats: int = 7, compare_tree: str | None = None, quick: bool = False) -> dict:
    jobs: list[tuple[str, str, str | None]] = [
        (name, code, None)
        for name, code in WORKLOADS.items()
        if not (quick and name.startswith("gait"))
    ]
    if compare_tree:
        jobs += [
            (f"{name} [compare tree]", WORKLOADS[name], compare_tree)
            for name in SWIMOPT
            if not (quick and name in ("gait", "harmonic_balance K=40"))
        ]
    for _, code, tree in jobs:  # warm the OS file cache and the on-disk caches: not timed
        run_once(code, tree)
    load_before = os.getloadavg()
    times: dict[str, list[float]] = {name: [] for name, _, _ in jobs}
    for r in range(repeats):
        k = r % len(jobs)
        for name, code, tree in jobs[k:] + jobs[:k]:  # rotated: no job always runs first
            times[name].append(run_once(code, tree))
    load_after = os.getloadavg()
    med = {name: statistics.median(t) for name, t in times.items()}
    print(f"cold starts, median of {repeats} interleaved runs each (wall, s)")
    print(f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f} (2 cores)")
    floor = med["import numpy, scipy.integrate"]
    for name, t in med.items():
        spread = f"[{min(times[name]):.3f}, {max(times[name]):.3f}]"
        print(f"  {name:42s} {t:7.3f} {spread:18s} / scipy floor {t / floor:5.2f}")
    if compare_tree:
        for name in SWIMOPT:
            other = f"{name} [compare tree]"
            if other in med:
                print(f"  {name}: compare tree / this tree = {med[other] / med[name]:.2f}")
    return {"median_s": med, "load": (load_before[0], load_after[0]), "repeats": repeats}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--compare-tree", default=None)
    parser.add_argument("--quick", action="store_true", help="3 rounds, no gait")
    args = parser.parse_args()
    main(3 if args.quick else args.repeats, args.compare_tree, args.quick)
