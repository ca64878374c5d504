"""RealTimeMPC against independent references: the full NMPC solved tightly by IPOPT,
a numpy evaluation of the cost, a finite-horizon Riccati recursion (the LQR limit) on
finite-difference linearizations of a numpy sleigh, and the Fig. 3 closed loop of the
full NMPC."""

import math

import numpy as np
import pytest

from swimopt._symbolic import pose_rhs, velocity_rhs
from swimopt.controllers.heading import HeadingSchedule
from swimopt.controllers.mpc import MPCController, mpc_objective
from swimopt.controllers.realtime import RealTimeMPC
from swimopt.controllers.robustness import draw_sleighs
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.sleigh import simulate
from swimopt.torque import CosineTorque, PlantState


def _kw(fig3, **changes):
    return {"v_ref": 0.2, "schedule": fig3["schedule"], "slip": fig3["slip"]} | changes


def _torque(fig3):
    return CosineTorque(A=fig3["A"], Omega=1.0)


STATE = PlantState(t=55.0, u_x=0.15, omega=0.1, x=3.0, y=0.2, theta=0.05)


def test_converged_first_plan_is_the_tightly_solved_nmpc(fig3):
    # at the first sample the RTI iterates its SQP to convergence: the plan must be the
    # NMPC's optimum (IPOPT at tol 1e-12), here 5 s before a previewed 90 degree turn
    kw = _kw(fig3, tau_max=1.1 * fig3["A"])
    nmpc = MPCController(fig3["params"], _torque(fig3), **kw, solver_options={"ipopt.tol": 1e-12})
    nmpc.command(STATE)
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **kw, initial_iterations=100)
    rti.command(STATE)
    assert np.max(np.abs(rti.last_plan["u"] - nmpc.last_plan["u"])) < 1e-5
    ref = MPCController(fig3["params"], _torque(fig3), **kw)
    assert mpc_objective(ref, STATE, rti.last_plan["u"]) == pytest.approx(
        nmpc.stats.objective[-1], rel=1e-8
    )


def test_linearization_cost_is_the_numpy_cost(fig3):
    # the cost the RTI linearizes (J = r'r) against the single-shooting numpy cost
    kw = _kw(fig3, tau_max=1.1 * fig3["A"])
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **kw)
    ref = MPCController(fig3["params"], _torque(fig3), **kw)
    s = np.array([STATE.u_x, STATE.omega, STATE.x, STATE.y, STATE.theta])
    rti._hist = np.repeat([STATE.theta, STATE.x, STATE.y], 8)
    rng = np.random.default_rng(1)
    for _ in range(3):
        U = rng.uniform(-1.0, 1.0, 16)
        rti._prepare(STATE.t, s, U)
        assert rti._J == pytest.approx(mpc_objective(ref, STATE, U), rel=1e-10)


@pytest.fixture(scope="module")
def fig3_loops(fig3):
    # the default RealTimeMPC and the full NMPC solved tightly (IPOPT at tol 1e-10)
    kw = _kw(fig3, tau_max=1.1 * fig3["A"])
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **kw)
    tr = simulate(fig3["params"], rti, 150.0, slip=fig3["slip"])
    nmpc = MPCController(fig3["params"], _torque(fig3), **kw, solver_options={"ipopt.tol": 1e-10})
    tm = simulate(fig3["params"], nmpc, 150.0, slip=fig3["slip"])
    return rti, tr, tm


def _period_gaps(tr, tm):
    """Per forcing period: |mean heading gap| [deg] and |mean speed gap| / v_ref."""
    pa, pm = tr.period_averages(), tm.period_averages()
    assert pa.t_end.size == pm.t_end.size == 23
    dh = np.degrees(np.abs(pa.mean_heading - pm.mean_heading))
    return dh, np.abs(pa.mean_speed - pm.mean_speed) / 0.2


