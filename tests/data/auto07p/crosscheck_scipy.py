"""Independent scipy cross-check of AUTO's first special point: the symmetry-breaking
pitchfork (BP) of the symmetric orbit at Omega = 1 with the Fig. 2c slip.

Shooting with the variational equations over half a period on the symmetric orbit
(shooting.symmetric_orbit: DOP853, rtol 1e-12, atol 1e-13; regular through the
pitchfork, where full-period shooting's Newton is singular) gives the orbit and its
two multipliers (the forced system's; AUTO's
trivial +1 and the oscillator's exp(-4 pi / Omega) are not in this 2-dim problem);
brentq finds where the leading real multiplier crosses +1 as A varies.

    python crosscheck_scipy.py [--auto-value A_BP]   (prints JSON)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parent))
import shooting  # noqa: E402
import sleigh_ode  # noqa: E402


def crossing(Omega=1.0, A_y=0.03, B_y=0.03, bracket=(0.02, 0.045), A_start=0.1):
    P = dict(sleigh_ode.FIG2, Omega=Omega, A_y=A_y, B_y=B_y, A=A_start)
    v, _, _ = shooting.periodic_orbit(P, (0.0, 0.0), transient_periods=60)
    state = {"v": v}

    def excess(A):
        # the symmetric orbit by half-period shooting (regular through the pitchfork);
        # the crossing of +1 by a full-period multiplier mu = lambda^2 is lambda = -1
        v, M, mu, lam = shooting.symmetric_orbit(dict(P, A=A), state["v"])
        state["v"] = v
        lead = mu[np.argmax(mu.real)]
        return float(lead.real) - 1.0

    A_c = brentq(excess, *bracket, xtol=1e-14, rtol=1e-14)
    v, M, mu, lam = shooting.symmetric_orbit(dict(P, A=A_c), state["v"])
    # the same multipliers from full-period shooting's monodromy at that orbit
    _, M_full, _ = shooting.flow(v, dict(P, A=A_c))
    mu_full = np.linalg.eigvals(M_full)
    return A_c, mu, v, np.sort(mu_full.real)[::-1], lam


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--auto-value", type=float, default=None)
    ap.add_argument("--Omega", type=float, default=1.0)
    ap.add_argument("--bracket", type=float, nargs=2, default=(0.02, 0.045))
    a = ap.parse_args()
    t0 = time.perf_counter()
    A_c, mu, v, mu_full, lam = crossing(Omega=a.Omega, bracket=tuple(a.bracket))
    out = {
        "Omega": a.Omega,
        "A_y": 0.03,
        "B_y": 0.03,
        "A_crossing_scipy": A_c,
        "multipliers_at_crossing": [[float(z.real), float(z.imag)] for z in mu],
        "multipliers_full_period_shooting": mu_full.tolist(),
        "half_period_map_eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
        "orbit_state_at_t0": v.tolist(),
        "integrator": "DOP853 rtol=1e-12 atol=1e-13, half-period symmetric shooting + variational eqs, brentq",
        "seconds": round(time.perf_counter() - t0, 2),
    }
    if a.auto_value is not None:
        out["A_auto"] = a.auto_value
        out["abs_difference"] = abs(A_c - a.auto_value)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
