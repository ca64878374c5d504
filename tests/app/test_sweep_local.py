"""The LocalCluster of a sweep: greedy hand-out of points, warmed workers, point timings.

Points are :func:`sweep_points.uneven_point`: one slow point (4 s) and seven fast ones
(0.3 s) on two workers. Handed out one at a time to a free worker, the other worker runs
all seven fast points while the slow one runs, and the sweep ends with the slow point
(about 4 s). Given all points at once, Dask's scheduler (its default ``worker-saturation``
1.1) gives each one-thread worker two points: a fast point queued behind the slow one then
waits ~4 s while the other worker idles (this test failed so before the sweep handed out
points one per free thread).
"""

from __future__ import annotations

import sys
from functools import partial

import dask
import numpy as np
import pytest
from sweep_points import GRID, uneven_point, write_base

from swimopt.app.sweeps import load_sweep, local_cluster, run_sweep, sweep_spec, warm_workers


def test_local_cluster_hands_out_one_point_per_free_worker(tmp_path):
    spec = sweep_spec(write_base(tmp_path), GRID, name="uneven")
    with local_cluster(2) as client:
        # the workers got the sweep's settings from their nannies (no profiler thread)
        profiling = client.run(partial(dask.config.get, "distributed.worker.profile.enabled"))
        result = run_sweep(spec, tmp_path / "store", client=client, point=uneven_point,
                           progress=False)  # fmt: skip
    assert list(profiling.values()) == [False, False]
    assert dask.config.get("distributed.worker.profile.enabled")  # this process's is untouched
    ds = result.dataset
    assert (ds["status"].values == "ok").all()
    started = ds["started"].values
    wall = ds["wall_time_s"].values
    slow = np.zeros(spec.shape, dtype=bool)
    slow[0, 0] = True  # (A, Omega) = (0.5, 0.8), the first point of the grid
    t0 = np.nanmin(started)
    # every fast point starts while the slow one is still running (not queued behind it):
    # measured against the slow point's own end, so a loaded machine does not fail it
    fast_start = started[~slow] - t0
    slow_end = float(started[slow][0] - t0 + wall[slow][0])
    assert fast_start.max() < slow_end, (fast_start, slow_end)
    # the recorded durations are the sleeps (the point's own clock, independent of the store)
    np.testing.assert_allclose(wall[slow], 4.0, atol=0.5)
    np.testing.assert_allclose(wall[~slow], 0.3, atol=0.3)
    # a sleeping point takes no CPU time: the CPU clock is not the wall clock
    assert np.all(ds["cpu_time_s"].values < 0.5), ds["cpu_time_s"].values
    # the slow point ran on a worker alone; the seven fast ones on the other
    pids = ds["pid"].values
    assert len(set(pids[~slow].ravel())) == 1
    assert set(pids[slow].ravel()).isdisjoint(pids[~slow].ravel())


def _loaded(name: str) -> bool:
    return name in sys.modules


@pytest.mark.slow  # two workers import the identification stack (scipy.signal, cvxpy)
def test_warm_workers_imports_what_the_points_load_lazily():
    spec = load_sweep("problems/foil_sweep.toml", quick=True)
    # the identification's solver module (cvxpy): the lazy swimopt.identify package and its
    # settings load with the registry of kinds, the solvers only when a point needs them
    with local_cluster(2) as client:
        before = client.run(partial(_loaded, "swimopt.identify.surrogate"))
        times = warm_workers(client, spec)
        after = client.run(partial(_loaded, "swimopt.identify.surrogate"))
        cvxpy = client.run(partial(_loaded, "cvxpy"))
    assert not any(before.values())  # a fresh worker has not imported the identification
    assert all(after.values()) and len(after) == 2 and all(cvxpy.values())
    assert set(times) == set(after) and all(t > 0 for t in times.values())


def test_points_are_submitted_longest_first_by_the_kinds_cost_estimate(monkeypatch):
    from swimopt.app.runners import monte_carlo_turn
    from swimopt.app.sweeping import driver

    spec = load_sweep("problems/monte_carlo_turn_sweep.toml", quick=True)
    # quick: 50 sleighs in chunks of 20, MPC on the first 2: chunk 0 holds both MPC runs
    costs = [monte_carlo_turn.sweep_cost(p, quick=True) for p in spec.problems]
    assert costs[0] > costs[1] > costs[2] > 0  # 2 MPC + 20 integral, 20 integral, 10 integral
    assert driver._order(spec, [2, 1, 0]) == [0, 1, 2]
    monkeypatch.setattr(monte_carlo_turn, "sweep_cost",
                        lambda problem, quick: problem.settings.chunk)  # fmt: skip
    assert driver._order(spec, [0, 1, 2]) == [2, 1, 0]


def test_points_that_warn_are_recorded_and_reported(tmp_path):
    """A point worse than its tolerance (one-term HB at Omega = 1e-3, 15 % off the true mean
    of u_x: its error estimate is infinite, no reference balance reaches it, against the
    tolerance 0.05) is kept, its AccuracyWarning stored with it and listed in the summary."""
    from sweep_points import one_term_point

    from swimopt.app.accuracy import ACCURACY_KEY
    from swimopt.app.sweeps import sweep_output

    spec = sweep_spec(write_base(tmp_path), {"forcing.Omega": [1e-3, 1.0]}, name="warns")
    with local_cluster(1) as client:
        result = run_sweep(spec, tmp_path / "store", client=client, point=one_term_point,
                           progress=False)  # fmt: skip
    ds = result.dataset
    assert (ds["status"].values == "ok").all()
    warned = ds["accuracy_warnings"].values
    assert "Omega=0.001: accuracy estimate inf above tolerance 0.05" in warned[0], warned[0]
    assert warned[1] == ""
    assert ds["ode_residual"].values[0] > 0.05 > ds["ode_residual"].values[1]
    out = sweep_output(result, tmp_path / "store")
    assert len(out.summary[ACCURACY_KEY]) == 1
    assert out.summary[ACCURACY_KEY][0].startswith("point 0 (forcing_Omega=0.001): ")
