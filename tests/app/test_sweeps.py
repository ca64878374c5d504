"""Sweeps on Dask: a real scheduler and workers on localhost, a killed worker, a killed driver.

The numbers of every sweep are checked against a serial reference built independently of the
sweep machinery (the sleigh and torque constructed here, harmonic balance called directly), and
every point is counted in the store's commit log (exactly once) and in the computation log of
the test point function (which shows the point that was lost with the killed worker computed
again elsewhere).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from sweep_points import GRID, hb_point, read_log, write_base

from swimopt.app.sweeps import (
    MAX_POINTS,
    load_sweep,
    open_sweep,
    run_sweep,
    sweep_spec,
)
from swimopt.errors import InvalidParameterError, ProblemFileError
from swimopt.periodic import harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
VARS = ("u_c", "A_x", "B_x", "A_w", "B_w", "mean_speed")


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(HERE), env.get("PYTHONPATH", "")])
    env["OMP_NUM_THREADS"] = "1"
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=15)


@contextlib.contextmanager
def _local_processes(logs: Path):
    """A ``dask scheduler`` and two ``dask worker`` processes on localhost (no nanny: a worker
    is one process, so killing it loses its task); all stopped at the end."""
    from distributed import Client

    assert DASK, "the dask command line is not installed"
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs.mkdir(parents=True, exist_ok=True)
    scheduler, workers = None, []
    try:
        scheduler = subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=open(logs / "scheduler.log", "w"), stderr=subprocess.STDOUT, env=_env(),
            cwd=ROOT)  # fmt: skip
        for k in range(2):
            workers.append(subprocess.Popen(
                [DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                 "--name", f"w{k}", "--death-timeout", "60"],
                stdout=open(logs / f"worker{k}.log", "w"), stderr=subprocess.STDOUT, env=_env(),
                cwd=ROOT))  # fmt: skip
        with Client(address, timeout=90) as client:
            client.wait_for_workers(2, timeout=120)
            yield {"address": address, "client": client, "workers": workers}
    finally:
        _stop(workers)  # workers first: they then need not wait for a lost scheduler
        _stop([scheduler] if scheduler else [])


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """One scheduler and two workers shared by the tests that do not kill anything."""
    with _local_processes(tmp_path_factory.mktemp("cluster_logs")) as c:
        yield c


@pytest.fixture
def own_cluster(tmp_path):
    """A scheduler and two workers of one test (which kills a worker)."""
    with _local_processes(tmp_path / "cluster_logs") as c:
        yield c


def _reference(spec) -> dict[str, np.ndarray]:
    """The sweep's numbers point by point in this process, the sleigh built by hand."""
    P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    out = {k: np.empty(spec.shape) for k in VARS}
    for i, A in enumerate(GRID["forcing.A"]):
        for j, Om in enumerate(GRID["forcing.Omega"]):
            lc = harmonic_balance(P, CosineTorque(A=A, Omega=Om), harmonics=3)
            for k in VARS:
                out[k][i, j] = getattr(lc, k)
    return out


def _commits(out: Path) -> list[tuple[int, str, str, str]]:
    lines = (out / "commits.log").read_text().split("\n")
    # a line being written may be incomplete: only whole lines count
    rows = [ln.split() for ln in lines[:-1]]
    return [(int(r[0]), r[1], r[2], r[3]) for r in rows if len(r) == 5]


def _check_against_reference(ds: xr.Dataset, spec) -> None:
    assert ds["u_c"].dims == ("forcing_A", "forcing_Omega")
    np.testing.assert_array_equal(ds["forcing_A"].values, GRID["forcing.A"])
    ref = _reference(spec)
    for k in VARS:
        np.testing.assert_allclose(ds[k].values, ref[k], rtol=1e-12, atol=1e-14, err_msg=k)
    assert (ds["status"].values == "ok").all()


