"""Benchmark: the real-time iteration MPC's feedback phase against the full NMPC,
python-control's ``solve_ocp`` at its defaults and do-mpc, on the Fig. 3 turn.

Same OCP everywhere: the Fig. 3 turn with the binding torque limit (tau_max = 1.1 A),
8 samples per period, a horizon of 2 periods (16 moves), the RK4 step with 2 substeps,
the period-window heading and speed cost with the MPC's weights. python-control and
do-mpc get it stage-wise (the state augmented by the time and the last period's theta,
x, y as shift registers, the problem of ``bench_mpc.py``), do-mpc with its default
IPOPT (MA27 is not bundled: MUMPS) and its own warm start.

Interleaved in one process, ``--rounds`` times: the RTI closed loop (the feedback
phase timed: the QP solve from the measurement to the torque; the preparation apart),
the full NMPC closed loop (IPOPT), do-mpc's closed loop (``make_step``), and
python-control's ``solve_ocp`` at its defaults on ``--snapshots`` states of the NMPC's
loop (a closed loop of it would take hours). Then the exported C (compiled or taken
from the disk cache) on the RTI loop's measured states: its feedback and whole step.

Run: ``python benchmarks/bench_realtime_mpc.py [--rounds 2] [--snapshots 2] [--histogram
[DIR]] [--qp-table]``; needs the ``[bench]`` extra (do-mpc). ``--histogram`` writes the
per-sample timing histogram (PNG) and the raw timings (.npz) into
``docs/results/realtime_mpc/`` (or DIR); ``--qp-table`` times the feedback QP in each
formulation (condensed, banded) and solver at the same prepared points. The machine's
load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402  (after the BLAS thread settings)

HERE = Path(__file__).resolve().parent


def _bench_mpc():
    """``bench_mpc.py``'s setup and its python-control problem (the same OCP; this folder
    is the script's, first on sys.path)."""
    import bench_mpc

    return bench_mpc


class _Recorder:
    def __init__(self, inner):
        self.inner, self.Omega, self.sample_time = inner, inner.Omega, inner.sample_time
        self.rows: list[list[float]] = []

    def reset(self):
        self.inner.reset()
        self.rows = []

    def command(self, state):
        self.rows.append([state.t, state.u_x, state.omega, state.x, state.y, state.theta])
        return self.inner.command(state)


class DoMPCController:
    """do-mpc's MPC of the same OCP as a swimopt controller (history kept here)."""

    def __init__(self, mpc_like):
        import casadi as ca
        import do_mpc  # type: ignore[import-untyped]

        N, n, h = mpc_like.samples_per_period, mpc_like._n, mpc_like.sample_time
        F, p = mpc_like._F, ca.DM(mpc_like._p_model)
        w_th, w_v, w_u = mpc_like._w
        T, v_ref, A_ff, Om = mpc_like.period, mpc_like.v_ref, mpc_like._A_ff, mpc_like.Omega
        self.N, self.sample_time, self.Omega = N, h, Om
        model = do_mpc.model.Model("discrete", "SX")
        z = model.set_variable("_x", "z", shape=(6 + 3 * N, 1))
        u = model.set_variable("_u", "tau")
        s, tt = z[:5], z[5]
        th, xx, yy = z[6 : 6 + N], z[6 + N : 6 + 2 * N], z[6 + 2 * N :]
        model.set_rhs(
            "z",
            ca.vertcat(F(tt, s, u, p), tt + h, th[1:], s[4], xx[1:], s[2], yy[1:], s[3]),
        )
        model.setup()
        # the objective on the set-up model's own symbols
        z, u = model.x["z"], model.u["tau"]
        s, tt = z[:5], z[5]
        th, xx, yy = z[6 : 6 + N], z[6 + N : 6 + 2 * N], z[6 + 2 * N :]
        sched = mpc_like.schedule
        ref = sched.headings[0]
        for t_i, h_i in zip(sched.times[1:], sched.headings[1:], strict=True):
            ref = ca.if_else(tt >= t_i, h_i, ref)
        th_all = ca.vertcat(th, s[4])
        th_bar = (ca.sum1(th_all[1:-1]) + 0.5 * (th_all[0] + th_all[-1])) / N
        v_bar = ca.sqrt((s[2] - xx[0]) ** 2 + (s[3] - yy[0]) ** 2 + 1e-12) / T
        node = w_th * (th_bar - ref) ** 2 + w_v * (v_bar - v_ref) ** 2
        half = 0.5 * Om * h
        uff = A_ff * half / math.sin(half) * ca.cos(Om * (tt + 0.5 * h))
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = n
        mpc.settings.t_step = h
        mpc.settings.store_full_solution = False
        mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes"}
        mpc.set_objective(lterm=(node + w_u * (u - uff) ** 2) / N, mterm=node / N)
        mpc.set_rterm(tau=0.0)
        mpc.bounds["lower", "_u", "tau"] = -mpc_like.tau_max
        mpc.bounds["upper", "_u", "tau"] = mpc_like.tau_max
        mpc.setup()
        self.mpc = mpc
        self.solve_time: list[float] = []
        self.reset()

    def reset(self):
        self.hist = None
        self.started = False
        self.solve_time = []

    def command(self, state):
        from swimopt.torque import TorqueCommand

        N = self.N
        if self.hist is None:
            self.hist = np.repeat([[state.theta], [state.x], [state.y]], N, axis=1)
        s = [state.u_x, state.omega, state.x, state.y, state.theta]
        z0 = np.concatenate([s, [state.t], self.hist.ravel()])[:, None]
        if not self.started:
            self.mpc.x0 = z0
            self.mpc.set_initial_guess()
            self.started = True
        wall = time.perf_counter()
        u = float(np.asarray(self.mpc.make_step(z0)).ravel()[0])
        self.solve_time.append(time.perf_counter() - wall)
        self.hist = np.column_stack([self.hist[:, 1:], [state.theta, state.x, state.y]])
        return TorqueCommand(0.0, self.Omega, u)


