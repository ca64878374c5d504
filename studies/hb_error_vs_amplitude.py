"""Study: how does the error of the paper's one-term harmonic balance grow with the
forcing amplitude?

For the Fig. 2 sleigh (m = 1, b = 1, c = 0.5, I = 1) at several forcing frequencies,
the one-term balance (13)-(15) is compared with the exact periodic orbit, computed
by a 10-harmonic balance (which the test suite checks against long simulations to
1e-6). Reported: the relative errors of the mean speed (18) and of u_c, and the
one-term ansatz's own residual, against A.

Run: python studies/hb_error_vs_amplitude.py [--quick]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import swimopt as so
from swimopt.app.io import write_json
from swimopt.app.plotting import pyplot, save_figure

OUT = Path("runs/hb_error_vs_amplitude")
SLEIGH = so.SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)


def main(quick: bool = False) -> dict:
    plt = pyplot()

    OUT.mkdir(parents=True, exist_ok=True)
    omegas = [0.5, 1.0, 2.0] if quick else [0.5, 1.0, 2.0, 4.0]
    amplitudes = np.geomspace(0.05, 5.0, 8 if quick else 30)
    results = {}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for Omega in omegas:
        rows = []
        exact = None
        for A in amplitudes:
            torque = so.CosineTorque(A=float(A), Omega=Omega)
            one = so.harmonic_balance(SLEIGH, torque)
            try:
                exact = so.harmonic_balance(SLEIGH, torque, harmonics=10, guess=exact or one)
            except so.ConvergenceError:
                break
            rows.append(
                {
                    "A": float(A),
                    "u_c_error": abs(one.u_c - exact.u_c) / abs(exact.u_c),
                    "speed_error": abs(one.mean_speed - exact.mean_speed) / abs(exact.mean_speed),
                    "ode_residual": one.ode_residual(),
                }
            )
        results[str(Omega)] = rows
        a = [r["A"] for r in rows]
        axes[0].loglog(a, [r["speed_error"] for r in rows], "o-", ms=3, label=f"Omega={Omega:g}")
        axes[1].loglog(a, [r["ode_residual"] for r in rows], "o-", ms=3, label=f"Omega={Omega:g}")
    axes[0].set_xlabel("A")
    axes[0].set_ylabel("relative error of the mean speed (18)")
    axes[1].set_xlabel("A")
    axes[1].set_ylabel("one-term ODE residual")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("One-term harmonic balance against the exact orbit (K = 10)")
    fig.tight_layout()
    save_figure(fig, OUT / "hb_error_vs_amplitude.png", dpi=120, tight=False)
    plt.close(fig)
    # the amplitude at which the one-term speed error first exceeds 1%
    summary = {}
    for Omega, rows in results.items():
        over = [r["A"] for r in rows if r["speed_error"] > 0.01]
        summary[Omega] = {
            "A_at_1pct_speed_error": over[0] if over else None,
            "max_A_solved": rows[-1]["A"] if rows else None,
        }
    out = {"results": results, "summary": summary}
    write_json(OUT / "results.json", out)
    lines = [
        "# One-term HB error against forcing amplitude",
        "",
        "| Omega | A where the mean-speed error first exceeds 1% |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v['A_at_1pct_speed_error']} |" for k, v in summary.items()]
    lines += ["", "![errors](hb_error_vs_amplitude.png)", ""]
    (OUT / "report.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    main(quick=parser.parse_args().quick)
