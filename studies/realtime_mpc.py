"""Study: the real-time iteration MPC with the sleigh EKF on the Monte Carlo turn.

The turn of ``problems/monte_carlo_turn.toml`` (designed on the nominal Fig. 3 sleigh,
mean speed 0.2, 0 -> 90 degrees at t = 100, 350 s, the MPC's settings: 8 samples per
period, 2 periods of horizon, no torque limit beyond the MPC's safety bound; the
preparation compiled, cached on disk) run by
:class:`~swimopt.controllers.realtime.RealTimeMPC` wrapped in
:class:`~swimopt.controllers.estimator.EstimatedMPC` on sleighs of the same draw
(``draw_sleighs(nominal, 1000, spread=0.2, seed=0)``): the first ``n`` of it and the
slow corner the full NMPC missed (b < 0.9 and m < 0.95: 16-22% below the target speed
in ``docs/results/monte_carlo_turn_1000``), scored by the same metrics
(``turn_metrics_batch``). Reports the worst final heading error, the |speed error| p95,
the worst settling and the wall time per sleigh against the issue's targets (0.05 deg,
1%, 30).

Writes ``runs/realtime_mpc[_quick]/``: ``report.md`` and ``results.json``.
Run: ``python studies/realtime_mpc.py [--quick] [--n 50]`` (quick: 10 + the slow corner's
first 5).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
import tomllib
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import swimopt as so  # noqa: E402
from swimopt.controllers.robustness import turn_metrics_batch  # noqa: E402

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "monte_carlo_turn.toml"
TARGETS = {"heading_deg": 0.05, "speed_p95": 0.01, "settling": 30.0}


def _setup():
    cfg = tomllib.loads(PROBLEM.read_text())
    mc = cfg["monte_carlo_turn"]
    nominal = so.SleighParams(**cfg["sleigh"])
    slip = so.Slip(**cfg["slip"])
    Omega = float(cfg["forcing"]["Omega"])
    schedule = so.HeadingSchedule.from_degrees([tuple(h) for h in mc["headings"]])
    draw = so.draw_sleighs(nominal, mc["n"], spread=mc["spread"], seed=mc["seed"])
    return cfg, mc, nominal, slip, Omega, schedule, draw


def run(n: int, n_corner: int) -> dict:
    _, mc, nominal, slip, Omega, schedule, draw = _setup()
    v_ref = float(mc["v_ref"])
    lc = so.amplitude_for_speed(nominal, v_ref, slip=slip, Omega=Omega)
    rti = so.RealTimeMPC(
        nominal, lc.torque, v_ref=v_ref, schedule=schedule, slip=slip,
        samples_per_period=mc["mpc_samples_per_period"],
        horizon_periods=mc["mpc_horizon_periods"], compiled=True,
    )  # fmt: skip
    ctrl = so.EstimatedMPC(rti, so.SleighEKF(nominal, slip=slip, Omega=Omega))
    T = 2 * math.pi / Omega
    t_final = T * math.ceil(mc["t_final"] / T - 1e-9)
    corner = [i for i, p in enumerate(draw) if p.b < 0.9 and p.m < 0.95][:n_corner]
    chosen = sorted(set(range(n)) | set(corner))
    rows, walls, feedback = [], [], []
    for i in chosen:
        p = draw[i]
        wall = time.perf_counter()
        pa = so.simulate(p, ctrl, t_final, slip=slip).period_averages()
        walls.append(time.perf_counter() - wall)
        feedback.extend(rti.stats.feedback_time)
        m = turn_metrics_batch(
            pa.t_end, pa.mean_heading, pa.mean_speed, target_deg=90.0,
            t_switch=schedule.times[-1], v_ref=v_ref, band_deg=mc["band_deg"],
            tail_periods=mc["tail_periods"],
        )  # fmt: skip
        row = {"index": i, "params": [p.m, p.b, p.c, p.I], "corner": i in corner}
        rows.append(row | {k: float(v[0]) for k, v in m.items()})
    return {"rows": rows, "wall_s": walls, "feedback_s": feedback, "load": os.getloadavg()}


def summarize(res: dict) -> dict:
    rows = res["rows"]
    h = np.array([abs(r["heading_error_deg"]) for r in rows])
    v = np.array([abs(r["speed_error"]) for r in rows])
    st = np.array([r["settling_time"] for r in rows])
    walls = np.array(res["wall_s"])
    fb = np.array(res["feedback_s"]) * 1e3
    return {
        "sleighs": len(rows),
        "corner_sleighs": sum(r["corner"] for r in rows),
        "worst_heading_error_deg": float(h.max()),
        "speed_error_abs_p95": float(np.percentile(v, 95)),
        "speed_error_abs_max": float(v.max()),
        "worst_settling": float(st.max()),
        "wall_s_per_sleigh_median": float(np.median(walls)),
        "projected_1000_sleighs_2_workers_min": float(np.mean(walls) * 1000 / 2 / 60),
        "feedback_ms_median": float(np.median(fb)),
        "feedback_ms_p95": float(np.percentile(fb, 95)),
        "load_average": res["load"][0],
    }


def report(s: dict) -> str:
    ok = {
        "heading": s["worst_heading_error_deg"] <= TARGETS["heading_deg"],
        "speed": s["speed_error_abs_p95"] <= TARGETS["speed_p95"],
        "settling": s["worst_settling"] <= TARGETS["settling"],
    }
    lines = [
        "### Real-time MPC + sleigh EKF on the Monte Carlo turn (reduced draw)",
        "",
        f"{s['sleighs']} sleighs of the 1,000-sleigh draw (seed 0, +-20% in m, b, c, I), "
        f"{s['corner_sleighs']} of them in the slow corner (b < 0.9, m < 0.95); load average "
        f"{s['load_average']:.1f} on 2 shared cores.",
        "",
        "| metric | value | target | met |",
        "|---|---|---|---|",
        f"| worst final heading error | {s['worst_heading_error_deg']:.3g} deg | 0.05 deg | "
        f"{ok['heading']} |",
        f"| abs speed error p95 | {100 * s['speed_error_abs_p95']:.3g}% | 1% | {ok['speed']} |",
        f"| abs speed error max | {100 * s['speed_error_abs_max']:.3g}% | | |",
        f"| worst settling (2 deg) | {s['worst_settling']:.3g} | 30 | {ok['settling']} |",
        f"| wall time per sleigh (median) | {s['wall_s_per_sleigh_median']:.2f} s | | |",
        f"| projected 1,000 sleighs on 2 workers | "
        f"{s['projected_1000_sleighs_2_workers_min']:.1f} min | 10 min | |",
        f"| RTI feedback median / p95 | {s['feedback_ms_median']:.3f} / "
        f"{s['feedback_ms_p95']:.3f} ms | 0.3 / 1 ms | |",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 sleighs + 5 of the slow corner")
    ap.add_argument("--n", type=int, default=None, help="first n sleighs of the draw")
    ap.add_argument("--corner", type=int, default=None, help="slow-corner sleighs added")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    n = args.n if args.n is not None else (10 if args.quick else 50)
    corner = args.corner if args.corner is not None else (5 if args.quick else 15)
    out = args.out or Path("runs") / ("realtime_mpc_quick" if args.quick else "realtime_mpc")
    out.mkdir(parents=True, exist_ok=True)
    res = run(n, corner)
    s = summarize(res)
    (out / "results.json").write_text(json.dumps({"summary": s} | res, indent=1))
    text = report(s)
    (out / "report.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
