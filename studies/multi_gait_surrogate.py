"""Study: over which range of gaits is one sleigh a good surrogate?

Runs ``problems/identify_multi_gait.toml`` (kind ``multi_gait``,
:mod:`swimopt.app.runners.multi_gait`): the Fig. 3 sleigh (m = b = 1, c = 0.5, I = 1) with the
periodic slip A_y = B_y = 0.03 is the truth, its limit cycles by harmonic balance (3
harmonics) over a grid of gaits (A, Omega); surrogates identified with the paper's five
balance equations (K = 1, problem (39)) with the slip known (``slip``) or a no-slip sleigh
(``no_slip``, the paper's choice for the foil). For each, the leave-one-out map (one sleigh
fitted on all other gaits predicts the left-out gait's mean speed (18)), against per-gait
surrogates and the surrogate of the gait nearest (1, 1) alone, and the largest blocks of gaits
predicted within 1% and 5%.

Writes ``runs/multi_gait_surrogate[_quick]/``: ``<setting>/leave_one_out.{json,png}``,
``summary_multi_gait.json`` and ``report.md``. Run:
``python studies/multi_gait_surrogate.py [--quick]`` (quick: a 3 x 3 grid; full: 6 x 6).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from swimopt.app.io import study_output  # noqa: E402
from swimopt.app.problems import load_problem  # noqa: E402
from swimopt.app.runners import multi_gait  # noqa: E402

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "identify_multi_gait.toml"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 3 x 3 grid of gaits")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    out = args.out or study_output("multi_gait_surrogate", quick=args.quick)
    output = multi_gait.run(load_problem(PROBLEM), out, quick=args.quick)
    (out / "report.md").write_text(output.markdown)
    print(output.markdown)
    return output.summary


if __name__ == "__main__":
    main()
