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

import contextlib
import dataclasses
import functools
import hashlib
import json
import math
import os
import tempfile
import threading
import time
import tomllib
import uuid
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import dask
import netCDF4  # noqa: F401  (the store's backend: imported before the first commit)
import numpy as np
import xarray as xr
from distributed import Client, LocalCluster, as_completed
from tqdm.auto import tqdm

from .._validation import check_file_name, check_int
from ..errors import InvalidParameterError, ProblemFileError, SwimoptError
from ..sleigh.params import SleighParams
from .accuracy import ACCURACY_KEY, capture_accuracy_warnings
from .io import FILE_MODE, write_json
from .problems import Problem, default_problems_dir, load_problem
from .runners import runner_for
from .runners.base import RunOutput

__all__ = [
    "KIND",
    "MAX_POINTS",
    "GridAxis",
    "SweepResult",
    "SweepSpec",
    "load_sweep",
    "local_cluster",
    "open_sweep",
    "run_point",
    "run_sweep",
    "sweep_spec",
    "warm_workers",
]

KIND = "sweep"
#: The most points one sweep may have (each point is a Dask task and a file in the store).
MAX_POINTS = 10_000
PointFunction = Callable[..., Mapping[str, Any]]
_TABLES = ("sleigh", "forcing", "slip")


# ---------------------------------------------------------------------------------------------
# The grid
@dataclass(frozen=True)
class GridAxis:
    """One axis of a sweep's grid.

    Attributes
    ----------
    key
        The dotted key into the base problem (``"forcing.A"``).
    name
        The dimension's name in the store (the key with ``.`` -> ``_``: ``"forcing_A"``).
    values
        The values, distinct.
    """

    key: str
    name: str
    values: tuple

    def to_dict(self) -> dict:
        return {"key": self.key, "name": self.name, "values": list(self.values)}


