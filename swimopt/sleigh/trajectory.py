"""The result of a sleigh simulation: time series, per-period averages and plots."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .._io import atomic_path, write_json
from .._periods import PeriodAverages, period_means
from .._validation import check_file_name, check_int, make_folder
from ..errors import InvalidParameterError
from .params import SleighParams, Slip

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

__all__ = ["PeriodAverages", "Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """Time series of a sleigh simulation on a uniform grid aligned with the periods.

    Attributes
    ----------
    t
        Times [time], ``t[0] = 0``, ``points_per_period`` samples per period.
    u_x, omega
        Body velocities [length/time], [rad/time].
    x, y, theta
        Pose of the centre of mass [length], heading [rad].
    tau
        Total torque [torque]; ``tau_feedback`` its held feedback part.
    u_y
        The prescribed slip [length/time].
    params, slip, Omega
        What was simulated.
    points_per_period
        Samples per forcing period.
    stats
        Wall time and integrator settings.
    """

    t: np.ndarray
    u_x: np.ndarray
    omega: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    tau: np.ndarray
    tau_feedback: np.ndarray
    u_y: np.ndarray
    params: SleighParams
    slip: Slip
    Omega: float
    points_per_period: int
    stats: dict = field(default_factory=dict)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.Omega

    @property
    def n_periods(self) -> int:
        """The number of whole forcing periods in the record."""
        return (self.t.size - 1) // self.points_per_period

    def state(self) -> np.ndarray:
        """``(n, 5)`` array of ``(u_x, omega, x, y, theta)``."""
        return np.column_stack([self.u_x, self.omega, self.x, self.y, self.theta])

    def period_averages(self) -> PeriodAverages:
        """Averages over each whole forcing period (eqs. (17)-(18))."""
        return period_means(
            self.t,
            self.x,
            self.y,
            self.theta,
            self.u_x,
            samples_per_period=self.points_per_period,
            period=self.period,
        )

    def mean_speed(self, periods: int = 1) -> float:
        """Eq. (18) averaged over the last ``periods`` whole periods [length/time]."""
        check_int("periods", periods, low=1, high=max(1, self.n_periods))
        if self.n_periods < 1:
            raise InvalidParameterError("t_final", float(self.t[-1]), "at least one whole period")
        return float(np.mean(self.period_averages().mean_speed[-periods:]))

    def last_period(self) -> dict[str, np.ndarray]:
        """The samples of the last whole period (without its end point)."""
        N = self.points_per_period
        end = self.n_periods * N
        sl = slice(end - N, end)
        return {
            "t": self.t[sl],
            "u_x": self.u_x[sl],
            "omega": self.omega[sl],
            "theta": self.theta[sl],
        }

    def harmonics(self, max_harmonic: int = 2) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
        """Fourier coefficients of ``u_x`` and ``omega`` over the last whole period.

        Returns ``{"u_x": (a_0, [a_k], [b_k]), "omega": ...}`` with
        ``v(t) = a_0 + sum_k a_k sin(k Omega t) + b_k cos(k Omega t)`` (the paper's
        ``A`` for sine, ``B`` for cosine), phase-referenced to ``t = 0`` of the run.
        """
        lp = self.last_period()
        out = {}
        for name in ("u_x", "omega"):
            v = lp[name]
            wt = self.Omega * lp["t"]
            k = np.arange(1, max_harmonic + 1)[:, None]
            out[name] = (
                float(v.mean()),
                2 * np.mean(v * np.sin(k * wt), axis=1),
                2 * np.mean(v * np.cos(k * wt), axis=1),
            )
        return out

    # ---------------------------------------------------------------- plots
    def plot_velocity(self, ax=None, *, limit_cycle=None, periods: int | None = None):
        """The velocity-space portrait ``(u_x, omega)``, with a limit cycle over it."""
        import matplotlib.pyplot as plt

        fig, ax = _fig_ax(ax, plt)
        sl = slice(None) if periods is None else slice(-periods * self.points_per_period, None)
        ax.plot(self.u_x[sl], self.omega[sl], "k:", lw=0.8, label="simulation")
        if limit_cycle is not None:
            tt = np.linspace(0, self.period, 400)
            ax.plot(
                limit_cycle.u_x(tt),
                limit_cycle.omega(tt),
                "b-",
                lw=1.8,
                label=f"harmonic balance (K={limit_cycle.harmonics})",
            )
        ax.set_xlabel(r"$u_x$")
        ax.set_ylabel(r"$\omega$")
        ax.legend(loc="best", fontsize=8)
        return fig

    def plot_path(self, ax: Axes | None = None) -> Figure | SubFigure:
        """The path of the centre of mass in the plane."""
        import matplotlib.pyplot as plt

        fig, ax = _fig_ax(ax, plt)
        ax.plot(self.x, self.y, "k-", lw=0.8)
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_aspect("equal", adjustable="datalim")
        return fig

    def plot_heading(
        self,
        ax: Axes | None = None,
        *,
        reference: Callable[[np.ndarray], float | np.ndarray] | None = None,
    ) -> Figure | SubFigure:
        """The heading and its per-period mean, in degrees."""
        import matplotlib.pyplot as plt

        fig, ax = _fig_ax(ax, plt)
        pa = self.period_averages()
        ax.plot(self.t, np.degrees(self.theta), "k-", lw=0.6, label=r"$\theta$")
        ax.plot(
            0.5 * (pa.t_start + pa.t_end), np.degrees(pa.mean_heading), "r.-", label="period mean"
        )
        if reference is not None:
            ax.step(self.t, np.degrees(reference(self.t)), "b--", where="post", label="reference")
        ax.set_xlabel("t")
        ax.set_ylabel("heading [deg]")
        ax.legend(loc="best", fontsize=8)
        return fig

    def plot_speed(self, ax=None, *, reference: float | None = None):
        """The per-period mean speed (18)."""
        import matplotlib.pyplot as plt

        fig, ax = _fig_ax(ax, plt)
        pa = self.period_averages()
        ax.plot(pa.t_end, pa.mean_speed, "k.-", label=r"$\bar v$ (18)")
        if reference is not None:
            ax.axhline(reference, color="b", ls="--", label="reference")
        ax.set_xlabel("t")
        ax.set_ylabel("mean speed")
        ax.legend(loc="best", fontsize=8)
        return fig

    def plot(self, *, limit_cycle=None) -> Figure:
        """Velocity portrait, path and heading side by side."""
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 4))
        self.plot_velocity(axes[0], limit_cycle=limit_cycle)
        self.plot_path(axes[1])
        self.plot_heading(axes[2])
        fig.tight_layout()
        return fig

    # ---------------------------------------------------------------- output
    def to_dict(self) -> dict:
        """Scalars and settings (JSON-ready); the series are written by :meth:`save`."""
        pa = self.period_averages()
        return {
            "params": self.params.to_dict(),
            "slip": self.slip.to_dict(),
            "Omega": self.Omega,
            "t_final": float(self.t[-1]),
            "points_per_period": self.points_per_period,
            "final_mean_speed": float(pa.mean_speed[-1]) if pa.mean_speed.size else None,
            "final_mean_heading_deg": (
                float(np.degrees(pa.mean_heading[-1])) if pa.mean_heading.size else None
            ),
            "stats": self.stats,
        }

    def save(self, directory: str | Path, name: str = "trajectory") -> Path:
        """Write ``name.csv`` (the series) and ``name.json`` (the scalars) to ``directory``."""
        name = check_file_name("name", name)  # stays inside directory
        d = Path(directory)
        make_folder("directory", directory)
        cols = ["t", "u_x", "omega", "x", "y", "theta", "tau", "u_y"]
        data = np.column_stack([getattr(self, c) for c in cols])
        with atomic_path(d / f"{name}.csv") as tmp:
            np.savetxt(tmp, data, delimiter=",", header=",".join(cols), comments="")
        write_json(d / f"{name}.json", self.to_dict())
        return d


def _fig_ax(ax: Axes | None, plt: ModuleType) -> tuple[Figure | SubFigure, Axes]:
    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 4))
        return fig, ax
    return ax.figure, ax
