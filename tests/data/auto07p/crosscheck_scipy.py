"""Independent scipy cross-check of AUTO's special points: the symmetry-breaking
pitchforks (BP) of the symmetric orbit with the Fig. 2c slip (A_y = B_y = 0.03).

Shooting with the variational equations over half a period on the symmetric orbit
(shooting.symmetric_orbit: DOP853, rtol 1e-12, atol 1e-13) gives the orbit and its two
Floquet multipliers (the forced 2-dim system's: AUTO's trivial +1 and its oscillator
multiplier exp(-4 pi / Omega) are not in this problem). Half-period shooting stays
regular through the pitchfork, where full-period shooting's Newton matrix M - I is
singular. brentq finds where the leading real multiplier crosses +1 as A varies, and
the multipliers there are recomputed from a full-period shooting monodromy.

    python crosscheck_scipy.py [--all] [--branch]   (prints JSON; --all: all four
        pitchforks, default: the first, Omega = 1, A > 0; --branch: also the multipliers
        and mean u_x at the UZ points of the Omega = 1 and 2 branches, full-period shooting)
Compares with parsed/reference_points.json when it exists.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import shooting  # noqa: E402
import sleigh_ode  # noqa: E402

#: key (as in reference_points.json): Omega, A bracket, a stable A for the first guess
POINTS = {
    "slip_W1_BP_plus": (1.0, (0.02, 0.045), 0.1),
    "slip_W1_BP_minus": (1.0, (-0.06, -0.03), -0.1),
    "slip_W2_BP_plus": (2.0, (0.05, 0.1), 0.3),
    "slip_W2_BP_minus": (2.0, (-0.12, -0.07), -0.3),
}


def crossing(Omega, bracket, A_guess, A_y=0.03, B_y=0.03):
    P = dict(sleigh_ode.FIG2, Omega=Omega, A_y=A_y, B_y=B_y, A=A_guess)
    v, _, _ = shooting.periodic_orbit(P, (0.0, 0.0), transient_periods=60)
    state = {"v": v}

    def excess(A):
        v, _, mu, _ = shooting.symmetric_orbit(dict(P, A=A), state["v"])
        state["v"] = v
        return float(mu[np.argmax(mu.real)].real) - 1.0

    # walk the symmetric orbit from the guess into the bracket
    for a in np.linspace(A_guess, bracket[0], 8):
        excess(a)
    A_c = brentq(excess, *bracket, xtol=1e-14, rtol=1e-14)
    v, _, mu, lam = shooting.symmetric_orbit(dict(P, A=A_c), state["v"])
    _, M_full, _ = shooting.flow(v, dict(P, A=A_c))
    mu_full = np.sort(np.linalg.eigvals(M_full).real)[::-1]
    return A_c, mu, mu_full, lam, v


#: the branches whose UZ points --branch compares: run, Omega, A_y (= B_y)
BRANCHES = [
    ("slip_W1_sym", 1.0, 0.03),
    ("slip_W2_sym", 2.0, 0.03),
    ("slip_W1_up", 1.0, 0.03),
    ("slip_W1_down", 1.0, 0.03),
    ("slip_W2_up", 2.0, 0.03),
    ("slip_W2_down", 2.0, 0.03),
    ("hom_W1_up", 1.0, 0.0),
    ("hom_W1_down", 1.0, 0.0),
]


def branch_check():
    """AUTO's multipliers and mean u_x at the UZ labels against half-period shooting
    on the symmetric orbit."""
    import csv

    out = []
    for run, Omega, a in BRANCHES:
        path = HERE / "parsed" / f"{run}.csv"
        if not path.exists():
            continue
        for row in csv.DictReader(open(path)):
            if row["TY"] != "UZ":
                continue
            A = float(row["A"])
            P = dict(sleigh_ode.FIG2, A=A, Omega=Omega, A_y=a, B_y=a)
            # the symmetric orbit (every branch listed is one), also where it is unstable
            v, _, _ = shooting.periodic_orbit(P, (0.0, 0.0), transient_periods=60)
            v, _, mu, _ = shooting.symmetric_orbit(P, v)
            _, _, sol = shooting.flow(v, P, dense=True)
            T = 2 * np.pi / Omega
            t = np.linspace(0.0, T, 2001)
            mean_u_x = float(np.trapezoid(sol.sol(t)[0], t) / T)
            mean_omega = float(np.trapezoid(sol.sol(t)[1], t) / T)
            auto_mu = sorted(
                (complex(float(row[f"mu{i}_re"]), float(row[f"mu{i}_im"])) for i in (2, 3, 4)),
                key=abs,
                reverse=True,
            )
            osc = np.exp(-4 * np.pi / Omega)
            sleigh_auto = [z for z in auto_mu if abs(z - osc) > 1e-9 * max(1.0, osc)]
            if len(sleigh_auto) != 2:  # the oscillator's is the smallest otherwise
                sleigh_auto = auto_mu[:2]
            diff = max(
                abs(x - y)
                for x, y in zip(sorted(sleigh_auto, key=abs), sorted(mu, key=abs), strict=True)
            )
            out.append(
                {
                    "run": run,
                    "A": A,
                    "Omega": Omega,
                    "A_y": a,
                    "auto_sleigh_multipliers": [[z.real, z.imag] for z in sleigh_auto],
                    "scipy_multipliers": [[float(z.real), float(z.imag)] for z in mu],
                    "max_abs_multiplier_difference": float(diff),
                    "auto_mean_u_x": float(row["mean_u_x"]),
                    "scipy_mean_u_x": mean_u_x,
                    "scipy_mean_omega": mean_omega,
                }
            )
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true")
    ap.add_argument("--branch", action="store_true")
    a = ap.parse_args()
    ref_file = HERE / "parsed" / "reference_points.json"
    ref = {p["key"]: p for p in json.loads(ref_file.read_text())} if ref_file.exists() else {}
    keys = list(POINTS) if a.all else ["slip_W1_BP_plus"]
    out = []
    for key in keys:
        t0 = time.perf_counter()
        Omega, bracket, A_guess = POINTS[key]
        A_c, mu, mu_full, lam, v = crossing(Omega, bracket, A_guess)
        rec = {
            "key": key,
            "Omega": Omega,
            "A_y": 0.03,
            "B_y": 0.03,
            "A_crossing_scipy": A_c,
            "multipliers": [[float(z.real), float(z.imag)] for z in mu],
            "multipliers_full_period_shooting": mu_full.tolist(),
            "half_period_map_eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
            "orbit_state_at_t0": v.tolist(),
            "seconds": round(time.perf_counter() - t0, 2),
        }
        if key in ref:
            rec["A_auto_refined"] = ref[key]["A"]
            rec["abs_difference_refined"] = abs(A_c - ref[key]["A"])
            rec["A_auto_detected"] = [d["A"] for d in ref[key]["detections"]]
            rec["max_abs_difference_detected"] = max(
                abs(A_c - d["A"]) for d in ref[key]["detections"]
            )
            auto_mu = ref[key]["multipliers"][2][0]
            rec["auto_multiplier_3"] = auto_mu
            rec["abs_difference_multiplier"] = abs(auto_mu - float(mu[-1].real))
        out.append(rec)
    print(
        json.dumps(
            {
                "integrator": "DOP853 rtol=1e-12 atol=1e-13; half-period symmetric shooting with "
                "variational equations; brentq xtol=1e-14",
                "points": out,
                **({"branch_points": branch_check()} if a.branch else {}),
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