@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A validated sweep: the base problem, the grid and every point's problem.

    Attributes
    ----------
    name
        The sweep's name.
    base
        The base problem.
    axes
        The grid, one axis per swept key (points in C order: the last axis varies fastest).
    problems
        The problem of every point, validated.
    quick
        Whether each point runs its base problem's quick version.
    retries
        Dask retries of a point whose task raises, before it is recorded as failed.
    path
        The sweep file (``None`` for a sweep built in Python).
    """

    name: str
    base: Problem
    axes: tuple[GridAxis, ...]
    problems: tuple[Problem, ...]
    quick: bool = False
    retries: int = 0
    path: Path | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    @property
    def n_points(self) -> int:
        return len(self.problems)

    def point(self, index: int) -> dict[str, Any]:
        """The swept values of point ``index``, by key."""
        ijk = np.unravel_index(index, self.shape)
        return {a.key: a.values[i] for a, i in zip(self.axes, ijk, strict=True)}

    def fingerprint(self, point_name: str = "") -> str:
        """A hash of everything that determines the points' results (checked on resume)."""
        text = json.dumps(
            {
                "axes": [a.to_dict() for a in self.axes],
                "base": repr(
                    (
                        self.base.kind,
                        self.base.sleigh,
                        self.base.forcing,
                        self.base.slip,
                        self.base.settings,
                    )
                ),
                "quick": self.quick,
                "point": point_name,
            },
            sort_keys=True,
            default=repr,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _axis(key: str, values: Any, where: Path | str, label: str) -> GridAxis:
    if not isinstance(key, str) or not key or key.count(".") < 1:
        raise ProblemFileError(where, f"{label}.{key}", "a dotted key 'table.field'")
    if isinstance(values, str | bytes) or not isinstance(values, Sequence) or not values:
        raise ProblemFileError(where, f"{label}.{key}", "a non-empty list of values")
    vals = []
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            raise ProblemFileError(where, f"{label}.{key}", f"finite values (got {v!r})")
        if not isinstance(v, bool | int | float | str):
            raise ProblemFileError(where, f"{label}.{key}", f"numbers or strings (got {v!r})")
        vals.append(v.item() if isinstance(v, np.generic) else v)
    if len(set(vals)) != len(vals):
        raise ProblemFileError(where, f"{label}.{key}", f"distinct values (got {vals})")
    return GridAxis(key=key, name=key.replace(".", "_"), values=tuple(vals))


def _sleigh_given(base: Problem) -> str:
    """``"I"`` or ``"alpha"``: which one the base file gives (kept fixed when m or b is swept)."""
    with contextlib.suppress(OSError, tomllib.TOMLDecodeError):
        table = tomllib.loads(Path(base.path).read_text()).get("sleigh", {})
        if "I" in table:
            return "I"
    return "alpha"


def _replace_path(obj: Any, parts: list[str], value: Any, given: str) -> Any:
    """``obj`` with the field ``parts[0]`` (recursively ``parts[1:]``) set to ``value``."""
    name, rest = parts[0], parts[1:]
    if isinstance(obj, dict):
        if name not in obj:
            raise KeyError(name)
        return {**obj, name: _replace_path(obj[name], rest, value, given) if rest else value}
    if not dataclasses.is_dataclass(obj):
        raise KeyError(name)
    names = {f.name for f in dataclasses.fields(obj) if f.init}
    if name not in names:
        raise KeyError(name)
    new = _replace_path(getattr(obj, name), rest, value, given) if rest else value
    if isinstance(obj, SleighParams):
        # I and alpha are two views of one inertia: sweeping one drops the other; sweeping
        # m or b keeps the one the file gave fixed
        if name in ("I", "alpha"):
            drop = "alpha" if name == "I" else "I"
        else:
            drop = "alpha" if given == "I" else "I"
        changes: dict[str, Any] = {name: new, drop: None}
        return dataclasses.replace(obj, **changes)
    # is_dataclass narrows obj to instance-or-class; here it is an instance
    return dataclasses.replace(obj, **{name: new})  # type: ignore[type-var]


def _point_problem(base: Problem, values: Mapping[str, Any], where, label: str) -> Problem:
    given = _sleigh_given(base)
    problem = base
    for key, value in values.items():
        table, *parts = key.split(".")
        if table in _TABLES:
            attr = table
        elif table == base.kind:
            attr = "settings"
        else:
            tables = ", ".join([*_TABLES, base.kind])
            raise ProblemFileError(
                where, f"{label}.{key}", f"no table '{table}' in a {base.kind} problem "
                f"({base.path}); sweepable tables: {tables}"
            )  # fmt: skip
        obj = getattr(problem, attr)
        if obj is None:
            raise ProblemFileError(where, f"{label}.{key}", f"{base.path} has no [{table}] table")
        try:
            new = _replace_path(obj, parts, value, given)
        except KeyError as exc:
            raise ProblemFileError(
                where, f"{label}.{key}", f"no key '{exc.args[0]}' in [{table}] of {base.path}"
            ) from None
        except (InvalidParameterError, TypeError) as exc:
            raise ProblemFileError(where, f"{label}.{key}", f"value {value!r}: {exc}") from None
        problem = dataclasses.replace(problem, **{attr: new})
    return problem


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
    """Validate a grid over a base problem and build every point's problem.

    Parameters
    ----------
    base
        The base problem, or its file (or the name of one in ``problems/``).
    grid
        Dotted key -> values (see the module docstring). Keys and values are checked against
        the base problem: every point is built and validated here, before anything runs.
    name
        The sweep's name (default ``<base>_sweep``).
    quick
        Run each point's quick version.
    retries
        Dask retries of a point whose task raises (0-10).
    max_points
        The most points allowed (at most :data:`MAX_POINTS`).
    path, label
        The sweep file and the table of the grid, for error messages.

    Raises
    ------
    ProblemFileError
        A key that the base problem does not have, a bad value, an empty grid or axis, or more
        than ``max_points`` points (naming the file and the key).
    """
    if not isinstance(base, Problem):
        base = load_problem(base)
    where = path or base.path
    if base.kind == KIND:
        raise ProblemFileError(where, "base", "a sweep's base problem cannot be a sweep")
    max_points = check_int("max_points", max_points, low=1, high=MAX_POINTS)
    retries = check_int("retries", retries, low=0, high=10)
    if not isinstance(grid, Mapping) or not grid:
        raise ProblemFileError(where, label, "an empty grid: give at least one key and values")
    axes = tuple(_axis(k, v, where, label) for k, v in grid.items())
    if len({a.name for a in axes}) != len(axes):
        raise ProblemFileError(where, label, "two keys give the same dimension name")
    n = math.prod(len(a.values) for a in axes)
    if n > max_points:
        raise ProblemFileError(where, label, f"{n} points, more than the limit of {max_points}")
    problems = []
    for ijk in np.ndindex(*(len(a.values) for a in axes)):
        values = {a.key: a.values[i] for a, i in zip(axes, ijk, strict=True)}
        problems.append(_point_problem(base, values, where, label))
    return SweepSpec(name=name or f"{base.name}_sweep", base=base, axes=axes,
                     problems=tuple(problems), quick=bool(quick), retries=retries,
                     path=Path(path) if path else None)  # fmt: skip


# ---------------------------------------------------------------------------------------------
# One point (runs on a worker)
def _flatten(prefix: str, value: Any, out: dict) -> None:
    if isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{prefix}_{k}" if prefix else str(k), v, out)
    elif isinstance(value, bool | np.bool_):
        out[prefix] = float(value)
    elif isinstance(value, int | float | np.number | str):
        out[prefix] = value
    elif isinstance(value, list | tuple | np.ndarray):
        with contextlib.suppress(ValueError, TypeError):
            arr = np.asarray(value, dtype=float)
            out[prefix] = arr


def run_point(problem: Problem, *, quick: bool = False) -> dict[str, Any]:
    """The default point function: the numbers of one problem.

    The kind's ``sweep_point(problem, quick=...)`` when its runner has one (numbers only, no
    files), else the kind's ``run`` into a temporary folder with its summary flattened
    (nested keys joined by ``_``; numbers, strings and numeric lists kept).
    """
    runner = runner_for(problem.kind)
    if hasattr(runner, "sweep_point"):
        return dict(runner.sweep_point(problem, quick=quick))
    with tempfile.TemporaryDirectory(prefix="swimopt-point-") as d:
        output = runner.run(problem, Path(d), quick=quick, progress=False)
    out: dict[str, Any] = {}
    _flatten("", output.summary, out)
    return out


def _as_variable(name: str, value: Any) -> tuple[tuple[str, ...], np.ndarray]:
    """A point's value as ``(dims, array)``: scalars 0-d, arrays with ``<name>_<k>`` dims."""
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], tuple | list):
        dims, arr = tuple(value[0]), np.asarray(value[1])
    else:
        arr = np.asarray(value)
        dims = tuple(f"{name}_{k}" for k in range(arr.ndim))
    if arr.dtype.kind in "US":
        return dims, arr.astype(object)
    if arr.dtype.kind not in "biuf":
        raise InvalidParameterError(f"point value {name}", value, "numbers or strings")
    return dims, arr.astype(float)


