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
5. On the foil (panel-method free swimmer, its own surrogate from ``identify_foil``, the
   settings in problems/gait_max_speed.toml and problems/turn_optimal.toml): the
   surrogate's maximum-speed waveforms of peak torque A (free phase, phase anchored to the
   identification's cosine, band-limited to 3 harmonics, a one-harmonic waveform of free
   phase) played open loop on the foil next to the cosine A cos(Omega t) (the
   identification run itself), each gain predicted and measured; the cosine of the
   anchored optimum's fundamental amplitude (the amplitude effect alone); and the
   surrogate's optimal turn on the foil open loop and closed loop (its torque as
   feedforward plus the integral law about its planned heading) beside the integral law
   (19)-(20) alone, K_I of both designed on the foil's identified steering response.

Measured on the foil (``--quick``, 14 periods, cosine 8.1 N m/m: 0.13604 m/s). Max speed,
predicted / foil gain: free phase +109.1% / +41.1% (38%): the optimizer shifts the square
wave against the prescribed slip, which the foil's slip (caused by its own motion) would
follow; a one-harmonic waveform of free phase (a shifted cosine) +37.8% / +0.3%; anchored
phase +45.1% / +42.0% (93%); anchored, 3 harmonics +24.6% / +20.8% (85%); re-identified on
the cosine and on the cosine of the optimum's fundamental (10.313) +43.8% / +42.0% (96%);
that cosine alone +44.0% / +37.1%. Turn (90 deg at 0.109 m/s, |tau| <= 8.1), settling to
2 deg on the foil: the optimal turn open loop never (27.5 deg); the integral law with the
surrogate's K_I = 0.175 never (68.7 deg at 20 s); with K_I = 1.203 from the foil's steering
response 13.19 s; the optimal turn plus the same integral law about its plan 10.84 s.

Writes runs/optimal_gaits/ (results.json, tradeoff.nc, figures, report.md). Run:
``python studies/optimal_gaits.py [--quick] [--no-foil] [--parts foil]``. The foil part
costs about 10 minutes on a quiet machine (6 gait runs of 14-16 periods, a steering
experiment of 14 and 3 turns of 30 periods).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from swimopt.app.io import write_json
from swimopt.app.plotting import pyplot, save_figure
from swimopt.optimal import optimize_gait, simulate_gait
from swimopt.optimal.pareto import tradeoff_curves
from swimopt.optimal.turn import optimal_turn
from swimopt.optimal.turn_comparison import compare_turn
from swimopt.sleigh import SleighParams, Slip

plt = pyplot()  # the app's Agg pyplot (no backend chosen here)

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
            "v_replayed": rep.mean_speed,
            "replay_rel_error": rep.mean_speed / g.mean_speed - 1,
            "multipliers_abs": np.abs(g.multipliers).tolist(),
            "status": g.status,
            "iterations": g.stats["iterations"],
            "wall_time_s": wall,
        }
        save_figure(g.plot(), out / f"max_speed_{name}.png", dpi=110, tight=False)
        g.save(out, f"max_speed_{name}")
    return res


def cost_of_transport(out: Path) -> dict:
    res = {}
    for name, slip in SLIPS.items():
        g = optimize_gait(
            FIG2, Omega=1.0, tau_max=1.0, slip=slip, objective="min_cost_of_transport",
            v_ref=0.2,
        )  # fmt: skip
        rep, rep_c = simulate_gait(g), simulate_gait(g.baseline)
        res[name] = {
            "cot_optimized": g.cost_of_transport,
            "cot_cosine": g.baseline.cost_of_transport,
            "saving": g.gain,
            "cot_optimized_replayed": rep.mean_power / rep.mean_speed,
            "cot_cosine_replayed": rep_c.mean_power / rep_c.mean_speed,
            "peak_torque": g.peak_torque,
            "cosine_A": float(g.baseline.controls[0]),
        }
        save_figure(g.plot(), out / f"min_cot_{name}.png", dpi=110, tight=False)
    return res


