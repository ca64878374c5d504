"""Study: which mean speeds can speed tracking reach, and at what torque?

The mean speed (18) of the limit cycle rises with the torque amplitude A, peaks and
falls (the heading oscillation grows until cos(phi) averages out). For the Fig. 2
sleigh this maps the peak speed and its amplitude against the forcing frequency,
and checks the amplitude that speed tracking returns for v = 0.2 by direct
simulation at each frequency.

Run: python studies/speed_tracking_range.py [--quick]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import swimopt as so
from swimopt.app.io import write_json
from swimopt.app.plotting import pyplot, save_figure

OUT = Path("runs/speed_tracking_range")
SLEIGH = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
V_REF = 0.2


def main(quick: bool = False) -> dict:
    plt = pyplot()

    OUT.mkdir(parents=True, exist_ok=True)
    omegas = np.geomspace(0.3, 5.0, 5 if quick else 16)
    rows = []
    for Omega in omegas:
        peak = so.peak_speed(SLEIGH, Omega=float(Omega))
        row = {"Omega": float(Omega), "peak_speed": peak.speed, "A_peak": peak.A}
        if V_REF < peak.speed:
            lc = so.amplitude_for_speed(SLEIGH, V_REF, Omega=float(Omega))
            traj = so.simulate(SLEIGH, lc.torque, 150 * lc.period)
            row |= {
                "A_for_v_ref": lc.torque.A,
                "simulated_speed": traj.mean_speed(),
                "tracking_error": abs(traj.mean_speed() - V_REF) / V_REF,
            }
        rows.append(row)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].semilogx(omegas, [r["peak_speed"] for r in rows], "o-")
    axes[0].axhline(V_REF, ls="--", color="gray")
    axes[0].set_xlabel("Omega")
    axes[0].set_ylabel("peak mean speed (18)")
    axes[1].semilogx(omegas, [r["A_peak"] for r in rows], "o-", label="A at the peak")
    axes[1].semilogx(
        [r["Omega"] for r in rows if "A_for_v_ref" in r],
        [r["A_for_v_ref"] for r in rows if "A_for_v_ref" in r],
        "s-",
        label=f"A for v = {V_REF}",
    )
    axes[1].set_xlabel("Omega")
    axes[1].set_ylabel("A")
    axes[1].legend()
    fig.tight_layout()
    save_figure(fig, OUT / "speed_tracking_range.png", dpi=120, tight=False)
    plt.close(fig)
    write_json(OUT / "results.json", rows)
    lines = [
        "# Reachable mean speeds",
        "",
        "| Omega | peak speed | A at peak | A for v=0.2 | simulated v | error |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['Omega']:.3f} | {r['peak_speed']:.4f} | {r['A_peak']:.3f} | "
            f"{r.get('A_for_v_ref', float('nan')):.4f} | "
            f"{r.get('simulated_speed', float('nan')):.5f} | "
            f"{r.get('tracking_error', float('nan')):.1e} |"
        )
    lines += ["", "![range](speed_tracking_range.png)", ""]
    (OUT / "report.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return {"rows": rows}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    main(quick=parser.parse_args().quick)