def _execute(point: PointFunction, problem: Problem, quick: bool, index: int) -> dict:
    """The task of one point: run ``point`` (BLAS on one thread) and tag the attempt."""
    from threadpoolctl import threadpool_limits

    try:
        from distributed import get_worker

        worker = get_worker().address
    except ValueError:  # not on a Dask worker (called directly)
        worker = "local"
    started = time.time()  # wall clock: comparable between processes on one machine
    start, cpu = time.perf_counter(), time.process_time()
    with threadpool_limits(limits=1, user_api="blas"), capture_accuracy_warnings() as accuracy:
        values = point(problem, quick=quick)
    return {
        # a point worse than its tolerance is kept and says so (the store, the summary)
        "accuracy_warnings": " | ".join(accuracy),
        "index": index,
        "values": {k: _as_variable(k, v) for k, v in values.items()},
        "attempt": uuid.uuid4().hex,
        "worker": worker,
        "pid": os.getpid(),
        "started": started,
        "wall_time_s": time.perf_counter() - start,
        "cpu_time_s": time.process_time() - cpu,  # the worker process's (its own threads)
    }


# ---------------------------------------------------------------------------------------------
# The store
def _local_io() -> dask.config.set:
    """xarray's file locks in this process only: with a distributed client open, xarray would
    take a distributed lock through the scheduler for every file (seconds on a loaded machine);
    the store has a single writer, so a local lock is enough."""
    return dask.config.set(scheduler="synchronous")


def _point_file(out_dir: Path, index: int) -> Path:
    return out_dir / "points" / f"p{index:06d}.nc"


