"""The Floquet analysis report: ``swimopt report floquet FILE``. It renders the study that
:func:`swimopt.periodic.floquet_study.floquet_study` computes.

From a problem file with a ``[sleigh]`` and a ``[forcing]`` table (and optionally
``[slip]``) this writes ``report.md`` with PNG figures into a folder:

* the collocation orbit in the velocity plane, beside the one-term harmonic balance;
* its Floquet multipliers in the complex plane with the unit circle, the CVODES
  cross-check, and the multipliers of every point of the stability map;
* the stability map over ``(A, Omega)``: spectral radius, HB error, mean speed,
  with the bifurcation flags;
* a mesh-refinement table (Legendre and Radau, error at mesh points and of the
  multipliers, observed slopes against the predicted orders ``2d`` and ``2d - 1``);
* a cross-check table: collocation multipliers against CVODES and scipy (DOP853)
  integrations of the variational equations and Liouville's formula, on a set of
  homogeneous and affine parameter sets;
* the accuracy of ``K``-harmonic balance against the collocation orbit;
* (``continuation = true``) the branch in ``A`` with its special points and the turning
  branch born at the first branch point (:mod:`swimopt.app.reports.bifurcations`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..._checkpoint import DirectoryStore
from ..._validation import check_bool
from ...errors import InvalidParameterError
from ...periodic.floquet_study import FloquetSettings, FloquetStudy, floquet_study, quick_settings
from ...periodic.stability_map import CHECKPOINT_KEY, CROSSING_LABELS
from ...sleigh.params import CosineTorque
from ..io import write_json
from ..plotting import pyplot, save_figure
from .bifurcations import figures as bifurcation_figures
from .bifurcations import section as bifurcation_section
from .writer import write_report

__all__ = ["FloquetSettings", "write_floquet_report"]

#: the folder of a report's checkpoints (a finished run's record skips it)
CHECKPOINTS = "checkpoints"


# --------------------------------------------------------------------------- the report
@dataclass(frozen=True)
class FloquetResults(FloquetStudy):
    """The study the Floquet report shows (:func:`~swimopt.periodic.floquet_study.floquet_study`)
    with the problem it is of and whether it is the quick run's."""

    problem: Any = None
    quick: bool = False


def write_floquet_report(
    problem: Any, out_dir: str | Path, *, quick: bool = False, progress: bool = True
) -> Path:
    """Write the Floquet analysis of ``problem`` to ``out_dir/report.md`` (with PNGs).

    Parameters
    ----------
    problem
        A :class:`~swimopt.app.problems.Problem` with ``[sleigh]`` and ``[forcing]``; its
        settings are used if it is of kind ``floquet``, else the defaults of
        :class:`FloquetSettings`.
    out_dir
        The output folder (created).
    quick
        The quick study (:func:`~swimopt.periodic.floquet_study.quick_settings`: a coarser
        map, fewer refinement meshes and cross-check sets, shorter branches).
    progress
        Show progress bars.

    Returns
    -------
    Path
        The report's path.
    """
    check_bool("quick", quick)
    s = problem_settings(problem)
    settings = quick_settings(s) if quick else s
    out = build_floquet_report(problem, out_dir, settings, quick=quick, progress=progress)
    return out["report"]


def problem_settings(problem: Any) -> FloquetSettings:
    """The problem's ``[floquet]`` settings, or the defaults for a problem of another kind."""
    s = getattr(problem, "settings", None)
    return s if isinstance(s, FloquetSettings) else FloquetSettings()


