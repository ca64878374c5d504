"""Study: optimal gaits and optimal turns on the sleigh, and whether they carry over to the foil.

1. Fig. 2 sleigh (m = 1, b = 1, c = 0.5, I = 1, Omega = 1), tau_max = 1, homogeneous and
   affine slip (A_y = B_y = 0.03): the maximum-speed waveform against the best cosine,
   replayed by direct simulation, with its Floquet multipliers.
2. The minimum cost-of-transport gait at the speed of the paper's turn (0.2) against the
   cosine that swims at 0.2.
3. Trade-off curves: cost of transport against speed, optimized and cosine, for several
   torque limits (saved as a netCDF dataset).
4. The minimum-time and minimum-energy 90 degree turn at mean speed 0.2 (affine slip)
   against the integral law (19)-(20) and the MPC under the same limit, all simulated.
5. On the foil (panel-method free swimmer, its own surrogate from ``identify_foil``): the
   surrogate's maximum-speed waveform of peak torque A played open loop on the foil next to
   the cosine A cos(Omega t) (the identification run itself), and the surrogate's optimal
   turn replayed on the foil. Reported: the gain the surrogate predicts and the one the
   foil shows.

Writes runs/optimal_gaits/ (results.json, tradeoff.nc, figures, report.md). Run:
``python studies/optimal_gaits.py [--quick] [--no-foil]``. The foil part costs minutes
(quick: 14 + 14 + 20 periods of the foil).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from swimopt.optimal import optimize_gait, simulate_gait
from swimopt.optimal.pareto import tradeoff_curves
from swimopt.optimal.turn import optimal_turn
from swimopt.optimal.turn_comparison import compare_turn
from swimopt.sleigh import SleighParams, Slip

OUT = Path("runs/optimal_gaits")
FIG2 = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
AFFINE = Slip(A_y=0.03, B_y=0.03)
SLIPS = {"homogeneous": None, "affine": AFFINE}


def max_speed(out: Path) -> dict:
    res = {}
    for name, slip in SLIPS.items():
        t = time.perf_counter()
        g = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, slip=slip)
        wall = time.perf_counter() - t
        rep = simulate_gait(g, periods=2)
        res[name] = {
            "v_optimized": g.mean_speed,
            "v_cosine": g.baseline.mean_speed,
            "cosine_A": float(g.baseline.controls[0]),
            "gain": g.gain,
            "v_replayed": rep["mean_speed"],
            "replay_rel_error": rep["mean_speed"] / g.mean_speed - 1,
            "multipliers_abs": np.abs(g.multipliers).tolist(),
            "status": g.status,
            "iterations": g.stats["iterations"],
            "wall_time_s": wall,
        }
        g.plot().savefig(out / f"max_speed_{name}.png", dpi=110)
        g.save(out, f"max_speed_{name}")
    return res


def cost_of_transport(out: Path) -> dict:
    res = {}
    for name, slip in SLIPS.items():
        g = optimize_gait(
            FIG2, Omega=1.0, tau_max=1.0, slip=slip, objective="min_cost_of_transport",
            v_target=0.2,
        )  # fmt: skip
        rep, rep_c = simulate_gait(g), simulate_gait(g.baseline)
        res[name] = {
            "cot_optimized": g.cost_of_transport,
            "cot_cosine": g.baseline.cost_of_transport,
            "saving": g.gain,
            "cot_optimized_replayed": rep["mean_power"] / rep["mean_speed"],
            "cot_cosine_replayed": rep_c["mean_power"] / rep_c["mean_speed"],
            "peak_torque": g.peak_torque,
            "cosine_A": float(g.baseline.controls[0]),
        }
        g.plot().savefig(out / f"min_cot_{name}.png", dpi=110)
    return res


def tradeoff(out: Path, quick: bool) -> dict:
    taus = [1.0] if quick else [0.6, 1.0, 1.5]
    vs = np.linspace(0.05, 0.3, 4 if quick else 8)
    tr = tradeoff_curves(FIG2, Omega=1.0, tau_max_values=taus, v_targets=vs, progress=True)
    tr.save(out)
    tr.plot().savefig(out / "tradeoff.png", dpi=110)
    ds = tr.dataset
    err = np.nanmax(np.abs(ds["sim_mean_speed"] / ds["mean_speed"] - 1).values)
    return {
        "tau_max": taus,
        "v": vs.tolist(),
        "monotone_optimized": tr.is_monotone("optimized"),
        "monotone_cosine": tr.is_monotone("cosine"),
        "max_replay_speed_rel_error": float(err),
        "points_converged": int(ds["converged"].sum()),
    }


def turns(out: Path, quick: bool) -> dict:
    res = {}
    for objective in ("min_time",) if quick else ("min_time", "min_energy"):
        t = time.perf_counter()
        turn = optimal_turn(
            FIG2, angle=math.pi / 2, v_mean=0.2, Omega=1.0, tau_max=1.0, slip=AFFINE,
            objective=objective,
        )  # fmt: skip
        wall = time.perf_counter() - t
        cmp = compare_turn(turn, after_periods=25 if quick else 40)
        cmp.plot().savefig(out / f"turn_{objective}.png", dpi=110)
        cmp.save(out, f"turn_{objective}")
        res[objective] = {
            "duration": turn.duration,
            "energy_maneuver": turn.energy,
            "wall_time_s": wall,
            "metrics": cmp.metrics,
        }
    return res


def foil(out: Path, quick: bool) -> dict:
    from swimopt.foil.free_swimming import default_swimmer, simulate_free
    from swimopt.pipeline import identify_foil

    A, Omega = 8.1, 2 * math.pi
    periods = 14 if quick else 30
    swimmer = default_swimmer()
    ident = identify_foil(swimmer, A, Omega, periods=periods, progress=True)
    P, slip = ident.params, ident.fit.slip
    g = optimize_gait(P, Omega=Omega, tau_max=A, slip=slip, intervals=32)
    run = simulate_free(swimmer, g.controller(32), periods * 2 * math.pi / Omega, progress=True)
    v_cos_foil, v_opt_foil = ident.foil_mean_speed, run.mean_speed(1)
    res = {
        "surrogate": P.to_dict() | {"A_y": slip.A_y, "B_y": slip.B_y},
        "predicted_gain": g.gain,
        "surrogate_v_opt": g.mean_speed,
        "surrogate_v_cos": g.baseline.mean_speed,
        "foil_v_cos": v_cos_foil,
        "foil_v_opt": v_opt_foil,
        "foil_gain": v_opt_foil / v_cos_foil - 1,
        "foil_orbit_repeatability": run.orbit_repeatability(),
    }
    res["fraction_of_prediction"] = res["foil_gain"] / res["predicted_gain"]
    # the paper's homogeneous surrogate (Sect. 5) from the same foil run: its optimum is the
    # same +-A square wave up to a time shift, to which the converged foil is indifferent
    hom = identify_foil(swimmer, A, Omega, periods=periods, slip="none", run=ident.run)
    g_h = optimize_gait(hom.params, Omega=Omega, tau_max=A, intervals=32)
    square = bool(np.all(np.abs(np.abs(g_h.controls) / A - 1) < 1e-3))
    res["homogeneous_surrogate"] = {
        "params": hom.params.to_dict(),
        "predicted_gain": g_h.gain,
        "optimum_is_square_wave": square,
        "fraction_of_prediction": res["foil_gain"] / g_h.gain if square else None,
    }
    (out / "foil_gait.json").write_text(json.dumps(res, indent=2, default=float))
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for r, label in ((ident.run, "cosine A cos(Omega t)"), (run, "surrogate's max-speed waveform")):
        pa = r.period_averages()
        ax.plot(pa["t_end"], pa["mean_speed"], ".-", label=label)
    ax.set(xlabel="t [s]", ylabel="foil mean speed (18) [m/s]", title="foil, open loop")
    ax.legend(fontsize=8)
    fig.savefig(out / "foil_gait.png", dpi=110)
    # the optimal turn of the surrogate, replayed on the foil after a cruise
    v_mean = 0.8 * ident.sleigh_mean_speed
    try:
        turn = optimal_turn(P, angle=math.pi / 2, v_mean=v_mean, Omega=Omega, tau_max=A, slip=slip)
    except Exception as exc:
        res["turn_error"] = str(exc)
        return res
    k0 = 10
    T = 2 * math.pi / Omega
    n_after = 10
    run_t = simulate_free(swimmer, turn.controller(k0 * T), (k0 + n_after) * T, progress=True)
    pa = run_t.period_averages()
    h = np.degrees(pa["mean_heading"])
    res["turn"] = {
        "v_mean": v_mean,
        "surrogate_duration_s": turn.duration,
        "foil_heading_before_deg": float(h[k0 - 1]),
        "foil_heading_after_deg": float(h[-1]),
        "foil_heading_change_deg": float(h[-1] - h[k0 - 1]),
        "target_deg": 90.0,
        "foil_mean_headings_deg": h.tolist(),
    }
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(pa["t_end"], h, ".-", label="foil, optimal turn of the surrogate (open loop)")
    ax.axvline(k0 * T, color="0.6", lw=0.8)
    ax.set(xlabel="t [s]", ylabel="mean heading [deg]")
    ax.legend(fontsize=8)
    fig.savefig(out / "foil_turn.png", dpi=110)
    return res


def report(results: dict) -> str:
    m, c = results["max_speed"], results["cost_of_transport"]
    lines = [
        "## Optimal gaits and turns (studies/optimal_gaits.py)",
        "",
        "| slip | best cosine v | optimized v | gain | replayed v (rel. err.) | |mu| | status |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, r in m.items():
        lines.append(
            f"| {k} | {r['v_cosine']:.5f} (A={r['cosine_A']:.3f}) | {r['v_optimized']:.5f} | "
            f"{r['gain']:+.1%} | {r['v_replayed']:.5f} ({r['replay_rel_error']:.1e}) | "
            f"{max(r['multipliers_abs']):.3f} | {r['status']} |"
        )
    lines += ["", "| slip | CoT cosine (v=0.2) | CoT optimized | saving |", "|---|---|---|---|"]
    for k, r in c.items():
        lines.append(
            f"| {k} | {r['cot_cosine_replayed']:.5f} | {r['cot_optimized_replayed']:.5f} | "
            f"{r['saving']:+.1%} |"
        )
    lines += ["", "![max speed](max_speed_affine.png)", "![trade-off](tradeoff.png)", ""]
    for obj, r in results["turns"].items():
        lines += [f"Turn ({obj}, 90 deg at v = 0.2, affine slip, tau_max = 1):", ""]
        lines += [
            "| controller | settling [time] | lead | energy | peak tau |",
            "|---|---|---|---|---|",
        ]
        for lab, mm in r["metrics"].items():
            lines.append(
                f"| {lab} | {mm['settling_time']:.2f} | {mm['lead_time']:.2f} | "
                f"{mm['energy']:.3f} | {mm['peak_torque']:.3f} |"
            )
        lines += ["", f"![turn](turn_{obj}.png)", ""]
    if "foil" in results:
        f = results["foil"]
        lines += [
            f"Foil: max-speed waveform (peak {8.1} N/m) vs the cosine of the same peak: "
            f"surrogate predicts {f['predicted_gain']:+.1%}, the foil shows {f['foil_gain']:+.1%} "
            f"({f['fraction_of_prediction']:.0%} of the prediction).",
            "",
        ]
        if "turn" in f:
            t = f["turn"]
            lines.append(
                f"Foil replay of the surrogate's optimal turn: mean heading changed by "
                f"{t['foil_heading_change_deg']:.1f} deg (target 90).\n"
            )
    return "\n".join(lines) + "\n"


PARTS = ("max_speed", "cost_of_transport", "tradeoff", "turns", "foil")


def main(quick: bool = False, with_foil: bool = True, parts: tuple[str, ...] = PARTS) -> dict:
    """Run the study's parts (results.json is updated after each, so a rerun of one part
    keeps the others)."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "results.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    results["quick"] = quick
    run = {
        "max_speed": lambda: max_speed(OUT),
        "cost_of_transport": lambda: cost_of_transport(OUT),
        "tradeoff": lambda: tradeoff(OUT, quick),
        "turns": lambda: turns(OUT, quick),
        "foil": lambda: foil(OUT, quick),
    }
    for part in parts:
        if part == "foil" and not with_foil:
            continue
        results[part] = run[part]()
        path.write_text(json.dumps(results, indent=2, default=float))
        plt.close("all")
    if all(k in results for k in PARTS[:4]):
        (OUT / "report.md").write_text(report(results))
    return results


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-foil", action="store_true")
    ap.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS))
    a = ap.parse_args()
    main(quick=a.quick, with_foil=not a.no_foil, parts=tuple(a.parts))
