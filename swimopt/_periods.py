"""Means over whole forcing periods of uniformly sampled series (paper, eqs. (17)-(18)).

A neutral helper at the ground of the package, shared by the sleigh's
:meth:`~swimopt.sleigh.Trajectory.period_averages` and the free foil's
:meth:`~swimopt.foil.free_swimming.FreeSwimRun.period_averages`, so that both records average
the same way: series sampled ``samples_per_period`` times per period from ``t[0]``, a period
boundary; each whole period is averaged by the trapezoidal rule over its ``N + 1`` samples,
which is spectrally accurate on periodic data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._compat import DictReads

__all__ = ["PeriodAverages", "period_means", "trapezoid_period_means"]


def trapezoid_period_means(
    values: np.ndarray, samples_per_period: int, n_periods: int
) -> np.ndarray:
    """Trapezoidal mean of ``values`` over each of the first ``n_periods`` whole periods.

    Parameters
    ----------
    values
        Samples ``v(t_0 + i T/N)``, at least ``n_periods * N + 1`` of them (any unit).
    samples_per_period
        ``N``, samples per period.
    n_periods
        Whole periods to average.

    Returns
    -------
    np.ndarray
        ``(n_periods,)`` means, in the unit of ``values``.
    """
    n, N = n_periods, samples_per_period
    idx = np.arange(n + 1) * N
    body = np.asarray(values)[: n * N + 1]
    ends = 0.5 * (body[idx[1:]] - body[idx[:-1]])
    return (body[:-1].reshape(n, N).sum(axis=1) + ends) / N


@dataclass(frozen=True)
class PeriodAverages(DictReads):
    """Averages over whole forcing periods ``[t_start, t_start + T]`` of a planar swimmer's
    record: the one type of the sleigh's
    :meth:`~swimopt.sleigh.Trajectory.period_averages` and the free foil's
    :meth:`~swimopt.foil.free_swimming.FreeSwimRun.period_averages` (whose former dict keys
    still read, deprecated, for one round).

    Attributes
    ----------
    t_start, t_end
        The bounds of each period [time].
    mean_velocity
        ``(n, 2)``: eq. (17), the mean velocity vector of the reference point (the sleigh's
        centre of mass, the foil's centroid): displacement over the period divided by ``T``
        [length/time].
    mean_speed
        Eq. (18): the mean velocity projected on the period's mean heading [length/time]. On
        a converged orbit with the half-period symmetry of the sleigh it equals
        ``|mean_velocity|``, as (18) assumes.
    mean_heading
        The heading averaged over the period (trapezoidal rule) [rad].
    mean_u_x
        ``u_x`` averaged over the period (the paper's ``u_0``) [length/time].
    """

    t_start: np.ndarray
    t_end: np.ndarray
    mean_velocity: np.ndarray
    mean_speed: np.ndarray
    mean_heading: np.ndarray
    mean_u_x: np.ndarray

    @property
    def speed_norm(self) -> np.ndarray:
        """``|mean_velocity|`` [length/time]."""
        return np.hypot(self.mean_velocity[:, 0], self.mean_velocity[:, 1])


def period_means(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    u_x: np.ndarray,
    *,
    samples_per_period: int,
    period: float,
) -> PeriodAverages:
    """Eqs. (17)-(18) over each whole period of a record sampled ``samples_per_period`` times a
    period from ``t[0]`` (times in s, positions in m, heading in rad, ``u_x`` in m/s)."""
    N = samples_per_period
    n = (np.size(t) - 1) // N
    idx = np.arange(n + 1) * N
    disp = np.column_stack([np.diff(x[idx]), np.diff(y[idx])]) / period
    heading = trapezoid_period_means(theta, N, n)
    along = disp[:, 0] * np.cos(heading) + disp[:, 1] * np.sin(heading)
    return PeriodAverages(
        t_start=t[idx[:-1]],
        t_end=t[idx[1:]],
        mean_velocity=disp,
        mean_heading=heading,
        mean_speed=along,
        mean_u_x=trapezoid_period_means(u_x, N, n),
    )