def _pct(x) -> str:
    x = np.asarray(x) * 1e3
    return f"median {np.median(x):8.3f} ms, p95 {np.percentile(x, 95):8.3f} ms"


def _c_step(params, slip, kw) -> dict:
    """The exported C (qrqp: the QP solver whose C is self-contained) on the measured
    states of the Python qrqp RTI's closed loop: compile (or take from the disk cache),
    run the harness, return its feedback and step times and the torque difference."""
    from swimopt.controllers.export import build_shared, export_controller
    from swimopt.controllers.realtime import RealTimeMPC
    from swimopt.sleigh import simulate
    from swimopt.torque import CosineTorque

    A = kw.pop("A")
    rti = RealTimeMPC(params, CosineTorque(A=A, Omega=1.0), qp_solver="qrqp", **kw)
    rec = _Recorder(rti)
    simulate(params, rec, 150.0, slip=slip)
    rows = rec.rows
    folder = Path(tempfile.mkdtemp(prefix="swimopt_rti_c_"))
    exported = export_controller(rti, folder)
    _, shared_s = build_shared(folder)
    wall = time.perf_counter()
    subprocess.run(exported.build_command.split(), cwd=folder, check=True)
    harness_s = time.perf_counter() - wall
    text = "\n".join(" ".join(f"{v:.17g}" for v in row) for row in rows)
    out = subprocess.run(
        [str(folder / "harness")], input=text, capture_output=True, text=True, check=True
    ).stdout
    L = np.array([[float(v) for v in line.split()] for line in out.strip().splitlines()])
    subprocess.run(
        ["cc", "-O2", "-ffp-contract=off", "-c", "swimopt_rti.c", "rti_functions.c"],
        cwd=folder,
        check=True,
    )
    size = subprocess.run(
        ["size", "swimopt_rti.o", "rti_functions.o"], cwd=folder, capture_output=True, text=True
    )
    return {
        "tau_diff": float(np.max(np.abs(L[:, 0] - rti.stats.tau))),
        "feedback_s": L[1:, 2] * 1e-9,
        "step_s": (L[1:, 2] + L[1:, 3]) * 1e-9,
        "shared_build_s": shared_s,
        "harness_build_s": harness_s,
        "size": size.stdout.strip(),
        "python_qrqp_feedback_s": rti.stats.feedback_time,
        "python_qrqp_failed": int(np.sum(~rti.stats.success)),
    }


#: the QP formulations and solvers the feedback can take (qp_form, qp_solver)
QP_CANDIDATES = (
    ("condensed", "daqp"),
    ("condensed", "qrqp"),
    ("banded", "hpipm"),
    ("banded", "qrqp"),
    ("banded", "proxqp"),
)


