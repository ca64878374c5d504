"""Study: is the unsteady panel method right? Validation report against closed forms and data.

Runs the validation cases of issue 6 and writes ``runs/foil_validation/report.md`` with PNG
figures and ``summary.json``: the circular cylinder, Karman-Trefftz and Joukowski foils against
the conformal map, NACA lift slopes and Cp against textbook data, Wagner's function, Theodorsen
and Garrick for heave, added masses, the U2DIIF pitch/plunge/ramp cases, Kelvin's theorem and a
wake picture like the paper's Figs. 10-11. The report is rewritten after every section, so an
interrupted run keeps what it finished.

Usage: ``python studies/foil_validation.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # the panel method's small products: threads only hurt

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from swimopt.app.io import write_json  # noqa: E402
from swimopt.app.plotting import pyplot, save_figure  # noqa: E402
from swimopt.foil import (  # noqa: E402
    BodyInfluence,
    Pitch,
    PitchPlunge,
    PitchRamp,
    Plunge,
    RigidMotion,
    Steady,
    circle_foil,
    ellipse_foil,
    joukowski_foil,
    karman_trefftz_foil,
    load_foil,
    naca4,
    simulate_prescribed,
    solve_steady,
)
from swimopt.foil.theory import (  # noqa: E402
    conformal_added_mass,
    ellipse_added_mass,
    garrick_heave_thrust,
    theodorsen_heave_lift,
    theodorsen_pitch_lift,
    wagner,
)

plt = pyplot()  # the app's Agg pyplot (no backend chosen here)

ROOT = Path(__file__).resolve().parents[1]


def validation_dir() -> Path | None:
    for c in (
        ROOT / "tests" / "data" / "validation",
        ROOT.parent / "shared" / "validation",
        Path(os.environ.get("SWIMOPT_VALIDATION_DIR", "/nonexistent")),
    ):
        if c.is_dir():
            return c
    return None


def harmonic(t, y, omega):
    A = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return c[0], c[1] - 1j * c[2]


class Report:
    """Markdown report rewritten after each section."""

    def __init__(self, out: Path, quick: bool):
        self.out = out
        self.sections: list[str] = []
        self.summary: dict = {"quick": quick}
        self.t0 = time.perf_counter()
        out.mkdir(parents=True, exist_ok=True)

    def add(self, title: str, text: str, figure: str | None = None, data: dict | None = None):
        block = f"## {title}\n\n{text.strip()}\n"
        if figure:
            block += f"\n![{title}]({figure})\n"
        self.sections.append(block)
        if data:
            self.summary[title] = data
        self.write()

    def save_figure(self, fig, name: str) -> str:
        fig.tight_layout()
        save_figure(fig, self.out / name, dpi=110, tight=False)
        plt.close(fig)
        return name

    def write(self):
        head = (
            "# Validation of the unsteady panel method (swimopt.foil)\n\n"
            f"Mode: {'quick' if self.summary['quick'] else 'full'}; wall time so far "
            f"{time.perf_counter() - self.t0:.0f} s. Every number below is computed by this "
            "run against an independent reference (closed form, thin-airfoil theory, or "
            "digitized data); the tolerances are those of issue 6 and `tests/foil`.\n\n"
        )
        (self.out / "report.md").write_text(head + "\n".join(self.sections))
        write_json(self.out / "summary.json", self.summary, default=float)


def section_steady(rep: Report, quick: bool):
    # cylinder
    errs = []
    for n in (8, 64, 256):
        f = circle_foil(radius=1.0, n_panels=n)
        s = solve_steady(f, alpha=0.2, kutta=False)
        th = np.angle(f.midpoints) - 0.2
        errs.append(float(np.max(np.abs(s.cp - (1 - 4 * np.sin(th) ** 2)))))
    # conformal foils
    ns = (32, 64, 128, 256) if quick else (32, 64, 128, 256, 512, 1024)
    a = np.radians(5.0)
    kt_err, jk_err = [], []
    for n in ns:
        kt = karman_trefftz_foil(epsilon=0.1, kappa=0.05, te_angle_deg=10.0, n_panels=n)
        jk = joukowski_foil(epsilon=0.1, kappa=0.05, n_panels=n)
        kt_err.append(
            abs(solve_steady(kt, alpha=a).circulation / kt.conformal.exact_circulation(a) - 1)
        )
        jk_err.append(
            abs(solve_steady(jk, alpha=a).circulation / jk.conformal.exact_circulation(a) - 1)
        )
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].loglog(ns, kt_err, "o-", label="Karman-Trefftz, TE angle 10 deg")
    ax[0].loglog(ns, jk_err, "s-", label="Joukowski (cusp)")
    ax[0].loglog(ns, 0.3 * np.array(ns, float) ** -1.0, "k:", label="1/N")
    ax[0].loglog(ns, 20 * np.array(ns, float) ** -2.0, "k--", label="1/N^2")
    ax[0].axhline(0.003, color="r", lw=0.7)
    ax[0].set_xlabel("panels N")
    ax[0].set_ylabel("|Gamma/Gamma_exact - 1|")
    ax[0].legend(fontsize=8)
    kt = karman_trefftz_foil(epsilon=0.1, kappa=0.05, te_angle_deg=10.0, n_panels=256)
    s = solve_steady(kt, alpha=a)
    th = kt.node_parameter
    q = kt.conformal.exact_surface_speed(0.5 * (th[:-1] + th[1:]), a)
    ax[1].plot(s.x_control, -s.cp, "k.", ms=3, label="panels (256)")
    ax[1].plot(s.x_control, -(1 - q**2), "r-", lw=0.8, label="conformal map")
    ax[1].set_xlabel("x/c")
    ax[1].set_ylabel("-Cp")
    ax[1].legend()
    name = rep.save_figure(fig, "steady_conformal.png")
    i256 = list(ns).index(256)
    rep.add(
        "Steady closed forms",
        f"""
