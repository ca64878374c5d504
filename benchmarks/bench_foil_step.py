"""Benchmark: one unsteady panel-method step with 100 panels and 300 wake vortices.

Two baselines, run in the same process on the same state (same panels, same vortices):

* ``numpy_step`` (the fair one): the textbook direct method as a careful user writes it with
  numpy, as in the published Python implementations of the scheme (e.g. ubem2d): body
  influence matrices and their LU factors built once, every velocity evaluation vectorized over
  panels and targets with numpy's complex arithmetic (``np.log`` of the complex ratio), the
  wake summed directly in O(K^2), two LU solves per wake-panel iteration;
* ``loop_step``: a per-element Python loop (``cmath``, loops over panels and vortices) written
  for this benchmark, with the same equations and LU factors. It is not any peer code; it
  shows what vectorization alone buys.

All three must give the same loads (force, moment, bound vortex density, vortex velocities), to
round-off, which is checked before timing. Prints the time per step of each, both ratios, and
the peak memory (tracemalloc) of the swimopt step. The step is timed as ``simulate_prescribed``
calls it: the wake-panel iteration starts from the extrapolation of the last two panels.
Times are CPU times (``time.process_time``; the machine may be shared), the three steps taking
turns within each repeat; printed are the medians, their ratios and the load average.
Run: ``python benchmarks/bench_foil_step.py [--repeats R]`` (default 7).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # small dense products: threads only add overhead

import argparse  # noqa: E402
import cmath  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from swimopt.foil import PanelSolver, Pitch, naca4  # noqa: E402
from swimopt.foil.solver import FlowState  # noqa: E402

TWO_PI = 2 * math.pi


def _panel_vel(z, nodes, sigma, gamma):
    """Velocity at one point from all panels, loop over panels."""
    v = 0j
    for j in range(len(nodes) - 1):
        a, b = nodes[j], nodes[j + 1]
        e = (b - a) / abs(b - a)
        lg = cmath.log((z - a) / (z - b))
        v += (e * (sigma[j] + 1j * gamma) * lg.conjugate()) / TWO_PI
    return v


def _vort_vel(z, zs, gs, delta):
    v = 0j
    for zj, gj in zip(zs, gs, strict=True):
        d = z - zj
        r2 = d.real * d.real + d.imag * d.imag
        if r2 > 0:
            v += 1j * gj * d * (1 - math.exp(-r2 / delta**2)) / (TWO_PI * r2)
    return v


def _matvec(A, x):
    return [sum(A[i][j] * x[j] for j in range(len(x))) for i in range(len(A))]


def loop_step(solver: PanelSolver, state: FlowState, kin, dt: float):
    """The same step as :meth:`PanelSolver.advance`, with Python loops (the baseline)."""
    from scipy.linalg import lu_solve

    n = solver.n_panels
    zc, tan, nrm, lengths = list(solver.zc), list(solver.tan), list(solver.nrm), solver.lengths
    nodes = list(solver.znodes)
    delta = solver.core_radius
    At = solver.infl.At.tolist()
    Bt, Bn = solver.infl.Bt.tolist(), solver.infl.Bn.tolist()
    kw, kws = solver.kutta_weights.tolist(), solver.kutta_weights_src.tolist()
    zw = [z + dt * v for z, v in zip(state.wake_z, state.wake_velocity, strict=True)]
    e_th = cmath.exp(-1j * kin.theta)
    zo = complex(kin.x, kin.y)
    zwb = [(z - zo) * e_th for z in zw]
    gw = list(state.wake_gamma)
    for z in zwb:  # point in polygon, crossing rule
        inside = False
        for j in range(n):
            a, b = nodes[j], nodes[j + 1]
            if (a.imag > z.imag) != (b.imag > z.imag):
                x = a.real + (z.imag - a.imag) * (b.real - a.real) / (b.imag - a.imag)
                if z.real < x:
                    inside = not inside
        if inside:
            raise RuntimeError("vortex in body")
    targets = zc + list(solver.ray_z) + [solver.z_te]
    v_tg = [_vort_vel(t, zwb, gw, delta) for t in targets]
    v_src = [_vort_vel(z, zwb, gw, delta) for z in zwb]
    cw, cw_ray, cw_te = v_tg[:n], v_tg[n:-1], v_tg[-1]
    vb = [complex(kin.u, kin.v) + 1j * kin.omega * z for z in zc]
    vbn = [(vb[i] * nrm[i].conjugate()).real for i in range(n)]
    vbt = [(vb[i] * tan[i].conjugate()).real for i in range(n)]
    cn = [(cw[i] * nrm[i].conjugate()).real for i in range(n)]
    ct = [(cw[i] * tan[i].conjugate()).real for i in range(n)]
    L, g_prev = solver.perimeter, state.gamma
    vb2_jump = 0.5 * (abs(vb[-1]) ** 2 - abs(vb[0]) ** 2)
    b_vec = lu_solve(solver.infl.lu, np.array(Bn)).tolist()
    a_vec = lu_solve(solver.infl.lu, np.array([vbn[i] - cn[i] for i in range(n)])).tolist()
    wp = state.wake_panel
    zte = solver.z_te
    for _ in range(solver.max_iterations):
        e = wp / abs(wp)
        Wc = [
            1j * (e.conjugate() * cmath.log((z - zte) / (z - zte - wp))).conjugate() / TWO_PI
            for z in zc
        ]
        Wn = [(Wc[i] * nrm[i].conjugate()).real for i in range(n)]
        Wt = [(Wc[i] * tan[i].conjugate()).real for i in range(n)]
        w_vec = lu_solve(solver.infl.lu, np.array(Wn)).tolist()
        f = L / abs(wp)
        fg = f * g_prev
        s0 = [a_vec[i] - fg * w_vec[i] for i in range(n)]
        s1 = [-b_vec[i] + f * w_vec[i] for i in range(n)]
        v0 = [fg * Wt[i] + ct[i] for i in range(n)]
        v1 = [Bt[i] - f * Wt[i] for i in range(n)]
        u0 = [x + y for x, y in zip(_matvec(At, s0), v0, strict=True)]
        u1 = [x + y for x, y in zip(_matvec(At, s1), v1, strict=True)]
        D0 = sum(kws[i] * s0[i] + kw[i] * v0[i] for i in range(n))
        D1 = sum(kws[i] * s1[i] + kw[i] * v1[i] for i in range(n))
        q1 = (u0[0] - vbt[0], u1[0])
        qN = (u0[-1] - vbt[-1], u1[-1])
        qa = 0.5 * (qN[1] ** 2 - q1[1] ** 2)
        qb = qN[0] * qN[1] - q1[0] * q1[1] + D1 / dt
        qc = 0.5 * (qN[0] ** 2 - q1[0] ** 2) - vb2_jump + (D0 - state.kutta_jump) / dt
        gamma, _ = solver._kutta_root(qa, qb, qc, q1, qN, g_prev)
        gamma_w = -f * (gamma - g_prev)
        sigma = [s0[i] + gamma * s1[i] for i in range(n)]
        zm = zte + 0.5 * wp
        vm = _panel_vel(zm, nodes, sigma, gamma) + _vort_vel(zm, zwb, gw, delta)
        qm = vm - (complex(kin.u, kin.v) + 1j * kin.omega * zm)
        wp_new = qm * dt
        if abs(wp_new - wp) <= solver.tol * abs(wp_new):
            break
        wp = wp_new
    u_vort = [ct[i] + gamma * Bt[i] + gamma_w * Wt[i] for i in range(n)]
    u = [x + y for x, y in zip(_matvec(At, sigma), u_vort, strict=True)]
    q = [u[i] - vbt[i] for i in range(n)]
    phi_ref = 0.0
    e = wp / abs(wp)
    for zr, wr, cr in zip(solver.ray_z, solver.ray_w, cw_ray, strict=True):
        v = _panel_vel(zr, nodes, [0.0] * n, gamma) + cr
        v += (
            gamma_w
            * 1j
            * (e.conjugate() * cmath.log((zr - zte) / (zr - zte - wp))).conjugate()
            / TWO_PI
        )
        phi_ref -= wr * (v * solver.ray_n.conjugate()).real
    phi = [
        a + b + phi_ref
        for a, b in zip(
            _matvec(solver.Phi.tolist(), sigma), _matvec(solver.P.tolist(), u_vort), strict=True
        )
    ]
    force_b = 0j
    moment = 0.0
    for i in range(n):
        p = -solver.density * (
            (phi[i] - state.phi[i]) / dt + 0.5 * q[i] ** 2 - 0.5 * abs(vb[i]) ** 2
        )
        fi = -p * lengths[i] * nrm[i]
        force_b += fi
        moment += (zc[i].conjugate() * fi).imag
    z_new = zte + 0.5 * wp
    zb_all = [*zwb, z_new]
    gw_all = [*gw, gamma_w * abs(wp)]
    v_all = [v_src[i] + _vort_vel(zwb[i], [z_new], [gw_all[-1]], delta) for i in range(len(zwb))]
    v_all.append(_vort_vel(z_new, zwb, gw, delta))
    v_all = [v_all[i] + _panel_vel(zb_all[i], nodes, sigma, gamma) for i in range(len(zb_all))]
    return force_b * cmath.exp(1j * kin.theta), moment, gamma, v_all, cw_te


def _np_panel_vel(z, nodes, sigma, gamma):
    """Velocity at points ``z`` (M,) of all panels, vectorized: an (M, N) complex log matrix."""
    z = np.atleast_1d(z)[:, None]
    a, b = nodes[None, :-1], nodes[None, 1:]
    e = (b - a) / np.abs(b - a)
    lg = np.log((z - a) / (z - b))
    return np.sum(e * (sigma + 1j * gamma) * np.conj(lg), axis=1) / TWO_PI


def _np_vort_vel(z, zs, gs, delta):
    """Gaussian-core vortex velocity at ``z`` (M,) of vortices ``zs`` (K,): (M, K) at once."""
    d = np.atleast_1d(z)[:, None] - zs[None, :]
    r2 = np.abs(d) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(r2 > 0, 1j * d * (1 - np.exp(-r2 / delta**2)) / (TWO_PI * r2), 0)
    return k @ gs


def _np_wake_panel(z, zte, wp):
    """Velocity at ``z`` of a unit-density vortex panel from ``zte`` to ``zte + wp``."""
    e = wp / abs(wp)
    return 1j * np.conj(np.conj(e) * np.log((z - zte) / (z - zte - wp))) / TWO_PI


def numpy_step(solver: PanelSolver, state: FlowState, kin, dt: float):
    """The same step as :meth:`PanelSolver.advance`, vectorized with numpy (the fair baseline)."""
    from scipy.linalg import lu_solve

    zc, tan, nrm, lengths = solver.zc, solver.tan, solver.nrm, solver.lengths
    nodes, delta, zte = solver.znodes, solver.core_radius, solver.z_te
    At, Bt, Bn = solver.infl.At, solver.infl.Bt, solver.infl.Bn
    kw, kws = solver.kutta_weights, solver.kutta_weights_src
    zwb = kin.to_body(state.wake_z + dt * state.wake_velocity)
    gw = state.wake_gamma
    if np.any(solver.foil.contains(zwb)):
        raise RuntimeError("vortex in body")
    cw = _np_vort_vel(zc, zwb, gw, delta)
    cw_ray = _np_vort_vel(solver.ray_z, zwb, gw, delta)
    vb = kin.point_velocity(zc)
    vbn, vbt = (vb * np.conj(nrm)).real, (vb * np.conj(tan)).real
    cn, ct = (cw * np.conj(nrm)).real, (cw * np.conj(tan)).real
    L, g_prev = solver.perimeter, state.gamma
    vb2_jump = 0.5 * (abs(vb[-1]) ** 2 - abs(vb[0]) ** 2)
    b_vec = lu_solve(solver.infl.lu, Bn)
    a_vec = lu_solve(solver.infl.lu, vbn - cn)
    wp = state.wake_panel
    for _ in range(solver.max_iterations):
        Wc = _np_wake_panel(zc, zte, wp)
        Wn, Wt = (Wc * np.conj(nrm)).real, (Wc * np.conj(tan)).real
        w_vec = lu_solve(solver.infl.lu, Wn)
        f = L / abs(wp)
        fg = f * g_prev
        s0, s1 = a_vec - fg * w_vec, -b_vec + f * w_vec
        v0, v1 = fg * Wt + ct, Bt - f * Wt
        u0, u1 = At @ s0 + v0, At @ s1 + v1
        D0, D1 = kws @ s0 + kw @ v0, kws @ s1 + kw @ v1
        q1 = (u0[0] - vbt[0], u1[0])
        qN = (u0[-1] - vbt[-1], u1[-1])
        qa = 0.5 * (qN[1] ** 2 - q1[1] ** 2)
        qb = qN[0] * qN[1] - q1[0] * q1[1] + D1 / dt
        qc = 0.5 * (qN[0] ** 2 - q1[0] ** 2) - vb2_jump + (D0 - state.kutta_jump) / dt
        gamma, _ = solver._kutta_root(qa, qb, qc, q1, qN, g_prev)
        gamma_w = -f * (gamma - g_prev)
        sigma = s0 + gamma * s1
        zm = zte + 0.5 * wp
        vm = _np_panel_vel(zm, nodes, sigma, gamma)[0] + _np_vort_vel(zm, zwb, gw, delta)[0]
        wp_new = (vm - kin.point_velocity(zm)) * dt
        if abs(wp_new - wp) <= solver.tol * abs(wp_new):
            break
        wp = wp_new
    u_vort = ct + gamma * Bt + gamma_w * Wt
    q = At @ sigma + u_vort - vbt
    v_ray = _np_panel_vel(solver.ray_z, nodes, np.zeros(nodes.size - 1), gamma) + cw_ray
    v_ray += gamma_w * _np_wake_panel(solver.ray_z, zte, wp)
    phi_ref = -np.sum(solver.ray_w * (v_ray * np.conj(solver.ray_n)).real)
    phi = solver.Phi @ sigma + solver.P @ u_vort + phi_ref
    p = -solver.density * ((phi - state.phi) / dt + 0.5 * q**2 - 0.5 * np.abs(vb) ** 2)
    f_pan = -p * lengths * nrm
    force_b, moment = np.sum(f_pan), np.sum((np.conj(zc) * f_pan).imag)
    z_new = zte + 0.5 * wp
    zb_all = np.append(zwb, z_new)
    gw_all = np.append(gw, gamma_w * abs(wp))
    v_all = _np_vort_vel(zb_all, zb_all, gw_all, delta) + _np_panel_vel(zb_all, nodes, sigma, gamma)
    return force_b * np.exp(1j * kin.theta), moment, gamma, v_all


def _agreement(ref_loads, ref_state, kin, force, moment, gamma, v_all) -> float:
    v_ref = ref_state.wake_velocity * np.exp(-1j * kin.theta)
    return max(
        abs(force - ref_loads.force) / abs(ref_loads.force),
        abs(moment - ref_loads.moment) / abs(ref_loads.moment),
        abs(gamma - ref_state.gamma) / abs(ref_state.gamma),
        float(np.max(np.abs(np.asarray(v_all) - v_ref)) / np.max(np.abs(v_ref))),
    )


def _interleaved(fns: dict, repeats: int, numbers: dict) -> dict[str, list[float]]:
    """Per-call CPU times (``time.process_time``, s) of each function, the functions taking
    turns within every repeat (so that a change of the machine's load hits all alike)."""
    out: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.process_time()
            for _ in range(numbers[name]):
                fn()
            out[name].append((time.process_time() - t0) / numbers[name])
    return out


def main(repeats: int = 7) -> dict:
    foil = naca4("0012", n_panels=100)
    solver = PanelSolver(foil, wake_method="direct")
    motion = Pitch(amplitude=0.1, frequency=0.5, pivot=0.25)
    dt = 0.01
    state = solver.initial_state(motion.kinematics(0.0))
    wp_prev = 0j
    for k in range(1, 301):
        guess = state
        if k >= 3:  # as simulate_prescribed: extrapolated start of the wake-panel iteration
            guess = replace(state, wake_panel=2 * state.wake_panel - wp_prev)
        wp_prev = state.wake_panel
        state, _ = solver.advance(guess, motion.kinematics(k * dt), dt)
    kin = motion.kinematics(301 * dt)
    assert state.n_vortices == 300
    state = replace(state, wake_panel=2 * state.wake_panel - wp_prev)

    new_state, loads = solver.advance(state, kin, dt)
    agree = _agreement(loads, new_state, kin, *loop_step(solver, state, kin, dt)[:4])
    agree_np = _agreement(loads, new_state, kin, *numpy_step(solver, state, kin, dt))
    if max(agree, agree_np) > 1e-8:
        raise RuntimeError(f"the baselines disagree with the solver: {agree:.2e}, {agree_np:.2e}")
    times = _interleaved(
        {
            "swimopt": lambda: solver.advance(state, kin, dt),
            "numpy": lambda: numpy_step(solver, state, kin, dt),
            "loop": lambda: loop_step(solver, state, kin, dt),
        },
        repeats,
        {"swimopt": 20, "numpy": 5, "loop": 1},
    )
    t_vec, t_np, t_loop = (float(np.median(times[k])) for k in ("swimopt", "numpy", "loop"))
    ratio_np = float(np.median(np.divide(times["numpy"], times["swimopt"])))
    load = os.getloadavg()
    tracemalloc.start()
    solver.advance(state, kin, dt)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    out = {
        "n_panels": foil.n_panels,
        "n_vortices": state.n_vortices,
        "vectorized_ms_per_step": 1e3 * t_vec,
        "numpy_direct_baseline_ms_per_step": 1e3 * t_np,
        "python_loop_baseline_ms_per_step": 1e3 * t_loop,
        "speedup_vs_numpy_direct_baseline": t_np / t_vec,
        "speedup_vs_numpy_median_of_repeat_ratios": ratio_np,
        "load_average": load,
        "speedup_vs_loop_baseline": t_loop / t_vec,
        "agreement_numpy_vs_swimopt": agree_np,
        "agreement_loop_vs_swimopt": agree,
        "wake_iterations": loads.iterations,
        "peak_memory_MiB_vectorized_step": peak / 2**20,
    }
    print(
        f"foil step: 100 panels, 300 wake vortices (CPU time, median of {repeats} interleaved "
        f"repeats; load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f})"
    )
    print(f"  swimopt step (PanelSolver.advance)       {out['vectorized_ms_per_step']:8.3f} ms")
    print(f"  baseline: numpy textbook direct method   {1e3 * t_np:8.3f} ms")
    print(f"  baseline: per-element Python loop (here) {1e3 * t_loop:8.1f} ms")
    print(
        f"  RATIO numpy direct / swimopt  {t_np / t_vec:7.1f}x  (the fair baseline; median of "
        f"the per-repeat ratios {ratio_np:.1f}x)"
    )
    print(
        f"  RATIO Python loop / swimopt   {t_loop / t_vec:7.1f}x  (a loop written for this bench)"
    )
    print(
        f"  agreement with swimopt (relative): numpy {agree_np:.2e}, loop {agree:.2e}; "
        f"wake-panel iterations {loads.iterations}"
    )
    print(f"  peak memory of a step {out['peak_memory_MiB_vectorized_step']:.2f} MiB")
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    main(parser.parse_args().repeats)
