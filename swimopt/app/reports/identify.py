"""The identification report: ``swimopt identify DATA.csv`` (markers -> surrogate -> report)."""

from __future__ import annotations

import math
from pathlib import Path

from ...identify.fit import DEFAULT_DRIFT_TOL
from ...identify.from_markers import identify_from_markers
from ...identify.markers import load_marker_csv
from ...identify.surrogate import PARAMETER_NAMES
from ..accuracy import ACCURACY_KEY, capture_accuracy_warnings
from ..plotting import pyplot, save_figure
from .writer import write_report

__all__ = ["write_identify_report"]


def write_identify_report(
    csv_path: str | Path,
    A: float,
    Omega: float,
    out_dir: str | Path,
    *,
    harmonics: int = 1,
    periods: int | None = None,
    window_time: float | None = None,
    polyorder: int = 5,
    drift_tol: float | None = DEFAULT_DRIFT_TOL,
    weights="paper",
) -> Path:
    """Identify a surrogate sleigh from a marker CSV and write a report.

    Writes to ``out_dir``: ``report.md``, ``summary.json``, ``body_velocities.csv``,
    ``surrogate.json``, ``limit_cycle.json``, ``fig7_velocity.png`` (the velocity
    portrait with the fitted limit cycle, as Fig. 7 of the paper), ``fit_time.png``
    (the velocities and the fit over the fitted periods) and ``surrogate_cycle.png``
    (the fitted limit cycle against the surrogate's own).

    Parameters
    ----------
    csv_path
        Marker CSV (see :func:`~swimopt.identify.load_marker_csv`).
    A, Omega
        Forcing amplitude [torque] and frequency [rad/time].
    out_dir
        Output folder.
    harmonics, periods, window_time, polyorder, drift_tol, weights
        See :func:`identify_from_markers`.

    Returns
    -------
    Path
        The report file.
    """
    track = load_marker_csv(csv_path)
    with capture_accuracy_warnings() as accuracy:
        res = identify_from_markers(
            track,
            A,
            Omega,
            harmonics=harmonics,
            periods=periods,
            window_time=window_time,
            polyorder=polyorder,
            drift_tol=drift_tol,
            weights=weights,
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    res.velocities.save(out)
    res.limit_cycle.save(out)
    res.fit.save(out)
    _write_figures(res, out)
    summary = _summary(csv_path, A, Omega, track, res)
    if accuracy:
        summary[ACCURACY_KEY] = accuracy
    return write_report(out, _markdown(csv_path, A, Omega, track, res), summary=summary)


def _write_figures(res, out: Path) -> None:
    """``fig7_velocity.png``, ``fit_time.png`` and ``surrogate_cycle.png``."""
    plt = pyplot()
    vel, lc, fit = res.velocities, res.limit_cycle, res.fit
    fig = vel.plot(limit_cycle=lc)
    fig.axes[0].set_title("velocity portrait and fitted limit cycle (cf. Fig. 7)")
    save_figure(fig, out / "fig7_velocity.png", dpi=120)

    t0, t1 = lc.stats["t_start"], lc.stats["t_end"]
    sel = (vel.t >= t0) & (vel.t <= t1)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, name, f in ((axes[0], "u_x", lc.u_x), (axes[1], "omega", lc.omega)):
        ax.plot(vel.t[sel], getattr(vel, name)[sel], ".", ms=2, color="0.5", label="markers")
        ax.plot(vel.t[sel], f(vel.t[sel]), "k-", lw=1.2, label=f"fit, K={lc.harmonics}")
        ax.set_ylabel(name)
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("t")
    fig.tight_layout()
    save_figure(fig, out / "fit_time.png", dpi=120, tight=False)

    fig = fit.plot()
    save_figure(fig, out / "surrogate_cycle.png", dpi=120)


def _summary(csv_path, A: float, Omega: float, track, res) -> dict:
    """The run's ``summary.json``."""
    vel, lc, fit = res.velocities, res.limit_cycle, res.fit
    summary = {
        "data": str(csv_path),
        "A": A,
        "Omega": Omega,
        "harmonics": lc.harmonics,
        "samples": int(track.t.size),
        "fps": 1.0 / vel.stats["dt"],
        "velocities": vel.stats,
        "limit_cycle": {
            k: lc.to_dict()[k] for k in ("u_c", "A_x", "B_x", "A_w", "B_w", "coefficients")
        },
        "fit_residual": lc.stats["fit_residual"],
        "drift": lc.stats["drift"],
        "fitted_periods": lc.stats["periods"],
        "surrogate": {k: getattr(fit, k) for k in (*PARAMETER_NAMES, "I")},
        "status": fit.status,
        "condition_number": fit.condition_number,
        "relative_residual": fit.relative_residual,
        "measured_mean_speed": res.measured_mean_speed,
        "surrogate_mean_speed": res.surrogate_mean_speed,
    }
    return summary


def _markdown(csv_path, A: float, Omega: float, track, res) -> list[str]:
    """The report's lines."""
    vel, lc, fit = res.velocities, res.limit_cycle, res.fit
    t0, t1 = lc.stats["t_start"], lc.stats["t_end"]
    h = lc.to_dict()
    lines = [
        f"# Surrogate identification: {Path(csv_path).name}",
        "",
        f"Forcing tau = {A:g} cos({Omega:g} t); {track.t.size} frames at "
        f"{1.0 / vel.stats['dt']:.4g} per time unit; Savitzky-Golay window "
        f"{vel.stats['window']} samples ({vel.stats['window_time']:.4g}), order "
        f"{vel.stats['polyorder']}{' (timestamps resampled to a uniform grid)' if vel.stats['resampled'] else ''}.",  # noqa: E501
        f"Marker separation {vel.stats['marker_separation_mean']:.4g} "
        f"(std {vel.stats['marker_separation_std']:.2g}).",
        "",
        "## Limit cycle (eqs. (13)-(14)), fitted by least squares",
        "",
        f"Periods {lc.stats['periods']} at the end of the record (t = {t0:.4g} to {t1:.4g}); "
        f"fit residual {lc.stats['fit_residual']:.3g} (relative RMS, includes the tracking "
        "noise); "
        f"trend of the single-period fits {lc.stats['drift']:.3g} per period (standard error "
        f"{lc.stats['drift_stderr']:.2g}).",
        "",
        "| u_c | A_x | B_x | A_w | B_w |",
        "|---|---|---|---|---|",
        "| " + " | ".join(f"{h[k]:.6g}" for k in ("u_c", "A_x", "B_x", "A_w", "B_w")) + " |",
        "",
        "![velocity portrait](fig7_velocity.png)",
        "",
        "![fit over time](fit_time.png)",
        "",
        f"## Surrogate sleigh, problem (39) (K = {fit.harmonics}, weights {fit.weights.tolist()})",
        "",
        f"Status **{fit.status}**; solver {fit.stats.get('solver')} "
        f"({fit.stats.get('solver_status')}); scipy BVLS agrees to "
        f"{fit.stats.get('second_solver_difference', math.nan):.1e}.",
        "",
        "| m | b | c | alpha | I = alpha - m b^2 |",
        "|---|---|---|---|---|",
        f"| {fit.m:.6g} | {fit.b:.6g} | {fit.c:.6g} | {fit.alpha:.6g} | {fit.I:.6g} |",
        "",
        f"Condition number of the column-scaled matrix {fit.condition_number:.3g}; "
        f"relative residual {fit.relative_residual:.3g}.",
        "",
        "| equation | residual |",
        "|---|---|",
        *(f"| {n} | {r:.3g} |" for n, r in zip(fit.equation_names, fit.residuals, strict=True)),
        "",
        "Mean speed (18): measured over the fitted periods "
        f"{res.measured_mean_speed:.6g}; surrogate (simulated to its limit cycle) "
        f"{res.surrogate_mean_speed:.6g} (difference {res.speed_error * 100:+.3g} %).",
        "",
        "![surrogate limit cycle](surrogate_cycle.png)",
        "",
    ]
    if fit.I < 0:
        lines.insert(
            -3,
            "The implied I is negative: only alpha enters the dynamics, so the "
            "surrogate is valid, but it is not a physical rigid body.\n",
        )
    return lines
