"""Closed-loop targets, torque and rotor constraints, the cost, and the errors of MPCController.

References: the targets themselves (mean speed 0.2, mean heading 90 deg) measured on
CVODES simulations of the true plant; a plain numpy rollout of the cost; the rotor
speed integrated from the simulated torque.
"""

import math

import numpy as np
import pytest

from swimopt.controllers.mpc import MPCController, MPCWeights, feedforward_torque, mpc_objective
from swimopt.errors import ConvergenceError, InvalidParameterError
from swimopt.sleigh import simulate
from swimopt.torque import CosineTorque, PlantState, TorqueCommand


def _fig3_mpc(fig3, **changes) -> MPCController:
    """The MPC of the Fig. 3 turn (mean speed 0.2, the turn schedule, the slip) with
    ``changes`` to its keywords."""
    keywords = {"v_ref": 0.2, "schedule": fig3["schedule"], "slip": fig3["slip"]} | changes
    return MPCController(fig3["params"], CosineTorque(A=fig3["A"], Omega=1.0), **keywords)


def _settling_time(traj, target_deg, t_turn, band_deg=2.0):
    pa = traj.period_averages()
    err = np.abs(np.degrees(pa.mean_heading) - target_deg)
    after = pa.t_start >= t_turn - 1e-9
    bad = np.nonzero(after & (err > band_deg))[0]
    if bad.size and bad[-1] == err.size - 1:
        return math.inf
    return (pa.t_end[bad[-1]] if bad.size else t_turn) - t_turn


@pytest.fixture(scope="module")
def limited_run(fig3):
    tau_max = 1.1 * fig3["A"]
    mpc = _fig3_mpc(fig3, tau_max=tau_max)
    traj = simulate(fig3["params"], mpc, 150.0, slip=fig3["slip"])
    return mpc, traj, tau_max


def test_fig3_turn_with_binding_torque_limit(fig3, limited_run):
    mpc, traj, tau_max = limited_run
    pa = traj.period_averages()
    # targets: the last five periods swim at 0.2 and head at 90 degrees
    assert np.all(np.abs(pa.mean_speed[-5:] - 0.2) < 0.002)
    assert np.all(np.abs(np.degrees(pa.mean_heading[-5:]) - 90.0) < 0.5)
    # before the turn it heads at 0 degrees
    before = (pa.t_end < fig3["t_turn"] - 2 * fig3["T"]) & (pa.t_start > 3 * fig3["T"])
    assert np.all(np.abs(np.degrees(pa.mean_heading[before])) < 0.5)
    # settles within 2 degrees in fewer than 4 periods after the switch
    assert _settling_time(traj, 90.0, fig3["t_turn"]) < 4 * fig3["T"]
    # the limit binds (a cosine of amplitude A would peak at A < tau_max) and holds exactly
    assert np.max(np.abs(traj.tau)) <= tau_max
    assert np.max(np.abs(traj.tau)) > 0.999 * tau_max
    st = mpc.stats
    assert st.success.all()
    assert np.max(np.abs(st.tau)) <= tau_max


def test_the_sqp_solver_turns_as_ipopt_does(fig3, limited_run):
    """``solver="sqpmethod"`` (CasADi's SQP with qrqp) on the same turn: a second solver of
    the same NLP. It fails a few solves (the shifted plan is applied there) but swims the
    same turn: the last five periods' speed and heading agree with IPOPT's run."""
    _, ref, tau_max = limited_run
    sqp = _fig3_mpc(fig3, tau_max=tau_max, solver="sqpmethod")
    traj = simulate(fig3["params"], sqp, 150.0, slip=fig3["slip"])
    pa, pa_ref = traj.period_averages(), ref.period_averages()
    assert np.allclose(pa.mean_speed[-5:], pa_ref.mean_speed[-5:], atol=2e-4)
    assert np.allclose(pa.mean_heading[-5:], pa_ref.mean_heading[-5:], atol=math.radians(0.05))
    st = sqp.stats
    assert np.sum(~st.success) <= 5  # measured: 3 of 191 (the first step, two before the turn)
    assert np.max(np.abs(st.tau)) <= tau_max