def tradeoff(out: Path, quick: bool) -> dict:
    taus = [1.0] if quick else [0.6, 1.0, 1.5]
    vs = np.linspace(0.05, 0.3, 4 if quick else 8)
    tr = tradeoff_curves(FIG2, Omega=1.0, tau_max_values=taus, v_targets=vs, progress=True)
    tr.save(out)
    save_figure(tr.plot(), out / "tradeoff.png", dpi=110, tight=False)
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
            FIG2, angle=math.pi / 2, v_ref=0.2, Omega=1.0, tau_max=1.0, slip=AFFINE,
            objective=objective,
        )  # fmt: skip
        wall = time.perf_counter() - t
        cmp = compare_turn(turn, after_periods=25 if quick else 40)
        save_figure(cmp.plot(), out / f"turn_{objective}.png", dpi=110, tight=False)
        cmp.save(out, f"turn_{objective}")
        res[objective] = {
            "duration": turn.duration,
            "energy_maneuver": turn.energy,
            "wall_time_s": wall,
            "metrics": cmp.metrics,
        }
    return res


GAIT_VARIANTS = {
    # label: optimize_gait options on the foil's surrogate (its prescribed slip)
    "free phase": {},
    "anchored phase": {"anchor_phase": True},
    "anchored, 3 harmonics": {"anchor_phase": True, "control": "fourier", "harmonics": 3},
    "free phase, 1 harmonic": {"control": "fourier", "harmonics": 1},
}


def _foil_setup(quick: bool):
    from swimopt.app.problems import load_problem
    from swimopt.foil.free_swimming import default_swimmer
    from swimopt.pipeline import identify_foil
    from swimopt.torque import CosineTorque

    problem = load_problem(Path(__file__).parents[1] / "problems" / "gait_max_speed.toml")
    tables = problem.runner.quick_tables(problem.tables) if quick else problem.tables
    check = tables["foil_check"]
    A, Omega, periods = check.A, 2 * math.pi, check.periods
    swimmer = default_swimmer()
    ident = identify_foil(swimmer, CosineTorque(A=A, Omega=Omega), periods=periods,
                          progress=True)  # fmt: skip
    return swimmer, ident, periods


def foil_gait(out: Path, quick: bool, setup) -> dict:
    """Each variant's waveform (peak A) on the surrogate and on the foil, open loop."""
    from swimopt.foil.free_swimming import simulate_free
    from swimopt.optimal._transcription import fundamental_rows
    from swimopt.pipeline import identify_foil
    from swimopt.sleigh import simulate
    from swimopt.torque import CosineTorque, OpenLoop

    swimmer, ident, periods = setup
    A, Omega = ident.A, ident.Omega
    T = 2 * math.pi / Omega
    P, slip = ident.params, ident.fit.slip
    v_cos = ident.foil_mean_speed
    res: dict = {
        "A": A,
        "periods": periods,
        "foil_v_cos": v_cos,
        "surrogate": P.to_dict() | {"A_y": slip.A_y, "B_y": slip.B_y},
        "variants": {},
    }
    fig, ax = plt.subplots(figsize=(6, 3.6))
    pa = ident.run.period_averages()
    ax.plot(pa.t_end, pa.mean_speed, ".-", label="cosine A cos(Omega t)")
    for label, opts in GAIT_VARIANTS.items():
        g = optimize_gait(P, Omega=Omega, tau_max=A, slip=slip, intervals=32, **opts)
        run = simulate_free(swimmer, g.controller(32), periods * T, progress=True)
        vals = np.asarray(g.controller(32).values)
        ra, rb = fundamental_rows(32)
        gain = run.mean_speed(1) / v_cos - 1
        res["variants"][label] = {
            "options": opts, "predicted_gain": g.gain, "surrogate_v": g.mean_speed,
            "foil_v": run.mean_speed(1), "foil_gain": gain,
            "fraction_of_prediction": gain / g.gain if g.gain else None,
            "fundamental_a1": float(ra @ vals), "fundamental_b1": float(rb @ vals),
            "peak_torque": g.peak_torque, "foil_orbit_repeatability": run.orbit_repeatability(),
        }  # fmt: skip
        pa = run.period_averages()
        ax.plot(pa.t_end, pa.mean_speed, ".-", label=label)
        write_json(out / "foil_gait.json", res, default=float)
    ax.set(xlabel="t [s]", ylabel="foil mean speed (18) [m/s]", title="foil, open loop")
    ax.legend(fontsize=8)
    save_figure(fig, out / "foil_gait.png", dpi=110, tight=False)
    # the amplitude effect alone: the cosine of the anchored optimum's fundamental amplitude
    a1 = res["variants"]["anchored phase"]["fundamental_a1"]
    run = simulate_free(swimmer, OpenLoop(A=a1, Omega=Omega), periods * T, progress=True)
    tr = simulate(P, CosineTorque(A=a1, Omega=Omega), 200 * T, slip=slip, points_per_period=64)
    res["cosine_at_fundamental"] = {
        "A": a1, "predicted_gain": tr.mean_speed(1) / ident.sleigh_mean_speed - 1,
        "foil_gain": run.mean_speed(1) / v_cos - 1,
    }  # fmt: skip
    res["reidentified"] = _reidentified(swimmer, ident, run, a1, periods)
    # the paper's homogeneous surrogate (Sect. 5) from the same foil run
    hom = identify_foil(swimmer, ident.torque, periods=periods, slip_model="none", run=ident.run)
    g_h = optimize_gait(hom.params, Omega=Omega, tau_max=A, intervals=32)
    res["homogeneous_surrogate"] = {
        "params": hom.params.to_dict(), "predicted_gain": g_h.gain,
        "optimum_is_square_wave": bool(np.all(np.abs(np.abs(g_h.controls) / A - 1) < 1e-3)),
    }  # fmt: skip
    write_json(out / "foil_gait.json", res, default=float)
    return res