def qp_table(params, slip, kw, A, repeats: int = 3) -> dict:
    """The feedback QP of each (form, solver) at the same prepared points: the default
    controller's samples over the Fig. 3 turn (40 <= t <= 100), each QP prepared (not
    timed) and solved from its measurement, the candidates in a random order at every
    sample, ``repeats`` passes. Returns per candidate the times [s], the largest step gap
    to the condensed daqp's and the failed QPs."""
    from swimopt.controllers.realtime import RealTimeMPC, _build, _build_banded
    from swimopt.sleigh import simulate
    from swimopt.torque import CosineTorque

    rti = RealTimeMPC(params, CosineTorque(A=A, Omega=1.0), **kw)
    points, feedback = [], rti._feedback

    def record(t0, s):
        points.append((rti._t_prep, rti._s_pred, rti._U, rti._hist, s - rti._s_pred))
        return feedback(t0, s)

    rti._feedback = record  # type: ignore[method-assign]
    simulate(params, rti, 150.0, slip=slip)
    points = [p for p in points if 40.0 <= p[0] <= 100.0]
    N, n, m = rti.samples_per_period, rti._n, rti.substeps
    fns = {
        k: _build(N, n, m, False, k[1]) if k[0] == "condensed" else _build_banded(N, n, m, k[1])
        for k in QP_CANDIDATES
    }
    out = {k: {"times": [], "steps": [], "failed": 0} for k in QP_CANDIDATES}
    rng = np.random.default_rng(0)
    for rep in range(repeats):
        for t0, s, U, hist, ds in points:
            ref = rti._references(t0)
            qps = {k: fns[k].prepare(t0, s, U, hist, ref, rti._cst)[0] for k in QP_CANDIDATES}
            for i in rng.permutation(len(QP_CANDIDATES)):
                k = QP_CANDIDATES[i]
                wall = time.perf_counter()
                try:
                    z, viol = fns[k].feedback(qps[k], ds)
                    ok = float(viol) <= 1e-8
                except RuntimeError:
                    ok = False
                out[k]["times"].append(time.perf_counter() - wall)
                if rep == 0:
                    out[k]["failed"] += not ok
                    step = np.asarray(z).ravel()[:n] if ok else np.full(n, np.nan)
                    out[k]["steps"].append(step)
    base = np.array(out[QP_CANDIDATES[0]]["steps"])
    for k in QP_CANDIDATES:
        out[k]["gap"] = float(np.nanmax(np.abs(np.array(out[k].pop("steps")) - base)))
    return out