def test_unlimited_mpc_swims_at_the_reference_speed_straight(fig3):
    mpc = _fig3_mpc(fig3, schedule=0.0)
    traj = simulate(fig3["params"], mpc, 60.0, slip=fig3["slip"])
    pa = traj.period_averages()
    assert abs(pa.mean_speed[-1] - 0.2) < 0.002
    assert abs(math.degrees(pa.mean_heading[-1])) < 0.5
    # on the straight it uses about the feedforward: its fundamental is close to A
    last = traj.last_period()
    tau = np.interp(last["t"], traj.t, traj.tau)
    a1 = 2 * np.mean(tau * np.cos(last["t"]))
    assert abs(a1 - fig3["A"]) < 0.05 * fig3["A"]


def test_feedforward_fundamental_is_A():
    # the zero-order hold of the scaled midpoint samples has the fundamental A exactly
    A, Om, N = 0.9, 1.3, 8
    h = 2 * math.pi / Om / N
    u = feedforward_torque(A, Om, h, 0.0, N)
    t = np.linspace(0, 2 * math.pi / Om, 8001)[:-1]
    tau = u[np.minimum((t / h).astype(int), N - 1)]
    assert 2 * np.mean(tau * np.cos(Om * t)) == pytest.approx(A, rel=1e-3)
    assert abs(2 * np.mean(tau * np.sin(Om * t))) < 1e-3


def test_nlp_cost_matches_an_independent_rollout(fig3):
    mpc = _fig3_mpc(fig3, tau_max=1.1 * fig3["A"])
    state = PlantState(t=50.0, u_x=0.15, omega=0.1, x=3.0, y=0.2, theta=0.05)
    mpc.command(state)
    f_nlp = mpc.stats.objective[-1]
    # the optimum, evaluated by single shooting in numpy, has the NLP's cost...
    mpc2 = _fig3_mpc(fig3, tau_max=1.1 * fig3["A"])
    U = mpc.last_plan["u"]
    assert mpc_objective(mpc2, state, U) == pytest.approx(f_nlp, rel=1e-5)
    # ... and beats the clipped feedforward and random feasible sequences
    uff = np.clip(
        feedforward_torque(fig3["A"], 1.0, mpc.sample_time, 50.0, U.size),
        -1.1 * fig3["A"],
        1.1 * fig3["A"],
    )
    assert f_nlp < mpc_objective(mpc2, state, uff)
    rng = np.random.default_rng(0)
    for _ in range(5):
        trial = np.clip(U + 0.05 * rng.standard_normal(U.size), -1.1 * fig3["A"], 1.1 * fig3["A"])
        assert f_nlp <= mpc_objective(mpc2, state, trial) + 1e-9


def test_prediction_matches_the_plant(fig3):
    # the RK4 model of the NLP against CVODES (rtol 1e-10) on the same held torques
    mpc = _fig3_mpc(fig3, schedule=0.0, substeps=2)
    traj = simulate(fig3["params"], mpc, 40.0, slip=fig3["slip"])
    s = np.array([traj.u_x[-1], traj.omega[-1], traj.x[-1], traj.y[-1], traj.theta[-1]])
    U = mpc.last_plan["u"]

    class Replay:
        Omega, sample_time = 1.0, mpc.sample_time

        def reset(self):
            self.k = 0

        def command(self, state):
            self.k += 1
            return TorqueCommand(0.0, 1.0, float(U[self.k - 1]))

    # the replay starts at t = 0, so the rollout does too (the slip phase)
    ref = simulate(
        fig3["params"], Replay(), U.size * mpc.sample_time - 1e-9, slip=fig3["slip"], x0=s
    )
    X = mpc._rollout(0.0, s, U)
    end = np.array([ref.u_x[-1], ref.omega[-1], ref.x[-1], ref.y[-1], ref.theta[-1]])
    assert np.max(np.abs(X[:, -1] - end)) < 2e-3