@pytest.mark.slow
def test_killed_worker_every_point_computed_exactly_once_in_the_store(own_cluster, tmp_path):
    """A worker killed while it computes a point: the scheduler reruns that point on the other
    worker, the store holds every point exactly once, with the serial run's numbers."""
    base = write_base(tmp_path)
    spec = sweep_spec(base, GRID, name="kill_worker")
    log, out = tmp_path / "computations.log", tmp_path / "store"
    victim = own_cluster["workers"][1]
    killed = {}

    def killer():
        # kill the victim once a point is finished and the victim is inside a computation
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            time.sleep(0.02)
            try:
                rows = read_log(log)
            except (ValueError, IndexError):  # a line being written
                continue
            starts = {r[1]: r for r in rows if r[0] == "start" and r[2] == victim.pid}
            ends = {r[1] for r in rows if r[0] == "end"}
            busy = [r for k, r in starts.items() if k not in ends]
            # mid-sweep: some point finished (its commit may lag on a loaded machine)
            if busy and any(r[0] == "end" for r in rows):
                victim.send_signal(signal.SIGKILL)
                killed["point"] = (busy[0][3], busy[0][4])
                return

    def guarded():
        try:
            killer()
        except Exception as exc:
            killed["error"] = repr(exc)

    t = threading.Thread(target=guarded, daemon=True)
    t.start()
    point = partial(hb_point, delay=3.0, log=str(log))
    result = run_sweep(spec, out, client=own_cluster["client"], point=point, progress=False)
    t.join(timeout=5)
    assert "point" in killed, f"the worker was not killed mid-sweep: {killed}"
    victim.wait(timeout=10)

    # the store: every point once, each commit a distinct point, all ok
    commits = _commits(out)
    assert sorted(i for i, *_ in commits) == list(range(spec.n_points))
    assert len(list((out / "points").glob("p*.nc"))) == spec.n_points
    assert result.stats["n_ok"] == spec.n_points and result.stats["duplicates_ignored"] == 0
    # the lost point was started on the killed worker, never finished there, and computed
    # again on the surviving one: computed twice, stored once
    rows = read_log(log)
    lost = [r for r in rows if (r[3], r[4]) == killed["point"]]
    assert sum(r[0] == "start" for r in lost) >= 2
    assert not any(r[0] == "end" and r[2] == victim.pid for r in lost)
    ds = open_sweep(out)
    A, Om = killed["point"]
    survivor = own_cluster["workers"][0].pid
    assert any(r[0] == "end" and r[2] == survivor for r in lost)
    assert ds["worker"].sel(forcing_A=A, forcing_Omega=Om).item() != ""
    _check_against_reference(ds, spec)
    # the merged file beside the store is the same data
    with xr.open_dataset(out / "sweep.nc") as merged:
        np.testing.assert_array_equal(merged["u_c"].values, ds["u_c"].values)


def _run_driver(base, out, log, tag, *, resume=False, delay=1.0):
    args = [sys.executable, str(HERE / "sweep_driver.py"), base, str(out), str(log), str(delay),
            tag] + (["--resume"] if resume else [])  # fmt: skip
    # own session: the driver and its LocalCluster's worker processes form one process group
    return subprocess.Popen(
        args, env=_env(), cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


@pytest.mark.slow
def test_killed_sweep_resumes_without_recomputing_finished_points(tmp_path):
    """The driver (and its LocalCluster) killed mid-sweep; the resumed sweep computes only the
    points missing from the store and ends with the serial run's numbers."""
    base = write_base(tmp_path)
    log, out = tmp_path / "computations.log", tmp_path / "store"
    spec = sweep_spec(base, GRID, name="resume_test")
    proc = _run_driver(base, out, log, "run1")
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "commits.log").exists() and len(_commits(out)) >= 3:
                break
            time.sleep(0.05)
        assert proc.poll() is None, f"the driver ended before the kill: {proc.stdout.read()}"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    # the point files are the truth: the kill may fall between a point's file and its line
    # in commits.log (the resume writes that line, below: each point once)
    first = {int(f.stem[1:]) for f in (out / "points").glob("p*.nc")}
    assert {i for i, *_ in _commits(out)} <= first
    assert 3 <= len(first) < spec.n_points
    # the partial store already opens, with the missing points marked
    partial_ds = open_sweep(out)
    assert int((partial_ds["status"] == "missing").sum()) == spec.n_points - len(first)

    proc = _run_driver(base, out, log, "run2", resume=True, delay=0.2)
    try:
        text, _ = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == 0, text
    commits = _commits(out)
    assert sorted(i for i, *_ in commits) == list(range(spec.n_points))  # each once
    # run 2 computed exactly the points that run 1 had not committed
    done_first = {(spec.point(i)["forcing.A"], spec.point(i)["forcing.Omega"]) for i in first}
    run2 = {(r[3], r[4]) for r in read_log(log) if r[5] == "run2" and r[0] == "start"}
    assert run2.isdisjoint(done_first)
    assert len(run2) == spec.n_points - len(first)
    _check_against_reference(open_sweep(out), spec)