def test_fig3_closed_loop_equals_the_tight_nmpc(fig3, fig3_loops):
    # the acceptance: the whole Fig. 3 loop, the turn included, period by period within
    # 0.2 deg of heading and 0.5% of speed of the tightly solved NMPC (measured with the
    # default: 0.0014 deg, 0.015%; the pure RTI: 1.45 deg, 6.8%)
    rti, tr, tm = fig3_loops
    dh, dv = _period_gaps(tr, tm)
    assert np.max(dh) < 0.2
    assert np.max(dv) < 0.005
    # both reach the targets: 90 degrees and 0.2 over the last five periods
    pa = tr.period_averages()
    assert np.all(np.abs(np.degrees(pa.mean_heading[-5:]) - 90.0) < 0.05)
    assert np.all(np.abs(pa.mean_speed[-5:] - 0.2) < 0.001)
    # the hard torque limit holds and binds
    tau_max = 1.1 * fig3["A"]
    assert np.max(np.abs(tr.tau)) <= tau_max
    assert np.max(np.abs(tr.tau)) > 0.999 * tau_max
    st = rti.stats
    assert st.success.all() and st.t.size == 191
    # its time is recorded per sample (how fast it is, the benchmark measures: a timed
    # assertion here failed under load, 8.7 ms median on the shared 2 cores)
    assert np.all(np.isfinite(st.feedback_time)) and np.all(st.feedback_time > 0)


def test_pure_rti_equals_the_tight_nmpc_off_the_turn(fig3, fig3_loops):
    # one linearization per sample (preparation_iterations=1): within 0.2 deg / 0.5% off
    # the turn transient (2 T before to 3 T after the switch), not in it
    _, _, tm = fig3_loops
    kw = _kw(fig3, tau_max=1.1 * fig3["A"])
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **kw, preparation_iterations=1)
    tr = simulate(fig3["params"], rti, 150.0, slip=fig3["slip"])
    dh, dv = _period_gaps(tr, tm)
    pa = tr.period_averages()
    T, t_turn = fig3["T"], fig3["t_turn"]
    off = (pa.t_end < t_turn - 2 * T) | (pa.t_start > t_turn + 3 * T)
    assert np.max(dh[off]) < 0.2
    assert np.max(dv[off]) < 0.005
    assert np.max(dh[~off]) > 0.5  # the unconverged preparation in the turn (1.45 deg)


def _numpy_step(fig3, t, s, u, h, substeps=2):
    """RK4 of eqs. (7)-(12) in numpy (the sleigh's own equations, no CasADi)."""
    p, sl = fig3["params"], fig3["slip"]

    def f(tt, x):
        u_y = sl.A_y * math.sin(tt) + sl.B_y * math.cos(tt)
        du_y = sl.A_y * math.cos(tt) - sl.B_y * math.sin(tt)
        dv = velocity_rhs(x[0], x[1], u, u_y, du_y, m=p.m, b=p.b, c=p.c, alpha=p.alpha)
        return np.array([*dv, *pose_rhs(x[0], x[1], x[4], u_y, b=p.b)])

    dt = h / substeps
    for i in range(substeps):
        ti = t + i * dt
        k1 = f(ti, s)
        k2 = f(ti + dt / 2, s + dt / 2 * k1)
        k3 = f(ti + dt / 2, s + dt / 2 * k2)
        k4 = f(ti + dt, s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def _riccati_gain(fig3, t0, s0, U, hist, N=8):
    """Finite-horizon LQR gain of the stage-wise problem: the state augmented by the
    window's delayed heading and position (N each), the Gauss-Newton stage costs of the
    period averages, finite-difference Jacobians, and the backward Riccati recursion."""
    n, h, T = U.size, 2 * math.pi / N, 2 * math.pi
    wth, wv, wu = math.radians(1.0) ** -2, (0.05 * 0.2) ** -2, (0.3 * fig3["A"]) ** -2
    nz = 5 + 3 * N

    def step(k, z, u):  # z = (s, theta_{k-1..k-N}, x_{k-1..k-N}, y_{k-1..k-N})
        s = z[:5]
        d = z[5:].reshape(3, N)
        new = np.column_stack([[s[4], s[2], s[3]], d[:, :-1]])
        return np.concatenate([_numpy_step(fig3, t0 + k * h, s, u, h), new.ravel()])

    def resid(z):
        s, d = z[:5], z[5:].reshape(3, N)
        th_bar = (d[0, : N - 1].sum() + 0.5 * (d[0, N - 1] + s[4])) / N
        v_bar = math.hypot(s[2] - d[1, N - 1], s[3] - d[2, N - 1]) / T
        return np.array([math.sqrt(wth / N) * th_bar, math.sqrt(wv / N) * v_bar])

    def jac(fun, x, eps=1e-6):
        cols = [(fun(x + eps * e) - fun(x - eps * e)) / (2 * eps) for e in np.eye(x.size)]
        return np.column_stack(cols)

    hh = np.asarray(hist).reshape(3, N)[:, ::-1]  # newest first
    z = [np.concatenate([s0, hh.ravel()])]
    for k in range(n):
        z.append(step(k, z[-1], U[k]))
    A = [jac(lambda zz, k=k: step(k, zz, U[k]), z[k]) for k in range(n)]
    B = [jac(lambda uu, k=k: step(k, z[k], uu[0]), np.array([U[k]])) for k in range(n)]
    Q = [np.zeros((nz, nz))] + [2 * jac(resid, z[k]).T @ jac(resid, z[k]) for k in range(1, n + 1)]
    R = 2 * wu / N
    P = Q[n]
    for k in range(n - 1, -1, -1):
        K = -np.linalg.solve(R + B[k].T @ P @ B[k], B[k].T @ P @ A[k])
        P = Q[k] + A[k].T @ P @ (A[k] + B[k] @ K)
    return K[0, :5]


def test_feedback_gain_is_the_riccati_lqr_gain(fig3):
    # unlimited torque on a straight: no bound is active, so the feedback is the LQR
    # law of the linearization (Gauss-Newton Hessian = the LQ stage costs)
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **_kw(fig3, schedule=0.0))
    simulate(fig3["params"], rti, 30.0, slip=fig3["slip"])
    H, g, _ = rti._qp_matrices()
    du = -np.linalg.solve(H, g)
    bound = 5 * fig3["A"]
    assert np.max(np.abs(rti._U + du)) < 0.9 * bound  # the bounds are inactive
    K_ref = _riccati_gain(fig3, rti._t_prep, rti._s_pred, rti._U, rti._hist)
    K = rti.feedback_gain()
    assert np.max(np.abs(K - K_ref)) < 1e-5 * np.max(np.abs(K_ref))
    # the banded (stage-wise) QP at the same point: its first move's sensitivity to the
    # measurement, by central differences of its (exact, qrqp) solution, is the same gain
    banded = RealTimeMPC(
        fig3["params"], _torque(fig3), **_kw(fig3, schedule=0.0), qp_form="banded", qp_solver="qrqp"
    )
    banded._hist = rti._hist
    banded._prepare(rti._t_prep, rti._s_pred, rti._U)
    eps = 1e-6

    def move(ds):
        return banded._fn.feedback(banded._qp, ds)[0][0]

    K_b = [(move(eps * e) - move(-eps * e)) / (2 * eps) for e in np.eye(5)]
    assert np.max(np.abs(np.array(K_b) - K_ref)) < 1e-5 * np.max(np.abs(K_ref))


