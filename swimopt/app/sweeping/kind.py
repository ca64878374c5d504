"""Kind ``sweep``: a parameter sweep as a problem file (``[sweep]``: its base problem and grid)."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import InvalidParameterError, ProblemFileError
from ..accuracy import ACCURACY_KEY
from ..runners.base import ProblemLike, Runner, RunOutput
from .spec import KIND, SweepSettings

if TYPE_CHECKING:  # the store and Dask load when a sweep runs, not with the registry of kinds
    import xarray as xr

    from .store import SweepResult

__all__ = ["SweepRunner", "run", "settings_from_table", "sweep_output"]


def settings_from_table(table: dict, path: str) -> SweepSettings:
    """The ``[sweep]`` table, its ``base`` already loaded into a problem (``PROBLEM_KEYS``:
    :func:`~swimopt.app.problems.load_problem` resolves and loads it); the sweep's name is
    the file's ``name`` (else its stem)."""
    allowed = {"base", "grid", "quick_grid", "retries", "max_points"}
    for k in table:
        if k not in allowed:
            raise ProblemFileError(path, f"sweep.{k}", f"unknown key (allowed: {sorted(allowed)})")
    if "grid" not in table:
        raise ProblemFileError(path, "sweep.grid", "an empty grid: give at least one key")
    name = tomllib.loads(Path(path).read_text()).get("name", Path(path).stem)
    try:
        return SweepSettings(**table, name=name, path=Path(path))
    except InvalidParameterError as exc:
        raise ProblemFileError(path, f"sweep.{exc.name}", str(exc)) from None


def run(
    problem: ProblemLike,
    out_dir: Path,
    *,
    quick: bool = False,
    progress: bool = True,
    resume: bool = False,
) -> RunOutput:
    """``swimopt run`` of a sweep: a LocalCluster; the base kind's ``sweep_report`` if any."""
    return SweepRunner().run(problem, out_dir, quick=quick, progress=progress, resume=resume)


class SweepRunner(Runner):
    """Kind ``sweep`` under the runner contract (:class:`~swimopt.app.runners.base.Runner`):
    its settings name a base problem file (``PROBLEM_KEYS``); a quick sweep runs its
    ``quick_grid`` of the base's quick points."""

    KIND = KIND
    Settings = SweepSettings
    NEEDS = ()
    PROBLEM_KEYS = ("base",)

    @classmethod
    def settings_from_table(cls, table: dict[str, Any], path: str) -> SweepSettings:
        return settings_from_table(table, path)

    def quick(self, settings: SweepSettings) -> SweepSettings:
        """The ``--quick`` sweep: the quick grid (default the grid) of the base's quick points."""
        grid = settings.grid if settings.quick_grid is None else settings.quick_grid
        return dataclasses.replace(settings, grid=grid, quick_grid=None, quick=True)

    def execute(
        self, problem, out_dir: Path, *, quick: bool, progress: bool, resume: bool
    ) -> RunOutput:
        from .driver import run_sweep

        result = run_sweep(problem.settings.spec(), out_dir, resume=resume, progress=progress)
        return sweep_output(result, out_dir)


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
