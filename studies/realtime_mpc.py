"""Study: the real-time iteration MPC with the sleigh EKF on the Monte Carlo turn.

The turn of ``problems/monte_carlo_turn.toml`` (designed on the nominal Fig. 3 sleigh,
mean speed 0.2, 0 -> 90 degrees at t = 100, 350 s; the MPC's settings: 8 samples per
period, 2 periods of horizon, the torque bound of the NMPC Monte Carlo) run by
:class:`~swimopt.controllers.realtime.RealTimeMPC` wrapped in
:class:`~swimopt.controllers.estimator.EstimatedMPC` with
:class:`~swimopt.controllers.estimator.SleighEKF` on the first ``n`` sleighs of the
1,000-sleigh draw (seed 0, +-20% in m, b, c, I): ``turn_robustness(..., mpc="rti")``, the
API the problem kind ``monte_carlo_turn`` calls with ``mpc = "rti"``. Sleigh 5 of the draw
(m = 0.81, b = 0.85) is in the slow corner where the full NMPC, predicting with the nominal
sleigh, swims 16-22% below the target (docs/results/monte_carlo_turn_1000/); the quick run
includes it.

The report is the kind's own section (:func:`swimopt.app.runners.monte_carlo_turn.markdown`:
the distributions, the worst cases against issue 21's targets 0.05 deg, 1%, 30, the peak
torque against the bound and the MPC's CPU time per sleigh), written with the app's writers
beside the result's files (``RobustnessResult.save``: ``monte_carlo.json``, ``.nc``,
``.png``). The whole 1,000-sleigh draw is the sweep
``swimopt sweep problems/monte_carlo_turn_rti_sweep.toml --workers 2``.

Writes ``runs/realtime_mpc[_quick]/``: ``report.md``, ``summary.json`` and the result's files.
Run: ``python studies/realtime_mpc.py [--quick] [--n 100]`` (quick: the first 6 sleighs).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from swimopt.app.io import study_output, write_json, write_text  # noqa: E402
from swimopt.app.problems import load_problem  # noqa: E402
from swimopt.app.runners.monte_carlo_turn import markdown  # noqa: E402
from swimopt.controllers.robustness import turn_robustness  # noqa: E402

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "monte_carlo_turn.toml"


def run(n: int, *, compiled: bool = True):
    """The RTI + EKF on the first ``n`` sleighs of the problem's draw."""
    problem = load_problem(PROBLEM)
    s = problem.settings
    return turn_robustness(
        problem.sleigh,
        settings=s,
        Omega=problem.forcing.Omega,
        slip=problem.slip,
        controllers=("mpc",),
        n_mpc=s.n,
        mpc_options=dict(s.mpc_options, jit=compiled),
        sleigh_range=(0, n),
        mpc="rti",
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the first 6 sleighs")
    ap.add_argument("--n", type=int, default=None, help="the first n sleighs of the draw")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    n = args.n if args.n is not None else (6 if args.quick else 100)
    out = args.out or study_output("realtime_mpc", quick=args.quick)
    result = run(n)
    result.save(out)
    write_json(out / "summary.json", result.to_dict())
    text = "### Real-time MPC + sleigh EKF on the Monte Carlo turn\n\n" + markdown(result)
    write_text(out / "report.md", text + "\n")
    print(text)


if __name__ == "__main__":
    main()
