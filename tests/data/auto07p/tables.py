"""Print the README's result tables (markdown) from parsed/, raw/times.txt,
crosscheck_result.json and bench_result.json. Standard library only.

    python3 tables.py
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent


def rows(run):
    with open(HERE / "parsed" / f"{run}.csv") as f:
        return list(csv.DictReader(f))


def main():
    ref = json.loads((HERE / "parsed" / "reference_points.json").read_text())
    cc = json.loads((HERE / "crosscheck_result.json").read_text())
    ccp = {p["key"]: p for p in cc["points"]}
    print(
        "| point | Omega | A (AUTO, refined, NTST=100) | A (NTST=200) | A (scipy) | |AUTO - scipy| "
        "| AUTO's one-parameter detections (min .. max, count) "
        "| sleigh multipliers at the BP (AUTO); oscillator's | mean u_x |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in ref:
        d = [x["A"] for x in r["detections"] if x["TY"] == "BP"]
        m = r["multipliers"]
        p = ccp[r["key"]]
        print(
            f"| {r['key']} | {r['Omega']:g} | {r['A']:.11g} | {r['A_fine_mesh']:.11g} "
            f"| {p['A_crossing_scipy']:.15g} | {p['abs_difference_refined']:.1e} "
            f"| {min(d):.11g} .. {max(d):.11g} ({len(d)}) "
            f"| {m[1][0]:.11g}, {m[2][0]:.11g}; {m[3][0]:.5g} | {r['mean_u_x']:.6g} |"
        )
    print()
    if "branch_points" in cc:
        print("| run | A | AUTO sleigh multipliers | scipy | max diff | mean u_x AUTO - scipy |")
        print("| --- | --- | --- | --- | --- | --- |")
        for b in cc["branch_points"]:
            am = ", ".join(f"{z[0]:.10g}" for z in b["auto_sleigh_multipliers"])
            sm = ", ".join(f"{z[0]:.10g}" for z in b["scipy_multipliers"])
            print(
                f"| {b['run']} | {b['A']:.10g} | {am} | {sm} "
                f"| {b['max_abs_multiplier_difference']:.1e} "
                f"| {b['auto_mean_u_x'] - b['scipy_mean_u_x']:.1e} |"
            )
        print()
    times = {}
    for line in (HERE / "raw" / "times.txt").read_text().splitlines():
        t = line.split()
        times[t[0]] = t[1].split("=")[1]
    print(
        "| run | what | A from -> to | points | stable | largest mean omega | special points "
        "| wall s |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for run in (HERE / "RUNS").read_text().split():
        rs = rows(run)
        A = [float(x["A"]) for x in rs]
        sp = []
        for x in rs:
            if x["TY"] in ("BP", "LP", "PD", "TR"):
                s = f"{x['TY']} {float(x['A']):.6g}"
                if "Omega" in x:
                    s += f" (Omega {float(x['Omega']):.5g})"
                sp.append(s)
        st = sum(x["stable"] == "True" for x in rs)
        mo = max((float(x["mean_omega"]) for x in rs), key=abs)
        what = (HERE / f"c.{run}").read_text().splitlines()[0].split(": ", 1)[1]
        print(
            f"| {run} | {what} | {A[0]:.6g} -> {A[-1]:.6g} | {len(rs)} | {st}/{len(rs)} "
            f"| {mo:.2g} | {'; '.join(sp) or '-'} | {times.get(run, '?')} |"
        )
    print()
    bench = HERE / "bench_result.json"
    if bench.exists():
        b = json.loads(bench.read_text())
        print("| run | points | wall s, min (median) | user CPU s, min (median) |")
        print("| --- | --- | --- | --- |")
        for run, v in b.items():
            if run == "load_average":
                continue
            print(
                f"| {run} | {v['points']} | {v['wall_min_s']} ({v['wall_median_s']}) "
                f"| {v['user_min_s']} ({v['user_median_s']}) |"
            )
        print(f"\nload average during the benchmark: {b['load_average']}")


if __name__ == "__main__":
    main()