def _commit(out_dir: Path, record: dict) -> bool:
    """Write one point atomically and at most once; ``False`` if it was already committed."""
    index = record["index"]
    final = _point_file(out_dir, index)
    if final.exists():
        return False
    data = {k: (dims, arr) for k, (dims, arr) in record.get("values", {}).items()}
    attrs = {k: record[k] for k in ("index", "status", "error", "attempt", "worker", "pid",
                                     "started", "wall_time_s", "cpu_time_s")}  # fmt: skip
    attrs["accuracy_warnings"] = record.get("accuracy_warnings", "")
    fd, tmp = tempfile.mkstemp(prefix=f".p{index:06d}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    try:
        with _local_io():
            xr.Dataset(data, attrs=attrs).to_netcdf(tmp)
        os.chmod(tmp, FILE_MODE)  # mkstemp's file is private; the store is not
        try:
            os.link(tmp, final)  # atomic and refuses to replace: the first commit wins
        except FileExistsError:
            return False
        except OSError:  # a file system without hard links: rename (still atomic)
            if final.exists():
                return False
            os.replace(tmp, final)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    line = f"{index} {record['status']} {record['attempt']} {record['worker']} {time.time():.3f}\n"
    with open(out_dir / "commits.log", "a") as log:
        log.write(line)
    return True


def _manifest(spec: SweepSpec, point: PointFunction) -> dict:
    # the function's name, not its bound arguments (a partial's delay or log file may change)
    func = point.func if isinstance(point, functools.partial) else point
    name = f"{getattr(func, '__module__', '')}.{getattr(func, '__qualname__', type(func).__name__)}"
    return {
        "name": spec.name,
        "fingerprint": spec.fingerprint(name),
        "base": str(spec.base.path),
        "sweep_file": str(spec.path) if spec.path else None,
        "quick": spec.quick,
        "point_function": name,
        "n_points": spec.n_points,
        "axes": [a.to_dict() for a in spec.axes],
    }


def _prepare_store(out_dir: Path, manifest: dict, *, resume: bool, retry_failed: bool) -> set:
    """Make or check the store; the indices of the points already committed (kept)."""
    mf = out_dir / "sweep.json"
    points = out_dir / "points"
    if mf.exists():
        old = json.loads(mf.read_text())
        committed = sorted(points.glob("p*.nc"))
        if committed and not resume:
            raise InvalidParameterError(
                "out_dir", str(out_dir), f"a new folder or resume=True (it holds "
                f"{len(committed)} finished points of sweep '{old.get('name')}')"
            )  # fmt: skip
        if committed and old.get("fingerprint") != manifest["fingerprint"]:
            raise InvalidParameterError(
                "out_dir", str(out_dir), "the store of the same sweep to resume (its grid, base "
                "problem or point function differ)"
            )  # fmt: skip
    points.mkdir(parents=True, exist_ok=True)
    tmp = out_dir / ".sweep.json.tmp"
    tmp.write_text(json.dumps(manifest, indent=2, default=repr))
    os.replace(tmp, mf)
    done = set()
    for f in points.glob("p*.nc"):
        index = int(f.stem[1:])
        if retry_failed:
            with _local_io(), xr.open_dataset(f) as ds:
                failed = ds.attrs.get("status") != "ok"
            if failed:
                f.unlink()
                continue
        done.add(index)
    return done


def open_sweep(out_dir: str | Path) -> xr.Dataset:
    """The store's points merged into one dataset with the grid's named dimensions.

    Works on a finished or a partial sweep: missing points are NaN with ``status =
    "missing"``. Variables ``status`` ("ok", "failed", "missing"), ``error`` (the failed
    point's message), ``attempt``, ``worker``, ``started`` (the Unix time its computation
    started on the worker), ``wall_time_s`` (its computation's duration) and ``cpu_time_s``
    (the CPU time of the worker process meanwhile) are per point.
    """
    out_dir = Path(out_dir)
    mf = out_dir / "sweep.json"
    if not mf.is_file():
        raise InvalidParameterError("out_dir", str(out_dir), "a sweep store (with sweep.json)")
    manifest = json.loads(mf.read_text())
    axes = manifest["axes"]
    shape = tuple(len(a["values"]) for a in axes)
    dims = tuple(a["name"] for a in axes)
    meta = {k: np.full(shape, "" if k != "status" else "missing", dtype=object)
            for k in ("status", "error", "attempt", "worker", "accuracy_warnings")}  # fmt: skip
    wall = np.full(shape, np.nan)
    started = np.full(shape, np.nan)
    cpu = np.full(shape, np.nan)
    # keyed like xarray's data_vars (Hashable; the names are str in our netCDF files)
    variables: dict[Hashable, tuple[tuple[Hashable, ...], np.ndarray]] = {}
    for f in sorted((out_dir / "points").glob("p*.nc")):
        with _local_io(), xr.open_dataset(f) as p:
            p.load()
        ijk = np.unravel_index(int(p.attrs["index"]), shape)
        for k in meta:
            meta[k][ijk] = str(p.attrs.get(k, ""))
        wall[ijk] = float(p.attrs.get("wall_time_s", np.nan))
        started[ijk] = float(p.attrs.get("started", np.nan))
        cpu[ijk] = float(p.attrs.get("cpu_time_s", np.nan))
        for name, da in p.data_vars.items():
            if name not in variables:
                fill = "" if da.dtype.kind in "OUS" else np.nan
                arr = np.full(shape + da.shape, fill, dtype=object if fill == "" else float)
                variables[name] = (dims + tuple(da.dims), arr)
            arr = variables[name][1]
            if arr.shape[len(shape) :] != da.shape:
                want = arr.shape[len(shape) :]
                raise InvalidParameterError(
                    f"variable {name}", da.shape, f"the same shape at every point {want}"
                )
            # a 0-d text value goes in as its str (as an array it would be one object in
            # a text column that also holds the failed points' "", which xarray rejects)
            arr[ijk] = da.values.item() if da.ndim == 0 and arr.dtype == object else da.values
    data: dict[Hashable, tuple[tuple[Hashable, ...], np.ndarray]]
    data = {k: (dims, v) for k, v in meta.items()}
    data["wall_time_s"] = (dims, wall)
    data["started"] = (dims, started)
    data["cpu_time_s"] = (dims, cpu)
    data.update(variables)
    coords = {a["name"]: (a["name"], np.asarray(a["values"]), {"key": a["key"]}) for a in axes}
    attrs = {k: manifest[k] for k in ("name", "fingerprint", "base", "point_function")}
    attrs["quick"] = int(manifest["quick"])
    return xr.Dataset(data, coords=coords, attrs=attrs)


# ---------------------------------------------------------------------------------------------
# The driver
@dataclass(frozen=True)
class SweepResult:
    """Result of :func:`run_sweep`.

    Attributes
    ----------
    spec
        The sweep.
    dataset
        All points (:func:`open_sweep` of the store), with the grid's named dimensions.
    out_dir
        The store.
    stats
        ``n_points``, ``n_ok``, ``n_failed``, ``n_missing``, ``computed`` (points computed in
        this call), ``reused`` (already in the store), ``duplicates_ignored``, ``wall_time_s``,
        ``n_workers``, ``scheduler``.
    """

    spec: SweepSpec
    dataset: xr.Dataset
    out_dir: Path
    stats: dict = field(default_factory=dict)

    def plot(self, variable: str | None = None, ax=None):
        """A map (2-D grid), a line (1-D) of one scalar variable per point; returns the figure."""
        import matplotlib.pyplot as plt

        ds = self.dataset
        # str(): xarray types the names Hashable; ours are str already
        grid_dims = tuple(a.name for a in self.spec.axes)
        timing = ("wall_time_s", "started", "cpu_time_s")
        names = [str(k) for k, v in ds.data_vars.items() if v.dims == grid_dims
                 and v.dtype.kind == "f" and k not in timing]  # fmt: skip
        variable = variable or (names[0] if names else "wall_time_s")
        if variable not in ds:
            raise InvalidParameterError(
                "variable", variable, f"one of {sorted(map(str, ds.data_vars))}"
            )
        if len(self.spec.axes) > 2:
            raise InvalidParameterError("grid", self.spec.shape, "1 or 2 axes to plot")
        fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5, 4))
        da = ds[variable]
        if da.ndim == 2:
            da.plot(ax=ax)
        else:
            da.plot(ax=ax, marker="o")
        ax.set_title(f"{self.spec.name}: {variable}")
        return fig

    def save(self, directory: str | Path) -> Path:
        """Write ``sweep.nc`` (the merged points) and ``sweep_stats.json`` into ``directory``."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        tmp = d / ".sweep.nc.tmp"
        with _local_io():
            self.dataset.to_netcdf(tmp)
        os.replace(tmp, d / "sweep.nc")
        write_json(d / "sweep_stats.json", self.stats, default=repr)
        return d


@contextlib.contextmanager
def _connect(client, scheduler: str | None, n_workers: int | None) -> Iterator[Client]:
    """The client to use: the given one, one to ``scheduler``, or a LocalCluster's."""
    if client is not None:
        if scheduler is not None or n_workers is not None:
            raise InvalidParameterError("scheduler/n_workers", (scheduler, n_workers),
                                        "None when a client is given")  # fmt: skip
        yield client
        return
    if scheduler is not None:
        if n_workers is not None:
            raise InvalidParameterError("n_workers", n_workers, "None with a scheduler address")
        with Client(scheduler) as c:
            yield c
        return
    with local_cluster(n_workers) as c:
        yield c


