"""Harmonic balance against long direct simulations, the paper's printed values and
the printed matrix of (39)."""

import numpy as np
import pytest

from swimopt import ConvergenceError, InvalidParameterError
from swimopt.periodic import LimitCycle, balance_matrix, harmonic_balance
from swimopt.sleigh import CosineTorque, SleighParams, Slip, simulate

P = SleighParams(m=1.0, b=1.0, c=0.5, I=1.0)
TORQUE = CosineTorque(A=1.0, Omega=1.0)


def random_cases(n=20, seed=1):
    rng = np.random.default_rng(seed)
    for i in range(n):
        params = SleighParams(
            m=rng.uniform(0.5, 2),
            b=rng.uniform(0.3, 1.5),
            c=rng.uniform(0.3, 2),
            I=rng.uniform(0.3, 2),
        )
        torque = CosineTorque(A=rng.uniform(0.3, 2), Omega=rng.uniform(0.7, 3))
        slip = Slip(A_y=rng.uniform(-0.05, 0.05), B_y=rng.uniform(-0.05, 0.05)) if i % 2 else None
        yield params, torque, slip


def converged_simulation(params, torque, slip, hb):
    """Long enough that the slowest transient (rate ~ min(c/m, m b u_c/alpha)) has died."""
    rate = min(params.c / params.m, params.mb * abs(hb.u_c) / params.alpha)
    periods = int(np.ceil(max(60.0, 40.0 / rate / torque.period)))
    traj = simulate(params, torque, periods * torque.period, slip=slip, points_per_period=128)
    drift = np.abs(np.diff(traj.period_averages().mean_u_x[-2:]))[0]
    assert drift < 1e-9, "the reference simulation has not converged"
    return traj


CASES = list(random_cases())


@pytest.mark.parametrize(("params", "torque", "slip"), CASES)
def test_hb_against_long_simulation(params, torque, slip):
    hb1 = harmonic_balance(params, torque, slip=slip, harmonics=1)
    hb6 = harmonic_balance(params, torque, slip=slip, harmonics=6, guess=hb1)
    traj = converged_simulation(params, torque, slip, hb1)
    sim = traj.harmonics(2)
    u0 = sim["u_x"][0]
    w1 = np.array([sim["omega"][1][0], sim["omega"][2][0]])
    x2 = np.array([sim["u_x"][1][1], sim["u_x"][2][1]])
    rho = hb1.ode_residual()  # the truncation error of the one-term ansatz
    # one-term HB: mean and Omega harmonic within rho/4, the 2 Omega harmonic within rho
    assert abs(hb1.u_c - u0) / abs(u0) <= 0.25 * rho
    assert np.linalg.norm([hb1.A_w, hb1.B_w] - w1) / np.linalg.norm(w1) <= 0.25 * rho
    assert np.linalg.norm([hb1.A_x, hb1.B_x] - x2) / np.linalg.norm(x2) <= rho
    # the K-harmonic balance reproduces the simulated orbit itself
    lp = traj.last_period()
    err = max(
        np.max(np.abs(hb6.u_x(lp["t"]) - lp["u_x"])),
        np.max(np.abs(hb6.omega(lp["t"]) - lp["omega"])),
    )
    assert err < 1e-6


@pytest.mark.parametrize(("slip", "paper_u0"), [(None, 0.2533), (Slip(A_y=0.03, B_y=0.03), 0.2545)])
def test_one_term_hb_reproduces_paper_mean_speed(slip, paper_u0):
    hb = harmonic_balance(P, TORQUE, slip=slip)
    assert abs(hb.u_c - paper_u0) / paper_u0 < 1e-3
    assert hb.stats["status"] == "Solve_Succeeded"
    assert hb.stats["balance_residual"] < 1e-12


def printed_15(z, A, Om, m, b, c, alpha):
    """(15a)-(15e) exactly as printed (u_y = 0), with the forcing 2A in (15d)."""
    uc, Ax, Bx, Aw, Bw = z
    bm = b * m
    return np.array(
        [
            Aw**2 * bm + Bw**2 * bm - 2 * c * uc,
            2 * Aw * Bw * bm - 2 * Ax * c + 4 * m * Om * Bx,
            -(Aw**2) * bm + Bw**2 * bm - 2 * Bx * c - 4 * m * Om * Ax,
            -Ax * Bw * bm + Aw * Bx * bm - 2 * Aw * bm * uc + 2 * A + 2 * alpha * Om * Bw,
            -Ax * Aw * bm - Bx * Bw * bm - 2 * Bw * bm * uc - 2 * alpha * Om * Aw,
        ]
    )


