"""Study: the free-swimming foil's limit cycle and its surrogate sleigh over a grid of (A, f).

At every point of ``problems/foil_sweep.toml`` (full: 8 x 8, A = 4-12 N, f = 0.6-1.3 Hz, 30
periods; ``--quick``: 3 x 3, 8 periods on 32 panels) the foil swims from rest, its limit cycle
is fitted and the surrogate sleigh identified by (39) (:func:`swimopt.pipeline.identify_foil`).
The points run on Dask (a LocalCluster of ``--workers`` processes, or ``--scheduler ADDRESS``),
are stored as they finish and resume after an interruption (``--resume``). Writes the store
(``sweep.nc``: maps of the mean speed, the limit-cycle harmonics, the surrogate's m, b, c,
alpha and slip, its speed error), ``foil_sweep_maps.png`` and ``report.md`` to
``runs/foil_sweep[_quick]/``. Run: ``python studies/foil_sweep.py [--quick] [--workers N]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

from swimopt.app.sweeps import load_sweep, run_sweep, sweep_output

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "foil_sweep.toml"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 x 3 short runs")
    ap.add_argument("--workers", type=int, help="local worker processes (default: CPUs)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler")
    ap.add_argument("--resume", action="store_true", help="keep the finished points")
    ap.add_argument("--out", help="output folder (default runs/foil_sweep[_quick])")
    args = ap.parse_args(argv)
    out = Path(args.out or ("runs/foil_sweep_quick" if args.quick else "runs/foil_sweep"))
    spec = load_sweep(PROBLEM, quick=args.quick)
    result = run_sweep(spec, out, n_workers=args.workers, scheduler=args.scheduler,
                       resume=args.resume)  # fmt: skip
    output = sweep_output(result, out)
    (out / "report.md").write_text(output.markdown)
    print(output.markdown)
    return result.stats


if __name__ == "__main__":
    main()