def _reidentified(swimmer, ident, run_a1, a1: float, periods: int) -> dict:
    """One step of surrogate-based optimization: refit the surrogate on the foil's records at
    the cosine and at the cosine of the optimum's fundamental amplitude ``a1`` (one sleigh,
    (39) stacked over both gaits, each with its own trailing-edge slip), optimize again
    (anchored, the slip of the ``a1`` record), run the new optimum on the foil."""
    from swimopt.foil.free_swimming import simulate_free
    from swimopt.identify import identify_multi_gait
    from swimopt.pipeline import identify_foil
    from swimopt.sleigh import simulate
    from swimopt.torque import CosineTorque

    A, Omega = ident.A, ident.Omega
    T = 2 * math.pi / Omega
    second = identify_foil(swimmer, CosineTorque(A=a1, Omega=Omega), periods=periods, run=run_a1)
    # the paper's row weights: with identify_foil's "speed" weights (2 Omega rows at 1e-3)
    # the two gaits drive c to its bound (a degenerate fit, measured)
    mg = identify_multi_gait([ident.limit_cycle, second.limit_cycle], weights="paper")
    if mg.params is None:
        return {"status": mg.status}
    tr = simulate(mg.params, ident.torque, 200 * T, slip=mg.slips[0], points_per_period=64)
    tr2 = simulate(mg.params, second.torque, 200 * T, slip=mg.slips[1], points_per_period=64)
    g = optimize_gait(mg.params, Omega=Omega, tau_max=A, slip=mg.slips[1], anchor_phase=True)
    run = simulate_free(swimmer, g.controller(32), periods * T, progress=True)
    pred = g.mean_speed / tr.mean_speed(1) - 1
    gain = run.mean_speed(1) / ident.foil_mean_speed - 1
    return {
        "params": mg.params.to_dict(), "gait_residuals": mg.gait_residuals.tolist(),
        "slips": [sl.to_dict() for sl in mg.slips], "predicted_gain": pred,
        "surrogate_v_cos": tr.mean_speed(1), "surrogate_v_opt": g.mean_speed,
        "surrogate_speed_errors": [tr.mean_speed(1) / ident.foil_mean_speed - 1,
                                   tr2.mean_speed(1) / second.foil_mean_speed - 1],
        "foil_gain": gain, "fraction_of_prediction": gain / pred,
    }  # fmt: skip


