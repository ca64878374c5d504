"""Kind ``sweep``: a parameter sweep as a problem file (``[sweep]``: its base problem and grid)."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import InvalidParameterError, ProblemFileError
from ..accuracy import ACCURACY_KEY
from ..runners.base import ProblemLike, Runner, RunOutput
from .spec import KIND, MAX_POINTS, SweepSpec, make_spec

if TYPE_CHECKING:  # the store and Dask load when a sweep runs, not with the registry of kinds
    import xarray as xr

    from .store import SweepResult

__all__ = ["Settings", "SweepRunner", "run", "settings_from_table", "sweep_output"]


@dataclass(frozen=True, kw_only=True)
class Settings:
    """Settings of a ``sweep`` problem (table ``[sweep]``).

    Parameters
    ----------
    base
        The base problem (from ``base = "file.toml"``, relative to the sweep file's folder, or
        the name of a problem in ``problems/``).
    grid
        ``[sweep.grid]``: dotted key -> list of values.
    quick_grid
        ``[sweep.quick_grid]``: the grid of ``--quick`` runs (default: ``grid``).
    retries
        Dask retries of a point whose task raises.
    max_points
        Upper bound on the points (at most :data:`~swimopt.app.sweeping.spec.MAX_POINTS`).
    """

    base: ProblemLike
    grid: dict
    quick_grid: dict
    retries: int = 0
    max_points: int = MAX_POINTS
    path: str = ""
    name: str = ""

    def spec(self, quick: bool = False) -> SweepSpec:
        """The validated sweep of the full (or the quick) grid."""
        label = "sweep.quick_grid" if quick and self.quick_grid is not self.grid else "sweep.grid"
        return make_spec(
            self.base,
            self.quick_grid if quick else self.grid,
            name=self.name,
            quick=quick,
            retries=self.retries,
            max_points=self.max_points,
            path=Path(self.path),
            label=label,
        )


def settings_from_table(table: dict, path: str) -> Settings:
    """The ``[sweep]`` table, its ``base`` already loaded into a problem (``PROBLEM_KEYS``:
    :func:`~swimopt.app.problems.load_problem` resolves and loads it)."""
    allowed = {"base", "grid", "quick_grid", "retries", "max_points"}
    for k in table:
        if k not in allowed:
            raise ProblemFileError(path, f"sweep.{k}", f"unknown key (allowed: {sorted(allowed)})")
    base_problem = table["base"]
    grid = table.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ProblemFileError(path, "sweep.grid", "an empty grid: give at least one key")
    quick_grid = table.get("quick_grid", grid)
    try:
        s = Settings(
            base=base_problem,
            grid=grid,
            quick_grid=quick_grid,
            retries=table.get("retries", 0),
            max_points=table.get("max_points", MAX_POINTS),
            path=str(path),
            name=tomllib.loads(Path(path).read_text()).get("name", Path(path).stem),
        )
        s.spec(False)  # validate both grids now, before anything runs
        s.spec(True)
    except InvalidParameterError as exc:
        raise ProblemFileError(path, f"sweep.{exc.name}", str(exc)) from None
    return s


def run(
    problem, out_dir: Path, *, quick: bool = False, progress: bool = True, resume: bool = False
) -> RunOutput:
    """``swimopt run`` of a sweep: a LocalCluster; the base kind's ``sweep_report`` if any."""
    from .driver import run_sweep

    spec = problem.settings.spec(quick)
    result = run_sweep(spec, Path(out_dir), resume=resume, progress=progress)
    return sweep_output(result, Path(out_dir))


_Settings = Settings  # (the class attribute below shadows the name)


class SweepRunner(Runner):
    """Kind ``sweep`` under the runner contract (:class:`~swimopt.app.runners.base.Runner`):
    its settings name a base problem file (``PROBLEM_KEYS``); a quick sweep runs its
    ``quick_grid`` of the base's quick points."""

    KIND = KIND
    Settings = Settings
    NEEDS = ()
    PROBLEM_KEYS = ("base",)

    @classmethod
    def settings_from_table(cls, table: dict[str, Any], path: str) -> _Settings:
        return settings_from_table(table, path)

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        return run(problem, out_dir, quick=quick, progress=progress, resume=resume)


def sweep_output(result: SweepResult, out_dir: Path) -> RunOutput:
    """The run output (summary, figures, markdown) of a finished sweep."""
    figures, md = result.spec.base.runner.sweep_report(result.dataset, out_dir, spec=result.spec)
    s = result.stats
    warned = _accuracy_warnings(result.dataset)
    if warned:
        md += "\n\n**Accuracy warnings** (points worse than their tolerance):\n\n"
        md += "\n".join(f"- {w}" for w in warned) + "\n"
    head = (
        f"### Sweep {result.spec.name} ({'quick' if result.spec.quick else 'full'})\n\n"
        f"{s['n_points']} points over {', '.join(a.key for a in result.spec.axes)}: "
        f"{s['n_ok']} ok, {s['n_failed']} failed, {s['n_missing']} missing; {s['computed']} "
        f"computed now, {s['reused']} reused from the store, {s['wall_time_s']:.1f} s on "
        f"{s['n_workers']} workers. Store: `{result.out_dir}`.\n\n"
    )
    summary: dict[str, Any] = {"sweep": s}
    if warned:
        summary[ACCURACY_KEY] = warned
    return RunOutput(summary=summary, figures=figures, markdown=head + md)


def _accuracy_warnings(ds: xr.Dataset) -> list[str]:
    """``"point <index> (<coordinates>): <warning>"`` for each point that warned."""
    if "accuracy_warnings" not in ds:
        return []
    out = []
    flat = ds["accuracy_warnings"].values.ravel()
    for i in np.nonzero([bool(w) for w in flat])[0]:
        ijk = np.unravel_index(int(i), ds["accuracy_warnings"].shape)
        dims = ds["accuracy_warnings"].dims
        where = ", ".join(f"{d}={ds[d].values[j]}" for d, j in zip(dims, ijk, strict=True))
        out.append(f"point {int(i)} ({where}): {flat[i]}")
    return out
