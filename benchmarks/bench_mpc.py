"""Benchmark: the MPC step against python-control's solve_ocp / create_mpc_iosystem.

The problem is the Fig. 3 turn with the binding torque limit (tau_max = 1.1 A): the
MPCController's NLP (8 samples per period, 2 periods, RK4 with 2 substeps, the
period-window heading and speed cost, hard |tau| <= tau_max). python-control gets the
*same* problem: a discrete-time NonlinearIOSystem whose update is the same CasADi RK4
step, with the state augmented by the time and shift registers of the last period's
theta, x, y (so that the window averages are stage costs), the same weights, the same
feedforward reference, the same input bounds and the same warm start (the shifted
previous plan). Both are timed in this process on the same snapshots of a closed-loop
run; both solutions are scored by one independent numpy rollout of the cost
(``mpc_objective``).

python-control runs twice on each snapshot: with SLSQP tightened (``ftol = 1e-12``, so that it
reaches the optimum: with its default absolute ``ftol = 1e-6`` it can stop at the warm start
when the cost is small) and with its DEFAULTS (what a user gets out of the box; faster, at the
cost it reaches, printed beside it). Both ratios are printed.

do-mpc (the ``[bench]`` extra) gets the same OCP too (``bench_realtime_mpc.py``'s
``DoMPCController``: stage-wise, IPOPT): its closed-loop ``make_step`` times beside ours,
``--rounds`` interleaved rounds of the 150 s run, and the ratio of the medians.

Run: ``python benchmarks/bench_mpc.py [--snapshots 3] [--rounds 2]``.
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import time
import warnings

# Small problems: a multi-threaded BLAS only spins against the solvers on the shared
# 2-core machine (measured: the IPOPT step 3-7x slower right after SLSQP's BLAS calls)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402  (after the BLAS thread settings)

# SLSQP's default ftol (1e-6, absolute) stops at the warm start when the cost is small
# (about 1e-6 on the straight): tightened so that python-control reaches the optimum too
SLSQP_OPTIONS = {"ftol": 1e-12, "maxiter": 1000}


def _setup():
    from swimopt.controllers.heading import HeadingSchedule
    from swimopt.periodic.tracking import amplitude_for_speed
    from swimopt.sleigh import SleighParams, Slip

    params = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
    slip = Slip(A_y=0.03, B_y=0.03)
    lc = amplitude_for_speed(params, 0.2, slip=slip, Omega=1.0)
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (60.0, 90.0)])
    return params, slip, lc.torque.A, schedule


def _python_control_problem(mpc):
    """The MPC's problem for python-control (see the module docstring)."""
    import control as ct
    import control.optimal as opt

    from swimopt.controllers.mpc import feedforward_torque

    N, n, h = mpc.samples_per_period, mpc._n, mpc.sample_time
    F, p_model = mpc._F, mpc._p_model
    w_th, w_v, w_u = mpc._w
    T = mpc.period
    v_ref = mpc.v_ref
    A_ff = mpc._A_ff
    nz = 6 + 3 * N  # s(5), t, theta/x/y registers (oldest first)

    def update(t, z, u, params=None):
        s, tt = z[:5], z[5]
        s_next = np.asarray(F(tt, s, float(np.atleast_1d(u)[0]), p_model)).ravel()
        th, xx, yy = z[6 : 6 + N], z[6 + N : 6 + 2 * N], z[6 + 2 * N :]
        return np.concatenate([s_next, [tt + h], th[1:], [s[4]], xx[1:], [s[2]], yy[1:], [s[3]]])

    sys = ct.NonlinearIOSystem(update, None, inputs=1, states=nz, dt=h, name="sleigh_mpc")

    def node_terms(z):
        th = np.append(z[6 : 6 + N], z[4])
        th_bar = (th[1:-1].sum() + 0.5 * (th[0] + th[-1])) / N
        dx, dy = z[2] - z[6 + N], z[3] - z[6 + 2 * N]
        v_bar = math.sqrt(dx * dx + dy * dy + 1e-12) / T
        ref = float(mpc.schedule(z[5]))  # the preview: the schedule at the node's time
        return w_th * (th_bar - ref) ** 2 + w_v * (v_bar - v_ref) ** 2

    def cost(z, u):
        uff = feedforward_torque(A_ff, mpc.Omega, h, z[5], 1)[0]
        return (node_terms(z) + w_u * (float(np.atleast_1d(u)[0]) - uff) ** 2) / N

    def terminal(z, u):
        return node_terms(z) / N

    constraints = [opt.input_range_constraint(sys, -mpc.tau_max, mpc.tau_max)]
    timepts = h * np.arange(n + 1)
    return sys, timepts, cost, terminal, constraints, node_terms