def test_banded_qp_step_equals_the_condensed_on_the_fig3_loop(fig3):
    # two independent formulations of the same QP: the condensed one (dynamics
    # eliminated, daqp) and the stage-wise banded one (delay states; qrqp, exact, and
    # hpipm, an interior point), at every sample of the default Fig. 3 loop
    kw = _kw(fig3, tau_max=1.1 * fig3["A"])
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **kw)
    banded = {
        name: RealTimeMPC(fig3["params"], _torque(fig3), **kw, qp_form="banded", qp_solver=name)
        for name in ("qrqp", "hpipm")
    }
    assert RealTimeMPC(fig3["params"], _torque(fig3), **kw, qp_form="banded").qp_solver == "hpipm"
    gaps: dict[str, list[float]] = {name: [] for name in banded}
    active, costs, rejected = 0, [], []
    condensed_feedback = rti._feedback

    def feedback(t0, s):
        out = condensed_feedback(t0, s)
        assert out[1]
        du_c = out[3] - rti._U
        for name, b in banded.items():
            b._hist = rti._hist
            b._prepare(rti._t_prep, rti._s_pred, rti._U)
            costs.append((b._J, rti._J))
            du_b, viol = b._fn.feedback(b._qp, s - rti._s_pred)
            if viol > 1e-8:
                # qrqp's known flaw (module docstring): "converged" off its bounds when
                # a bound sits at its start point; the controller counts a failed QP
                assert name == "qrqp"
                rejected.append(t0)
                continue
            gaps[name].append(np.max(np.abs(du_b - du_c)))
        nonlocal active
        active += bool(np.any(np.abs(np.abs(out[3]) - rti._tau_bound) < 1e-9))
        return out

    rti._feedback = feedback  # type: ignore[method-assign]
    simulate(fig3["params"], rti, 150.0, slip=fig3["slip"])
    assert len(gaps["hpipm"]) == 191
    assert rejected == [0.0]  # measured: the first sample only (5 bounds at U)
    assert max(gaps["qrqp"]) < 1e-8
    # hpipm's accuracy: CasADi passes the unbounded states as boxes at +-1e8, so its
    # complementarity stalls near 1e-8 (3.6e-7 measured on active torque bounds)
    assert max(gaps["hpipm"]) < 2e-6
    assert active > 10  # the torque bound is active in the turn's QPs
    assert all(cb == pytest.approx(cc, rel=1e-12, abs=1e-15) for cb, cc in costs)


