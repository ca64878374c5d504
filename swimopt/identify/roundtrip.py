"""Round trip: simulate a known sleigh, fit its limit cycle, identify, simulate the surrogate.

The check that ties the pieces together (DESIGN.md, "recovery of a known sleigh from its
own simulated data"): the identified sleigh must swim at the original's mean speed (18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_json
from .._settings import resolve_settings
from .._validation import check_int, check_positive, check_real, make_folder
from ..errors import InvalidParameterError
from ..periodic import harmonic_balance
from ..sleigh import CosineTorque, SleighParams, Slip, Trajectory, simulate
from .fit import fit_limit_cycle
from .settings import FromRestSettings
from .surrogate import SurrogateFit, identify_surrogate

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "RoundTrip",
    "orbit_mismatch",
    "round_trip",
    "settling_periods",
    "simulate_from_rest",
    "simulate_to_limit_cycle",
]


def settling_periods(
    params: SleighParams, torque: CosineTorque, *, decades: float = 13.0, margin: int = 8
) -> int:
    """Forcing periods from rest until the transient has decayed by ``10**-decades``.

    The slowest rates of the velocity dynamics near the limit cycle are ``c/m`` (the
    damping of (7)) and ``m b u_c / alpha`` (the damping of (8) by the mean speed,
    with ``u_c`` from the one-term balance), so ``decades ln(10) / rate`` plus
    ``margin`` periods.
    """
    decades = check_real("decades", decades, low=0.0, high=300.0)  # nan: a ValueError
    margin = check_int("margin", margin, low=0)
    u_c = harmonic_balance(params, torque).u_c
    rate = min(params.c / params.m, params.mb * max(abs(u_c), 1e-6) / params.alpha)
    return math.ceil(decades * math.log(10.0) / rate / torque.period) + int(margin)


def simulate_to_limit_cycle(
    params: SleighParams,
    torque: CosineTorque,
    *,
    slip: Slip | None = None,
    max_periods: int = 4000,
    points_per_period: int = 64,
) -> Trajectory:
    """Simulate from rest for :func:`settling_periods` periods (at most ``max_periods``)."""
    max_periods = check_int("max_periods", max_periods, low=10)
    n = min(settling_periods(params, torque), max_periods)
    return simulate(
        params, torque, n * torque.period, slip=slip, points_per_period=points_per_period
    )


def simulate_from_rest(
    params: SleighParams,
    torque: CosineTorque,
    settings: FromRestSettings | None = None,
    *,
    slip: Slip | None = None,
    **shorthand: Any,
) -> Trajectory:
    """Simulate the sleigh ``params`` from rest for ``periods`` forcing periods (7)-(8).

    Parameters
    ----------
    params, torque
        The sleigh and its forcing ``A cos(Omega t)``.
    settings
        The length and sampling (:class:`~swimopt.identify.settings.FromRestSettings`); None: the
        defaults.
    slip
        The periodic slip (12), or None.
    **shorthand
        Fields of :class:`~swimopt.identify.settings.FromRestSettings` as keywords
        (``periods=250``).
    """
    st = resolve_settings(FromRestSettings, settings, shorthand, caller="simulate_from_rest")
    if not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a CosineTorque")
    return simulate(
        params,
        torque,
        st.periods * torque.period,
        slip=slip,
        points_per_period=st.points_per_period,
    )


@dataclass(frozen=True)
class RoundTrip:
    """Result of :func:`round_trip`.

    Attributes
    ----------
    params
        The original sleigh.
    torque
        The forcing.
    fit
        The surrogate identified from the original's simulated limit cycle.
    mean_speed
        The original's mean speed (18), converged simulation [length/time].
    surrogate_mean_speed
        The surrogate's, converged simulation [length/time].
    hb1_mismatch
        ``|v_HB1 / v_sim - 1|``: how accurate the one-term ansatz's mean speed is.
    hb1_orbit_mismatch
        The RMS over the last period of the one-term orbit minus the simulated one,
        relative to the RMS of the simulated velocity, the larger of ``u_x`` and
        ``omega``: how accurate the one-term ansatz's orbit is. (The speed mismatch
        alone can be small by accident where the orbit is far off.)
    ode_residual
        :meth:`~swimopt.periodic.LimitCycle.ode_residual` of the original's one-term orbit.
    stats
        Periods simulated, fit statistics.
    """

    params: SleighParams
    torque: CosineTorque
    fit: SurrogateFit
    mean_speed: float
    surrogate_mean_speed: float
    hb1_mismatch: float
    hb1_orbit_mismatch: float
    ode_residual: float
    stats: dict = field(default_factory=dict)

    @property
    def one_term_accuracy(self) -> float:
        """``max(hb1_mismatch, hb1_orbit_mismatch)``."""
        return max(self.hb1_mismatch, self.hb1_orbit_mismatch)

    @property
    def speed_error(self) -> float:
        """``v_surrogate / v_original - 1``."""
        return self.surrogate_mean_speed / self.mean_speed - 1.0

    @property
    def parameter_errors(self) -> dict[str, float]:
        """Relative errors of ``m, b, c, alpha`` and of the product ``m b``."""
        f, P = self.fit, self.params
        return {
            "m": f.m / P.m - 1,
            "b": f.b / P.b - 1,
            "c": f.c / P.c - 1,
            "alpha": f.alpha / P.alpha - 1,
            "mb": f.x[0] / P.mb - 1,
        }

    def plot(self, ax=None) -> Figure:
        """The original's limit cycle (fitted) against the surrogate's (harmonic balance)."""
        return self.fit.plot(ax)

    def save(self, directory: str | Path, name: str = "round_trip") -> Path:
        d = Path(directory)
        make_folder("directory", directory)
        write_json(d / f"{name}.json", self.to_dict(), default=float)
        return d

    def to_dict(self) -> dict:
        return {
            "params": self.params.to_dict(),
            "torque": self.torque.to_dict(),
            "harmonics": self.fit.harmonics,
            "status": self.fit.status,
            "identified": {
                "m": self.fit.m,
                "b": self.fit.b,
                "c": self.fit.c,
                "alpha": self.fit.alpha,
                "I": self.fit.I,
            },
            "parameter_errors": self.parameter_errors,
            "mean_speed": self.mean_speed,
            "surrogate_mean_speed": self.surrogate_mean_speed,
            "speed_error": self.speed_error,
            "hb1_mismatch": self.hb1_mismatch,
            "hb1_orbit_mismatch": self.hb1_orbit_mismatch,
            "one_term_accuracy": self.one_term_accuracy,
            "ode_residual": self.ode_residual,
            "condition_number": self.fit.condition_number,
            "relative_residual": self.fit.relative_residual,
            "stats": self.stats,
        }


def orbit_mismatch(limit_cycle, trajectory: Trajectory) -> float:
    """Relative RMS difference between a limit cycle and the last period of a simulation.

    ``max(rms(du_x) / rms(u_x), rms(domega) / rms(omega))`` over the samples of the last
    whole period.
    """
    lp = trajectory.last_period()
    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))  # noqa: E731
    du = rms(limit_cycle.u_x(lp["t"]) - lp["u_x"]) / rms(lp["u_x"])
    dw = rms(limit_cycle.omega(lp["t"]) - lp["omega"]) / rms(lp["omega"])
    return max(du, dw)


def round_trip(
    params: SleighParams,
    torque: CosineTorque,
    *,
    harmonics: int = 1,
    fit_periods: int = 4,
    max_periods: int = 4000,
    trajectory: Trajectory | None = None,
) -> RoundTrip:
    """Simulate ``params``, fit ``K`` harmonics, identify (39), simulate the surrogate.

    Parameters
    ----------
    params, torque
        The known sleigh and its forcing (no slip).
    harmonics
        ``K`` of the fit and of the balance equations of the identification.
    fit_periods
        Whole periods at the end of the record that are fitted.
    max_periods
        Cap on each simulation's length.
    trajectory
        The original's converged simulation, if already computed (reused across ``K``).
    """
    check_positive("fit_periods", fit_periods)
    if not isinstance(torque, CosineTorque):
        raise InvalidParameterError("torque", torque, "a CosineTorque")
    if trajectory is not None and not isinstance(trajectory, Trajectory):
        raise InvalidParameterError("trajectory", trajectory, "None or a swimopt Trajectory")
    tr = trajectory or simulate_to_limit_cycle(params, torque, max_periods=max_periods)
    v = tr.mean_speed(1)
    hb1 = harmonic_balance(params, torque)
    lc = fit_limit_cycle(
        tr.t, tr.u_x, tr.omega, torque.Omega, harmonics=harmonics, periods=fit_periods, A=torque.A
    )
    fit = identify_surrogate(lc)
    v_s = math.nan
    n_s = 0
    if fit.params is not None:
        tr_s = simulate_to_limit_cycle(fit.params, torque, max_periods=max_periods)
        v_s, n_s = tr_s.mean_speed(1), tr_s.n_periods
    return RoundTrip(
        params=params,
        torque=torque,
        fit=fit,
        mean_speed=v,
        surrogate_mean_speed=v_s,
        hb1_mismatch=abs(hb1.mean_speed / v - 1.0),
        hb1_orbit_mismatch=orbit_mismatch(hb1, tr),
        ode_residual=hb1.ode_residual(),
        stats={
            "periods": tr.n_periods,
            "surrogate_periods": n_s,
            "fit_drift": lc.stats["drift"],
            "fit_residual": lc.stats["fit_residual"],
        },
    )
