"""Kind ``hb_map``: one-term (or K-harmonic) limit cycles over a grid of (A, Omega),
saved as netCDF, with maps of the mean speed (18) and of the ansatz's accuracy."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..._io import atomic_path
from ..._validation import check_int, check_positive, check_real
from ...errors import InvalidParameterError
from ...periodic.grid import harmonic_balance_grid
from ..io import write_json
from .base import Runner, RunOutput, pyplot, save_figure

KIND = "hb_map"


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of an ``hb_map`` problem.

    Parameters
    ----------
    A_range
        ``[low, high]`` torque amplitudes, ``low < high``.
    Omega_range
        ``[low, high]`` forcing frequencies, ``0 < low < high``.
    points
        Grid points along each axis, >= 2.
    harmonics
        ``K`` of the balance.
    """

    A_range: tuple[float, float] = (0.1, 5.0)
    Omega_range: tuple[float, float] = (0.2, 5.0)
    points: int = 100
    harmonics: int = 1

    def __post_init__(self) -> None:
        for name in ("A_range", "Omega_range"):
            value = tuple(getattr(self, name))
            if len(value) != 2:
                raise InvalidParameterError(name, value, "[low, high]")
            low, high = (check_real(f"{name}[{i}]", v) for i, v in enumerate(value))
            if not low < high:
                raise InvalidParameterError(name, value, "low < high")
            object.__setattr__(self, name, (low, high))
        check_positive("Omega_range[0]", self.Omega_range[0])
        object.__setattr__(self, "points", check_int("points", self.points, low=2, high=2000))
        object.__setattr__(self, "harmonics", check_int("harmonics", self.harmonics, low=1))


def _run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True) -> RunOutput:
    s: Settings = problem.settings
    if problem.sleigh is None:
        raise InvalidParameterError("problem", problem.name, "a [sleigh] table")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    n = s.points
    A = np.linspace(*s.A_range, n)
    W = np.linspace(*s.Omega_range, n)
    ds = harmonic_balance_grid(problem.sleigh, A, W, slip=problem.slip, harmonics=s.harmonics)
    with atomic_path(out_dir / "hb_map.nc") as tmp:
        ds.to_netcdf(tmp)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    mesh = ax.pcolormesh(W, A, ds.mean_speed.values, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="mean speed (18)")
    ax.set_xlabel(r"$\Omega$")
    ax.set_ylabel("A")
    ax.set_title(f"Mean speed of the {s.harmonics}-harmonic limit cycle")
    figures = {"mean_speed_map": save_figure(fig, out_dir / "mean_speed_map.png")}
    summary = {
        "points": int(ds.converged.size),
        "converged": int(ds.converged.sum()),
        "max_residual": float(ds.residual.where(ds.converged).max()),
        "wall_time_s": float(ds.attrs["wall_time_s"]),
        "max_mean_speed": float(ds.mean_speed.max()),
        # the accuracy contract per point (the grid also warns once if any is above it):
        # the estimate bounds the relative error of each point's mean speed, u_c, harmonics
        "max_error_estimate": float(ds.error_estimate.where(ds.converged).max()),
        "error_tolerance": float(ds.attrs["max_residual"]),
        "max_ode_residual": float(ds.ode_residual.where(ds.converged).max()),
        "inaccurate_points": int((ds.converged & ~ds.accurate).sum()),
    }
    write_json(out_dir / "summary.json", summary)
    md = (
        f"{summary['converged']} of {summary['points']} grid points solved in "
        f"{summary['wall_time_s']:.2f} s (max residual of (15): {summary['max_residual']:.1e}); "
        "the grid is in `hb_map.nc` (netCDF, dimensions A and Omega). Where the forcing is "
        "slow and strong the heading swings by more than 90 degrees and (18), the velocity "
        "projected on the mean heading, turns negative; the one-term ansatz is inaccurate "
        "there (studies/hb_error_vs_amplitude.py). Its accuracy estimate (a bound of the "
        "relative error of each point's mean speed, u_c and harmonics, variable "
        f"`error_estimate`) is above the tolerance {summary['error_tolerance']:g} at "
        f"{summary['inaccurate_points']} points (variable `accurate`)."
    )
    return RunOutput(summary=summary, figures=figures, markdown=md)


_Settings = Settings  # (the class attribute below shadows the name)


class HBMapRunner(Runner):
    """Kind ``hb_map``: its runner (the contract: :class:`~.base.Runner`)."""

    KIND = KIND
    Settings = Settings
    NEEDS = ("sleigh",)

    def quick(self, settings: _Settings) -> _Settings:
        """The ``--quick`` run's settings."""
        return dataclasses.replace(settings, points=min(settings.points, 40))

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir, quick=quick, progress=progress)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = HBMapRunner().run
settings_from_table = HBMapRunner.settings_from_table
