"""The compiled fixed-step RK8 path of simulate() against independent references: a tight
scipy DOP853 solve with its own inline right-hand side (open loop), and a scipy loop over
the controller's samples with its own integral law (feedback)."""

import math
from collections import deque

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swimopt.errors import InvalidParameterError
from swimopt.sleigh import CosineTorque, SleighParams, Slip, compiled, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=1.0)
SLIP = Slip(A_y=0.03, B_y=0.03)


def inline_rhs(offset=0.0):
    """Eqs. (7)-(12) written out here, independent of swimopt's model code."""
    m, b, c, alpha = P.m, P.b, P.c, P.alpha
    Ay, By, A, Om = SLIP.A_y, SLIP.B_y, TORQUE.A, TORQUE.Omega

    def f(t, s):
        u, w, th = s[0], s[1], s[4]
        u_y = Ay * math.sin(Om * t) + By * math.cos(Om * t)
        du_y = Om * (Ay * math.cos(Om * t) - By * math.sin(Om * t))
        tr = u_y + b * w
        return [
            b * w * w + w * u_y - c / m * u,
            (A * math.cos(Om * t) + offset - m * b * w * u - m * b * du_y) / alpha,
            u * math.cos(th) - tr * math.sin(th),
            u * math.sin(th) + tr * math.cos(th),
            w,
        ]

    return f


def test_open_loop_matches_a_tight_dop853_reference():
    periods = 200
    traj = simulate(P, TORQUE, periods * TORQUE.period, slip=SLIP)
    assert traj.stats["integrator"].startswith("rk8")
    ref = solve_ivp(
        inline_rhs(),
        (0.0, traj.t[-1]),
        np.zeros(5),
        method="DOP853",
        rtol=1e-13,
        atol=1e-15,
        t_eval=traj.t[-65:],
    )
    got = np.column_stack([traj.u_x, traj.omega, traj.x, traj.y, traj.theta])[-65:]
    # stated accuracy: states to 1e-10 relative to their scale after 200 periods
    scale = np.maximum(np.abs(ref.y.T).max(axis=0), 1.0)
    assert np.max(np.abs(got - ref.y.T) / scale) < 1e-10
    # mean speed (18) over the last period to 1e-11
    T = TORQUE.period
    heading = np.trapezoid(ref.y[4], ref.t) / T
    speed = (ref.y[2, -1] - ref.y[2, 0]) / T * math.cos(heading) + (
        ref.y[3, -1] - ref.y[3, 0]
    ) / T * math.sin(heading)
    assert traj.mean_speed() == pytest.approx(speed, rel=1e-11, abs=1e-12)


def test_feedback_matches_a_scipy_loop_over_samples():
    from swimopt.controllers import IntegralHeading

    K_I, heading, spp, periods = 0.5, 0.3, 32, 20
    law = IntegralHeading(TORQUE, K_I=K_I, schedule=heading, samples_per_period=spp)
    traj = simulate(P, law, periods * TORQUE.period, slip=SLIP)
    # the discrete law (19), trapezoidal over the last period's samples, held: written here
    step = TORQUE.period / spp
    errors: deque = deque(maxlen=spp + 1)
    s = np.zeros(5)
    for k in range(periods * spp):
        errors.append(s[4] - heading)
        integral = step * (sum(errors) - 0.5 * (errors[0] + errors[-1])) if len(errors) > 1 else 0
        sol = solve_ivp(
            inline_rhs(-K_I * integral),
            (k * step, (k + 1) * step),
            s,
            method="DOP853",
            rtol=1e-13,
            atol=1e-15,
        )
        s = sol.y[:, -1]
    got = np.array([traj.u_x[-1], traj.omega[-1], traj.x[-1], traj.y[-1], traj.theta[-1]])
    assert np.max(np.abs(got - s) / np.maximum(np.abs(s), 1.0)) < 1e-10


def test_cvodes_method_and_the_rk8_default_agree():
    a = simulate(P, TORQUE, 30 * TORQUE.period, slip=SLIP)
    b = simulate(P, TORQUE, 30 * TORQUE.period, slip=SLIP, method="cvodes")
    assert b.stats["integrator"] == "cvodes"
    assert a.mean_speed() == pytest.approx(b.mean_speed(), rel=1e-9)


def test_a_tight_tolerance_refines_the_steps_then_falls_back_to_cvodes(monkeypatch):
    tight = {"points_per_period": 8, "rtol": 1e-16, "atol": 1e-16}
    traj = simulate(P, TORQUE, 2 * TORQUE.period, **tight)
    # refined: more than one step per output interval, still the compiled path
    assert traj.stats["integrator"].startswith("rk8 (fixed step, ")
    assert traj.stats["integrator"] != "rk8 (fixed step, 1 per output interval)"
    monkeypatch.setattr(compiled, "MAX_REFINEMENTS", 0)
    assert simulate(P, TORQUE, 2 * TORQUE.period, **tight).stats["integrator"] == "cvodes"


def test_method_is_validated():
    with pytest.raises(InvalidParameterError, match="method"):
        simulate(P, TORQUE, 1.0, method="euler")


def test_compiles_into_the_cache_and_falls_back_to_the_vm_without_a_compiler(tmp_path, monkeypatch):
    reference = simulate(P, TORQUE, 5 * TORQUE.period, slip=SLIP)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    compiled.compiled_sleigh.cache_clear()
    try:
        built = compiled.compiled_sleigh()
        assert built.backend == "compiled-c"
        assert built.library is not None and built.library.startswith(str(tmp_path))
        compiled.compiled_sleigh.cache_clear()
        monkeypatch.setenv("CC", "no-such-compiler-swimopt")
        with pytest.warns(RuntimeWarning, match="virtual"):
            vm = compiled.compiled_sleigh()
        assert vm.backend == "casadi-vm"
        traj = simulate(P, TORQUE, 5 * TORQUE.period, slip=SLIP)
        assert traj.mean_speed() == pytest.approx(reference.mean_speed(), rel=1e-13)
    finally:
        compiled.compiled_sleigh.cache_clear()


def test_batch_lane_kernel_matches_the_casadi_march_and_falls_back(monkeypatch):
    from swimopt.sleigh import simulate_batch

    sets = [SleighParams(m=1.0 + 0.1 * i, b=1.0, c=0.5, I=1.0) for i in range(6)]  # 6: padded
    fast = simulate_batch(sets, TORQUE, 20, slip=SLIP)
    assert compiled._lane_kernel() is not None
    monkeypatch.setenv("CC", "no-such-compiler-swimopt")
    compiled._lane_kernel.cache_clear()
    compiled.compiled_sleigh.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="virtual"):
            slow = simulate_batch(sets, TORQUE, 20, slip=SLIP)  # CasADi VM, set after set
    finally:
        compiled._lane_kernel.cache_clear()
        compiled.compiled_sleigh.cache_clear()
    # the same formula; FMA contraction (-march=native) moves only the last digits
    assert np.allclose(fast.period_state, slow.period_state, rtol=1e-12, atol=1e-12)
    assert np.allclose(fast.mean_speed, slow.mean_speed, rtol=1e-11, atol=1e-13)