def main(snapshots: int = 3, rounds: int = 2) -> dict:
    import control.optimal as opt

    from swimopt.controllers.mpc import MPCController, mpc_objective
    from swimopt.sleigh import CosineTorque, simulate

    params, slip, A, schedule = _setup()
    tau_max = 1.1 * A
    results = {}
    # --- 1. closed-loop step times (the real-time figure), both NLP solvers
    for solver in ("ipopt", "sqpmethod"):
        mpc = MPCController(
            params,
            CosineTorque(A=A, Omega=1.0),
            v_ref=0.2,
            schedule=schedule,
            slip=slip,
            tau_max=tau_max,
            solver=solver,
        )
        snaps = []
        # before, during and after the turn (it starts at step 76, t = 60)
        chosen = set(np.linspace(40, 120, snapshots).astype(int))
        orig = mpc.command

        def command(state, _orig=orig, _mpc=mpc, _snaps=snaps, _chosen=chosen):
            if len(_mpc.stats.t) in _chosen:
                _snaps.append(
                    (
                        state,
                        copy.deepcopy(_mpc._hist),
                        _mpc._w0.copy(),
                        _mpc._lam_g.copy(),
                        _mpc._lam_x.copy(),
                    )
                )
            return _orig(state)

        mpc.command = command
        simulate(params, mpc, 150.0, slip=slip)
        st = mpc.stats.solve_time
        results[solver] = {
            "median_ms": float(np.median(st) * 1e3),
            "p95_ms": float(np.percentile(st, 95) * 1e3),
            "max_ms": float(np.max(st) * 1e3),
            "steps": int(st.size),
            "failed": int(np.sum(~mpc.stats.success)),
        }
        if solver == "ipopt":
            snapshots_ipopt = snaps
    # --- 1b. do-mpc on the same OCP (bench_realtime_mpc's DoMPCController: the problem of
    # _python_control_problem in do-mpc's stage-wise form, IPOPT), closed loop beside ours,
    # interleaved rounds
    results["dompc"] = _dompc_rounds(params, slip, A, schedule, tau_max, rounds)
    # --- 2. the same problems, python-control vs ours, same warm start
    ours, theirs, theirs_default, mpc_iosys, costs = [], [], [], [], []
    for state, hist, w_prev, lam_g, lam_x in snapshots_ipopt:
        mine = MPCController(
            params,
            CosineTorque(A=A, Omega=1.0),
            v_ref=0.2,
            schedule=schedule,
            slip=slip,
            tau_max=tau_max,
        )
        mine._hist = copy.deepcopy(hist)
        mine._w0 = w_prev
        guess = mine._L.U(mine._guess(state.t, _vec(state)))
        # its own warm start, as in the closed loop: the shifted plan and the multipliers
        mine._w0, mine._lam_g, mine._lam_x = w_prev, lam_g, lam_x
        t0 = time.perf_counter()
        mine.command(state)
        ours.append(time.perf_counter() - t0)
        U_ours = mine.last_plan["u"]

        sys, timepts, cost, terminal, cons, _ = _python_control_problem(mine)
        z0 = np.concatenate([_vec(state), [state.t], hist["theta"], hist["x"], hist["y"]])
        guess_pc = np.append(guess, guess[-1])  # python-control has an input per time point
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            res = opt.solve_ocp(
                sys,
                timepts,
                z0,
                cost,
                cons,
                terminal_cost=terminal,
                initial_guess=guess_pc[None, :],
                print_summary=False,
                minimize_options=SLSQP_OPTIONS,
            )
            theirs.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            res_def = opt.solve_ocp(
                sys,
                timepts,
                z0,
                cost,
                cons,
                terminal_cost=terminal,
                initial_guess=guess_pc[None, :],
                print_summary=False,
            )
            theirs_default.append(time.perf_counter() - t0)
            ctrl = opt.create_mpc_iosystem(
                sys, timepts, cost, cons, terminal_cost=terminal, minimize_options=SLSQP_OPTIONS
            )
            t0 = time.perf_counter()
            # its state is the previous plan, which its update shifts: the same warm start
            prev = np.asarray(mine._L.U(w_prev)).ravel()
            ctrl.updfcn(0.0, np.append(prev, prev[-1]), z0, {})
            mpc_iosys.append(time.perf_counter() - t0)
        U_pc = np.asarray(res.inputs).ravel()[: U_ours.size]
        U_def = np.asarray(res_def.inputs).ravel()[: U_ours.size]
        fresh = MPCController(
            params,
            CosineTorque(A=A, Omega=1.0),
            v_ref=0.2,
            schedule=schedule,
            slip=slip,
            tau_max=tau_max,
        )
        fresh._hist = copy.deepcopy(hist)
        costs.append(
            (
                mpc_objective(fresh, state, U_ours),
                mpc_objective(fresh, state, U_pc),
                bool(res.success),
                float(U_ours[0]),
                float(U_pc[0]),
                mpc_objective(fresh, state, U_def),
                bool(res_def.success),
            )
        )
    med_ours_cl = results["ipopt"]["median_ms"]
    med_pc = float(np.median(theirs) * 1e3)
    results["snapshots"] = {
        "ours_same_warm_start_ms": [1e3 * x for x in ours],
        "solve_ocp_ms": [1e3 * x for x in theirs],
        "solve_ocp_default_ms": [1e3 * x for x in theirs_default],
        "cost_solve_ocp_default": [c[5] for c in costs],
        "solve_ocp_default_success": [c[6] for c in costs],
        "create_mpc_iosystem_step_ms": [1e3 * x for x in mpc_iosys],
        "cost_ours_vs_solve_ocp": [(c[0], c[1]) for c in costs],
        "solve_ocp_success": [c[2] for c in costs],
        "first_move_ours_vs_solve_ocp": [(c[3], c[4]) for c in costs],
    }
    results["ratio_solve_ocp_vs_closed_loop_median"] = med_pc / med_ours_cl
    per = np.asarray(theirs) / np.asarray(ours)
    results["ratio_solve_ocp_vs_ours_same_snapshot"] = float(np.median(per))
    results["ratio_solve_ocp_vs_ours_same_snapshot_min"] = float(np.min(per))
    per_def = np.asarray(theirs_default) / np.asarray(ours)
    results["ratio_solve_ocp_default_vs_ours_same_snapshot"] = float(np.median(per_def))
    results["ratio_solve_ocp_default_vs_ours_same_snapshot_min"] = float(np.min(per_def))
    results["ratio_create_mpc_iosystem_vs_closed_loop_median"] = (
        float(np.median(mpc_iosys) * 1e3) / med_ours_cl
    )
    return results


