"""Study: does MPC turn the sleigh better than the integral heading law (19)-(20)?

The Fig. 3 maneuver (m = b = 1, c = 0.5, I = 1, Omega = 1, slip A_y = B_y = 0.03, mean
speed 0.2, 0 -> 90 degrees) and a sequence of turns through waypoints, each with the
integral law (gain from the averaged heading model, ``design_turn``) and with MPC,
without a torque limit and with a binding one (``tau_max`` 10% above the amplitude
that speed tracking needs); MPC also without preview under the limit, to separate
what the preview buys from what the optimization buys.

Writes to ``runs/mpc_vs_integral/``: ``metrics.csv``, ``summary.json``, ``report.md``
and the heading/speed/torque figures. ``python studies/mpc_vs_integral.py [--quick]``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
from pathlib import Path

# the MPC step is timed here: a multi-threaded BLAS spinning after the python-control
# gain design only steals the 2 shared cores from it
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402  (after the BLAS thread settings)

from swimopt.app.io import write_json  # noqa: E402
from swimopt.app.plotting import pyplot, save_figure  # noqa: E402
from swimopt.controllers.comparison import (  # noqa: E402
    plot_comparison,
    run_controllers,
    waypoint_schedule,
)
from swimopt.controllers.heading import HeadingSchedule  # noqa: E402
from swimopt.controllers.mpc import MPCWeights  # noqa: E402
from swimopt.periodic.tracking import amplitude_for_speed  # noqa: E402
from swimopt.sleigh import SleighParams, Slip  # noqa: E402

OUT = Path("runs/mpc_vs_integral")
PARAMS = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)
V_REF, OMEGA = 0.2, 1.0
# legs of about 20 length units: 100 time units each at the mean speed 0.2, longer than
# the integral law needs to settle (about 60), so every turn is judged on its own
WAYPOINTS = [(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (38.0, 28.0), (38.0, 8.0)]
T_TURN = 100.0  # the Fig. 3 switch: after both laws have settled on 0 degrees
COLUMNS = [
    ("maneuver", "maneuver", "{}"),
    ("limit", "torque limit", "{}"),
    ("controller", "controller", "{}"),
    ("settling_time_max", "settling to 2 deg (max over turns)", "{:.1f}"),
    ("overshoot_max", "overshoot [% of turn]", "{:.1%}"),
    ("lead_time_max", "leaves old band before switch", "{:.1f}"),
    ("speed_error_rms", "mean-speed error RMS", "{:.4f}"),
    ("speed_error_max", "mean-speed error max", "{:.4f}"),
    ("peak_abs_tau", "peak abs tau", "{:.4f}"),
    ("peak_abs_tau_after_startup", "peak abs tau after start-up", "{:.4f}"),
    ("torque_violation", "limit violation", "{:.2e}"),
    ("solve_time_median_ms", "solve median [ms]", "{:.2f}"),
    ("solve_time_p95_ms", "solve p95 [ms]", "{:.2f}"),
    ("step_time_median_ms", "step median [ms]", "{:.2f}"),
]


def _fmt(fmt, v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "not settled"
    return fmt.format(v)


def main(quick: bool = False, out_dir: Path | str = OUT) -> dict:
    """Run the comparison; returns the metrics rows and writes the report."""
    plt = pyplot()

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lc = amplitude_for_speed(PARAMS, V_REF, slip=SLIP, Omega=OMEGA)
    A = lc.torque.A
    tau_limit = 1.1 * A
    fig3 = HeadingSchedule.from_degrees([(0.0, 0.0), (T_TURN, 90.0)])
    wp_schedule, wp_switches = waypoint_schedule(WAYPOINTS, V_REF, t_first=20.0)
    maneuvers = [("fig3", fig3, T_TURN + (90.0 if quick else 120.0))]
    if not quick:
        maneuvers.append(("waypoints", wp_schedule, float(wp_switches[-1]) + 100.0))
    rows, figures, runs_by = [], {}, {}
    for name, schedule, t_final in maneuvers:
        for limit_name, tau_max in (("none", None), ("1.1 A", tau_limit)):
            setups = [("integral", {}), ("mpc", {})]
            if tau_max is not None:
                setups.append(("mpc (no preview)", {"preview": False}))
                if name == "fig3":
                    # ablation: an integral gain pushed to a 30 deg phase margin
                    setups.append(
                        ("integral (PM 30)", {"criterion": "phase_margin", "phase_margin": 30.0})
                    )
            runs = run_controllers(
                PARAMS, V_REF, OMEGA, schedule, t_final, slip=SLIP, tau_max=tau_max, setups=setups
            )
            runs_by[(name, limit_name)] = runs
            for r in runs:
                row = {"maneuver": name, "limit": limit_name, "controller": r.label}
                row.update({k: v for k, v in r.metrics.items() if k != "turns"})
                row["turns"] = r.metrics["turns"]
                rows.append(row)
            fig = plot_comparison(
                runs,
                schedule,
                v_ref=V_REF,
                tau_max=tau_max,
                title=f"{name}, torque limit: {limit_name}",
            )
            key = f"{name}_{'limit' if tau_max else 'free'}"
            figures[key] = out / f"{key}.png"
            save_figure(fig, figures[key], dpi=110, tight=False)
            plt.close(fig)
        if name == "waypoints":
            fig, ax = plt.subplots(figsize=(6, 5))
            for r in runs_by[(name, "1.1 A")]:
                ax.plot(r.trajectory.x, r.trajectory.y, lw=0.8, label=r.label)
            W = np.asarray(WAYPOINTS)
            ax.plot(W[:, 0], W[:, 1], "ks--", ms=5, lw=0.8, label="waypoints")
            ax.set_aspect("equal", adjustable="datalim")
            ax.legend(fontsize=8)
            ax.set_title("paths, torque limit 1.1 A")
            figures["waypoints_path"] = out / "waypoints_path.png"
            save_figure(fig, figures["waypoints_path"], dpi=110, tight=False)
            plt.close(fig)

    with (out / "metrics.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c[0] for c in COLUMNS])
        for row in rows:
            w.writerow([row.get(c[0]) for c in COLUMNS])
    from swimopt.controllers.design import integral_gain

    design = integral_gain(lc).to_dict()
    summary = {
        "A": A,
        "tau_max_binding": tau_limit,
        "u_c": lc.u_c,
        "rows": rows,
        "integral_gain_design": design,
        "figures": {k: str(v) for k, v in figures.items()},
        "quick": quick,
    }
    write_json(out / "summary.json", summary, default=float)
    (out / "report.md").write_text(_report(rows, figures, A, tau_limit, quick, design))
    return summary


def _table(rows) -> str:
    head = "| " + " | ".join(c[1] for c in COLUMNS) + " |"
    sep = "|" + "---|" * len(COLUMNS)
    lines = [head, sep]
    for row in rows:
        lines.append("| " + " | ".join(_fmt(c[2], row.get(c[0])) for c in COLUMNS) + " |")
    return "\n".join(lines)


def _report(rows, figures, A, tau_limit, quick, design) -> str:
    def get(man, lim, ctl, key):
        for r in rows:
            if (r["maneuver"], r["limit"], r["controller"]) == (man, lim, ctl):
                return r.get(key)
        return None

    f1, f2, f4 = "{:.1f}", "{:.2f}", "{:.4f}"
    mpc_rows = [r for r in rows if r["controller"].startswith("mpc")]
    med_max = max((r["solve_time_median_ms"] for r in mpc_rows), default=None)
    p95_max = max((r["solve_time_p95_ms"] for r in mpc_rows), default=None)
    s_int = get("fig3", "1.1 A", "integral", "settling_time_max")
    s_mpc = get("fig3", "1.1 A", "mpc", "settling_time_max")
    s_np = get("fig3", "1.1 A", "mpc (no preview)", "settling_time_max")
    o_int = get("fig3", "1.1 A", "integral", "overshoot_max")
    peak_int = get("fig3", "1.1 A", "integral", "peak_abs_tau")
    s_hi = get("fig3", "1.1 A", "integral (PM 30)", "settling_time_max")
    o_hi = get("fig3", "1.1 A", "integral (PM 30)", "overshoot_max")
    k_hi = get("fig3", "1.1 A", "integral (PM 30)", "K_I")
    peak_hi = get("fig3", "1.1 A", "integral (PM 30)", "peak_abs_tau")
    peak_free = get("fig3", "none", "mpc", "peak_abs_tau_after_startup")
    v_mpc = get("fig3", "1.1 A", "mpc", "speed_error_max")
    v_int = get("fig3", "1.1 A", "integral", "speed_error_max")
    v_np = get("fig3", "1.1 A", "mpc (no preview)", "speed_error_max")
    lead = get("fig3", "1.1 A", "mpc", "lead_time_max")
    tot_mpc = None if s_mpc is None or lead is None else s_mpc + lead
    text = [
        "# MPC vs the integral heading law (19)-(20)",
        "",
        f"Sleigh m = b = 1, c = 0.5, I = 1, Omega = 1, slip A_y = B_y = 0.03; mean speed 0.2 "
        f"needs A = {A:.4f} (speed tracking). Binding limit tau_max = 1.1 A = {tau_limit:.4f}. "
        f"Fig. 3 maneuver: 0 deg, then 90 deg from t = {T_TURN:g}. Waypoints "
        f"{WAYPOINTS} flown at the mean speed (legs of about 100 time units)."
        + (" **Quick run: Fig. 3 maneuver only, shortened.**" if quick else ""),
        "",
        "Settling: time after the switch until the per-period mean heading (windows "
        "[jT, (j+1)T], T = 6.28) stays within 2 deg; max over the turns. The 'leaves old band' "
        "column is how long before the switch a period mean is already off the old heading "
        "(anticipation from the preview). Solve: the NLP solve (MPC) or the law's evaluation "
        "(integral); step: the whole `command()` call. Integral law: K_I from "
        "`integral_gain` (below); MPC: 8 samples per period, 2-period horizon, IPOPT.",
        "",
        _table(rows),
        "",
        "## Integral gain from the averaged heading model (python-control)",
        "",
        f"K_I = {design['K_I']:.5f} (criterion '{design['criterion']}'): phase margin "
        f"{design['phase_margin_deg']:.1f} deg, gain margin {design['gain_margin']:.2f}, "
        f"closed-loop spectral radius {design['spectral_radius']:.5f} (time constant "
        f"{design['time_constant']:.1f}). Predicted for a 90 deg step: overshoot "
        f"{design['predicted_overshoot']:.1%}, settling to 2 deg in "
        f"{design['predicted_settling_time']:.1f}; simulated (table): overshoot "
        f"{_fmt('{:.1%}', o_int)}, settling {_fmt(f1, s_int)} (on whole periods).",
        "",
        "## Findings (Fig. 3, binding limit)",
        "",
        f"* **{'MPC settles faster' if (s_mpc or 0) < (s_int or 0) else 'MPC is not faster'}**: "
        f"{_fmt(f1, s_mpc)} time units after the switch against {_fmt(f1, s_int)} for the "
        f"integral law. Without preview MPC needs {_fmt(f1, s_np)}: the optimization alone "
        f"takes the settling from {_fmt(f1, s_int)} to {_fmt(f1, s_np)}, the preview (turning "
        "up to a period early) does the rest. Counted from the moment its mean heading "
        f"leaves the old heading, the MPC turn takes {_fmt(f1, tot_mpc)} time units.",
        f"* **The 10% limit does not bind for the integral law**: its peak |tau| is "
        f"{_fmt(f4, peak_int)} < tau_max = {tau_limit:.4f}, so the limit changes nothing for it. "
        "Its turn is slow because of its gain, not its torque: on the averaged heading loop "
        "(window delay ~T/2 and the rotational lag alpha/D ~ 7) a larger K_I loses phase "
        f"margin: the ablation 'integral (PM 30)' (K_I = {_fmt('{:.4f}', k_hi)}, peak |tau| "
        f"{_fmt(f4, peak_hi)}) overshoots by {_fmt('{:.1%}', o_hi)} and settles in "
        f"{_fmt(f1, s_hi)}, slower, not faster. The gain that settles fastest keeps "
        f"|tau_I| <= {_fmt(f4, None if peak_int is None else peak_int - A)} (peak |tau| - A).",
        "* **MPC uses the headroom differently**: it turns by reshaping the held torque "
        "waveform within the limit (not by a bias on a fixed cosine), reaching the limit "
        "during the turn; after the start-up its unlimited peak is "
        f"{_fmt(f4, peak_free)}, so 1.1 A is binding for it. It never exceeds the limit "
        "(violation 0 by construction: the held value is the torque, clipped to the bound).",
        f"* **Mean speed during the turn**: max mean-speed error {_fmt(f4, v_mpc)} for MPC "
        f"(with preview), {_fmt(f4, v_np)} without preview, {_fmt(f4, v_int)} for the integral "
        "law. Without preview MPC must turn after the switch as fast as it can and gives up "
        "speed to do it; with preview it spreads the turn and keeps the speed. Cost scales: "
        f"heading {math.degrees(MPCWeights().heading):g} deg, speed 5% of v_ref, torque 30% "
        "of A (one period of such an error costs 1).",
        f"* MPC solve time over all MPC runs: median at most {_fmt(f2, med_max)} ms, 95th "
        f"percentile at most {_fmt(f2, p95_max)} ms (the 50 Hz budget is 10 ms; this 2-core "
        "machine is shared, so the spread is partly load). `benchmarks/bench_mpc.py` "
        "compares the step with python-control's solve_ocp on the same problem.",
        "",
        "## Figures",
        "",
    ]
    for key, path in figures.items():
        text.append(f"![{key}]({Path(path).name})")
    return "\n".join(text) + "\n"


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the Fig. 3 maneuver only, shorter")
    args = ap.parse_args()
    res = main(quick=args.quick)
    print(_table(res["rows"]))
    print(f"written to {OUT}/")
