"""One point of a sweep, as it runs on a worker: the default point function and the task."""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InvalidParameterError
from ..accuracy import capture_accuracy_warnings
from ..runners.base import ProblemLike
from .spec import PointFunction

__all__ = ["run_point"]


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


def run_point(problem: ProblemLike, *, quick: bool = False) -> dict[str, Any]:
    """The default point function: the numbers of one problem.

    The kind's :meth:`~swimopt.app.runners.base.Runner.sweep_point` when it gives one
    (numbers only, no files), else the kind's ``run`` into a temporary folder with its summary
    flattened (nested keys joined by ``_``; numbers, strings and numeric lists kept).
    """
    runner = problem.runner
    values = runner.sweep_point(problem, quick=quick)
    if values is not None:
        return dict(values)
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


def _execute(point: PointFunction, problem: ProblemLike, quick: bool, index: int) -> dict:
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