def test_printed_15d_15e_misprint_is_detected_by_simulation():
    """The printed system's solution is a phase-shifted orbit that simulation rejects;
    the corrected one (forcing in (15e)) matches the simulation."""
    from scipy.optimize import fsolve

    z_printed = fsolve(
        printed_15, [0.2, 0, 0, 0, 0.5], args=(1.0, 1.0, 1.0, 1.0, 0.5, 2.0), xtol=1e-13
    )
    traj = simulate(P, TORQUE, 200 * TORQUE.period)
    sim = traj.harmonics(1)
    sim_w = np.array([sim["omega"][1][0], sim["omega"][2][0]])
    hb = harmonic_balance(P, TORQUE)
    assert np.linalg.norm([hb.A_w, hb.B_w] - sim_w) < 0.01
    assert np.linalg.norm(z_printed[3:] - sim_w) > 0.3  # printed: omega in the wrong phase


def test_balance_matrix_matches_printed_39():
    """For K = 1 the linear form C x - d of the balance equations is the printed (39)
    (rows up to sign; the printed third row is (15b) halved)."""
    Ax, Bx, Aw, Bw, uc, A, Om = 0.001779, -0.000932, 0.115531, 0.699560, 0.434879, 12.0, 2 * np.pi
    printed_C = np.array(
        [
            [Aw**2 + Bw**2, 0, -2 * uc, 0],
            [Bw**2 - Aw**2, -4 * Om * Ax, -2 * Bx, 0],
            [Aw * Bw, 2 * Bx * Om, -Ax, 0],
            [Ax * Aw + Bx * Bw + 2 * uc * Bw, 0, 0, 2 * Om * Aw],
            [Bx * Aw - Ax * Bw - 2 * uc * Aw, 0, 0, 2 * Om * Bw],
        ]
    )
    printed_d = np.array([0, 0, 0, 2 * A, 0])
    # ours: (15a), (15b), (15c), (15d), (15e); printed rows: (15a), (15c), (15b)/2, (15e), (15d)
    C, d = balance_matrix([uc, Ax, Bx, Aw, Bw], K=1, A=A, Omega=Om)
    ours = np.column_stack([C, d])[[0, 2, 1, 4, 3]]
    ours[2] /= 2
    printed = np.column_stack([printed_C, printed_d])
    for row_ours, row_printed in zip(ours, printed, strict=True):
        sign = np.sign(row_ours @ row_printed)
        assert np.allclose(sign * row_ours, row_printed, rtol=1e-12, atol=1e-12)


def test_limit_cycle_evaluation_and_output(tmp_path):
    hb = harmonic_balance(P, TORQUE, harmonics=3)
    t = np.linspace(0, hb.period, 7)
    assert np.allclose(hb.u_x(t), hb.u_x(t + hb.period))
    # heading oscillation is the zero-mean integral of omega
    tt = np.linspace(0, hb.period, 2001)
    phi = hb.heading_oscillation(tt)
    assert abs(np.mean(phi[:-1])) < 1e-12
    dphi = np.gradient(phi, tt)
    assert np.max(np.abs(dphi[5:-5] - hb.omega(tt)[5:-5])) < 1e-4
    hb.save(tmp_path)
    assert (tmp_path / "limit_cycle.json").is_file()
    assert hb.plot().axes


def test_hb_rejects_bad_input():
    with pytest.raises(InvalidParameterError, match="harmonics"):
        harmonic_balance(P, TORQUE, harmonics=0)
    with pytest.raises(InvalidParameterError, match="harmonics"):
        harmonic_balance(P, TORQUE, harmonics=2.5)
    with pytest.raises(InvalidParameterError, match="torque"):
        harmonic_balance(P, 1.0)
    with pytest.raises(InvalidParameterError, match="params"):
        harmonic_balance(None, TORQUE)
    with pytest.raises(InvalidParameterError, match="guess"):
        harmonic_balance(P, TORQUE, guess=[np.nan] * 5)
    with pytest.raises(InvalidParameterError, match="tol"):
        harmonic_balance(P, TORQUE, tol=0.0)


def test_failed_solve_raises_convergence_error_with_status():
    # IPOPT cannot reach a residual below round-off: the error carries its status
    with pytest.raises(ConvergenceError) as err:
        harmonic_balance(P, TORQUE, tol=1e-30)
    assert err.value.status == "Solve_Succeeded"
    assert "residual" in str(err.value)
    assert isinstance(err.value, RuntimeError)


def test_limit_cycle_from_another_K_is_a_valid_guess():
    hb1 = harmonic_balance(P, TORQUE)
    hb4 = harmonic_balance(P, TORQUE, harmonics=4, guess=hb1)
    assert isinstance(hb4, LimitCycle)
    assert hb4.ode_residual() < 1e-4 < hb1.ode_residual()