#: Settings of the LocalCluster's workers (handed to them by their nannies). The statistical
#: profiler samples the computing thread's stack every 10 ms from a thread of its own, which
#: takes the GIL and a share of a core that, with every core computing a point, a point would
#: have had; there is no dashboard to show its profiles (``dashboard_address=None``).
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}


@contextlib.contextmanager
def local_cluster(n_workers: int | None = None) -> Iterator[Client]:
    """A client of a :class:`distributed.LocalCluster` made for sweeps, closed on exit.

    ``n_workers`` processes (default: the number of CPUs) of one thread each: the points hold
    the GIL (numpy on small arrays, CasADi).
    """
    n = check_int("n_workers", n_workers or os.cpu_count() or 1, low=1, high=512)
    with (
        dask.config.set(LOCAL_WORKER_CONFIG),
        LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def _failure(index: int, exc: BaseException | None) -> dict:
    text = f"{type(exc).__name__}: {exc}" if exc is not None else "unknown error"
    return {"index": index, "status": "failed", "error": text, "attempt": "", "worker": "",
            "pid": -1, "started": float("nan"), "wall_time_s": float("nan"),
            "cpu_time_s": float("nan"),
            "values": {}}  # fmt: skip


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    client: Client | None = None,
    scheduler: str | None = None,
    n_workers: int | None = None,
    point: PointFunction = run_point,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
) -> SweepResult:
    """Run a sweep on Dask, writing every point into the store ``out_dir`` as it finishes.

    Parameters
    ----------
    spec
        The sweep (:func:`load_sweep`, :func:`sweep_spec`).
    out_dir
        The store (see the module docstring); made if missing.
    client, scheduler, n_workers
        Where to run: a :class:`distributed.Client`, or the address of a running scheduler, or
        (default) a LocalCluster of ``n_workers`` single-threaded worker processes (default: the
        number of CPUs) started and closed here.
    point
        ``point(problem, quick=...) -> {name: value}`` computing one point on a worker: a
        number, a string, an array or ``(dims, array)`` per name; default :func:`run_point`.
        Must be importable by the workers (a module-level function or a partial of one).
    resume
        Keep the points already in ``out_dir`` and compute the rest (the store must be the same
        sweep's). Without it a store with finished points is an error.
    retry_failed
        With ``resume``, compute the points recorded as failed again.
    progress
        Show a tqdm bar: points done, failed, estimated time left.
    """
    if not isinstance(spec, SweepSpec):
        raise InvalidParameterError("spec", spec, "a SweepSpec (load_sweep, sweep_spec)")
    if not callable(point):
        raise InvalidParameterError("point", point, "a callable point(problem, quick=...)")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    manifest = _manifest(spec, point)
    done = _prepare_store(out_dir, manifest, resume=resume, retry_failed=retry_failed)
    todo = [i for i in range(spec.n_points) if i not in done]
    start = time.perf_counter()
    counts = {"computed": 0, "failed_now": 0, "duplicates_ignored": 0}
    info = {"n_workers": 0, "scheduler": ""}
    bar = tqdm(total=spec.n_points, initial=len(done), desc=spec.name, unit="point",
               disable=not progress)  # fmt: skip
    try:
        if todo:
            with _connect(client, scheduler, n_workers) as c:
                assert c.scheduler is not None  # a connected client has its scheduler's rpc
                info = {"n_workers": len(c.scheduler_info()["workers"]),
                        "scheduler": c.scheduler.address}  # fmt: skip
                _drive(c, spec, point, todo, out_dir, manifest["fingerprint"], counts, bar)
    finally:
        bar.close()
    ds = open_sweep(out_dir)
    status = ds["status"].values
    stats = {
        "n_points": spec.n_points,
        "n_ok": int(np.sum(status == "ok")),
        "n_failed": int(np.sum(status == "failed")),
        "n_missing": int(np.sum(status == "missing")),
        "reused": len(done),
        **counts,
        "wall_time_s": time.perf_counter() - start,
        **info,
    }
    result = SweepResult(spec=spec, dataset=ds, out_dir=out_dir, stats=stats)
    result.save(out_dir)
    return result