def test_rotor_speed_limit_is_respected_and_reported(fig3):
    I_r = 0.5
    mpc = _fig3_mpc(fig3, tau_max=1.1 * fig3["A"], rotor_inertia=I_r, rotor_speed_max=3.0)
    traj = simulate(fig3["params"], mpc, 90.0, slip=fig3["slip"])
    st = mpc.stats
    # independent: the rotor's momentum is -int tau dt from rest relative to the body; the
    # simulated torque is held on each output sub-interval (its right-end sample belongs to it)
    h = I_r * traj.omega[0] - np.concatenate([[0.0], np.cumsum(traj.tau[1:] * np.diff(traj.t))])
    rotor = h / I_r - traj.omega
    at = np.searchsorted(traj.t, st.t - 1e-9)
    assert np.allclose(st.rotor_speed, rotor[at], atol=2e-2)
    assert st.summary()["max_rotor_violation"] < 0.05
    assert np.max(np.abs(rotor)) < 3.1
    # a limit below the speed-tracking cycle's own rotor swing (about A/(Omega I_r) = 1.8)
    # is met by giving up speed: the constraint wins over the speed cost
    tight = _fig3_mpc(fig3, schedule=0.0, rotor_inertia=I_r, rotor_speed_max=0.5)
    tr = simulate(fig3["params"], tight, 40.0, slip=fig3["slip"])
    assert tight.stats.summary()["max_rotor_violation"] < 0.05
    assert tr.period_averages().mean_speed[-1] < 0.15


def test_failed_solves_raise_convergence_error(fig3):
    mpc = _fig3_mpc(fig3, schedule=0.0, max_iter=1, max_failures=0)
    with pytest.raises(ConvergenceError) as info:
        simulate(fig3["params"], mpc, 5.0, slip=fig3["slip"])
    assert "Maximum_Iterations" in info.value.status


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"tau_max": 0.5}, "tau_max"),  # below (pi/4) A
        ({"tau_max": -1.0}, "tau_max"),
        ({"horizon_periods": 1}, "horizon_periods"),
        ({"samples_per_period": 3}, "samples_per_period"),
        ({"substeps": 0}, "substeps"),
        ({"rotor_speed_max": 2.0}, "rotor_speed_max"),  # without rotor_inertia
        ({"rotor_inertia": 0.0}, "rotor_inertia"),
        ({"solver": "snopt"}, "solver"),
        ({"weights": {"heading": 1.0}}, "weights"),
        ({"preview": "yes"}, "preview"),
        ({"jit": 1}, "jit"),
        ({"torque": CosineTorque(A=-1.0, Omega=1.0)}, "torque.A"),
        ({"torque": (1.0, 1.0)}, "torque"),
        ({"v_ref": 0.0}, "v_ref"),
        ({"max_iter": 0}, "max_iter"),
    ],
)
def test_bad_settings_raise(fig3, kwargs, name):
    base = {"torque": CosineTorque(A=fig3["A"], Omega=1.0), "v_ref": 0.2}
    base.update(kwargs)
    with pytest.raises(InvalidParameterError) as info:
        MPCController(fig3["params"], **base)
    assert info.value.name == name


def test_bad_weights_raise():
    with pytest.raises(InvalidParameterError) as info:
        MPCWeights(heading=0.0)
    assert info.value.name == "weights.heading"
    with pytest.raises(InvalidParameterError):
        MPCWeights(speed=-1.0)


def test_bad_params_raise():
    with pytest.raises(InvalidParameterError) as info:
        MPCController("sleigh", CosineTorque(A=1.0, Omega=1.0), v_ref=0.2)
    assert info.value.name == "params"


def test_stats_and_settings_outputs(limited_run):
    import json

    mpc, _, tau_max = limited_run
    summary = mpc.stats.summary()
    assert summary["steps"] == len(mpc.stats.t) > 100
    assert summary["peak_abs_tau"] <= tau_max
    assert summary["solve_time_median_ms"] > 0
    json.dumps(summary)
    json.dumps(mpc.settings())
    assert "MPCController" in repr(mpc)


@pytest.mark.slow
def test_jit_compiled_nlp_gives_the_interpreted_closed_loop(fig3):
    """``jit=True`` (the NLP compiled to C, as the 1,000-sleigh Monte Carlo sweep runs it) must
    change the speed only: the same plans, so the same closed loop to round-off."""
    runs = {}
    for jit in (False, True):
        mpc = _fig3_mpc(fig3, jit=jit)
        runs[jit] = (simulate(fig3["params"], mpc, 20 * fig3["T"], slip=fig3["slip"]), mpc)
    (plain, mpc_plain), (compiled, mpc_jit) = runs[False], runs[True]
    assert mpc_jit.stats.success.all()
    np.testing.assert_allclose(mpc_jit.stats.tau, mpc_plain.stats.tau, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(compiled.theta, plain.theta, rtol=0, atol=1e-7)
