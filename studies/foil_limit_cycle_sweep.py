"""Study: does the free-swimming foil reach a figure-8 limit cycle at every forcing?

The paper (end of Sect. 4): "We ran simulations for a range of forcing amplitudes and
frequencies to find that such a limit cycle exists in all cases." Here the default swimmer
(:func:`swimopt.foil.free_swimming.default_swimmer`: 36 cm x 14 cm Joukowski foil, neutrally
buoyant in water) is run from rest at a few torque amplitudes ``A`` (N m per metre of span) and
frequencies ``f`` (Hz). A case has a limit cycle when, over the last periods,

* the orbit repeats to within 1% from period to period (``FreeSwimRun.orbit_repeatability``),
* omega's dominant harmonic is the forcing frequency with a mean below 2% of its amplitude,
* u_x's dominant oscillation is at twice the forcing frequency about a positive mean.

Writes runs/foil_limit_cycle_sweep/ (results.json, sweep.png). Run:
``python studies/foil_limit_cycle_sweep.py [--quick]``
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from swimopt.app.io import write_json
from swimopt.app.plotting import pyplot, save_figure
from swimopt.controllers import OpenLoop
from swimopt.foil.analysis import figure_eight_checks
from swimopt.foil.free_swimming import default_swimmer, simulate_free

OUT = Path("runs/foil_limit_cycle_sweep")


def classify(checks: dict) -> bool:
    """The three criteria of the module docstring."""
    return (
        checks["orbit_repeatability"] < 0.01
        and checks["omega_dominant_harmonic"] == 1
        and checks["omega_mean_over_amplitude"] < 0.02
        and checks["u_x_dominant_harmonic"] == 2
        and checks["u_x_mean_m_s"] > 0
    )


def main(quick: bool = False) -> dict:
    if quick:
        amplitudes, frequencies, periods, panels = (6.0, 8.1), (1.0,), 16, 48
    else:
        amplitudes, frequencies, periods, panels = (4.0, 8.1, 12.0), (0.75, 1.0, 1.25), 40, 64
    sw = default_swimmer(n_panels=panels)
    OUT.mkdir(parents=True, exist_ok=True)
    cases = []
    for f in frequencies:
        for A in amplitudes:
            Om = 2 * math.pi * f
            run = simulate_free(sw, OpenLoop(A=A, Omega=Om), periods / f, steps_per_period=32)
            ch = figure_eight_checks(run, periods=1)
            pa = run.period_averages()
            cases.append(
                {
                    "A_N": A,
                    "frequency_Hz": f,
                    "periods": periods,
                    "limit_cycle": classify(ch),
                    **ch,
                    "mean_speed_bl_per_s": float(pa.mean_speed[-1] / run.chord),
                    "wall_time_s": run.stats["wall_time_s"],
                    "mean_iterations": run.stats["mean_iterations"],
                }
            )
            print(
                f"f={f:g} Hz A={A:g} N: limit cycle {cases[-1]['limit_cycle']}, repeat "
                f"{100 * ch['orbit_repeatability']:.2f}%, v = "
                f"{cases[-1]['mean_speed_bl_per_s']:.3f} BL/s"
            )
    result = {
        "quick": quick,
        "n_panels": panels,
        "cases": cases,
        "all_have_limit_cycles": all(c["limit_cycle"] for c in cases),
    }
    write_json(OUT / "results.json", result, default=float)
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(5, 4))
    for f in frequencies:
        cs = [c for c in cases if c["frequency_Hz"] == f]
        ax.plot(
            [c["A_N"] for c in cs], [c["mean_speed_bl_per_s"] for c in cs], "o-", label=f"{f:g} Hz"
        )
        for c in cs:
            if not c["limit_cycle"]:
                ax.plot(c["A_N"], c["mean_speed_bl_per_s"], "rx", ms=10)
    ax.set_xlabel("A [N m/m]")
    ax.set_ylabel("mean speed on the limit cycle [BL/s]")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, OUT / "sweep.png", dpi=120, tight=False)
    plt.close(fig)
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