def test_failed_point_is_recorded_and_the_sweep_goes_on(cluster, tmp_path):
    base = write_base(tmp_path)
    spec = sweep_spec(base, GRID, name="failing")
    point = partial(hb_point, fail_A=1.5)
    result = run_sweep(spec, tmp_path / "s", client=cluster["client"], point=point,
                       progress=False)  # fmt: skip
    ds = result.dataset
    assert result.stats["n_failed"] == 2 and result.stats["n_ok"] == 6
    fig = result.plot("u_c")
    assert fig.axes[0].get_title() == "failing: u_c"
    bad = ds.sel(forcing_A=1.5)
    assert (bad["status"].values == "failed").all()
    assert all("ConvergenceError" in e and "test failure" in e for e in bad["error"].values)
    assert np.isnan(bad["u_c"].values).all()
    ref = _reference(spec)
    good = ds["status"].values == "ok"
    np.testing.assert_allclose(ds["u_c"].values[good], ref["u_c"][good], rtol=1e-12)
    # a store with finished points is not overwritten by accident ...
    with pytest.raises(InvalidParameterError, match="resume"):
        run_sweep(spec, tmp_path / "s", client=cluster["client"], point=point, progress=False)
    # ... resuming computes nothing, retrying the failed points computes exactly those
    again = run_sweep(spec, tmp_path / "s", client=cluster["client"], point=point,
                      resume=True, progress=False)  # fmt: skip
    assert again.stats["computed"] == 0 and again.stats["reused"] == 8
    fixed = run_sweep(spec, tmp_path / "s", client=cluster["client"], point=hb_point,
                      resume=True, retry_failed=True, progress=False)  # fmt: skip
    assert fixed.stats["computed"] == 2 and fixed.stats["n_ok"] == 8
    _check_against_reference(fixed.dataset, spec)


def _sweep_file(tmp_path, grid_lines: str, extra: str = "") -> Path:
    write_base(tmp_path)
    path = tmp_path / "sw.toml"
    path.write_text(f'name = "sw"\nkind = "sweep"\n[sweep]\nbase = "base.toml"\n{extra}'
                    f"[sweep.grid]\n{grid_lines}\n")  # fmt: skip
    return path


def test_sweep_file_validation(tmp_path):
    ok = _sweep_file(tmp_path, '"forcing.A" = [1.0, 2.0]\n"sleigh.c" = [0.4, 0.5, 0.6]')
    spec = load_sweep(ok)
    assert spec.shape == (2, 3) and spec.n_points == 6
    # the values reach the point problems; sweeping m keeps the file's I fixed
    assert spec.problems[5].forcing.A == 2.0 and spec.problems[5].sleigh.c == 0.6
    m_sweep = sweep_spec(write_base(tmp_path), {"sleigh.m": [2.0]})
    assert m_sweep.problems[0].sleigh.I == 1.0 and m_sweep.problems[0].sleigh.alpha == 3.0
    settings = sweep_spec(write_base(tmp_path), {"limit_cycle.harmonics": [2, 4]})
    assert [p.settings.harmonics for p in settings.problems] == [2, 4]
    cases = {
        '"forcing.frequency" = [1.0]': "forcing.frequency",  # no such key
        '"foil.chord" = [0.3]': "foil.chord",  # no such table in a limit_cycle problem
        '"slip.A_y" = [0.1]': "slip.A_y",  # the base has no [slip] table
        '"forcing.Omega" = [-1.0]': "forcing.Omega",  # a bad value
        '"forcing.A" = []': "forcing.A",  # an empty axis
        '"forcing.A" = [1.0, 1.0]': "forcing.A",  # repeated values
    }
    for line, key in cases.items():
        with pytest.raises(ProblemFileError) as err:
            load_sweep(_sweep_file(tmp_path, line))
        assert err.value.key.endswith(key) and err.value.path.endswith("sw.toml"), line
    with pytest.raises(ProblemFileError, match="empty grid"):
        load_sweep(_sweep_file(tmp_path, ""))
    with pytest.raises(ProblemFileError, match="more than the limit of 4"):
        load_sweep(_sweep_file(tmp_path, '"forcing.A" = [1.0, 2.0, 3.0]\n"sleigh.c" = [1, 2]',
                               "max_points = 4\n"))  # fmt: skip
    big = {"forcing.A": list(range(1, 101)), "forcing.Omega": list(range(1, 102))}
    with pytest.raises(ProblemFileError, match=f"limit of {MAX_POINTS}"):
        sweep_spec(write_base(tmp_path), big)
    with pytest.raises(ProblemFileError, match=r"sweep\.base"):
        load_sweep(_bad_base(tmp_path))