def test_unlimited_torque_on_a_wrong_sleigh_stays_on_target(fig3):
    # sleigh 1 of the Monte Carlo draw (m, b, c, I = 1.125, 1.165, 0.521, 1.092), no
    # torque limit (the safety bound 5 A): the trust region keeps the Gauss-Newton steps
    # from diverging (without it the heading ended 37 deg off); targets: 90 deg, 0.2
    plant = draw_sleighs(fig3["params"], 2, spread=0.2, seed=0)[1]
    schedule = HeadingSchedule.from_degrees([(0.0, 0.0), (100.0, 90.0)])
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **_kw(fig3, schedule=schedule))
    traj = simulate(plant, rti, 352.0, slip=fig3["slip"])
    pa = traj.period_averages()
    assert abs(math.degrees(pa.mean_heading[-1]) - 90.0) < 0.01
    assert abs(pa.mean_speed[-1] / 0.2 - 1.0) < 0.15  # the nominal model: an offset
    assert rti.stats.success.all()


def test_rotor_speed_limit_is_respected_and_reported(fig3):
    I_r = 0.5
    rti = RealTimeMPC(
        fig3["params"],
        _torque(fig3),
        **_kw(fig3, tau_max=1.1 * fig3["A"]),
        rotor_inertia=I_r,
        rotor_speed_max=3.0,
    )
    traj = simulate(fig3["params"], rti, 90.0, slip=fig3["slip"])
    st = rti.stats
    # independent: the rotor's momentum from -int tau dt, from rest relative to the body
    h = I_r * traj.omega[0] - np.concatenate([[0.0], np.cumsum(traj.tau[:-1] * np.diff(traj.t))])
    r = h / I_r - traj.omega
    assert np.max(np.abs(r)) < 3.0 * 1.05
    assert np.max(st.rotor_violation) < 0.15
    assert np.all(np.isfinite(st.rotor_speed))


def test_failed_qps_apply_the_shifted_plan_then_raise(fig3, monkeypatch):
    rti = RealTimeMPC(fig3["params"], _torque(fig3), **_kw(fig3), max_failures=2)
    rti.command(STATE)
    fn = rti._fn

    class Failing:
        def __getattr__(self, name):
            return getattr(fn, name)

        def feedback(self, *args):
            raise RuntimeError("rti_qp: failed")

    rti._fn = Failing()  # type: ignore[assignment]
    t = STATE.t
    for _ in range(2):
        t += rti.sample_time
        rti.command(PlantState(t=t, u_x=0.15, omega=0.1, x=3.0, y=0.2, theta=0.05))
    assert list(rti.stats.success) == [True, False, False]
    with pytest.raises(ConvergenceError):
        rti.command(PlantState(t=t + rti.sample_time, u_x=0.15, omega=0.1, x=3, y=0.2, theta=0))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"qp_solver": "hpipm"}, "qp_solver"),
        ({"qp_form": "sparse"}, "qp_form"),
        ({"qp_form": "banded", "qp_solver": "daqp"}, "qp_solver"),
        ({"qp_form": "banded", "rotor_inertia": 0.5}, "qp_form"),
        ({"qp_solver": "qrqp", "rotor_inertia": 0.5}, "qp_solver"),
        ({"samples_per_period": 3}, "samples_per_period"),
        ({"horizon_periods": 1}, "horizon_periods"),
        ({"tau_max": 0.5}, "tau_max"),
        ({"rotor_speed_max": 1.0}, "rotor_speed_max"),
        ({"preparation_iterations": 0}, "preparation_iterations"),
        ({"initial_iterations": 0}, "initial_iterations"),
        ({"v_ref": -1.0}, "v_ref"),
    ],
)
def test_bad_settings_raise(fig3, kwargs, name):
    with pytest.raises(InvalidParameterError) as err:
        RealTimeMPC(fig3["params"], _torque(fig3), **(_kw(fig3) | kwargs))
    assert err.value.name == name


def test_feedback_gain_needs_a_prepared_qp(fig3):
    with pytest.raises(InvalidParameterError):
        RealTimeMPC(fig3["params"], _torque(fig3), **_kw(fig3)).feedback_gain()
