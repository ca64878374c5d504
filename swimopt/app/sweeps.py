"""Parameter sweeps on Dask: a grid over any parameters of a problem, one task per point.

A sweep names a *base problem* (a problem file) and a *grid*: dotted keys into the base problem
(``"forcing.A"``, ``"forcing.Omega"``, ``"sleigh.c"``, ``"slip.A_y"``, or ``"<kind>.<setting>"``
for the kind's own settings: foil settings, controller gains, ...) with a list of values each.
Every point of the Cartesian product is the base problem with those values, validated as the
problem file would be, and is computed as one Dask task (``client.submit``); the driver takes
the results as they finish (``distributed.as_completed``) and writes each into the store.

The store (``out_dir``)::

    sweep.json        the manifest: the grid and a fingerprint of the sweep
    points/p000012.nc one netCDF file per finished point (values, or its error), written to a
                      temporary file and hard-linked into place: a point is committed atomically
                      and at most once (a second commit of the same point is refused by the
                      file system and ignored)
    commits.log       one line per commit (index, status, attempt id, worker): the audit trail
    sweep.nc          all points merged, with the grid's named dimensions (``xarray``)

Only the driver writes (a single writer: no locks, and workers need no shared file system), so
a point whose task was lost with a killed worker and rerun elsewhere by the scheduler is written
once. A killed or interrupted sweep resumes (``resume=True``, ``swimopt sweep FILE --resume``)
by computing only the points without a file. A point whose task raises (after ``retries``
retries by Dask) is committed as failed with its error message and the sweep goes on; resume
with ``retry_failed=True`` to compute failed points again. Progress (tqdm) shows points done,
failed and the estimated time left.

The cluster is a :class:`distributed.LocalCluster` started for the sweep by default
(``n_workers`` processes of one thread each: the panel method and the solvers are single-threaded
and hold the GIL), any running scheduler by address (``scheduler="tcp://host:8786"``), or a
:class:`distributed.Client` you made, for example on a Slurm or PBS cluster with dask-jobqueue
(not a dependency of swimopt)::

    from dask_jobqueue import SLURMCluster
    from distributed import Client
    from swimopt.app.sweeps import load_sweep, run_sweep

    cluster = SLURMCluster(cores=1, processes=1, memory="2GB", walltime="02:00:00")
    cluster.scale(jobs=32)
    with Client(cluster) as client:
        result = run_sweep(load_sweep("problems/foil_sweep.toml"), "runs/foil_sweep",
                           client=client, resume=True)

or start ``dask scheduler`` and ``dask worker`` yourself and pass ``--scheduler ADDRESS``.
Workers must be able to import swimopt.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from ..errors import ProblemFileError
from .problems import Problem, load_problem
from .sweeping import spec as _spec
from .sweeping.driver import local_cluster, run_sweep, warm_workers
from .sweeping.kind import SweepRunner, sweep_output
from .sweeping.point import run_point
from .sweeping.spec import KIND, MAX_POINTS, GridAxis, SweepSettings, SweepSpec
from .sweeping.store import SweepResult, open_sweep

__all__ = [
    "KIND",
    "MAX_POINTS",
    "GridAxis",
    "SweepResult",
    "SweepSettings",
    "SweepSpec",
    "load_sweep",
    "local_cluster",
    "open_sweep",
    "run_point",
    "run_sweep",
    "sweep_output",
    "sweep_spec",
    "warm_workers",
]


def sweep_spec(
    base: Problem | str | Path,
    grid: Mapping[str, Sequence],
    *,
    name: str | None = None,
    quick: bool = False,
    retries: int = 0,
    max_points: int = MAX_POINTS,
    path: Path | None = None,
    label: str = "grid",
) -> SweepSpec:
    """Validate a grid over a base problem and build every point's problem:
    :func:`~swimopt.app.sweeping.spec.make_spec`, whose parameters and errors these are,
    except that ``base`` may also be a problem file (or the name of one in ``problems/``).
    """
    if not isinstance(base, Problem):
        base = load_problem(base)
    return _spec.make_spec(
        base,
        grid,
        name=name,
        quick=quick,
        retries=retries,
        max_points=max_points,
        path=path,
        label=label,
    )


def load_sweep(path: str | Path, *, quick: bool = False) -> SweepSpec:
    """The sweep of a problem file of kind ``sweep`` (its quick grid with ``quick``)."""
    problem = load_problem(path)
    settings = problem.settings
    if not isinstance(settings, SweepSettings):  # the kind sweep (its settings)
        raise ProblemFileError(problem.path, "kind", f"'{KIND}' (got '{problem.kind}')")
    # the same quick transform as ``swimopt run --quick`` of the file (Runner.quick)
    return (SweepRunner().quick(settings) if quick else settings).spec()
