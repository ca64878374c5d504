"""The real-time MPC with the sleigh EKF on the Fig. 3 turn, measured through the marker
pipeline's noise (issue 21): two markers on the chord tracked at 60 frames per forcing
period with 1 mm of Gaussian noise per coordinate (``synthetic_marker_track``, the model of
studies/synthetic_experiment.py), the state at each control sample from the local
least-squares cubic over the last 11 frames (the Savitzky-Golay fit of
``body_velocities_from_markers``: checked equal on a frame), the plant integrated by scipy
(DOP853) between samples.

Units: the experiment's robot (studies/synthetic_experiment.py: markers 20 cm apart, 1 Hz,
mean speed 6.03 cm/s) mapped onto the Fig. 3 sleigh by its time (one forcing period = 1 s,
so 60 fps = 60 frames per period) and length scale (the distance swum per period: 6.03 cm
<-> 0.2 * 2 pi units, so 1 unit = 4.80 cm): noise 0.0208 units, separation 4.17 units.
The reference is the target itself (90 deg) in the true plant's heading averaged over the
last 5 periods. The controller runs on the EKF's filtered state (``filter_state=True``);
measured over seeds 0-5 (the test runs 0-3): final heading error -0.074 .. +0.041 deg
(on the raw measurement instead: -1.91 .. +0.93 deg), mean speed 0.2032-0.2037."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swimopt.controllers.estimator import EstimatedMPC, SleighEKF
from swimopt.controllers.realtime import RealTimeMPC
from swimopt.identify import body_velocities_from_markers, synthetic_marker_track
from swimopt.sleigh.model import SleighModel
from swimopt.torque import PlantState

#: the experiment's length unit per sleigh unit [m]: its mean speed 0.0603 m/s over 1 s
#: periods against the sleigh's 0.2 over 2 pi
LENGTH = 0.0603026 / (0.2 * 2 * math.pi)
NOISE = 1e-3 / LENGTH  # the pipeline's 1 mm
SEPARATION = 0.20 / LENGTH  # its markers 20 cm apart
FRAMES_PER_PERIOD = 60
WINDOW = 11  # body_velocities_from_markers' default window


def _fit(t, states, t_k, rng):
    """The state ``(u_x, omega, x, y, theta)`` at ``t_k`` from the noisy markers of the
    frames ``t``: the local cubic least-squares fit (Savitzky-Golay) evaluated at ``t_k``."""
    track = synthetic_marker_track(
        t, states[:, 2], states[:, 3], states[:, 4], separation=SEPARATION, noise=NOISE, rng=rng
    )
    V = np.vander(t - t_k, 4, increasing=True)
    coef = np.linalg.lstsq(V, np.column_stack([track.centre, track.heading]), rcond=None)[0]
    (x, y, theta), (vx, vy, omega) = coef[0], coef[1]
    return np.array([math.cos(theta) * vx + math.sin(theta) * vy, omega, x, y, theta])


def _frames_between(t0, t1, dt):
    j = np.arange(math.floor(t0 / dt + 1e-9) + 1, math.floor(t1 / dt + 1e-9) + 1)
    return dt * j


def marker_loop(ctrl, fig3, t_final, seed):
    """The closed loop through the markers: ``(t, states, torques)`` at the samples."""
    rng = np.random.default_rng(seed)
    model = SleighModel(fig3["params"], slip=fig3["slip"], Omega=1.0)
    h, dt = ctrl.sample_time, fig3["T"] / FRAMES_PER_PERIOD
    ctrl.reset()
    s, ft, fs = np.zeros(5), [0.0], [np.zeros(5)]
    out_t, out_s, out_u = [], [], []
    for k in range(math.ceil(t_final / h - 1e-9)):
        t_k = k * h
        y = (
            s
            if len(ft) < WINDOW
            else _fit(np.array(ft[-WINDOW:]), np.array(fs[-WINDOW:]), t_k, rng)
        )
        out_t.append(t_k)
        out_s.append(s)
        tau = ctrl.command(PlantState.from_vector(t_k, y)).offset
        out_u.append(tau)
        frames = np.minimum(_frames_between(t_k, t_k + h, dt), t_k + h)  # rounding
        grid = frames if frames.size and frames[-1] >= t_k + h else np.r_[frames, t_k + h]
        sol = solve_ivp(
            model.numpy_rhs(lambda t, tau=tau: tau),
            (t_k, t_k + h),
            s,
            method="DOP853",
            rtol=1e-10,
            atol=1e-12,
            t_eval=grid,
        )
        ft += list(sol.t[: frames.size])
        fs += list(sol.y.T[: frames.size])
        s = sol.y[:, -1]
    return np.array(out_t), np.array(out_s), np.array(out_u)


def _rti_ekf(fig3, *, filter_state=True):
    # the pure RTI (one preparation iteration), as measured
    rti = RealTimeMPC(
        fig3["params"],
        fig3["lc"].torque,
        v_ref=0.2,
        schedule=fig3["schedule"],
        slip=fig3["slip"],
        tau_max=1.1 * fig3["A"],
        compiled=True,
        preparation_iterations=1,
    )
    ekf = SleighEKF(fig3["params"], slip=fig3["slip"], measurement_std=0.02)
    return EstimatedMPC(rti, ekf, filter_state=filter_state)


def test_the_fit_is_the_pipelines_savitzky_golay_on_a_frame(fig3):
    t = np.arange(WINDOW) / FRAMES_PER_PERIOD * fig3["T"]
    states = np.column_stack(
        [0.2 + 0.05 * np.sin(t), 0.3 * np.cos(t), 0.2 * t, 0.1 * np.sin(t), 0.3 * np.sin(t)]
    )
    ours = _fit(t, states, t[-1], np.random.default_rng(3))
    track = synthetic_marker_track(
        t,
        states[:, 2],
        states[:, 3],
        states[:, 4],
        separation=SEPARATION,
        noise=NOISE,
        rng=np.random.default_rng(3),
    )
    bv = body_velocities_from_markers(track, window=WINDOW, polyorder=3)
    ref = [bv.u_x[-1], bv.omega[-1], bv.x[-1], bv.y[-1], bv.theta[-1]]
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-9)


SEEDS = (0, 1, 2, 3)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_turn_ends_within_one_degree_under_marker_noise(fig3, seed):
    t_final = fig3["t_turn"] + 20 * fig3["T"]
    t, S, u = marker_loop(_rti_ekf(fig3), fig3, t_final, seed)
    last = t >= t[-1] - 5 * fig3["T"] + 1e-9  # the last 5 periods (40 samples)
    final = math.degrees(S[last, 4].mean())
    assert abs(final - 90.0) <= 1.0, final
    assert np.max(np.abs(u)) <= 1.1 * fig3["A"] * (1 + 1e-12)  # the torque limit holds
