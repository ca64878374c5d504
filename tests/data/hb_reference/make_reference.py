"""Independent reference for the harmonic-balance accuracy contract (issue 19).

The true periodic steady state of the forced sleigh (7)-(11), computed with numpy and
scipy only (no swimopt import): a DOP853 run of ``settle`` forcing periods from rest,
then Newton shooting on the period map (scipy.optimize.root, DOP853 at rtol 1e-11),
checked to repeat over one more period and to be stable (finite-difference monodromy,
both multipliers inside the unit circle). Over the last period it records the mean of
u_x (u_c), the first harmonics of u_x (2 Omega: A_x sin + B_x cos) and omega (Omega:
A_w sin + B_w cos), and the mean speed (18): the mean of the velocity along the mean
heading, from the integrated heading.

Run (from the repository root; about 10 minutes on one core)::

    python tests/data/hb_reference/make_reference.py

It writes ``tests/data/hb_reference/reference.csv``.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

# the Fig. 2 sleigh: m = 1, b = 1, c = 0.5, I = 1 (alpha = I + m b^2 = 2)
M, B, C, ALPHA = 1.0, 1.0, 0.5, 2.0
A_VALUES = np.geomspace(0.01, 50.0, 9)
OMEGA_VALUES = np.geomspace(0.01, 100.0, 9)
SLIPS = ((0.0, 0.0), (0.03, 0.03))
OUT = Path(__file__).with_name("reference.csv")


def rhs(t, s, A, W, Ay, By):
    u, w = s[0], s[1]
    uy = Ay * math.sin(W * t) + By * math.cos(W * t)
    duy = W * (Ay * math.cos(W * t) - By * math.sin(W * t))
    du = B * w * w + w * uy - C / M * u
    dw = (A * math.cos(W * t) - M * B * w * u - M * B * duy) / ALPHA
    return [du, dw, w]


def period_map(s0, A, W, Ay, By, n_eval=None):
    T = 2 * math.pi / W
    t_eval = None if n_eval is None else np.linspace(0.0, T, n_eval + 1)
    sol = solve_ivp(
        rhs,
        (0.0, T),
        [s0[0], s0[1], 0.0],
        method="DOP853",
        args=(A, W, Ay, By),
        rtol=1e-11,
        atol=1e-13,
        t_eval=t_eval,
    )
    return sol


def steady_state(A, W, Ay, By, settle=10):
    T = 2 * math.pi / W
    sol = solve_ivp(
        rhs,
        (0.0, settle * T),
        [0.0, 0.0, 0.0],
        method="DOP853",
        args=(A, W, Ay, By),
        rtol=1e-8,
        atol=1e-12,
    )
    s = sol.y[:2, -1]
    g = lambda s0: period_map(s0, A, W, Ay, By).y[:2, -1] - s0  # noqa: E731
    r = root(g, s, method="hybr", options={"xtol": 1e-13})
    s = r.x
    # stability: monodromy by central differences
    h = 1e-6 * max(1.0, float(np.max(np.abs(s))))
    J = np.column_stack([(g(s + h * e) - g(s - h * e)) / (2 * h) + e for e in np.eye(2)])
    mu = float(np.max(np.abs(np.linalg.eigvals(J))))
    n = 4096
    sol = period_map(s, A, W, Ay, By, n_eval=n)
    t, u, w, th = sol.t[:-1], sol.y[0, :-1], sol.y[1, :-1], sol.y[2, :-1]
    repeat = float(np.max(np.abs(sol.y[:2, -1] - s)) / max(np.max(np.abs(sol.y[:2])), 1e-300))
    ph = W * t
    uy = Ay * np.sin(ph) + By * np.cos(ph)
    phi = th - th.mean()
    speed = float(np.mean(u * np.cos(phi) - (uy + B * w) * np.sin(phi)))
    return {
        "u_c": float(u.mean()),
        "A_x": float(2 * np.mean(u * np.sin(2 * ph))),
        "B_x": float(2 * np.mean(u * np.cos(2 * ph))),
        "A_w": float(2 * np.mean(w * np.sin(ph))),
        "B_w": float(2 * np.mean(w * np.cos(ph))),
        "w_mean": float(w.mean()),
        "mean_speed": speed,
        "multiplier": mu,
        "repeat": repeat,
        # (hybr may stop "not making progress" on an orbit it has solved)
        "ok": bool(repeat < 1e-7 and mu < 1.0),
    }


def main() -> None:
    rows = []
    for Ay, By in SLIPS:
        for A in A_VALUES:
            for W in OMEGA_VALUES:
                ref = steady_state(float(A), float(W), Ay, By)
                rows.append({"A": float(A), "Omega": float(W), "A_y": Ay, "B_y": By, **ref})
                print(rows[-1], file=sys.stderr, flush=True)
    with OUT.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})


if __name__ == "__main__":
    main()