def _warm_worker(kind: str) -> float:
    """On a worker: import the kind's runner and run its ``sweep_warm()``; the seconds taken."""
    start = time.perf_counter()
    runner = runner_for(kind)
    if hasattr(runner, "sweep_warm"):
        runner.sweep_warm()
    return time.perf_counter() - start


def warm_workers(client: Client, spec: SweepSpec) -> dict[str, float]:
    """Prepare every worker of ``client`` for the points of ``spec``: import the base kind's
    runner and what its points load lazily (its ``sweep_warm()``), on all workers at once.

    :func:`run_sweep` calls it before submitting the points, so that no point's time includes
    the imports. Returns the seconds each worker took (by address); a worker that failed is
    left out (its first point then pays the imports).
    """
    if not isinstance(spec, SweepSpec):
        raise InvalidParameterError("spec", spec, "a SweepSpec (load_sweep, sweep_spec)")
    times = client.run(_warm_worker, spec.base.kind, on_error="return")
    return {str(k): float(v) for k, v in times.items() if isinstance(v, float)}


def _order(spec: SweepSpec, todo: Sequence[int]) -> list[int]:
    """The order of submission: by the base kind's cost estimate ``sweep_cost(problem,
    quick)``, longest first, if it has one (the last points to start are then short ones and
    the workers finish together), else the grid's order."""
    runner = runner_for(spec.base.kind)
    if not hasattr(runner, "sweep_cost"):
        return list(todo)
    cost = {i: float(runner.sweep_cost(spec.problems[i], quick=spec.quick)) for i in todo}
    return sorted(todo, key=lambda i: (-cost[i], i))