def build_floquet_report(
    problem: Any,
    out_dir: str | Path,
    settings: FloquetSettings,
    *,
    quick: bool = False,
    progress: bool = True,
    report_name: str = "report.md",
) -> dict[str, Any]:
    """As :func:`write_floquet_report`, with the study's ``settings`` as given (``quick``
    only labels the report); the Markdown in ``out_dir/report_name``. Returns ``report``,
    ``summary``, ``figures`` and the nominal orbits (for the runner)."""
    for name, v in (("quick", quick), ("progress", progress)):
        check_bool(name, v)
    forcing = getattr(problem, "forcing", None)
    if getattr(problem, "sleigh", None) is None or not isinstance(forcing, CosineTorque):
        raise InvalidParameterError(
            "problem",
            getattr(problem, "name", problem),
            "a problem with a [sleigh] and a [forcing] table",
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    res = compute_floquet(problem, out, settings, quick=quick, progress=progress)
    figures = _figures(res, out)
    wall = time.perf_counter() - wall
    summary = _summary(res, wall)
    nom = res.nominal
    write_json(out / "refinement.json", res.ref_rows)
    write_json(out / "crosscheck.json", res.cc_rows)
    nom.orbit.save(out, "orbit")
    nom.fa.save(out, "floquet")
    report = write_report(out, _markdown(res, wall), summary=summary, name=report_name)
    return {
        "report": report,
        "summary": summary,
        "figures": figures,
        "orbit": nom.orbit,
        "orbit_slip": nom.orbit_slip,
        "stability_map": res.smap,
    }


def compute_floquet(
    problem: Any, out: Path, settings: FloquetSettings, *, quick: bool, progress: bool
) -> FloquetResults:
    """The Floquet study of ``problem`` with ``settings`` by
    :func:`~swimopt.periodic.floquet_study.floquet_study`; its stability map is saved into
    ``out`` (its checkpoint lives in ``out/checkpoints`` while it runs)."""
    store = DirectoryStore(out / CHECKPOINTS)
    P, torque = problem.sleigh, problem.forcing
    assert P is not None and isinstance(torque, CosineTorque)  # build_floquet_report checked
    study = floquet_study(P, torque, settings, slip=problem.slip, progress=progress, store=store)
    study.smap.save(out)
    store.delete(CHECKPOINT_KEY)  # the finished map is saved: its checkpoint is done
    with contextlib.suppress(OSError):  # and the store's folder, if nothing else is in it
        store.root.rmdir()
    fields = {f.name: getattr(study, f.name) for f in dataclasses.fields(study)}
    return FloquetResults(**fields, problem=problem, quick=quick)


# --------------------------------------------------------------------------- the figures
def _figures(res: FloquetResults, out: Path) -> dict[str, Path]:
    extra = {} if res.bifurcations is None else bifurcation_figures(res.bifurcations, out)
    return extra | {
        "orbit": save_figure(_plot_orbit(res), out / "orbit.png", dpi=110),
        "multipliers": save_figure(_plot_multipliers(res), out / "multipliers.png", dpi=110),
        "stability_map": save_figure(_plot_map(res), out / "stability_map.png", dpi=110),
        "refinement": save_figure(_plot_refinement(res), out / "refinement.png", dpi=110),
    }


def _plot_orbit(res: FloquetResults):
    """The collocation orbit(s) in the velocity plane beside the one-term balance."""
    plt = pyplot()
    nom, torque, slip = res.nominal, res.torque, res.slip
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    nom.orbit.plot(ax=ax, label="collocation, $u_y = 0$")
    t = np.linspace(0, nom.orbit.period, 400)
    ax.plot(
        nom.hb1.u_x(t), nom.hb1.omega(t), "--", color="C0", lw=1.2, label="one-term HB (13)-(14)"
    )
    if nom.orbit_slip is not None and slip is not None:
        nom.orbit_slip.plot(
            ax=ax, color="C3", lw=1.2, label=f"collocation, $A_y$={slip.A_y:g}, $B_y$={slip.B_y:g}"
        )
    ax.set_title(f"Periodic orbit, A = {torque.A:g}, $\\Omega$ = {torque.Omega:g}")
    ax.legend(fontsize=8)
    return fig


def _plot_multipliers(res: FloquetResults):
    """The multipliers in the complex plane: nominal, with slip, every map point."""
    plt = pyplot()
    fa, fa_slip, ds = res.nominal.fa, res.nominal.fa_slip, res.smap.dataset
    fig, ax = plt.subplots(figsize=(5, 5))
    mu_map = (ds.mu_real + 1j * ds.mu_imag).values
    pts = mu_map[ds.converged.values].ravel()
    ax.plot(pts.real, pts.imag, ".", color="0.7", ms=2, label="all map points")
    fa.plot(ax=ax)
    if fa_slip is not None:
        ax.plot(
            fa_slip.multipliers.real,
            fa_slip.multipliers.imag,
            "d",
            color="C2",
            mfc="none",
            label="collocation, with slip",
        )
    ax.set_xlim(-1.15, 1.15)
    ax.set_ylim(-1.15, 1.15)
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title("Floquet multipliers")
    return fig


def _plot_map(res: FloquetResults):
    """Spectral radius, HB error and mean speed over the map, one row per slip scale."""
    plt = pyplot()
    smap, torque = res.smap, res.torque
    n_slip = smap.dataset.sizes["slip_scale"]
    fig, axes = plt.subplots(n_slip, 3, figsize=(16, 4.3 * n_slip), squeeze=False)
    for k in range(n_slip):
        label = "" if n_slip == 1 else (" ($u_y = 0$)" if k == 0 else " (with slip)")
        smap.plot(ax=axes[k, 0], variable="spectral_radius", slip_index=k, log=False)
        axes[k, 0].set_title("spectral radius" + label)
        smap.plot(ax=axes[k, 1], variable="hb_error", slip_index=k)
        axes[k, 1].set_title("one-term HB error (max over mesh)" + label)
        smap.plot(ax=axes[k, 2], variable="mean_speed", slip_index=k, log=False)
        axes[k, 2].set_title("mean speed (18)" + label)
        for ax in axes[k]:
            ax.plot([torque.A], [torque.Omega], "*", color="r", ms=10)
    fig.tight_layout()
    return fig


def _plot_refinement(res: FloquetResults):
    """Orbit and multiplier errors against the mesh, with the predicted slopes."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for scheme, colour in (("legendre", "C0"), ("radau", "C1")):
        sub = [r for r in res.ref_rows if r["scheme"] == scheme]
        N = np.array([r["intervals"] for r in sub])
        for ax, key in zip(axes, ("state_error", "multiplier_error"), strict=True):
            e = np.array([r[key] for r in sub])
            ax.loglog(
                N,
                e,
                "o-",
                color=colour,
                label=f"{scheme} d={res.settings.refinement_degree} "
                f"(slope {res.slopes[scheme][key.split('_')[0] + '_slope']:.2f})",
            )
            order = sub[0]["order"]
            ax.loglog(
                N, e[0] * (N / N[0]) ** (-order), ":", color=colour, label=f"$N^{{-{order}}}$"
            )
    axes[0].set_title("orbit error at mesh points")
    axes[1].set_title("multiplier error (vs CVODES)")
    for ax in axes:
        ax.set_xlabel("intervals N")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- summary, text
def _summary(res: FloquetResults, wall: float) -> dict:
    nom = res.nominal
    orbit, fa, heading = nom.orbit, nom.fa, nom.heading
    summary = {
        "problem": res.problem.name,
        "quick": res.quick,
        "u_c": orbit.u_c,
        "mean_speed": orbit.mean_speed,
        "multipliers": [[float(z.real), float(z.imag)] for z in fa.multipliers],
        "spectral_radius": fa.spectral_radius,
        "is_stable": fa.is_stable,
        "refinement_change": fa.refinement_change,
        "crosscheck_difference": fa.crosscheck_difference,
        "liouville_error": fa.liouville_error,
        "trivial_multiplier_error": heading.trivial_multiplier_error,
        "heading_drift": heading.orbit.heading_drift,
        "orbit_wall_time_s": orbit.stats["warm_wall_time_s"],
        "hb_errors": {str(K): v["orbit_error"] for K, v in nom.hb.items()},
        "refinement_slopes": res.slopes,
        "crosscheck_max_cvodes": max(r["cvodes_difference"] for r in res.cc_rows),
        "crosscheck_max_scipy": max(r["scipy_difference"] for r in res.cc_rows),
        "map": res.msum,
        "wall_time_s": wall,
    }
    if nom.orbit_slip is not None:
        summary |= {
            "u_c_slip": nom.orbit_slip.u_c,
            "spectral_radius_slip": nom.fa_slip.spectral_radius,
            "crosscheck_difference_slip": nom.fa_slip.crosscheck_difference,
        }
    return summary


def _cx(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-12:
        return f"{z.real:.8g}"
    return f"{z.real:.6g} {'+' if z.imag >= 0 else '-'} {abs(z.imag):.6g}i"


def stability_answer(msum: dict, ds) -> str:
    """Where, if anywhere, the limit cycle loses stability on the map (Markdown text)."""
    text = (
        f"Of {msum['points']} grid points, {msum['converged']} converged; "
        f"{msum['unstable_points']} have a multiplier outside the unit circle.\n"
    )
    A, W = ds["A"].values, ds["Omega"].values
    for k, scale in enumerate(ds["slip_scale"].values):
        sub = ds.isel(slip_scale=k)
        ok = sub["converged"].values
        rho = np.where(ok, sub["spectral_radius"].values, np.nan)
        Ay, By = scale * ds.attrs["A_y"], scale * ds.attrs["B_y"]
        label = "u_y = 0" if Ay == 0 and By == 0 else f"slip A_y = {Ay:g}, B_y = {By:g}"
        j, i = np.unravel_index(np.nanargmax(rho), rho.shape)
        unstable = ok & ~sub["stable"].values
        flags = {name: int(sub[name].values.sum()) for name in ("fold", "period_doubling", "torus")}
        if not unstable.any():
            text += (
                f"\n- {label}: stable at every point. Least stable: A = {A[i]:.3g}, "
                f"Omega = {W[j]:.3g}, spectral radius {rho[j, i]:.6f}."
            )
            if label == "u_y = 0":
                text += (
                    " Stability weakens towards small amplitudes, where the mean u_c, "
                    "which damps omega through the m b omega u_x term of (8), vanishes "
                    "like A^2."
                )
            continue
        jj, ii = np.nonzero(unstable)
        mu = sub["mu_real"].values + 1j * sub["mu_imag"].values
        lead = mu[j, i, 0]
        kind = (
            "a real multiplier through +1"
            if abs(lead.imag) < 1e-9 and lead.real > 0
            else "a real multiplier through -1"
            if abs(lead.imag) < 1e-9
            else "a complex pair through the unit circle"
        )
        u_c = sub["u_c"].values
        neg = int((ok & (u_c < 0)).sum())
        text += (
            f"\n- {label}: unstable at {unstable.sum()} points, A in "
            f"[{A[ii].min():.3g}, {A[ii].max():.3g}], Omega in [{W[jj].min():.3g}, "
            f"{W[jj].max():.3g}]; multiplier crossings flagged: "
            + ", ".join(f"{CROSSING_LABELS[n]} {v}" for n, v in flags.items())
            + f". The largest multiplier is {_cx(lead)} at A = {A[i]:.3g}, "
            f"Omega = {W[j]:.3g}: {kind}. The mean u_c is negative at {neg} points: by "
            "Liouville (det M = exp(-T(c/m + m b u_c/alpha))) a slip-driven negative "
            "mean speed removes the damping of omega."
        )
    return text + "\n"


def _markdown(res: FloquetResults, wall: float) -> str:
    """The report's Markdown, section by section."""
    L: list[str] = []
    sections = (_md_header, _md_orbit, _md_hb, _md_multipliers, _md_map)
    for section in (*sections, _md_refinement, _md_crosscheck):
        section(res, wall, L)
    if res.bifurcations is not None:
        bifurcation_section(res.bifurcations, L)
    return "\n".join(L)


def _md_header(res: FloquetResults, wall: float, L: list[str]) -> None:
    """The title, the set-up and the discretization."""
    s = res.settings
    torque = res.torque
    slip = res.slip
    quick = res.quick
    orbit = res.nominal.orbit
    problem = res.problem
    P = orbit.params
    L.append(f"# Floquet analysis: {problem.name}\n")
    if getattr(problem, "description", ""):
        L.append(f"{problem.description}\n")
    L.append(
        f"Sleigh m = {P.m:g}, b = {P.b:g}, c = {P.c:g}, I = {P.I:g} (alpha = {P.alpha:g}); "
        f"torque A cos(Omega t) with A = {torque.A:g}, Omega = {torque.Omega:g} "
        f"(T = {orbit.period:.6g})"
        + (f"; slip A_y = {slip.A_y:g}, B_y = {slip.B_y:g}" if slip is not None else "")
        + ".\n"
    )
    L.append(
        f"Collocation: {s.scheme}, N = {s.intervals} intervals, d = {s.degree} points "
        f"(order {orbit.order} at mesh points), Newton on the square system from the "
        f"one-term harmonic balance. {'Quick run. ' if quick else ''}"
        f"Written in {wall:.1f} s.\n"
    )


def _md_orbit(res: FloquetResults, wall: float, L: list[str]) -> None:
    """The periodic orbit's table and the heading-extended system."""
    orbit = res.nominal.orbit
    fa = res.nominal.fa
    heading = res.nominal.heading
    orbit_slip = res.nominal.orbit_slip
    fa_slip = res.nominal.fa_slip
    L.append("## The periodic orbit\n")
    L.append("![orbit in the velocity plane](orbit.png)\n")
    L.append("| quantity | u_y = 0 |" + (" with slip |" if orbit_slip is not None else ""))
    L.append("|---|---|" + ("---|" if orbit_slip is not None else ""))

    def row(name: str, a: str, b: str | None = None) -> None:
        L.append(f"| {name} | {a} |" + (f" {b} |" if orbit_slip is not None else ""))

    row("mean u_x (u_c)", f"{orbit.u_c:.10f}", orbit_slip and f"{orbit_slip.u_c:.10f}")
    row(
        "mean speed (18)",
        f"{orbit.mean_speed:.10f}",
        orbit_slip and f"{orbit_slip.mean_speed:.10f}",
    )
    row(
        "multipliers",
        ", ".join(_cx(z) for z in fa.multipliers),
        fa_slip and ", ".join(_cx(z) for z in fa_slip.multipliers),
    )
    row(
        "spectral radius",
        f"{fa.spectral_radius:.10f}",
        fa_slip and f"{fa_slip.spectral_radius:.10f}",
    )
    row(
        "Floquet exponents [1/time]",
        ", ".join(_cx(z) for z in fa.floquet_exponents),
        fa_slip and ", ".join(_cx(z) for z in fa_slip.floquet_exponents),
    )
    row("stable", str(fa.is_stable), fa_slip and str(fa_slip.is_stable))
    row(
        "change under mesh doubling",
        f"{fa.refinement_change:.2e}",
        fa_slip and f"{fa_slip.refinement_change:.2e}",
    )
    row(
        "difference to CVODES variational eqs",
        f"{fa.crosscheck_difference:.2e}",
        fa_slip and f"{fa_slip.crosscheck_difference:.2e}",
    )
    row(
        "det M vs Liouville exp(-T(c/m + m b u_c/alpha))",
        f"{fa.liouville_error:.2e}",
        fa_slip and f"{fa_slip.liouville_error:.2e}",
    )
    row(
        "defect max|x' - f| between collocation points",
        f"{orbit.stats['defect']:.2e}",
        orbit_slip and f"{orbit_slip.stats['defect']:.2e}",
    )
    row(
        "orbit + monodromy time (solver built, from one-term HB)",
        f"{1e3 * orbit.stats['warm_wall_time_s']:.1f} ms",
        orbit_slip and f"{1e3 * orbit_slip.stats['wall_time_s']:.1f} ms",
    )
    L.append("")
    L.append(
        f"Heading-extended system (u_x, omega, theta): multipliers "
        f"{', '.join(_cx(z) for z in heading.multipliers)}; the trivial multiplier of the "
        f"rotation symmetry is 1 to {heading.trivial_multiplier_error:.1e}, and the heading "
        f"drift over one period is {heading.orbit.heading_drift:.1e} rad.\n"
    )


def _md_hb(res: FloquetResults, wall: float, L: list[str]) -> None:
    """Harmonic balance against the collocation orbit."""
    hb = res.nominal.hb
    L.append("### Harmonic balance against the collocation orbit\n")
    L.append("| K | max orbit error (mesh points) | error of u_c | error of mean speed (18) |")
    L.append("|---|---|---|---|")
    for K, v in hb.items():
        L.append(
            f"| {K} | {v['orbit_error']:.2e} | {v['u_c_error']:.2e} | {v['mean_speed_error']:.2e} |"
        )
    L.append("")


def _md_multipliers(res: FloquetResults, wall: float, L: list[str]) -> None:
    """The multipliers figure."""
    L.append("## Floquet multipliers\n")
    L.append("![multipliers in the complex plane](multipliers.png)\n")
    L.append(
        "Circles: collocation; crosses: CVODES on the variational equations; grey: every "
        "point of the stability map.\n"
    )


def _md_map(res: FloquetResults, wall: float, L: list[str]) -> None:
    """The stability map."""
    s = res.settings
    n = s.grid
    smap = res.smap
    msum = res.msum
    L.append("## Stability map\n")
    ds = smap.dataset
    L.append(
        f"{n} x {n} grid, A in [{s.A_range[0]:g}, {s.A_range[1]:g}], Omega in "
        f"[{s.Omega_range[0]:g}, {s.Omega_range[1]:g}]"
        + (", homogeneous and with the problem's slip" if ds.sizes["slip_scale"] > 1 else "")
        + f"; continuation along rows of constant Omega with warm starts; "
        f"{msum['wall_time_s']:.1f} s in all. Data: `stability_map.nc` (netCDF).\n"
    )
    L.append("![stability map](stability_map.png)\n")
    L.append(stability_answer(msum, ds) + "\n")
    L.append(
        f"Largest one-term HB error over the map: {msum['max_hb_error']:.3g}; largest "
        f"collocation defect: {msum['max_defect']:.2e}.\n"
    )


def _md_refinement(res: FloquetResults, wall: float, L: list[str]) -> None:
    """The mesh-refinement table and slopes."""
    s = res.settings
    ref_rows = res.ref_rows
    slopes = res.slopes
    ref_name = res.ref_name
    L.append("## Mesh refinement\n")
    L.append(
        f"At the nominal forcing, u_y = 0, degree d = {s.refinement_degree}; the orbit "
        f"error is measured at the mesh points against {ref_name}, the multiplier error "
        "against CVODES (rtol 1e-12).\n"
    )
    L.append("![mesh refinement](refinement.png)\n")
    L.append("| scheme | N | predicted order | orbit error | slope | multiplier error | slope |")
    L.append("|---|---|---|---|---|---|---|")
    for r in ref_rows:
        sl = f"{r['state_slope']:.2f}" if "state_slope" in r else ""
        ml = f"{r['multiplier_slope']:.2f}" if "multiplier_slope" in r else ""
        L.append(
            f"| {r['scheme']} | {r['intervals']} | {r['order']} | {r['state_error']:.3e} | "
            f"{sl} | {r['multiplier_error']:.3e} | {ml} |"
        )
    L.append("")
    for scheme, v in slopes.items():
        L.append(
            f"- {scheme}: least-squares slope {v['state_slope']:.2f} (orbit), "
            f"{v['multiplier_slope']:.2f} (multipliers); predicted {v['order']} "
            f"({'2d' if scheme == 'legendre' else '2d - 1'})."
        )
    L.append("")


def _md_crosscheck(res: FloquetResults, wall: float, L: list[str]) -> None:
    """The cross-check table of the multipliers."""
    cc_rows = res.cc_rows
    L.append("## Cross-check of the multipliers\n")
    L.append(
        "Collocation multipliers against two other integrators of the variational "
        "equations over one period from the orbit's initial state: CVODES (BDF, "
        "rtol 1e-12) and scipy DOP853 (rtol 1e-12).\n"
    )
    L.append(
        "| A | Omega | A_y | B_y | multipliers (collocation) | vs CVODES | vs scipy | "
        "mesh doubling | Liouville | HB K=5 error |"
    )
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in cc_rows:
        mus = ", ".join(_cx(complex(*z)) for z in r["multipliers"])
        L.append(
            f"| {r['A']:.4g} | {r['Omega']:.4g} | {r['A_y']:g} | {r['B_y']:g} | {mus} | "
            f"{r['cvodes_difference']:.1e} | {r['scipy_difference']:.1e} | "
            f"{r['refinement_change']:.1e} | {r['liouville_error']:.1e} | "
            f"{r['hb5_error']:.1e} |"
        )
    L.append("")
    L.append(
        f"Largest difference: {max(r['cvodes_difference'] for r in cc_rows):.1e} (CVODES), "
        f"{max(r['scipy_difference'] for r in cc_rows):.1e} (scipy).\n"
    )
