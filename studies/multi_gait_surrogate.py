"""Study: over which range of gaits is one sleigh a good surrogate?

The "truth" is the Fig. 3 sleigh (m = b = 1, c = 0.5, I = 1) with the periodic slip
A_y = B_y = 0.03, its limit cycles computed by harmonic balance with 3 harmonics (the
exact orbit to ~1e-6) over a grid of gaits (A, Omega). Surrogates are identified with the
paper's five balance equations (K = 1, problem (39)), in two settings:

* ``slip``: the slip is known and used in the balance equations (model error: only the
  one-term truncation);
* ``no_slip``: a no-slip sleigh is fitted, as the paper does for the foil (model error:
  the unmodelled slip as well).

For each, the leave-one-out map (one sleigh fitted on all other gaits predicts the left
out gait's mean speed (18), by its own 3-harmonic balance), against per-gait surrogates
and the surrogate of the centre gait alone.

Writes ``runs/multi_gait_surrogate[_quick]/``: ``<setting>/leave_one_out.{json,png}``
and ``summary.json``. Run: ``python studies/multi_gait_surrogate.py [--quick]``
(quick: a 3 x 3 grid; full: 6 x 6).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

from swimopt.identify import leave_one_out  # noqa: E402
from swimopt.periodic import harmonic_balance  # noqa: E402
from swimopt.sleigh import CosineTorque, SleighParams, Slip  # noqa: E402

TRUTH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
TRUTH_HARMONICS = 3


def grid(quick: bool) -> tuple[np.ndarray, np.ndarray]:
    if quick:
        return np.array([0.5, 1.0, 2.0]), np.array([0.6, 1.0, 1.4])
    return np.linspace(0.4, 2.4, 6), np.linspace(0.5, 1.5, 6)


def _finite(obj):
    """JSON has no NaN (a failed prediction): write null."""
    if isinstance(obj, float):
        return obj if np.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 3 x 3 grid of gaits")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path("runs") / (
        "multi_gait_surrogate_quick" if args.quick else "multi_gait_surrogate"
    )
    amplitudes, frequencies = grid(args.quick)
    gaits = [(A, W) for W in frequencies for A in amplitudes]
    cycles = [
        harmonic_balance(TRUTH, CosineTorque(A=A, Omega=W), slip=SLIP, harmonics=TRUTH_HARMONICS)
        for A, W in tqdm(gaits, desc="truth limit cycles")
    ]
    centre = int(np.argmin([abs(A - 1.0) + abs(W - 1.0) for A, W in gaits]))
    summary = {"truth": TRUTH.to_dict(), "slip": SLIP.to_dict(), "gaits": len(gaits)}
    for setting, use_slip in (("slip", True), ("no_slip", False)):
        loo = leave_one_out(
            cycles,
            harmonics=1,
            predict_harmonics=TRUTH_HARMONICS,
            use_slip=use_slip,
            reference=centre,
        )
        loo.save(out / setting)
        summary[setting] = {
            "summary": loo.summary(),
            "loo_within_1pct": loo.gait_ranges("loo_error", 0.01),
            "loo_within_5pct": loo.gait_ranges("loo_error", 0.05),
            "centre_within_1pct": loo.gait_ranges("reference_error", 0.01),
            "centre_within_5pct": loo.gait_ranges("reference_error", 0.05),
            "all_gaits_sleigh": loo.all_fit.to_dict()["params"],
            "loo_error_pct": np.round(100 * loo.loo_error, 4).tolist(),
            "reference_error_pct": np.round(100 * loo.reference_error, 4).tolist(),
            "own_error_pct": np.round(100 * loo.own_error, 4).tolist(),
            "A": loo.A.tolist(),
            "Omega": loo.Omega.tolist(),
        }
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_finite(summary), indent=2, allow_nan=False)
    (out / "summary.json").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