def _dompc_rounds(params, slip, A, schedule, tau_max, rounds: int) -> dict | None:
    """Closed-loop step times of our MPC (IPOPT) and of do-mpc's ``make_step`` on the same
    OCP, ``rounds`` interleaved rounds of the 150 s run each; ``None`` without do-mpc (the
    ``[bench]`` extra)."""
    from swimopt.controllers.mpc import MPCController
    from swimopt.sleigh import CosineTorque, simulate

    try:
        import do_mpc  # type: ignore[import-untyped]  # noqa: F401
    except ImportError:
        return None
    # this folder is the script's, first on sys.path: its do-mpc controller, not a copy
    import bench_realtime_mpc as rt

    kw = {"v_ref": 0.2, "schedule": schedule, "slip": slip, "tau_max": tau_max}
    ours = MPCController(params, CosineTorque(A=A, Omega=1.0), **kw)
    theirs = rt.DoMPCController(ours)
    t_ours: list[float] = []
    t_theirs: list[float] = []
    finals = {}
    for _ in range(rounds):
        for name, ctrl in (("ours", ours), ("dompc", theirs)):
            traj = simulate(params, ctrl, 150.0, slip=slip)
            pa = traj.period_averages()
            finals[name] = (math.degrees(pa.mean_heading[-1]), float(pa.mean_speed[-1]))
            if name == "ours":
                t_ours += list(ours.stats.solve_time)
            else:
                t_theirs += theirs.solve_time
    return {
        "ours_median_ms": float(np.median(t_ours) * 1e3),
        "dompc_median_ms": float(np.median(t_theirs) * 1e3),
        "ratio": float(np.median(t_theirs) / np.median(t_ours)),
        "steps": (len(t_ours), len(t_theirs)),
        "finals": finals,
    }


