"""The store of a sweep (see :mod:`swimopt.app.sweeps`): atomic, at-most-once point files, the
manifest, the merged dataset and the :class:`SweepResult`."""

from __future__ import annotations

import contextlib
import functools
import json
import os
import tempfile
import time
from collections.abc import Hashable
from dataclasses import dataclass, field
from pathlib import Path

import dask
import netCDF4  # noqa: F401  (the store's backend: imported before the first commit)
import numpy as np
import xarray as xr

from ...errors import InvalidParameterError
from ..io import FILE_MODE, write_json
from .spec import PointFunction, SweepSpec

__all__ = ["SweepResult", "open_sweep"]


def _local_io():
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
    attrs = {
        k: record[k]
        for k in (
            "index",
            "status",
            "error",
            "attempt",
            "worker",
            "pid",
            "started",
            "wall_time_s",
            "cpu_time_s",
        )
    }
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
                "out_dir",
                str(out_dir),
                f"a new folder or resume=True (it holds "
                f"{len(committed)} finished points of sweep '{old.get('name')}')",
            )
        if committed and old.get("fingerprint") != manifest["fingerprint"]:
            raise InvalidParameterError(
                "out_dir",
                str(out_dir),
                "the store of the same sweep to resume (its grid, base "
                "problem or point function differ)",
            )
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
    _repair_commit_log(out_dir, done)
    return done


def _repair_commit_log(out_dir: Path, done: set[int]) -> None:
    """Give every committed point its line in ``commits.log``.

    A process killed after a point's file was linked into place but before its line was
    appended (or while the line was being written) leaves a committed point without its
    record. The file is the truth, so on the next start the log is rewritten atomically
    with its whole lines and one line for each such point, made from the file's own
    attributes, with the file's time. The audit trail then holds each committed point
    exactly once."""
    log = out_dir / "commits.log"
    text = log.read_text() if log.exists() else ""
    lines = [ln for ln in text.split("\n")[:-1] if len(ln.split()) == 5]  # whole lines only
    logged = {int(ln.split()[0]) for ln in lines}
    for index in sorted(done - logged):
        f = _point_file(out_dir, index)
        with _local_io(), xr.open_dataset(f) as ds:
            a = ds.attrs
        lines.append(f"{index} {a['status']} {a['attempt']} {a['worker']} {f.stat().st_mtime:.3f}")
    repaired = "".join(ln + "\n" for ln in lines)
    if repaired == text:  # whole, nothing missing: left as it is
        return
    tmp = out_dir / ".commits.log.tmp"
    tmp.write_text(repaired)
    os.replace(tmp, log)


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
    meta = {
        k: np.full(shape, "" if k != "status" else "missing", dtype=object)
        for k in ("status", "error", "attempt", "worker", "accuracy_warnings")
    }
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


@dataclass(frozen=True)
class SweepResult:
    """Result of :func:`~swimopt.app.sweeping.driver.run_sweep`.

    Attributes
    ----------
    spec
        The sweep.
    dataset
        All points (:func:`~swimopt.app.sweeping.store.open_sweep` of the store), with the
        grid's named dimensions.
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
        names = [
            str(k)
            for k, v in ds.data_vars.items()
            if v.dims == grid_dims and v.dtype.kind == "f" and k not in timing
        ]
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
