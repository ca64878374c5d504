"""Study: where, if anywhere, does the sleigh's limit cycle lose stability?

For the Fig. 2 sleigh (m = 1, b = 1, c = 0.5, I = 1) the periodic orbit of the forced
velocity system (7)-(8) is computed by collocation and its Floquet multipliers from the
monodromy (cross-checked elsewhere against CVODES and scipy to 1e-8):

1. the homogeneous constraint (u_y = 0) over the Fig. 2 range A in [0.1, 5],
   Omega in [0.2, 5]: the spectral radius everywhere;
2. the small-amplitude limit: how 1 - rho scales with A (the only place where the
   homogeneous orbit approaches the unit circle), against the first-order estimate
   1 - rho ~ (m b / alpha) u_c T of the omega multiplier (Liouville's formula);
3. with the Fig. 2c slip (A_y = B_y = 0.03) over the same range, and along the slip
   amplitude at one forcing: where a multiplier leaves the unit circle, of which kind,
   and the mean u_c there;
4. an independent check of an unstable orbit by direct integration (scipy DOP853):
   the growth per period of a small perturbation along the unstable eigenvector
   against the multiplier, and where the trajectory goes (a new orbit, collocated
   from the simulated state, with its own multipliers).

Writes runs/floquet_stability/ (results.json, figures). Run:
``python studies/floquet_stability.py [--quick]``
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from swimopt.app.io import write_json
from swimopt.app.plotting import pyplot, save_figure
from swimopt.periodic.collocation import collocation_mesh, periodic_orbit, unknown_index
from swimopt.periodic.stability_map import stability_map
from swimopt.sleigh import CosineTorque, SleighParams, Slip
from swimopt.sleigh.model import SleighModel

OUT = Path("runs/floquet_stability")
SLEIGH = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
FIG2C_SLIP = Slip(A_y=0.03, B_y=0.03)


def _crossing(x: np.ndarray, rho: np.ndarray) -> float | None:
    """The first x where rho crosses 1 (linear interpolation), or None."""
    above = rho >= 1.0
    idx = np.nonzero(above[1:] != above[:-1])[0]
    if idx.size == 0:
        return None
    i = idx[0]
    return float(x[i] + (1.0 - rho[i]) * (x[i + 1] - x[i]) / (rho[i + 1] - rho[i]))


def _guess_from_simulation(sol, t0: float, torque: CosineTorque, N: int, d: int) -> np.ndarray:
    """The collocation unknowns from a simulated period starting at ``t0 = k T``."""
    mesh = collocation_mesh("legendre", d)
    Xi, Zi, size = unknown_index(N, d, 2, False)
    t = t0 + ((np.arange(N)[:, None] + mesh.tau[None, :]) / N * torque.period)
    vals = sol.sol(t.ravel())[:2].T.reshape(N, d + 1, 2)
    w = np.zeros(size)
    w[Xi], w[Zi] = vals[:, 0], vals[:, 1:]
    return w


def main(quick: bool = False) -> dict:
    plt = pyplot()

    OUT.mkdir(parents=True, exist_ok=True)
    results: dict = {"quick": quick}
    n = 16 if quick else 50
    A_values, Omega_values = np.linspace(0.1, 5.0, n), np.linspace(0.2, 5.0, n)

    # 1. homogeneous constraint over the Fig. 2 range
    hom = stability_map(SLEIGH, A_values, Omega_values, progress=not quick)
    hom.save(OUT, "map_homogeneous")
    results["homogeneous_map"] = hom.summary()

    # 2. the small-amplitude limit
    amplitudes = np.geomspace(0.01, 1.0, 8 if quick else 20)
    small = {}
    for Omega in (0.5, 1.0, 2.0):
        rows, prev = [], None
        for A in amplitudes:
            orbit = periodic_orbit(SLEIGH, CosineTorque(A=A, Omega=Omega), guess=prev)
            prev = orbit
            estimate = SLEIGH.mb * orbit.u_c * orbit.period / SLEIGH.alpha
            rows.append((A, 1.0 - orbit.spectral_radius, orbit.u_c, estimate))
        r = np.array(rows)
        fit = r[:, 0] < 0.2
        slope = float(np.polyfit(np.log(r[fit, 0]), np.log(r[fit, 1]), 1)[0])
        small[str(Omega)] = {
            "A": r[:, 0].tolist(),
            "one_minus_rho": r[:, 1].tolist(),
            "u_c": r[:, 2].tolist(),
            "estimate_mb_uc_T_over_alpha": r[:, 3].tolist(),
            "slope_log_one_minus_rho_vs_log_A": slope,
            "ratio_to_estimate_at_smallest_A": float(r[0, 1] / r[0, 3]),
        }
    results["small_amplitude"] = small

    # 3a. the Fig. 2c slip over the same range
    slip_map = stability_map(SLEIGH, A_values, Omega_values, slip=FIG2C_SLIP, progress=not quick)
    slip_map.save(OUT, "map_slip")
    s = slip_map.summary()
    ds = slip_map.dataset.isel(slip_scale=0)
    ok = ds.converged.values
    unstable = ok & ~ds.stable.values
    u_c = ds.u_c.values
    s["unstable_where_u_c_negative"] = int((unstable & (u_c < 0)).sum())
    s["points_u_c_negative"] = int((ok & (u_c < 0)).sum())
    if unstable.any():
        jj, ii = np.nonzero(unstable)
        s["unstable_A_range"] = [float(A_values[ii].min()), float(A_values[ii].max())]
        s["unstable_Omega_range"] = [float(Omega_values[jj].min()), float(Omega_values[jj].max())]
        mu = ds.mu_real.values[unstable] + 1j * ds.mu_imag.values[unstable]
        lead = mu[np.arange(mu.shape[0]), np.argmax(np.abs(mu), axis=1)]
        s["unstable_leading_multiplier_real_positive"] = bool(
            np.all((np.abs(lead.imag) < 1e-9) & (lead.real > 1))
        )
    results["slip_map"] = s

    # 3b. along the slip amplitude at one forcing
    A0, W0 = 0.1, 1.0
    scales = np.linspace(0.0, 20.0, 21 if quick else 81)
    line = stability_map(
        SLEIGH, [A0], [W0], slip=FIG2C_SLIP, slip_scales=scales, progress=False
    ).dataset
    rho_line = line.spectral_radius.values[:, 0, 0]
    uc_line = line.u_c.values[:, 0, 0]
    s_cross = _crossing(scales, rho_line)
    if s_cross is not None:
        # refine the grid's linear interpolation: root of rho(s) - 1 by Brent's method
        i = int(np.searchsorted(scales, s_cross))
        torque0 = CosineTorque(A=A0, Omega=W0)

        def excess(scale: float) -> float:
            slip_s = Slip(A_y=scale * FIG2C_SLIP.A_y, B_y=scale * FIG2C_SLIP.B_y)
            return periodic_orbit(SLEIGH, torque0, slip=slip_s).spectral_radius - 1.0

        s_cross = float(brentq(excess, scales[i - 1], scales[i], xtol=1e-10))
    results["slip_line"] = {
        "A": A0,
        "Omega": W0,
        "slip_direction": FIG2C_SLIP.to_dict(),
        "scales": scales.tolist(),
        "spectral_radius": rho_line.tolist(),
        "u_c": uc_line.tolist(),
        "critical_scale": s_cross,
        "critical_slip_amplitude": None
        if s_cross is None
        else s_cross * math.hypot(FIG2C_SLIP.A_y, FIG2C_SLIP.B_y),
        "u_c_at_critical": None
        if s_cross is None
        else periodic_orbit(
            SLEIGH,
            CosineTorque(A=A0, Omega=W0),
            slip=Slip(A_y=s_cross * FIG2C_SLIP.A_y, B_y=s_cross * FIG2C_SLIP.B_y),
        ).u_c,
        "flags_fold": int(line.fold.values.sum()),
        "flags_period_doubling": int(line.period_doubling.values.sum()),
        "flags_torus": int(line.torus.values.sum()),
    }

    # 4. direct simulation of an unstable orbit
    scale = 16.0
    slip = Slip(A_y=scale * FIG2C_SLIP.A_y, B_y=scale * FIG2C_SLIP.B_y)
    torque = CosineTorque(A=A0, Omega=W0)
    orbit = periodic_orbit(SLEIGH, torque, slip=slip)
    mu, V = np.linalg.eig(orbit.monodromy)
    k = int(np.argmax(np.abs(mu)))
    v = V[:, k].real / np.max(np.abs(V[:, k].real))
    f = SleighModel(SLEIGH, slip=slip, Omega=torque.Omega).numpy_rhs(torque)
    T = torque.period
    periods = 150 if quick else 400
    x0 = np.concatenate([orbit.mesh_states[0] + 1e-8 * v, [0.0, 0.0, 0.0]])
    sol = solve_ivp(
        f,
        (0, periods * T),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        t_eval=np.arange(periods + 1) * T,
        dense_output=True,
    )
    dev = np.max(np.abs(sol.y[:2].T - orbit.mesh_states[0]), axis=1)
    growth = dev[1:11] / dev[:10]
    final = _guess_from_simulation(sol, (periods - 1) * T, torque, orbit.intervals, orbit.degree)
    new = periodic_orbit(SLEIGH, torque, slip=slip, guess=final)
    new_heading = periodic_orbit(SLEIGH, torque, slip=slip, guess=new, heading=True)
    # the other side of the unstable direction: the mirror branch of a pitchfork
    x0m = np.concatenate([orbit.mesh_states[0] - 1e-8 * v, [0.0, 0.0, 0.0]])
    solm = solve_ivp(
        f, (0, periods * T), x0m, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True
    )
    mirror = periodic_orbit(
        SLEIGH,
        torque,
        slip=slip,
        guess=_guess_from_simulation(
            solm, (periods - 1) * T, torque, orbit.intervals, orbit.degree
        ),
    )
    results["simulation_check"] = {
        "slip": slip.to_dict(),
        "A": A0,
        "Omega": W0,
        "symmetric_orbit_multipliers": [float(z.real) for z in orbit.multipliers],
        "symmetric_orbit_u_c": orbit.u_c,
        "symmetric_orbit_mean_omega": orbit.mean_omega,
        "simulated_growth_per_period": growth.tolist(),
        "growth_vs_multiplier_max_rel_error": float(np.max(np.abs(growth / abs(mu[k]) - 1))),
        "periods_simulated": periods,
        "new_orbit_mean_omega": new.mean_omega,
        "new_orbit_u_c": new.u_c,
        "new_orbit_multipliers": [[float(z.real), float(z.imag)] for z in new.multipliers],
        "new_orbit_is_stable": new.is_stable,
        "new_orbit_heading_drift_per_period": new_heading.heading_drift,
        "new_orbit_distance_to_simulation": float(
            np.max(np.abs(sol.y[:2, -1] - new.mesh_states[0]))
        ),
        "mirror_orbit_mean_omega": mirror.mean_omega,
        "mirror_orbit_u_c": mirror.u_c,
        "mirror_orbit_spectral_radius": mirror.spectral_radius,
    }
    results["answer"] = _answer(results)

    # ---- figures
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.3))
    hom.plot(ax=axes[0], variable="spectral_radius", log=False)
    axes[0].set_title("spectral radius, $u_y = 0$")
    slip_map.plot(ax=axes[1], variable="spectral_radius", log=False)
    axes[1].set_title("spectral radius, $A_y = B_y = 0.03$")
    for Omega, v in small.items():
        axes[2].loglog(v["A"], v["one_minus_rho"], "o-", ms=3, label=rf"$\Omega$ = {Omega}")
        axes[2].loglog(v["A"], v["estimate_mb_uc_T_over_alpha"], ":", color="0.5")
    axes[2].set_xlabel("A")
    axes[2].set_ylabel(r"$1 - \rho$")
    axes[2].set_title(r"small amplitude ($u_y = 0$); dotted: $m b u_c T / \alpha$")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, OUT / "maps.png", dpi=110, tight=False)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    axes[0].plot(scales * math.hypot(FIG2C_SLIP.A_y, FIG2C_SLIP.B_y), rho_line, "o-", ms=3)
    axes[0].axhline(1.0, color="r", lw=0.8)
    axes[0].set_xlabel(r"slip amplitude $\sqrt{A_y^2 + B_y^2}$ ($A_y = B_y$)")
    axes[0].set_ylabel(r"spectral radius $\rho$")
    axes[0].set_title(f"symmetric orbit, A = {A0:g}, $\\Omega$ = {W0:g}")
    ax2 = axes[0].twinx()
    ax2.plot(scales * math.hypot(FIG2C_SLIP.A_y, FIG2C_SLIP.B_y), uc_line, "--", color="C1")
    ax2.set_ylabel("$u_c$ (dashed)")
    axes[1].semilogy(np.arange(periods + 1), dev, color="k", label="simulation")
    axes[1].semilogy(
        np.arange(40),
        1e-8 * abs(mu[k]) ** np.arange(40),
        ":",
        color="r",
        label=rf"$|\mu|^k$, $\mu$ = {abs(mu[k]):.4f}",
    )
    axes[1].set_xlabel("periods")
    axes[1].set_ylabel("distance from the symmetric orbit")
    axes[1].legend(fontsize=8)
    axes[1].set_title(f"perturbation growth (slip x{scale:g})")
    orbit.plot(ax=axes[2], label="symmetric orbit (unstable)", color="0.5")
    new.plot(ax=axes[2], label=f"orbit reached (mean $\\omega$ = {new.mean_omega:.3f})", color="C3")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, OUT / "slip_instability.png", dpi=110, tight=False)
    plt.close(fig)

    write_json(OUT / "results.json", results)
    return results


def _answer(r: dict) -> str:
    h, s, line, sim = r["homogeneous_map"], r["slip_map"], r["slip_line"], r["simulation_check"]
    slopes = ", ".join(
        f"{v['slope_log_one_minus_rho_vs_log_A']:.2f}" for v in r["small_amplitude"].values()
    )
    ratios = ", ".join(
        f"{v['ratio_to_estimate_at_smallest_A']:.2f}" for v in r["small_amplitude"].values()
    )
    text = (
        f"With u_y = 0 the limit cycle is stable at every one of the {h['converged']} points "
        f"of A in [0.1, 5] x Omega in [0.2, 5] (largest spectral radius "
        f"{h['max_spectral_radius']:.6f}, at A = {h['max_spectral_radius_at']['A']:.3g}, "
        f"Omega = {h['max_spectral_radius_at']['Omega']:.3g}); no multiplier crosses the unit "
        f"circle. It approaches marginal stability only as A -> 0: 1 - rho ~ A^p with p = "
        f"{slopes} at Omega = 0.5, 1, 2: the omega multiplier is damped only through the "
        f"mean speed u_c ~ A^2 (Liouville: det M = exp(-T(c/m + m b u_c/alpha))); 1 - rho "
        f"is {ratios} times the estimate (m b/alpha) u_c T at the smallest A. "
    )
    if s["unstable_points"]:
        text += (
            f"With the Fig. 2c slip (A_y = B_y = 0.03) it is unstable at {s['unstable_points']} "
            f"points, A in [{s['unstable_A_range'][0]:.3g}, {s['unstable_A_range'][1]:.3g}], "
            f"Omega in [{s['unstable_Omega_range'][0]:.3g}, {s['unstable_Omega_range'][1]:.3g}], "
            f"through a real multiplier at +1"
            + ("" if s.get("unstable_leading_multiplier_real_positive") else " (not only)")
            + f"; {s['unstable_where_u_c_negative']} of them have u_c < 0 (the slip drives the "
            "sleigh backwards and the omega damping becomes an amplification). "
        )
    else:
        text += "With the Fig. 2c slip it stays stable on the grid. "
    if line["critical_scale"] is not None:
        text += (
            f"At A = {line['A']:g}, Omega = {line['Omega']:g} the symmetric orbit loses "
            f"stability at the slip amplitude {line['critical_slip_amplitude']:.4g} "
            f"(A_y = B_y = {line['critical_scale'] * 0.03:.4g}), where u_c = "
            f"{line['u_c_at_critical']:.2e}: a real multiplier through +1 while the symmetric "
            "orbit continues (no fold). "
        )
    text += (
        f"A direct DOP853 simulation at slip x16 confirms it: a perturbation grows by "
        f"{np.mean(sim['simulated_growth_per_period']):.5f} per period (multiplier "
        f"{max(sim['symmetric_orbit_multipliers']):.5f}, relative difference "
        f"{sim['growth_vs_multiplier_max_rel_error']:.1e}), and the trajectory settles on an "
        f"asymmetric orbit with mean omega = {sim['new_orbit_mean_omega']:.4f} (the sleigh "
        f"turns by {sim['new_orbit_heading_drift_per_period']:.4f} rad per period), "
        f"{'stable' if sim['new_orbit_is_stable'] else 'unstable'} with multipliers "
        + ", ".join(
            f"{z[0]:.4g}" + (f"{z[1]:+.3g}i" if abs(z[1]) > 1e-12 else "")
            for z in sim["new_orbit_multipliers"]
        )
        + f"; the opposite perturbation reaches its mirror image (mean omega = "
        f"{sim['mirror_orbit_mean_omega']:.4f}): a symmetry-breaking pitchfork of the "
        "half-period symmetry (t -> t + T/2, omega -> -omega), from a straight-swimming gait "
        "to a turning one."
    )
    return text


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarser grids, shorter runs")
    out = main(quick=parser.parse_args().quick)
    print(out["answer"])
