"""The Dask driver of a sweep: the cluster, the dispatch of points one per free worker thread,
the commits as they complete."""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import dask
import numpy as np
from distributed import Client, LocalCluster, as_completed
from tqdm.auto import tqdm

from ..._validation import check_int
from ...errors import InvalidParameterError
from ..runners.base import Runner
from .point import _execute, run_point
from .spec import PointFunction, SweepSpec
from .store import SweepResult, _commit, _manifest, _prepare_store, open_sweep

__all__ = ["LOCAL_WORKER_CONFIG", "local_cluster", "run_sweep", "warm_workers"]


@contextlib.contextmanager
def _connect(client, scheduler: str | None, n_workers: int | None) -> Iterator[Client]:
    """The client to use: the given one, one to ``scheduler``, or a LocalCluster's."""
    if client is not None:
        if scheduler is not None or n_workers is not None:
            raise InvalidParameterError(
                "scheduler/n_workers", (scheduler, n_workers), "None when a client is given"
            )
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
    return {
        "index": index,
        "status": "failed",
        "error": text,
        "attempt": "",
        "worker": "",
        "pid": -1,
        "started": float("nan"),
        "wall_time_s": float("nan"),
        "cpu_time_s": float("nan"),
        "values": {},
    }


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
        The sweep (:func:`~swimopt.app.sweeps.load_sweep`, :func:`~swimopt.app.sweeps.sweep_spec`).
    out_dir
        The store (see the module docstring); made if missing.
    client, scheduler, n_workers
        Where to run: a :class:`distributed.Client`, or the address of a running scheduler, or
        (default) a LocalCluster of ``n_workers`` single-threaded worker processes (default: the
        number of CPUs) started and closed here.
    point
        ``point(problem, quick=...) -> {name: value}`` computing one point on a worker: a
        number, a string, an array or ``(dims, array)`` per name; default
        :func:`~swimopt.app.sweeping.point.run_point`. Must be importable by the workers (a
        module-level function or a partial of one).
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
    bar = tqdm(
        total=spec.n_points, initial=len(done), desc=spec.name, unit="point", disable=not progress
    )
    try:
        if todo:
            with _connect(client, scheduler, n_workers) as c:
                assert c.scheduler is not None  # distributed types it Optional; connected here
                info = {
                    "n_workers": len(c.scheduler_info()["workers"]),
                    "scheduler": c.scheduler.address,
                }
                _drive(
                    c,
                    spec,
                    point,
                    todo,
                    out_dir,
                    token=manifest["fingerprint"],
                    counts=counts,
                    bar=bar,
                )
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


def _warm_worker(runner: type[Runner]) -> float:
    """On a worker: import the kind's runner (its class arrives by reference: unpickling it
    imports its module) and run its ``sweep_warm()``; the seconds taken."""
    start = time.perf_counter()
    runner().sweep_warm()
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
    times = client.run(_warm_worker, type(spec.base.runner), on_error="return")
    return {str(k): float(v) for k, v in times.items() if isinstance(v, float)}


def _order(spec: SweepSpec, todo: Sequence[int]) -> list[int]:
    """The order of submission: by the base kind's cost estimate ``sweep_cost(problem,
    quick)``, longest first, if it has one (the last points to start are then short ones and
    the workers finish together), else the grid's order."""
    runner = spec.base.runner
    costs = {i: runner.sweep_cost(spec.problems[i], quick=spec.quick) for i in todo}
    if any(c is None for c in costs.values()):
        return list(todo)
    cost = {i: float(c) for i, c in costs.items() if c is not None}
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
                fut = self.c.submit(
                    _execute,
                    self.point,
                    self.spec.problems[i],
                    self.spec.quick,
                    i,
                    key=f"swimopt-sweep-{self.token}-{i}",
                    retries=self.spec.retries,
                )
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


def _drive(
    c: Client,
    spec: SweepSpec,
    point: Any,
    todo: list[int],
    out_dir: Path,
    *,
    token: str,
    counts: dict[str, int],
    bar: Any,
) -> None:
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