def _slots(c: Client) -> int:
    """Points to keep in flight: one per worker thread (at least one)."""
    return max(1, sum(c.nthreads().values()))


class _Dispatcher:
    """Hands out points one per free worker thread: the next point is submitted from the
    done-callback of the previous one (Dask runs those in a thread of their own), so a worker
    gets its next point while the driver's main thread is still committing results."""

    def __init__(self, c: Client, spec: SweepSpec, point, order: list[int], token: str):
        self.c, self.spec, self.point, self.token = c, spec, point, token
        self.queue = order[::-1]  # pop() from the end
        self.index_of: dict = {}
        self.submitted: list = []
        self.in_flight = 0
        self.stopped = False
        self.lock = threading.Lock()
        self.ac = as_completed(loop=c.loop)

    def fill(self) -> None:
        while True:
            with self.lock:
                if self.stopped or not self.queue or self.in_flight >= _slots(self.c):
                    return
                i = self.queue.pop()
                self.in_flight += 1
            try:
                fut = self.c.submit(_execute, self.point, self.spec.problems[i], self.spec.quick,
                                    i, key=f"swimopt-sweep-{self.token}-{i}",
                                    retries=self.spec.retries)  # fmt: skip
            except Exception:  # the client is closing: leave the point for a resume
                with self.lock:
                    self.in_flight -= 1
                    self.stopped = True
                return
            self.index_of[fut.key] = i
            self.submitted.append(fut)
            self.ac.add(fut)
            fut.add_done_callback(self._done)

    def _done(self, fut) -> None:
        with self.lock:
            self.in_flight -= 1
        self.fill()

    def finished(self) -> bool:
        with self.lock:
            return self.in_flight == 0 and (self.stopped or not self.queue)

    def stop(self) -> None:
        with self.lock:
            self.stopped = True
            self.queue.clear()
        self.c.cancel([f for f in self.submitted if not f.done()])


def _drive(c: Client, spec, point, todo, out_dir: Path, token: str, counts: dict, bar) -> None:
    """Hand out the points, commit them as they complete (as_completed), cancel leftovers.

    A point is submitted only when a worker thread is free (one in flight per thread of the
    cluster, counted again at every completion: workers may come and go): a scheduler given
    all points at once may queue a second point on a busy worker (Dask's default
    ``worker-saturation`` 1.1 does on one-thread workers) while another worker idles.
    """
    warm_workers(c, spec)
    d = _Dispatcher(c, spec, point, _order(spec, todo), token)
    failed = 0
    try:
        d.fill()
        while True:
            for fut in d.ac:
                i = d.index_of.pop(fut.key)
                if fut.status == "cancelled":  # the cluster went away: leave it for a resume
                    continue
                record = _record(i, fut)
                fut.release()
                if _commit(out_dir, record):
                    counts["computed"] += 1
                    failed += record["status"] != "ok"
                else:
                    counts["duplicates_ignored"] += 1
                counts["failed_now"] = failed
                bar.update(1)
                bar.set_postfix(failed=failed, refresh=False)
            if d.finished() and d.ac.is_empty():
                break
            time.sleep(0.02)  # a successor is being submitted by a done-callback
    finally:
        d.stop()