def _foil_turn_laws(turn, P, slip, steering, t0, tf):
    """The compared laws (all saturated at turn.tau_max) and the integral law's K_I."""
    from swimopt.controllers import HeadingSchedule, IntegralHeading
    from swimopt.controllers.design import design_turn
    from swimopt.controllers.saturation import TorqueLimit
    from swimopt.optimal.turn_tracking import tracked_turn
    from swimopt.steering import steering_integral_gain

    sched = HeadingSchedule(times=(0.0, t0), headings=(0.0, turn.angle))
    lc = design_turn(P, turn.v_ref, sched, Omega=turn.Omega, method="integral", slip=slip,
                     samples_per_period=turn.samples_per_period).limit_cycle  # fmt: skip
    K = steering_integral_gain(
        steering, lc, samples_per_period=turn.samples_per_period, criterion="settling"
    ).K_I
    integral = IntegralHeading(lc.torque, K_I=K, schedule=sched,
                               samples_per_period=turn.samples_per_period)  # fmt: skip
    n_s = turn.samples_per_period
    surrogate_K = design_turn(P, turn.v_ref, sched, Omega=turn.Omega, method="integral",
                              slip=slip, samples_per_period=n_s).gain.K_I  # fmt: skip
    integral_s = IntegralHeading(lc.torque, K_I=surrogate_K, schedule=sched,
                                 samples_per_period=turn.samples_per_period)  # fmt: skip
    laws = {
        "optimal turn, open loop": turn.controller(t0),
        "integral law (19)-(20), K_I of the surrogate": TorqueLimit(
            integral_s, turn.tau_max, subdivisions=2
        ),
        "integral law (19)-(20)": TorqueLimit(integral, turn.tau_max, subdivisions=2),
        "optimal turn + integral law about its plan": tracked_turn(
            turn, t_start=t0, t_final=tf, K_I=K
        ),
    }
    return laws, K, surrogate_K


def foil_turn(out: Path, quick: bool, setup) -> dict:
    """The surrogate's optimal turn on the foil, open and closed loop, beside the integral law."""
    from swimopt.app.problems import load_problem
    from swimopt.foil.free_swimming import simulate_free
    from swimopt.optimal.turn_tracking import settling_time
    from swimopt.sleigh import simulate
    from swimopt.steering import identify_steering
    from swimopt.torque import CosineTorque

    swimmer, ident, _ = setup
    problem = load_problem(Path(__file__).parents[1] / "problems" / "turn_optimal.toml")
    s, band_deg = problem.settings, problem.tables["comparison"].band_deg
    check = problem.tables["foil_check"]
    A, Omega = ident.A, ident.Omega
    T = 2 * math.pi / Omega
    P, slip = ident.params, ident.fit.slip
    v_mean = 0.8 * ident.sleigh_mean_speed
    turn = optimal_turn(P, Omega, s, v_ref=v_mean, tau_max=A, slip=slip)
    steering = identify_steering(swimmer, CosineTorque(A=turn.A_c, Omega=Omega),
                                 offset=check.steering_offset, t_on=8 * T, t_final=14 * T,
                                 progress=True)  # fmt: skip
    k0, k1 = check.cruise_periods, check.after_periods
    t0, tf = k0 * T, (k0 + k1) * T
    laws, K, K_s = _foil_turn_laws(turn, P, slip, steering, t0, tf)
    res: dict = {
        "v_mean": v_mean, "tau_max": A, "A_cruise": turn.A_c, "surrogate_duration_s": turn.duration,
        "K_I": K, "K_I_surrogate": K_s, "steering": steering.to_dict(), "band_deg": band_deg,
        "t_switch": t0, "t_final": tf, "laws": {},
    }  # fmt: skip
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for label, law in laws.items():
        run = simulate_free(swimmer, law, tf, progress=True)
        tr = simulate(P, law, tf, slip=slip, x0=turn.cruise_state, points_per_period=64)
        kw = {"t_switch": t0, "target": turn.angle, "band_deg": band_deg}
        pa = run.period_averages()
        res["laws"][label] = {
            "foil_settling_s": settling_time(run.t, run.theta,
                                             samples_per_period=run.steps_per_period, **kw),
            "surrogate_settling_s": settling_time(tr.t, tr.theta,
                                                  samples_per_period=tr.points_per_period, **kw),
            "foil_final_mean_heading_deg": float(np.degrees(pa.mean_heading[-1])),
            "foil_peak_torque": float(np.max(np.abs(run.tau))),
        }  # fmt: skip
        ax.plot(pa.t_end, np.degrees(pa.mean_heading), ".-", label=label)
    ax.axvline(t0, color="0.6", lw=0.8)
    ax.axhline(math.degrees(s.angle), color="0.6", lw=0.8)
    ax.set(xlabel="t [s]", ylabel="foil mean heading [deg]")
    ax.legend(fontsize=7)
    save_figure(fig, out / "foil_turn.png", dpi=110, tight=False)
    write_json(out / "foil_turn.json", res, default=float)
    return res


