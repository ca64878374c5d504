"""Study: why is the wake-induced fluid velocity at the trailing edge (Fig. 11) smaller than the
paper's?

Fig. 11 of the paper plots, on the free swimmer's limit cycle, the body-frame transverse velocity
of the trailing edge (TE) and "the fluid velocity at the trailing edge from the vortex wake"; the
two nearly coincide (their difference, the slip, is small). swimopt's default swimmer
(:func:`swimopt.foil.free_swimming.default_swimmer`) gives a fluid velocity of clearly smaller
amplitude. The paper prints none of its simulation settings, so each candidate is varied alone
from the default (64 panels, 32 steps per period, Gaussian core 5% of the chord, linear drag
20 N s/m^2, A = 8.1 N, 1 Hz):

* the core radius of the shed vortices (2%, 5%, 10% of the chord),
* the drag model (linear 20 N s/m^2; a quadratic drag ``C_D = 0.8`` that gives about the same
  drag at the limit-cycle speed; linear 10 N s/m^2),
* the time step (32 and 64 steps per period),
* the panel count (64 and 128).

Measured over the last forcing period: the first-harmonic amplitudes of the TE velocity
``te_body_vy`` and of the fluid velocity ``te_fluid_vy`` (free vortices, the solver's Gaussian
kernel), their ratio and phase difference, and the mean speed. At the final instant the same
frozen wake is also evaluated at the TE with the singular point-vortex kernel (no core): the
ratio of the two isolates what the core alone does to the induced velocity, for a wake that is
otherwise the same.

Findings (full run, 12 periods; ratios of first-harmonic amplitudes to the TE's):

| case | ``te_fluid_vy`` (Gaussian core) | same wake, point vortices | + vortex shed at the step |
|---|---|---|---|
| default (64 panels, 32 steps, core 5%, linear drag 20) | 0.183 | 0.249 | 0.902 |
| core 2% / 10% of the chord | 0.253 / 0.038 | 0.255 / 0.270 | 0.958 / 0.884 |
| quadratic drag C_D = 0.8 / linear drag 10 | 0.182 / 0.258 | 0.246 / 0.306 | 0.901 / 0.928 |
| 64 steps per period | 0.256 | 0.486 | 1.151 |
| 128 panels | 0.205 | 0.277 | 0.968 |

What makes the paper's two curves nearly coincide is what "the fluid velocity from the vortex
wake" includes: the vortex shed at the current step (the wake panel's circulation, about
``gamma_w / pi`` at the TE whatever the step) carries most of it; with it the ratio is 0.9-1.15
in every case, without it 0.04-0.26. The core radius is the largest of the four settings
(0.18 -> 0.25 at 2%, 0.04 at 10%), then the time step (0.26 at 64 steps) and the drag (through
the speed it sets: 0.26 at half the drag, where the foil swims 0.64 BL/s); the panel count and
the drag law at equal drag change it little (0.21, 0.18). None of these brings the free-vortex
velocity near the TE velocity, so no default setting is the cause: the difference is one of
definition (``te_fluid_vy`` excludes the wake panel).

Writes ``runs/fig11_wake_velocity/`` (``table.md``, ``results.json``). Run:
``python studies/fig11_wake_velocity.py [--quick]`` (quick: 3 periods, 40 panels, 3 cases).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from swimopt.app.io import write_json
from swimopt.controllers import OpenLoop
from swimopt.foil import RigidMotion, simulate_prescribed
from swimopt.foil.free_swimming import default_swimmer, simulate_free
from swimopt.foil.wake import direct_velocity

OUT = Path("runs/fig11_wake_velocity")
A_TORQUE, OMEGA = 8.1, 2 * math.pi


def first_harmonic(t: np.ndarray, y: np.ndarray, omega: float) -> complex:
    """Complex amplitude ``C`` of ``y ~ c0 + Re(C e^{i omega t})`` by least squares."""
    M = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c = np.linalg.lstsq(M, y, rcond=None)[0]
    return complex(c[1], -c[2])


def replay_kernels(run, swimmer, n_last: int) -> dict[str, np.ndarray]:
    """The free swimmer's recorded motion replayed as a prescribed motion (same dt, same core),
    with the wake kept at every step: the body-frame transverse velocity at the TE over the last
    ``n_last`` steps from the free vortices (those shed before the step, as in
    ``te_fluid_vy``) with the Gaussian core, with point vortices (no core) at the same
    positions, and with point vortices plus the vortex shed at the step (the wake panel's
    circulation, concentrated at its midpoint).
    """
    t = run.t
    dt = t[1] - t[0]
    e = np.exp(1j * run.theta)
    vi = (run.u_x + 1j * run.v) * e  # inertial velocity of the body-frame origin

    def pose(s):
        return (np.interp(s, t, run.x), np.interp(s, t, run.y), np.interp(s, t, run.theta))

    def velocity(s):
        return (np.interp(s, t, vi.real), np.interp(s, t, vi.imag), np.interp(s, t, run.omega))

    rep = simulate_prescribed(swimmer.body, RigidMotion(pose=pose, velocity=velocity), t[-1], dt,
                              freestream=0.0, density=swimmer.density,
                              core_radius=swimmer.core_radius, wake_every=1)  # fmt: skip
    z_te = np.array([swimmer.body.trailing_edge])
    out = {k: np.zeros(n_last) for k in ("gauss", "point", "point_with_new", "replay_check")}
    for j, snap in enumerate(rep.wake_snapshots[-n_last:]):
        _, x, y, th, wz, wg = snap
        zb = (wz - complex(x, y)) * np.exp(-1j * th)
        out["gauss"][j] = direct_velocity(z_te, zb[:-1], wg[:-1], swimmer.core_radius)[0].imag
        out["point"][j] = direct_velocity(z_te, zb[:-1], wg[:-1], 1e-9 * swimmer.chord)[0].imag
        out["point_with_new"][j] = direct_velocity(z_te, zb, wg, 1e-9 * swimmer.chord)[0].imag
    out["replay_check"] = rep.te_wake_vy[-n_last:]
    return out


def one_case(label: str, periods: int, *, n_panels: int, steps: int, **overrides) -> dict:
    sw = default_swimmer(n_panels=n_panels, **overrides)
    run = simulate_free(sw, OpenLoop(A=A_TORQUE, Omega=OMEGA), periods * 2 * math.pi / OMEGA,
                        steps_per_period=steps)  # fmt: skip
    last = slice(run.t.size - 1 - steps, run.t.size)
    t = run.t[last]
    cb = first_harmonic(t, run.te_body_vy[last], OMEGA)
    cw = first_harmonic(t, run.te_fluid_vy[last], OMEGA)
    rk = replay_kernels(run, sw, steps + 1)
    amp = {k: abs(first_harmonic(t, v, OMEGA)) / abs(cb) for k, v in rk.items()}
    row = {
        "case": label,
        "n_panels": n_panels,
        "steps_per_period": steps,
        "core_over_chord": sw.core_radius / sw.chord,
        "drag_linear": sw.drag_linear,
        "drag_coefficient": sw.drag_coefficient,
        "te_body_amp_bl_s": abs(cb) / sw.chord,
        "te_fluid_amp_bl_s": abs(cw) / sw.chord,
        "ratio_fluid_over_body": abs(cw) / abs(cb),
        "phase_fluid_minus_body_deg": math.degrees(np.angle(cw / cb)),
        "slip_ptp_over_te_ptp": float(np.ptp(run.slip[last]) / np.ptp(run.te_body_vy[last])),
        "mean_speed_bl_s": float(run.period_averages().mean_speed[-1] / run.chord),
        "replay_gauss_ratio": amp["gauss"],
        "replay_point_ratio": amp["point"],
        "replay_point_with_new_ratio": amp["point_with_new"],
        "replay_mismatch": float(
            np.max(np.abs(rk["gauss"] - run.te_fluid_vy[last])) / np.ptp(run.te_body_vy[last])
        ),
        "wall_time_s": run.stats["wall_time_s"],
    }
    print(
        f"{label:28s} ratio {row['ratio_fluid_over_body']:.3f} phase "
        f"{row['phase_fluid_minus_body_deg']:+6.1f} deg  v {row['mean_speed_bl_s']:.3f} BL/s  "
        f"point {row['replay_point_ratio']:.3f} +new {row['replay_point_with_new_ratio']:.3f} "
        f"(replay {row['replay_mismatch']:.1e})  ({row['wall_time_s']:.0f} s)",
        flush=True,
    )
    return row


def cases(quick: bool) -> tuple[int, list[tuple[str, dict]]]:
    n = 40 if quick else 64
    periods = 3 if quick else 12
    base = {"n_panels": n, "steps": 32}
    out = [
        ("default", base),
        ("core 2% chord", {**base, "core_radius": 0.02 * 0.36}),
        ("quadratic drag C_D=0.8", {**base, "drag_linear": 0.0, "drag_coefficient": 0.8}),
    ]
    if not quick:
        out += [
            ("core 10% chord", {**base, "core_radius": 0.10 * 0.36}),
            ("linear drag 10", {**base, "drag_linear": 10.0}),
            ("64 steps/period", {**base, "steps": 64}),
            ("128 panels", {**base, "n_panels": 128}),
        ]
    return periods, out


def table(rows: list[dict]) -> str:
    head = (
        "| case | fluid/TE amplitude | phase (deg) | slip ptp / TE ptp | mean speed (BL/s) | "
        "same wake, point vortices | + the vortex shed at the step | replay mismatch |\n"
        "|---|---|---|---|---|---|---|---|\n"
    )
    body = "".join(
        f"| {r['case']} | {r['ratio_fluid_over_body']:.3f} | "
        f"{r['phase_fluid_minus_body_deg']:+.1f} | {r['slip_ptp_over_te_ptp']:.3f} | "
        f"{r['mean_speed_bl_s']:.3f} | {r['replay_point_ratio']:.3f} | "
        f"{r['replay_point_with_new_ratio']:.3f} | {r['replay_mismatch']:.1e} |\n"
        for r in rows
    )
    return head + body


def main(quick: bool = False, out_dir: Path | str = OUT) -> dict:
    periods, cs = cases(quick)
    rows = [one_case(label, periods, **kw) for label, kw in cs]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = {"quick": quick, "periods": periods, "A_N": A_TORQUE, "Omega": OMEGA, "rows": rows}
    write_json(out / "results.json", result)
    (out / "table.md").write_text(table(rows))
    print(table(rows))
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    main(quick=ap.parse_args().quick)