def _vec(state):
    return np.array([state.u_x, state.omega, state.x, state.y, state.theta])


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--snapshots", type=int, default=7)
    ap.add_argument("--rounds", type=int, default=2, help="closed-loop rounds beside do-mpc")
    args = ap.parse_args()
    r = main(args.snapshots, args.rounds)
    d = r["dompc"]
    if d is None:
        print("do-mpc: not installed (the [bench] extra), skipped")
    else:
        print(
            f"do-mpc make_step (IPOPT) on the same OCP: median {d['dompc_median_ms']:.2f} ms "
            f"against ours {d['ours_median_ms']:.2f} ms ({d['steps'][0]} and {d['steps'][1]} "
            f"steps, interleaved rounds): RATIO do-mpc / ours {d['ratio']:.1f}x"
        )
        for k, (hd, v) in d["finals"].items():
            print(f"  closed loop {k:5s}: last period's heading {hd:.4f} deg, speed {v:.5f}")
    for solver in ("ipopt", "sqpmethod"):
        s = r[solver]
        print(
            f"MPC closed loop ({solver}): median {s['median_ms']:.2f} ms, p95 "
            f"{s['p95_ms']:.2f} ms, max {s['max_ms']:.2f} ms over {s['steps']} steps, "
            f"{s['failed']} failed"
        )
    sn = r["snapshots"]
    for i, (a, b, c) in enumerate(
        zip(
            sn["ours_same_warm_start_ms"],
            sn["solve_ocp_ms"],
            sn["create_mpc_iosystem_step_ms"],
            strict=True,
        )
    ):
        co, cp = sn["cost_ours_vs_solve_ocp"][i]
        print(
            f"snapshot {i}: ours {a:.2f} ms, solve_ocp {b:.0f} ms (ftol 1e-12), "
            f"{sn['solve_ocp_default_ms'][i]:.0f} ms (defaults), create_mpc_iosystem step "
            f"{c:.0f} ms; cost ours {co:.6g} vs python-control {cp:.6g} (ftol 1e-12), "
            f"{sn['cost_solve_ocp_default'][i]:.6g} (defaults) "
            f"(success {sn['solve_ocp_success'][i]}, {sn['solve_ocp_default_success'][i]})"
        )
    print(
        f"ratio solve_ocp / MPC closed-loop median step: "
        f"{r['ratio_solve_ocp_vs_closed_loop_median']:.0f}x"
    )
    print(
        f"ratio solve_ocp (ftol 1e-12) / MPC on the same snapshots, each warm-started: median "
        f"{r['ratio_solve_ocp_vs_ours_same_snapshot']:.0f}x, min "
        f"{r['ratio_solve_ocp_vs_ours_same_snapshot_min']:.0f}x"
    )
    print(
        f"ratio solve_ocp with its DEFAULTS / MPC on the same snapshots: median "
        f"{r['ratio_solve_ocp_default_vs_ours_same_snapshot']:.0f}x, min "
        f"{r['ratio_solve_ocp_default_vs_ours_same_snapshot_min']:.0f}x"
    )
    print(
        f"ratio create_mpc_iosystem step / MPC closed-loop median step: "
        f"{r['ratio_create_mpc_iosystem_vs_closed_loop_median']:.0f}x"
    )