def write_histogram(times: dict, folder: Path, load) -> list[Path]:
    """The per-sample timing histogram of the RTI's feedback and preparation phases and
    of the full NMPC (PNG, matplotlib Agg) and the raw timings [s] (.npz) in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    raw = folder / "timings.npz"
    np.savez(raw, load=np.asarray(load), **{k: np.asarray(v) for k, v in times.items()})
    fig, ax = plt.subplots(figsize=(7, 4))
    bins = np.logspace(-5, 0, 60)
    labels = {
        "rti": "RTI feedback (one QP)",
        "rti_prep": "RTI preparation",
        "nmpc": "full NMPC (IPOPT)",
        "dompc": "do-mpc make_step",
    }
    for key, label in labels.items():
        if times.get(key):
            ax.hist(np.asarray(times[key]), bins=bins, histtype="step", label=label)
    ax.set_xscale("log")
    ax.set_xlabel("wall time per sample [s]")
    ax.set_ylabel("samples")
    ax.set_title(f"Fig. 3 turn, 2 shared cores, load {load[0]:.1f}")
    ax.legend()
    png = folder / "timing_histogram.png"
    fig.savefig(png, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return [png, raw]


def _solve_ocp_default(bm, snapshot, A, params, slip, schedule, tau_max) -> float:
    import control.optimal as opt

    from swimopt.controllers.mpc import MPCController
    from swimopt.torque import CosineTorque

    state, hist = snapshot
    mine = MPCController(
        params,
        CosineTorque(A=A, Omega=1.0),
        v_ref=0.2,
        schedule=schedule,
        slip=slip,
        tau_max=tau_max,
    )
    sys_, timepts, cost, terminal, cons, _ = bm._python_control_problem(mine)
    z0 = np.concatenate([[state.u_x, state.omega, state.x, state.y, state.theta], [state.t], *hist])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wall = time.perf_counter()
        opt.solve_ocp(
            sys_, timepts, z0, cost, cons, terminal_cost=terminal, print_summary=False
        )  # its defaults
        return time.perf_counter() - wall


def main(rounds: int = 2, snapshots: int = 2) -> dict:
    from swimopt.controllers.mpc import MPCController
    from swimopt.controllers.realtime import RealTimeMPC
    from swimopt.sleigh import simulate
    from swimopt.torque import CosineTorque

    bm = _bench_mpc()
    params, slip, A, schedule = bm._setup()
    tau_max = 1.1 * A
    kw = {"v_ref": 0.2, "schedule": schedule, "slip": slip, "tau_max": tau_max}
    times: dict[str, list[float]] = {"rti": [], "rti_prep": [], "nmpc": [], "dompc": []}
    times["solve_ocp"] = []
    rti = RealTimeMPC(params, CosineTorque(A=A, Omega=1.0), **kw)
    nmpc = MPCController(params, CosineTorque(A=A, Omega=1.0), **kw)
    dompc = DoMPCController(nmpc)
    finals: dict[str, tuple[float, float]] = {}

    def final(name, traj):
        pa = traj.period_averages()
        finals[name] = (math.degrees(pa.mean_heading[-1]), float(pa.mean_speed[-1]))

    for _ in range(rounds):
        final("rti", simulate(params, rti, 150.0, slip=slip))
        times["rti"] += list(rti.stats.feedback_time)
        times["rti_prep"] += list(rti.stats.preparation_time)
        snaps: list = []
        orig = nmpc.command
        chosen = set(np.linspace(40, 120, snapshots).astype(int))

        def command(state, _orig=orig, _snaps=snaps, _chosen=chosen):
            if len(nmpc.stats.t) in _chosen:
                h = nmpc._hist
                _snaps.append((state, [list(h["theta"]), list(h["x"]), list(h["y"])]))
            return _orig(state)

        nmpc.command = command  # type: ignore[method-assign]
        final("nmpc", simulate(params, nmpc, 150.0, slip=slip))
        del nmpc.command
        times["nmpc"] += list(nmpc.stats.solve_time)
        final("dompc", simulate(params, dompc, 150.0, slip=slip))
        times["dompc"] += dompc.solve_time
        for snap in snaps:
            times["solve_ocp"].append(
                _solve_ocp_default(bm, snap, A, params, slip, schedule, tau_max)
            )
    c = _c_step(params, slip, kw | {"A": A})
    return {"times": times, "c": c, "load": os.getloadavg(), "finals": finals}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--snapshots", type=int, default=2)
    ap.add_argument(
        "--histogram",
        nargs="?",
        const=str(HERE.parent / "docs" / "results" / "realtime_mpc"),
        default=None,
        help="write the timing histogram (PNG) and the raw timings (.npz) into this "
        "folder (default with the flag: docs/results/realtime_mpc/)",
    )
    ap.add_argument("--qp-table", action="store_true", help="also time each QP form and solver")
    args = ap.parse_args()
    load0 = os.getloadavg()
    r = main(args.rounds, args.snapshots)
    t, c = r["times"], r["c"]
    if args.histogram:
        for path in write_histogram(t, Path(args.histogram), r["load"]):
            print(f"wrote {path}")
    if args.qp_table:
        bm = _bench_mpc()
        params, slip, A, schedule = bm._setup()
        kw = {"v_ref": 0.2, "schedule": schedule, "slip": slip, "tau_max": 1.1 * A}
        table = qp_table(params, slip, kw, A)
        base = np.median(table[QP_CANDIDATES[0]]["times"])
        print(f"feedback QP at the same points (load {os.getloadavg()[0]:.2f}):")
        for (form, solver), row in table.items():
            x = np.asarray(row["times"])
            print(
                f"  {form:9s} {solver:7s} {_pct(x)}  ratio {np.median(x) / base:7.1f}  "
                f"max |step - condensed daqp| {row['gap']:.1e}  failed {row['failed']}"
            )
    med = {k: float(np.median(v)) for k, v in t.items()}
    print(f"load average before {load0[0]:.2f} / after {r['load'][0]:.2f} (2 cores, shared)")
    print(f"RTI feedback (Python, daqp)   {_pct(t['rti'])}  over {len(t['rti'])} steps")
    print(
        f"RTI feedback (Python, qrqp)   {_pct(c['python_qrqp_feedback_s'])}  "
        f"({c['python_qrqp_failed']} QPs failed the bound check)"
    )
    print(f"RTI preparation (Python)      {_pct(t['rti_prep'])}")
    print(f"RTI feedback (exported C)     {_pct(c['feedback_s'])}")
    print(f"RTI whole step (exported C)   {_pct(c['step_s'])}")
    print(f"full NMPC (IPOPT)             {_pct(t['nmpc'])}  over {len(t['nmpc'])} steps")
    print(f"do-mpc make_step (IPOPT)      {_pct(t['dompc'])}  over {len(t['dompc'])} steps")
    print(f"python-control solve_ocp dflt {_pct(t['solve_ocp'])}  on {len(t['solve_ocp'])} states")
    for k in ("nmpc", "dompc", "solve_ocp"):
        print(f"ratio {k} / RTI feedback (medians): {med[k] / med['rti']:.0f}x")
    for k, (hd, v) in r["finals"].items():
        print(f"closed loop {k:6s}: last period's mean heading {hd:.4f} deg, mean speed {v:.5f}")
    print(f"C vs Python torques: max |diff| {c['tau_diff']:.3g}")
    print(
        f"C build: shared library {c['shared_build_s']:.2f} s (0 = disk cache), "
        f"harness {c['harness_build_s']:.2f} s"
    )
    print("static memory (size of the objects):\n" + c["size"])
    ok = np.median(t["rti"]) <= 0.3e-3 and np.percentile(t["rti"], 95) <= 1e-3
    print(f"targets (median <= 0.3 ms, p95 <= 1 ms): {'met' if ok else 'NOT met'}")
    sys.exit(0)
