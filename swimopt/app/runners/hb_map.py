"""Kind ``hb_map``: one-term (or K-harmonic) limit cycles over a grid of (A, Omega),
saved as netCDF, with maps of the mean speed (18) and of the ansatz's accuracy."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from ..._io import atomic_path
from ...errors import InvalidParameterError
from ...periodic.grid import ForcingGrid, HarmonicBalanceGridSettings, harmonic_balance_grid
from ..io import write_json
from .base import Runner, RunOutput, pyplot, save_figure

KIND = "hb_map"


def _run(problem: Any, out_dir: Path) -> RunOutput:
    s: HarmonicBalanceGridSettings = problem.settings
    axes: ForcingGrid = problem.tables.get("grid") or ForcingGrid()
    if problem.sleigh is None:
        raise InvalidParameterError("problem", problem.name, "a [sleigh] table")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    W = axes.Omega_values
    ds = harmonic_balance_grid(problem.sleigh, axes.A_values, W, s, slip=problem.slip)
    with atomic_path(out_dir / "hb_map.nc") as tmp:
        ds.to_netcdf(tmp)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    mesh = ax.pcolormesh(W, axes.A_values, ds.mean_speed.values, shading="auto", cmap="viridis")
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


class HBMapRunner(Runner):
    """Kind ``hb_map``: its runner (the contract: :class:`~.base.Runner`). The kind's table
    is :class:`~swimopt.periodic.grid.HarmonicBalanceGridSettings`; the optional ``[grid]``
    table (:class:`~swimopt.periodic.grid.ForcingGrid`) spans the forcings."""

    KIND = KIND
    Settings = HarmonicBalanceGridSettings
    TABLES: ClassVar[Mapping[str, type[Any]]] = {"grid": ForcingGrid}
    NEEDS = ("sleigh",)

    def quick_tables(self, tables: Mapping[str, Any]) -> Mapping[str, Any]:
        """The ``--quick`` run's grid: at most 40 x 40 points."""
        axes = tables.get("grid") or ForcingGrid()
        return {**tables, "grid": dataclasses.replace(axes, points=min(axes.points, 40))}

    def execute(
        self, problem: Any, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return _run(problem, out_dir)


#: ``run(problem, out_dir, *, quick=False, progress=True)``: the quick variant applied
run = HBMapRunner().run
settings_from_table = HBMapRunner.settings_from_table
