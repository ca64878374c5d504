"""Study: how robust is the Fig. 3 turn to a wrong surrogate?

The integral heading law (19)-(20) and MPC are designed on the nominal sleigh of Fig. 3
(m = b = 1, c = 0.5, I = 1, Omega = 1, slip A_y = B_y = 0.03, mean speed 0.2, 0 -> 90
degrees) and run on sleighs whose m, b, c, I are drawn within +-20% of it
(``problems/monte_carlo_turn.toml``): 1,000 sleighs for the integral law (batch
simulator), the first 20 of them for MPC (one NLP per sample, per sleigh; finished runs
are checkpointed, so an interrupted study resumes). Distributions of the final heading
error, the speed error and the settling time into 2 degrees. The MPC on all 1,000 sleighs
runs on the sweep machinery instead: ``swimopt sweep problems/monte_carlo_turn_sweep.toml
--resume`` (56 minutes on two cores; its report is ``docs/results/monte_carlo_turn_1000/``).

Writes ``runs/monte_carlo_turn[_quick]/``: ``monte_carlo.{json,nc,png}``, ``report.md``.
Run: ``python studies/monte_carlo_turn.py [--quick]`` (quick: 50 sleighs, 2 MPC runs).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from swimopt.app.io import strict_json, study_output  # noqa: E402
from swimopt.app.problems import load_problem  # noqa: E402
from swimopt.app.runners import monte_carlo_turn as runner  # noqa: E402

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "monte_carlo_turn.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="50 sleighs, 2 MPC runs")
    parser.add_argument("--out", type=Path, default=None, help="output folder")
    args = parser.parse_args()
    out = args.out or study_output("monte_carlo_turn", quick=args.quick)
    problem = load_problem(PROBLEM)
    output = runner.run(problem, out, quick=args.quick, progress=True)
    (out / "report.md").write_text(
        "# Monte Carlo robustness of the Fig. 3 turn\n\n" + output.markdown + "\n"
    )
    print(output.markdown)
    print(
        strict_json(
            {
                c: {m: {k: r.get(k) for k in ("mean", "p5", "p50", "p95")} for m, r in v.items()}
                for c, v in output.summary.items()
            }
        )
    )


if __name__ == "__main__":
    main()
