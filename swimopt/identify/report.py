"""From a marker CSV to a surrogate sleigh and a report: ``swimopt identify DATA.csv``.

The pipeline of Sects. 3 and 5: markers -> body velocities (21) -> the limit cycle's
harmonics (a linear fit over whole periods at the end of the record) -> the surrogate
(39) -> the surrogate's own motion, compared with the measured one.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validation import check_int, check_positive, check_real
from ..errors import ConvergenceError, SimulationError
from ..periodic import LimitCycle
from ..sleigh import CosineTorque
from .fit import DEFAULT_DRIFT_TOL, fit_limit_cycle
from .markers import BodyVelocities, MarkerTrack, body_velocities_from_markers, load_marker_csv
from .roundtrip import simulate_to_limit_cycle
from .surrogate import PARAMETER_NAMES, SurrogateFit, identify_surrogate

__all__ = ["MarkerIdentification", "identify_from_markers", "write_identify_report"]


@dataclass(frozen=True)
class MarkerIdentification:
    """Everything :func:`identify_from_markers` computed.

    Attributes
    ----------
    velocities
        Body velocities from the markers, eq. (21).
    limit_cycle
        The fitted limit cycle (``params = None``).
    fit
        The surrogate, problem (39).
    measured_mean_speed
        Mean speed of the markers' centre over the fitted periods: displacement of each
        period projected on its mean heading, divided by the period, averaged (eq. (18)
        applied to the data) [length/time].
    surrogate_mean_speed
        The surrogate's mean speed (18) from a converged simulation [length/time]
        (``nan`` when the surrogate is degenerate).
    """

    velocities: BodyVelocities
    limit_cycle: LimitCycle
    fit: SurrogateFit
    measured_mean_speed: float
    surrogate_mean_speed: float

    @property
    def speed_error(self) -> float:
        """``surrogate / measured - 1``."""
        return self.surrogate_mean_speed / self.measured_mean_speed - 1.0

    def plot(self, ax=None):
        """The velocity portrait from the markers with the fitted limit cycle (Fig. 7)."""
        return self.velocities.plot(ax, limit_cycle=self.limit_cycle)

    def to_dict(self) -> dict:
        return {
            "velocities": self.velocities.to_dict(),
            "limit_cycle": self.limit_cycle.to_dict(),
            "surrogate": self.fit.to_dict(),
            "measured_mean_speed": self.measured_mean_speed,
            "surrogate_mean_speed": self.surrogate_mean_speed,
        }

    def save(self, directory: str | Path) -> Path:
        """Velocities (CSV), limit cycle and surrogate (JSON), and a summary JSON."""
        d = Path(directory)
        self.velocities.save(d)
        self.limit_cycle.save(d)
        self.fit.save(d)
        (d / "identification.json").write_text(json.dumps(self.to_dict(), indent=2, default=float))
        return d


def measured_mean_speed(velocities: BodyVelocities, Omega: float, t_start: float) -> float:
    """Eq. (18) on tracked data: per whole period from ``t_start``, the displacement of
    the centre projected on the period's mean heading, over the period; averaged."""
    T = 2.0 * math.pi / Omega
    t = velocities.t
    n = math.floor((t[-1] - t_start) / T + 1e-9)
    speeds = []
    for p in range(n):
        lo, hi = t_start + p * T, t_start + (p + 1) * T
        # the samples strictly inside the period plus both ends interpolated, so that
        # the mean heading is taken over exactly one period whatever the sampling phase
        inner = t[(t > lo + 1e-9 * T) & (t < hi - 1e-9 * T)]
        tt = np.concatenate([[lo], inner, [hi]])
        x0, x1 = np.interp([lo, hi], t, velocities.x)
        y0, y1 = np.interp([lo, hi], t, velocities.y)
        heading = np.trapezoid(np.interp(tt, t, velocities.theta), tt) / T
        speeds.append(((x1 - x0) * math.cos(heading) + (y1 - y0) * math.sin(heading)) / T)
    return float(np.mean(speeds)) if speeds else math.nan


def identify_from_markers(
    track: MarkerTrack,
    A: float,
    Omega: float,
    *,
    harmonics: int = 1,
    periods: int | None = None,
    window_time: float | None = None,
    polyorder: int = 5,
    drift_tol: float | None = DEFAULT_DRIFT_TOL,
    weights="paper",
    simulate_surrogate: bool = True,
) -> MarkerIdentification:
    """Markers -> body velocities (21) -> fitted limit cycle -> surrogate (39).

    Parameters
    ----------
    track
        Tracked markers; times on the torque's clock, ``tau = A cos(Omega t)``.
    A, Omega
        The forcing [torque], [rad/time].
    harmonics
        ``K`` of the fit and of the identification.
    periods
        Whole periods at the end of the record that are fitted; default the second half
        of the record (checked for convergence by the drift test).
    window_time, polyorder
        Savitzky-Golay window [time] and order; default ``T/4`` and 5, which bias the
        derivative of the ``Omega`` and ``2 Omega`` harmonics by less than 0.02 % (``4
        Omega``: 1 %) with half the noise of a cubic on ``T/8`` (see
        :func:`~swimopt.identify.body_velocities_from_markers`).
    drift_tol
        Convergence check of the fit.
    weights
        Row weights of (39).
    simulate_surrogate
        Simulate the surrogate to its limit cycle for its mean speed.
    """
    A = check_real("A", A)
    Omega = check_positive("Omega", Omega)
    K = check_int("harmonics", harmonics, low=1, high=40)
    T = 2.0 * math.pi / Omega
    vel = body_velocities_from_markers(
        track, window_time=window_time or T / 4.0, polyorder=polyorder
    )
    if periods is None:
        # the second half of the record: the transient from rest is usually in the first,
        # and the drift check says if it is not; noise wants as many periods as possible
        periods = max(1, math.floor((vel.t[-1] - vel.t[0]) / T + 1e-9) // 2)
    lc = fit_limit_cycle(
        vel.t, vel.u_x, vel.omega, Omega, harmonics=K, periods=periods, A=A, drift_tol=drift_tol
    )
    fit = identify_surrogate(lc, CosineTorque(A=A, Omega=Omega), weights=weights)
    v_meas = measured_mean_speed(vel, Omega, lc.stats["t_start"])
    v_sur = math.nan
    if simulate_surrogate and fit.params is not None:
        try:
            v_sur = simulate_to_limit_cycle(fit.params, fit.torque, max_periods=3000).mean_speed(1)
        except (SimulationError, ConvergenceError):
            v_sur = math.nan
    return MarkerIdentification(
        velocities=vel,
        limit_cycle=lc,
        fit=fit,
        measured_mean_speed=v_meas,
        surrogate_mean_speed=v_sur,
    )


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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    track = load_marker_csv(csv_path)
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
    vel, lc, fit = res.velocities, res.limit_cycle, res.fit
    vel.save(out)
    lc.save(out)
    fit.save(out)

    fig = vel.plot(limit_cycle=lc)
    fig.axes[0].set_title("velocity portrait and fitted limit cycle (cf. Fig. 7)")
    fig.savefig(out / "fig7_velocity.png", dpi=120, bbox_inches="tight")
    plt.close(fig)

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
    fig.savefig(out / "fit_time.png", dpi=120)
    plt.close(fig)

    fig = fit.plot()
    fig.savefig(out / "surrogate_cycle.png", dpi=120, bbox_inches="tight")
    plt.close(fig)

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
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))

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
    report = out / "report.md"
    report.write_text("\n".join(lines))
    return report