def _bad_base(tmp_path) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text('name = "b"\nkind = "sweep"\n[sweep]\nbase = "nope.toml"\n'
                    '[sweep.grid]\n"forcing.A" = [1.0]\n')  # fmt: skip
    return path


def test_cli_sweep_against_a_scheduler(cluster, tmp_path):
    """``swimopt sweep FILE --scheduler ADDRESS --out DIR`` (kind limit_cycle points through
    the default point function: the kind's run, summary flattened) and ``--resume``."""
    from swimopt.app.cli import main

    path = _sweep_file(tmp_path, '"forcing.A" = [0.5, 1.0]')
    out = tmp_path / "cli"
    argv = ["sweep", str(path), "--scheduler", cluster["address"], "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    ds = open_sweep(out)
    P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    for A in (0.5, 1.0):
        lc = harmonic_balance(P, CosineTorque(A=A, Omega=1.0), harmonics=1)
        got = ds.sel(forcing_A=A)
        # the runner's one-term balance, flattened from its summary
        np.testing.assert_allclose(got["mean_u_x_hb1"].item(), lc.u_c, rtol=1e-9)
    assert main([*argv, "--resume"]) == 0
    assert len(_commits(out)) == 2
    assert (out / "report.md").is_file()


def test_cli_sweep_with_failed_points_exits_4(cluster, tmp_path, capsys):
    """A sweep whose only point fails, and one with a failed point beside a finished one,
    exit 4 (the README's code for a sweep with failed or missing points); the second merges
    its store although the failed point has no value for the text fields of the finished
    one (``hb1_stats_solver``), which crashed the merge (exit 1) before."""
    from swimopt.app.cli import EXIT_INCOMPLETE, main

    # A = 1e6: the one-term balance of the limit_cycle runner fails (ConvergenceError)
    for grid, n_ok in (('"forcing.A" = [1e6]', 0), ('"forcing.A" = [1.0, 1e6]', 1)):
        path = _sweep_file(tmp_path, grid)
        out = tmp_path / f"cli{n_ok}"
        argv = ["sweep", str(path), "--scheduler", cluster["address"], "--out", str(out),
                "--no-progress"]  # fmt: skip
        assert main(argv) == EXIT_INCOMPLETE == 4
        err = capsys.readouterr().err
        assert f"1 failed and 0 missing of {n_ok + 1} points" in err
        ds = open_sweep(out)
        failed = ds.sel(forcing_A=1e6)
        assert failed["status"].item() == "failed"
        # a named error of the run (which one depends on where the point's run fails)
        assert failed["error"].item().split(":")[0] in ("ConvergenceError", "SimulationError")
        if n_ok:
            ok = ds.sel(forcing_A=1.0)
            assert ok["status"].item() == "ok"
            assert ok["hb1_stats_solver"].item() == "ipopt"  # a text field of the summary
            assert failed["hb1_stats_solver"].item() == ""
            lc = harmonic_balance(SleighParams(m=1.0, b=1.0, c=0.5, I=1.0),
                                  CosineTorque(A=1.0, Omega=1.0), harmonics=1)  # fmt: skip
            np.testing.assert_allclose(ok["mean_u_x_hb1"].item(), lc.u_c, rtol=1e-9)


@pytest.mark.slow  # a LocalCluster of its own (~15 s)
def test_cli_run_of_a_sweep_with_a_failed_point_exits_4(tmp_path, capsys):
    """``swimopt run`` of a sweep file exits 4 like ``swimopt sweep``."""
    from swimopt.app.cli import main

    path = _sweep_file(tmp_path, '"forcing.A" = [1.0, 1e6]')
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--no-progress"]) == 4
    assert "1 failed and 0 missing of 2 points" in capsys.readouterr().err