def _record(i: int, fut) -> dict:
    if fut.status == "error":
        return _failure(i, fut.exception())
    try:
        return {**fut.result(), "status": "ok", "error": ""}
    except Exception as exc:  # the result could not be fetched or decoded
        return _failure(i, exc)


# ---------------------------------------------------------------------------------------------
# Kind ``sweep``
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
        Upper bound on the points (at most :data:`MAX_POINTS`).
    """

    base: Problem
    grid: dict
    quick_grid: dict
    retries: int = 0
    max_points: int = MAX_POINTS
    path: str = ""
    name: str = ""

    def spec(self, quick: bool = False) -> SweepSpec:
        """The validated sweep of the full (or the quick) grid."""
        label = "sweep.quick_grid" if quick and self.quick_grid is not self.grid else "sweep.grid"
        return sweep_spec(self.base, self.quick_grid if quick else self.grid, name=self.name,
                          quick=quick, retries=self.retries, max_points=self.max_points,
                          path=Path(self.path), label=label)  # fmt: skip


def settings_from_table(table: dict, path: str) -> Settings:
    allowed = {"base", "grid", "quick_grid", "retries", "max_points"}
    for k in table:
        if k not in allowed:
            raise ProblemFileError(path, f"sweep.{k}", f"unknown key (allowed: {sorted(allowed)})")
    base = table.get("base")
    if not isinstance(base, str) or not base:
        raise ProblemFileError(path, "sweep.base", "required: a problem file or name")
    # reads are confined like writes: a file of the sweep's own folder or a shipped
    # problem, never a path out of them (``../x.toml``, ``/etc/...``, a symlink out)
    try:
        check_file_name("sweep.base", base)
    except InvalidParameterError as exc:
        raise ProblemFileError(path, "sweep.base", str(exc)) from None
    here = Path(path).parent
    shipped = default_problems_dir()
    candidates = [here / base, here / f"{base}.toml", shipped / f"{base}.toml"]
    base_path = next((p for p in candidates if p.is_file()), None)
    if base_path is None:
        raise ProblemFileError(path, "sweep.base", f"no such problem file '{base}'")
    if base_path.resolve().parent not in (here.resolve(), shipped.resolve()):
        raise ProblemFileError(
            path, "sweep.base", f"'{base}' leads out of the sweep's folder (a link)"
        )
    if base_path.resolve() == Path(path).resolve():
        raise ProblemFileError(path, "sweep.base", "a sweep cannot be its own base")
    try:
        base_problem = load_problem(base_path)
    except SwimoptError as exc:
        raise ProblemFileError(path, "sweep.base", f"the base problem is invalid: {exc}") from None
    grid = table.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ProblemFileError(path, "sweep.grid", "an empty grid: give at least one key")
    quick_grid = table.get("quick_grid", grid)
    try:
        s = Settings(base=base_problem, grid=grid, quick_grid=quick_grid,
                     retries=table.get("retries", 0), max_points=table.get("max_points",
                     MAX_POINTS), path=str(path), name=tomllib.loads(Path(path).read_text())
                     .get("name", Path(path).stem))  # fmt: skip
        s.spec(False)  # validate both grids now, before anything runs
        s.spec(True)
    except InvalidParameterError as exc:
        raise ProblemFileError(path, f"sweep.{exc.name}", str(exc)) from None
    return s


def load_sweep(path: str | Path, *, quick: bool = False) -> SweepSpec:
    """The sweep of a problem file of kind ``sweep`` (its quick grid with ``quick``)."""
    problem = load_problem(path)
    if problem.kind != KIND:
        raise ProblemFileError(problem.path, "kind", f"'{KIND}' (got '{problem.kind}')")
    return problem.settings.spec(quick)


def run(problem, out_dir: Path, *, quick: bool = False, progress: bool = True,
        resume: bool = False) -> RunOutput:  # fmt: skip
    """``swimopt run`` of a sweep: a LocalCluster; the base kind's ``sweep_report`` if any."""
    spec = problem.settings.spec(quick)
    result = run_sweep(spec, Path(out_dir), resume=resume, progress=progress)
    return sweep_output(result, Path(out_dir))


def sweep_output(result: SweepResult, out_dir: Path) -> RunOutput:
    """The run output (summary, figures, markdown) of a finished sweep."""
    runner = runner_for(result.spec.base.kind)
    figures, md = {}, ""
    if hasattr(runner, "sweep_report"):
        figures, md = runner.sweep_report(result.dataset, out_dir, spec=result.spec)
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