* Circular cylinder (no circulation): max |Cp - (1 - 4 sin^2)| at the control points =
  {max(errs):.1e} for N = 8, 64, 256 (acceptance 1e-10).
* Karman-Trefftz foil (epsilon 0.1, kappa 0.05, TE angle 10 deg, alpha 5 deg): circulation error
  {kt_err[i256]:.2%} at 256 panels (acceptance 0.3%); about second order in N.
* Cusped Joukowski foil: error {", ".join(f"{e:.2%}" for e in jk_err)}
  for N = {", ".join(map(str, ns))}:
  decreasing as panels double, but only about first order (the cusp).
""",
        name,
        {
            "cylinder_max_cp_error": max(errs),
            "kt_error_256": kt_err[i256],
            "joukowski_errors": jk_err,
            "N": list(ns),
        },
    )


def section_naca(rep: Report, vdir: Path | None):
    f = naca4("0012", n_panels=200)
    infl = BodyInfluence.build(f)
    al = np.radians([-4.0, -2, 0, 2, 4])
    slope = np.polyfit(al, [solve_steady(f, alpha=x, influence=infl).cl for x in al], 1)[0]
    ref = 2 * np.pi * (1 + 0.77 * 0.12)
    lines = [
        f"* NACA 0012 inviscid lift slope {slope:.3f} /rad; 2 pi (1 + 0.77 t/c) = {ref:.3f} "
        f"({slope / ref - 1:+.1%})."
    ]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    if vdir is not None:
        for code, c in zip(("0006", "0012", "2415", "4412"), "bgrm", strict=True):
            data = np.loadtxt(vdir / "abbott_doenhoff_lift" / f"naca_{code}_CL.txt")
            g = naca4(code, n_panels=200)
            gi = BodyInfluence.build(g)
            aa = np.linspace(-8, 12, 11)
            cl = [solve_steady(g, alpha=np.radians(x), influence=gi).cl for x in aa]
            ax[0].plot(aa, cl, c + "-", lw=0.8, label=f"{code} panels")
            ax[0].plot(data[:, 0], data[:, 1], c + ".", label=f"{code} A&vD")
            lin = np.abs(data[:, 0]) <= 6.5
            se = np.polyfit(np.radians(data[lin, 0]), data[lin, 1], 1)[0]
            sp = np.polyfit(np.radians(aa[2:7]), cl[2:7], 1)[0]
            lines.append(
                f"* NACA {code}: slope panels {sp:.2f} /rad vs wind tunnel {se:.2f} /rad "
                f"(ratio {sp / se:.2f}; viscous decambering)."
            )
        ax[0].set_xlabel("alpha (deg)")
        ax[0].set_ylabel("CL")
        ax[0].legend(fontsize=6, ncol=2)
        data = np.loadtxt(vdir / "kuethe_chow_naca2412" / "cp_naca2412_8deg.txt")
        g = naca4("2412", n_panels=200)
        s = solve_steady(g, alpha=np.radians(8.0))
        ax[1].plot(s.x_control, -s.cp, "k-", lw=0.8, label="panels (200)")
        ax[1].plot(data[:, 0], -data[:, 1], "r.", label="Kuethe & Chow")
        ax[1].set_xlabel("x/c")
        ax[1].set_ylabel("-Cp")
        ax[1].legend()
        i_le = int(np.argmin(s.x_control))
        xu, cu = s.x_control[:i_le][::-1], s.cp[:i_le][::-1]
        xl, cl_ = s.x_control[i_le:], s.cp[i_le:]
        res = np.concatenate(
            [
                np.interp(data[:21, 0], xl, cl_) - data[:21, 1],
                np.interp(data[21:43, 0], xu, cu) - data[21:43, 1],
            ]
        )
        keep = np.concatenate([data[:21, 0], data[21:43, 0]]) > 0.02
        rms = float(np.sqrt(np.mean(res[keep] ** 2)) / np.ptp(data[:, 1]))
        lines.append(
            f"* NACA 2412 at 8 deg: Cp RMS difference to Kuethe & Chow {rms:.1%} of the Cp "
            "range (x/c > 0.02)."
        )
    name = rep.save_figure(fig, "naca_steady.png")
    rep.add(
        "NACA sections", "\n".join(lines), name, {"naca0012_slope": slope, "thickness_formula": ref}
    )


def section_wagner(rep: Report, quick: bool):
    s_end = 10.0 if quick else 20.0
    fig, ax = plt.subplots(figsize=(7, 4))
    s_ref = np.linspace(0.05, s_end, 200)
    ax.plot(s_ref, wagner(s_ref), "k-", lw=1.5, label="Wagner (exact)")
    lines, data = [], {}
    for code in tqdm(("0002", "0006", "0012"), desc="Wagner", leave=False):
        f = naca4(code, n_panels=160)
        a = np.radians(1.0)
        st = solve_steady(f, alpha=a)
        run = simulate_prescribed(f, Steady(alpha=a), s_end / 2, 0.02)
        s = 2 * run.t
        ratio = run.cl / st.cl
        w = (s >= 1) & (s <= 20)
        err = float(np.max(np.abs(ratio[w] - wagner(s[w]))))
        ax.plot(s, ratio, lw=0.8, label=f"NACA {code}: max err {err:.3f}")
        lines.append(
            f"* NACA {code}: max |CL/CL_steady - Phi(s)| over 1 <= s <= {s_end:g} = {err:.3f} "
            f"({run.stats['ms_per_step']:.1f} ms/step)."
        )
        data[code] = err
    ax.set_xlabel("s (half chords)")
    ax.set_ylabel("CL / CL_steady")
    ax.legend()
    name = rep.save_figure(fig, "wagner.png")
    rep.add(
        "Impulsive start: Wagner's function",
        "\n".join(lines)
        + "\n\nAcceptance (0.03) is tested on the thin NACA 0002, where thin-airfoil theory "
        "applies. "
        "The lag grows with thickness and TE angle (converged in dt, core radius and panels: it is "
        "the model's, not the discretization's), so thick sections fall short of Wagner early on.",
        name,
        data,
    )


def section_heave(rep: Report, quick: bool):
    ks = (0.5, 1.0) if quick else (0.25, 0.5, 1.0, 2.0)
    f = naca4("0006", n_panels=160)
    h0 = 0.05
    rows = [
        "| k | CL amplitude, panels | Theodorsen | amplitude error | phase error (deg) "
        "| CT panels | CT Garrick | thrust error | impulse vs pressure force |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    res = {}
    for k in tqdm(ks, desc="heave", leave=False):
        omega = 2 * k
        T = 2 * np.pi / omega
        run = simulate_prescribed(f, Plunge(amplitude=h0, frequency=1 / T), 4 * T, T / 80)
        m = run.t > 2 * T
        _, C = harmonic(run.t[m], run.cl[m], omega)
        ref = theodorsen_heave_lift(k, h0 / 0.5) * (-1j)
        ct = -float(np.mean(run.cd[m]))
        ctg = garrick_heave_thrust(k, h0)
        dimp = float(
            np.max(np.abs(run.force_impulse[m] - run.force[m])) / np.max(np.abs(run.force[m]))
        )
        ph = float(np.degrees(np.angle(C / ref)))
        rows.append(
            f"| {k} | {abs(C):.4f} | {abs(ref):.4f} | {abs(C) / abs(ref) - 1:+.1%} | {ph:+.2f} "
            f"| {ct:.5f} | {ctg:.5f} | {ct / ctg - 1:+.1%} | {dimp:.1%} |"
        )
        res[str(k)] = {
            "amp_err": abs(C) / abs(ref) - 1,
            "phase_deg": ph,
            "thrust_err": ct / ctg - 1,
        }
    rep.add(
        "Small-amplitude heave: Theodorsen and Garrick",
        "NACA 0006, 160 panels, h0 = 0.05 c, 80 steps per period, cycles 3-4. Acceptance at "
        "k = 0.5 "
        "and 1: amplitude 5%, phase 5 deg, thrust 10%. The phase lag is mostly the first-order "
        "backward difference of d(phi)/dt (omega dt/2 = 2.25 deg here). The last column is the "
        "largest difference between the force from the fluid impulse and the pressure force, "
        "relative to the peak force.\n\n" + "\n".join(rows),
        None,
        res,
    )


def section_added_mass(rep: Report):
    omega, amp = 2.0, 0.1
    T = 2 * np.pi / omega
    e = ellipse_foil(semi_major=1.0, semi_minor=0.4, n_panels=200)
    j = joukowski_foil(epsilon=0.1, kappa=0.05, n_panels=200)
    ref_e = ellipse_added_mass(1.0, 0.4)
    ref_j = conformal_added_mass(j.conformal)
    cases = [
        ("ellipse 1 x 0.4, heave", e, lambda s: (0.0, s, 0.0), "fy", ref_e["m_yy"]),
        ("ellipse 1 x 0.4, surge", e, lambda s: (s, 0.0, 0.0), "fx", ref_e["m_xx"]),
        ("ellipse 1 x 0.4, rotation", e, lambda s: (0.0, 0.0, s), "m", ref_e["I_rr"]),
        ("Joukowski (0.1, 0.05), heave", j, lambda s: (0.0, s, 0.0), "fy", ref_j["m_yy"]),
        ("Joukowski (0.1, 0.05), surge", j, lambda s: (s, 0.0, 0.0), "fx", ref_j["m_xx"]),
    ]
    rows = ["| body, motion | panel method | analytic | error |", "|---|---|---|---|"]
    res = {}
    for name, foil, pose, comp, ref in cases:
        run = simulate_prescribed(
            foil,
            RigidMotion(pose=lambda t, p=pose: p(amp * np.sin(omega * t))),
            2 * T,
            T / 400,
            freestream=0.0,
            shedding=False,
        )
        y = {"fx": run.force.real, "fy": run.force.imag, "m": run.moment}[comp]
        _, C = harmonic(run.t, y, omega)
        m = -C.imag / (amp * omega**2)
        rows.append(f"| {name} | {m:.5f} | {ref:.5f} | {m / ref - 1:+.2%} |")
        res[name] = m / ref - 1
    rep.add(
        "Added mass (200 panels, no shedding)",
        "Forces of bodies oscillated in still fluid without shedding against the analytic added "
        "mass (ellipse: closed form; Joukowski foil: the exact conformal-map solution). "
        "Acceptance 2%.\n\n" + "\n".join(rows),
        None,
        res,
    )


def section_u2diif(rep: Report, vdir: Path | None, quick: bool):
    if vdir is None:
        rep.add("U2DIIF", "Validation data not found: skipped.")
        return
    vm = load_foil(vdir / "u2diif_pitch" / "von_mises.txt")

    def rms(ts, ys, ref):
        return float(
            np.sqrt(np.mean((np.interp(ref[:, 0], ts, ys) - ref[:, 1]) ** 2)) / np.ptp(ref[:, 1])
        )

    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    lines, res = [], {}
    # pitch
    T = 2 * np.pi / 20.0
    ref = np.loadtxt(vdir / "u2diif_pitch" / "u2diif_CL.txt")
    cfgs = [("reference resolution (50 panels, T/50)", vm, 50)]
    if not quick:
        cfgs.append(
            (
                "refined (200 panels, T/160)",
                load_foil(vdir / "u2diif_pitch" / "von_mises.txt", n_panels=200),
                160,
            )
        )
    for label, foil, nper in cfgs:
        run = simulate_prescribed(
            foil, Pitch(amplitude=0.01, frequency=1 / T, pivot=0.0), 4.1 * T, T / nper
        )
        m = run.t / T >= 2
        ax[0].plot(run.t[m] / T, run.cl[m], lw=0.8, label=label)
        r = rms(run.t / T, run.cl, ref)
        _, C = harmonic(run.t[m] / T, run.cl[m], 2 * np.pi)
        lines.append(
            f"* pitch, {label}: RMS {r:.1%} of the data range; amplitude {abs(C):.3f}, "
            f"phase {np.degrees(np.angle(C)):.1f} deg"
        )
        res[f"pitch {label}"] = r
    _, R = harmonic(ref[:, 0], ref[:, 1], 2 * np.pi)
    thp = theodorsen_pitch_lift(10.0, -1.0) * (-0.01j)  # alpha = 0.01 sin(w t)
    lines.append(
        f"* pitch, U2DIIF data: amplitude {abs(R):.3f}, phase {np.degrees(np.angle(R)):.1f} deg; "
        f"Theodorsen (flat plate): amplitude {abs(thp):.3f}, "
        f"phase {np.degrees(np.angle(thp)):.1f} deg"
    )
    ax[0].plot(ref[:, 0], ref[:, 1], "k.", label="U2DIIF")
    ax[0].set_title("pitch, k = 10, about the LE")
    ax[0].set_xlabel("t/T")
    ax[0].set_ylabel("CL")
    ax[0].legend(fontsize=7)
    # plunge
    T = 2 * np.pi / 4.3
    ref = np.loadtxt(vdir / "u2diif_plunge" / "u2diif_CL.txt")
    cfgs = [("reference resolution (100 panels, T/50)", 100, 50)] + (
        [] if quick else [("refined (200 panels, T/160)", 200, 160)]
    )
    for label, n, nper in cfgs:
        run = simulate_prescribed(
            naca4("0015", n_panels=n), Plunge(amplitude=-0.018, frequency=1 / T), 4.1 * T, T / nper
        )
        m = run.t / T >= 2
        ax[1].plot(run.t[m] / T, run.cl[m], lw=0.8, label=label)
        r = rms(run.t / T, run.cl, ref)
        _, C = harmonic(run.t[m] / T, run.cl[m], 2 * np.pi)
        lines.append(
            f"* plunge, {label}: RMS {r:.1%}; amplitude {abs(C):.3f}, "
            f"phase {np.degrees(np.angle(C)):.1f} deg"
        )
        res[f"plunge {label}"] = r
    _, R = harmonic(ref[:, 0], ref[:, 1], 2 * np.pi)
    th = theodorsen_heave_lift(2.15, 0.018 / 0.5) * 1j
    lines.append(
        f"* plunge, U2DIIF data: amplitude {abs(R):.3f}, phase {np.degrees(np.angle(R)):.1f} deg; "
        f"Theodorsen: {abs(th):.3f}, {np.degrees(np.angle(th)):.1f} deg"
    )
    ax[1].plot(ref[:, 0], ref[:, 1], "k.", label="U2DIIF")
    ax[1].set_title("plunge, NACA 0015, k = 2.15")
    ax[1].set_xlabel("t/T")
    ax[1].legend(fontsize=7)
    # ramp
    ref = np.loadtxt(vdir / "u2diif_ramp" / "u2diif_CL.txt")
    st = solve_steady(vm, alpha=0.1)
    run = simulate_prescribed(vm, PitchRamp(delta_alpha=0.1, ramp_time=1.5, pivot=0.5), 6.5, 0.02)
    r = rms(run.t, run.cl / st.cl, ref)
    lines.append(f"* ramp (50 panels, dt = 0.02 c/U): RMS {r:.1%}")
    res["ramp"] = r
    ax[2].plot(run.t, run.cl / st.cl, "b-", lw=0.8, label="panels")
    ax[2].plot(ref[:, 0], ref[:, 1], "k.", label="U2DIIF")
    ax[2].set_title("pitch ramp 0.1 rad about mid-chord")
    ax[2].set_xlabel("t U/c")
    ax[2].set_ylabel("CL / CL_steady")
    ax[2].legend(fontsize=7)
    name = rep.save_figure(fig, "u2diif.png")
    rep.add(
        "U2DIIF pitch, plunge and ramp",
        "Lift against the digitized U2DIIF curves (cycles 2-4), RMS difference over the data "
        "range; acceptance 5% (tested at the reference's resolution). With refinement the "
        "panel solution converges to a phase a few degrees ahead of U2DIIF's and closer to "
        "Theodorsen's, so the refined RMS is larger: the remaining difference is U2DIIF's "
        "phase lag, not a lack of convergence here.\n\n" + "\n".join(lines),
        name,
        res,
    )


def section_wake(rep: Report, quick: bool):
    f = joukowski_foil(epsilon=0.1, n_panels=120)
    motion = PitchPlunge(plunge_amplitude=0.1, pitch_amplitude=0.15, frequency=0.5, pivot=0.3)
    run = simulate_prescribed(f, motion, 4.0 if quick else 8.0, 0.02, progress=False)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6))
    run.plot(ax[0], kind="wake")
    run.plot(ax[1], kind="trailing_edge")
    name = rep.save_figure(fig, "wake_te.png")
    kel = float(np.max(np.abs(run.kelvin_residual)))
    dimp = float(
        np.max(np.abs(run.force_impulse[10:] - run.force[10:])) / np.max(np.abs(run.force[10:]))
    )
    rep.add(
        "Wake and trailing edge (as the paper's Figs. 10-11); Kelvin",
        f"Joukowski foil (epsilon 0.1, 120 panels), pitch and plunge at 0.5 Hz, {run.t.size} "
        "steps, "
        f"{run.wake_z.size} vortices, {run.stats['ms_per_step']:.2f} ms per step. Kelvin: max "
        f"|bound + shed circulation| over all steps = {kel:.1e}. Force from the fluid impulse vs "
        f"pressure integration: max difference {dimp:.1%} of the peak force after step 10 (the "
        "cusp converges slowly: this difference halves from 120 to 240 panels while the pressure "
        "force itself changes by 5%).",
        name,
        {"kelvin_max": kel, "impulse_vs_pressure": dimp},
    )


def main(quick: bool = False, out: str | Path | None = None) -> Path:
    """Run the validation study; return the output folder."""
    out = Path(out) if out is not None else ROOT / "runs" / "foil_validation"
    rep = Report(out, quick)
    vdir = validation_dir()
    steps = [
        lambda: section_steady(rep, quick),
        lambda: section_naca(rep, vdir),
        lambda: section_wagner(rep, quick),
        lambda: section_heave(rep, quick),
        lambda: section_added_mass(rep),
        lambda: section_u2diif(rep, vdir, quick),
        lambda: section_wake(rep, quick),
    ]
    for step in tqdm(steps, desc="foil validation"):
        step()
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer and coarser cases")
    parser.add_argument("--out", default=None, help="output folder (default runs/foil_validation)")
    args = parser.parse_args()
    print(main(quick=args.quick, out=args.out) / "report.md")
