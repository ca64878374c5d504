"""From tracked markers to a surrogate sleigh (the report is :mod:`swimopt.app.reports.identify`).

The pipeline of Sects. 3 and 5: markers -> body velocities (21) -> the limit cycle's
harmonics (a linear fit over whole periods at the end of the record) -> the surrogate
(39) -> the surrogate's own motion, compared with the measured one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._io import write_json
from .._validation import check_int, check_real
from ..errors import (
    ConvergenceError,
    IdentificationError,
    InvalidParameterError,
    SimulationError,
)
from ..periodic import LimitCycle
from ..sleigh import CosineTorque
from ..torque import check_frequency
from .fit import DEFAULT_DRIFT_TOL, fit_limit_cycle
from .markers import BodyVelocities, MarkerTrack, body_velocities_from_markers
from .roundtrip import simulate_to_limit_cycle
from .surrogate import SurrogateFit, identify_surrogate

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["MarkerIdentification", "identify_from_markers", "measured_mean_speed"]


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

    def plot(self, ax=None) -> Figure:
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
        write_json(d / "identification.json", self.to_dict(), default=float)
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

    Raises
    ------
    IdentificationError
        When (39) finds no sleigh surrogate (``"degenerate"`` or ``"unidentifiable"``):
        usually ``A`` or ``Omega`` is not the record's forcing.
    """
    if not isinstance(track, MarkerTrack):  # None gave an AttributeError
        raise InvalidParameterError("track", track, "a MarkerTrack (load_marker_csv)")
    A = check_real("A", A)
    Omega = check_frequency("Omega", Omega)
    K = check_int("harmonics", harmonics, low=1, high=40)
    T = 2.0 * math.pi / Omega
    if window_time is None and track.t.size >= 2:
        dt = float(np.median(np.diff(track.t)))
        if (round(T / 4.0 / dt) | 1) < polyorder + 1:
            # the default window T/4 would be under polyorder + 2 samples: say which of
            # the user's inputs does not fit the record's sampling
            raise InvalidParameterError(
                "Omega",
                Omega,
                f"<= {2.0 * math.pi / (4.0 * (polyorder + 0.5) * dt):.6g} for this record's "
                f"sampling dt={dt:.6g} (a quarter period must span polyorder + 1 samples); "
                "is Omega the record's forcing?",
            )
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
    if fit.status != "optimal":
        # a record with no sleigh surrogate is a wrong input, not a result (the CLI used
        # to exit 0 with b = 1e17, I = -1e27 and a NaN speed)
        raise IdentificationError(
            f"the record's limit cycle has no sleigh surrogate (status {fit.status!r}, "
            f"active bounds {list(fit.stats.get('active_bounds', []))})",
            hint=f"is A={A:g}, Omega={Omega:g} the record's forcing (sign and frequency)?",
        )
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
