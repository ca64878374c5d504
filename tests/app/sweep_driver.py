"""A sweep driver run as its own process by the resume test (killed mid-sweep, then resumed).

``python sweep_driver.py BASE OUT LOG DELAY TAG [--resume]``: the grid ``sweep_points.GRID`` over
``BASE`` on a LocalCluster of two workers, points by ``sweep_points.hb_point``.
"""

import sys
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sweep_points import GRID, hb_point

from swimopt.app.sweeps import run_sweep, sweep_spec

if __name__ == "__main__":
    base, out, log, delay, tag = sys.argv[1:6]
    spec = sweep_spec(base, GRID, name="resume_test")
    point = partial(hb_point, delay=float(delay), log=log, tag=tag)
    result = run_sweep(spec, out, n_workers=2, point=point, resume="--resume" in sys.argv,
                       progress=False)  # fmt: skip
    print(result.stats)
