"""Study: where the Fig. 2 sleigh's gait loses stability, and what it becomes.

For the Fig. 2 sleigh (m = 1, b = 1, c = 0.5, I = 1) the forced periodic orbit is
continued in the torque amplitude A (pseudo-arclength on the collocation, swimopt's
:func:`~swimopt.continuation`):

1. at Omega = 1 and Omega = 2, with u_y = 0 and with the Fig. 2c slip: the special
   points (type, A, multipliers) with A from 1 down to -1 (slip) or 0.01 (u_y = 0),
   against AUTO-07p's refined ones (``tests/data/auto07p/parsed/reference_points.json``);
2. at the slip's symmetry-breaking pitchfork (BP): both turning branches
   (:func:`~swimopt.switch_branch`), their turning rate and circle, one checked by a
   direct scipy simulation of the pose;
3. a bias torque of 1e-7 (``offset``) unfolds the pitchfork: the turning branch then
   folds (LP), traversed by the continuation;
4. the BP's curve in (A, Omega), the stability boundary, over the stability map's
   crossing flags on a grid of spacing 0.01 in A.

Writes runs/bifurcations/ (results.json, report.md, figures). Run:
``python studies/bifurcations.py [--quick]``
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import swimopt as so
from swimopt.app.io import write_json
from swimopt.app.plotting import pyplot, save_figure
from swimopt.sleigh.model import SleighModel

OUT = Path("runs/bifurcations")
AUTO = Path(__file__).resolve().parents[1] / "tests/data/auto07p/parsed/reference_points.json"
SLEIGH = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
FIG2C_SLIP = so.Slip(A_y=0.03, B_y=0.03)


def _auto_points() -> list[dict]:
    """AUTO-07p's refined special points (the four pitchforks), if the data is there."""
    if not AUTO.exists():
        return []
    return json.loads(AUTO.read_text())


def _branches(quick: bool) -> dict:
    settings = so.ContinuationSettings(max_points=120 if quick else 400)
    out = {}
    for W in (1.0, 2.0):
        for name, slip in (("homogeneous", None), ("slip", FIG2C_SLIP)):
            out[f"{name}_W{W:g}"] = so.continuation(
                SLEIGH,
                so.CosineTorque(A=1.0, Omega=W),
                "A",
                (0.01 if slip is None else -1.0, 5.0),
                slip=slip,
                direction=-1,
                settings=settings,
            )
    return out


def _simulated_circle(turning) -> dict:
    """Simulate the last turning orbit's pose (scipy DOP853) for 20 periods."""
    last = turning.dataset.isel(point=-1)
    torque = so.CosineTorque(A=float(last.parameter), Omega=1.0)
    f = SleighModel(SLEIGH, slip=FIG2C_SLIP, Omega=1.0).numpy_rhs(torque)
    k, T = 20, torque.period
    x0 = np.concatenate([np.asarray(last.unknowns.values[:2]), [0.0, 0.0, 0.0]])
    sol = solve_ivp(
        f, (0, k * T), x0, method="DOP853", rtol=1e-12, atol=1e-13, t_eval=np.arange(k + 1) * T
    )
    z = sol.y[2] + 1j * sol.y[3]
    a, b, c = z[0], z[k // 3], z[2 * k // 3]
    w = (c - a) / (b - a)
    centre = (b - a) * (w - abs(w) ** 2) / (2j * w.imag) + a
    return {
        "turning_rate_simulated": float(sol.y[4, -1] / (k * T)),
        "turning_rate_continuation": float(last.turning_rate),
        "radius_simulated": float(np.mean(np.abs(z - centre))),
        "radius_continuation": float(last.radius),
    }


def _compare(branches: dict, auto: list[dict]) -> list[dict]:
    rows = []
    for name, br in branches.items():
        for sp in br.special_points:
            row = {"branch": name, **sp.to_dict()}
            W = br.problem.torque.Omega
            near = [
                p
                for p in auto
                if p["type"] == sp.kind and p["Omega"] == W and abs(p["A"] - sp.value) < 1e-3
            ]
            if near:
                row["auto_A"] = near[0]["A"]
                row["relative_difference"] = abs(sp.value - row["auto_A"]) / abs(row["auto_A"])
            rows.append(row)
    return rows


def main(quick: bool = False) -> dict:
    plt = pyplot()

    OUT.mkdir(parents=True, exist_ok=True)
    results: dict = {"quick": quick}
    branches = _branches(quick)
    results["branches"] = {k: b.summary() for k, b in branches.items()}
    results["special_points"] = _compare(branches, _auto_points())

    slip_branch = branches["slip_W1"]
    bp = max(slip_branch.points_of("BP"), key=lambda p: p.value)
    turning = [
        so.switch_branch(slip_branch, bp, direction=d, bounds=(0.01, 0.1), rejoin=False)
        for d in (1, -1)
    ]
    results["turning"] = [_simulated_circle(t) for t in turning]

    # 3. the imperfect pitchfork: a bias torque makes the turning branch fold
    start = turning[0].orbit(len(turning[0]) - 1)
    folded = so.continuation(
        SLEIGH,
        start.torque,
        "A",
        (0.0, 0.2),
        slip=FIG2C_SLIP,
        start=start,
        offset=1e-7,
        direction=1,
    )
    results["imperfect"] = folded.summary()

    # 4. the BP curve and the grid flags
    curve = so.bifurcation_curve(
        slip_branch, bp, "Omega", (0.5, 2.0), max_points=40 if quick else 200
    )
    grid = so.stability_map(
        SLEIGH,
        np.linspace(0.01, 0.1, 10),
        np.linspace(0.6, 1.8, 4),
        slip=FIG2C_SLIP,
        progress=False,
    )
    results["bp_curve"] = curve.to_dict()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    slip_branch.plot(axes[0], y="turning_rate")
    for t, color in zip(turning, ("C0", "C2"), strict=True):
        t.plot(axes[0], y="turning_rate", color=color)
    folded.plot(axes[1], y="turning_rate", color="C3")
    axes[0].set_xlim(-0.08, 0.08)
    axes[0].set_title("Omega = 1, Fig. 2c slip: pitchforks and the turning branches")
    axes[1].set_title("bias torque 1e-7: the turning branch folds (LP)")
    save_figure(fig, OUT / "bifurcation_diagram.png", dpi=110)
    save_figure(curve.plot(flags=grid), OUT / "bp_curve.png", dpi=110)
    plt.close("all")
    write_json(OUT / "results.json", results, default=_plain)
    (OUT / "report.md").write_text(_report(results))
    return results


def _plain(v):
    if isinstance(v, complex):
        return [v.real, v.imag]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return str(v)


def _report(results: dict) -> str:
    L = [
        "# Bifurcations of the Fig. 2 sleigh's gait\n",
        "| branch | kind | A | multipliers | AUTO-07p A | rel. difference |",
        "|---|---|---|---|---|---|",
    ]
    for r in results["special_points"]:
        mu = ", ".join(f"{m:.10g}" for m in r["multipliers_real"])
        L.append(
            f"| {r['branch']} | {r['kind']} | {r['value']:.12g} | {mu} | "
            f"{r.get('auto_A', 'n/a')} | {r.get('relative_difference', 'n/a')} |"
        )
    L.append("\n![diagram](bifurcation_diagram.png)\n\n![BP curve](bp_curve.png)\n")
    for t in results["turning"]:
        L.append(
            f"- turning gait: rate {t['turning_rate_continuation']:.8g} "
            f"(simulated {t['turning_rate_simulated']:.8g}), radius "
            f"{t['radius_continuation']:.8g} (simulated {t['radius_simulated']:.8g})"
        )
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