def foil(out: Path, quick: bool) -> dict:
    setup = _foil_setup(quick)
    return {"gait": foil_gait(out, quick, setup), "turn": foil_turn(out, quick, setup)}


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
    if "foil" in results and "gait" in results["foil"]:
        lines += foil_report(results["foil"])
    return "\n".join(lines) + "\n"


def foil_report(f: dict) -> list[str]:
    g, t = f["gait"], f["turn"]
    lines = [
        f"### On the foil (its own surrogate, peak torque {g['A']:g} N m/m, "
        f"{g['periods']} periods from rest)",
        "",
        "| waveform on the surrogate | predicted gain | foil gain | foil / predicted |",
        "|---|---|---|---|",
    ]
    for label, r in g["variants"].items():
        frac = r["fraction_of_prediction"]
        lines.append(f"| {label} | {r['predicted_gain']:+.1%} | {r['foil_gain']:+.1%} | "
                     f"{'n/a' if frac is None else f'{frac:.0%}'} |")  # fmt: skip
    c = g["cosine_at_fundamental"]
    lines += [
        "",
        f"Cosine at the anchored optimum's fundamental amplitude {c['A']:.3f}: surrogate "
        f"{c['predicted_gain']:+.1%}, foil {c['foil_gain']:+.1%}. Homogeneous surrogate "
        f"(Sect. 5) predicts {g['homogeneous_surrogate']['predicted_gain']:+.1%}.",
        "",
    ]
    r = g.get("reidentified", {})
    if "predicted_gain" in r:
        lines += [
            f"Re-identified on both foil records (cosine at {g['A']:g} and at {c['A']:.3f}, one "
            f"sleigh): the anchored optimum predicted {r['predicted_gain']:+.1%}, foil "
            f"{r['foil_gain']:+.1%} ({r['fraction_of_prediction']:.0%}).",
            "",
        ]
    lines += [
        f"Turn ({t['v_mean']:.4f} m/s, |tau| <= {t['tau_max']:g}, K_I = {t['K_I']:.3f} from the "
        f"foil's steering response, gain {t['steering']['gain_rad_per_s_per_Nm']:.3f} rad/s/N m, "
        f"where not marked; the surrogate's own design {t['K_I_surrogate']:.3f}):",
        "",
        "| law | surrogate settling [s] | foil settling [s] | foil final heading [deg] |",
        "|---|---|---|---|",
    ]
    for label, r in t["laws"].items():
        lines.append(f"| {label} | {r['surrogate_settling_s']:.2f} | {r['foil_settling_s']:.2f} "
                     f"| {r['foil_final_mean_heading_deg']:.1f} |")  # fmt: skip
    return [*lines, "", "![foil gait](foil_gait.png) ![foil turn](foil_turn.png)", ""]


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
        value = run[part]()
        # re-read before writing: another run of other parts may have written meanwhile
        results = (json.loads(path.read_text()) if path.exists() else {}) | {"quick": quick}
        results[part] = value
        write_json(path, results, default=float)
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
