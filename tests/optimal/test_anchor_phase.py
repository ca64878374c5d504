"""The anchored phase of optimize_gait: a prescribed slip is a fixed function of time, so a
waveform free in phase can be shifted against it; the anchor pins the fundamental to
cos(Omega t). Checked by numpy quadrature of the played waveform and direct simulation
(swimopt.simulate), never by the optimizer's own numbers."""

import math

import numpy as np
import pytest

from swimopt.errors import InvalidParameterError
from swimopt.optimal import optimize_gait, simulate_gait
from swimopt.sleigh import SleighParams, Slip, simulate

FIG2 = SleighParams(m=1, b=1, c=0.5, I=1)
# a large slip (a free phase gains 2.5 % with one harmonic on 16 intervals)
SLIP = Slip(A_y=0.1, B_y=0.1)
T = 2 * math.pi


def _fundamental(g) -> tuple[float, float]:
    """(a_1, b_1) of the waveform by quadrature on a fine grid (independent of the NLP)."""
    t = (np.arange(4096) + 0.5) / 4096 * g.period
    tau = g.torque(t)
    w = 2 * math.pi / g.period
    return 2 * np.mean(tau * np.cos(w * t)), 2 * np.mean(tau * np.sin(w * t))


def _sim_speed(g, slip, periods: int = 2) -> float:
    """Mean speed over the last period of a CVODES run of the played gait from its orbit."""
    traj = simulate(FIG2, g.controller(), periods * T, slip=slip, x0=g.initial_state())
    n = traj.points_per_period
    return math.hypot(traj.x[-1] - traj.x[-1 - n], traj.y[-1] - traj.y[-1 - n]) / T


@pytest.mark.parametrize("control", ["piecewise", "fourier"])
def test_anchored_waveform_has_the_cosine_phase(control):
    g = optimize_gait(
        FIG2, Omega=1.0, tau_max=1.0, slip=SLIP, anchor_phase=True, control=control,
        harmonics=3, intervals=16, compare=False,
    )  # fmt: skip
    a1, b1 = _fundamental(g)
    assert abs(b1) < 1e-6 * abs(a1)
    assert a1 > 0
    # its speed is that of the exact waveform replayed by scipy (DOP853)
    assert simulate_gait(g, periods=2).mean_speed == pytest.approx(g.mean_speed, rel=1e-6)
    if control == "piecewise":  # and played by swimopt.simulate from rest (exact hold)
        assert _sim_speed(g, SLIP) == pytest.approx(g.mean_speed, rel=1e-6)


def test_free_phase_exploits_the_prescribed_slip():
    """One harmonic is a cosine of any phase: free, it beats the cosine on the slip model by
    shifting against the slip; anchored it is the cosine (speeds by simulation)."""
    free = optimize_gait(
        FIG2,
        Omega=1.0,
        tau_max=1.0,
        slip=SLIP,
        control="fourier",
        harmonics=1,
        compare=False,
        intervals=16,
    )
    anchored = optimize_gait(
        FIG2, Omega=1.0, tau_max=1.0, slip=SLIP, control="fourier", harmonics=1,
        anchor_phase=True, compare=False, intervals=16,
    )  # fmt: skip
    # the best cosine (at the limit), replayed by scipy from its orbit
    cosine = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, slip=SLIP, control="cosine", intervals=16,
                           compare=False)  # fmt: skip
    assert cosine.controls[0] == pytest.approx(1.0)
    v_cos = simulate_gait(cosine, periods=2).mean_speed
    a1, b1 = _fundamental(free)
    # a cosine at the limit (bounded at the mesh and collocation points only: 0.2 % above
    # between them on 16 intervals)
    assert math.hypot(a1, b1) == pytest.approx(1.0, rel=5e-3)
    assert abs(b1) > 0.1  # ... shifted in phase
    assert simulate_gait(free, periods=2).mean_speed > 1.02 * v_cos  # measured +2.5 %
    assert simulate_gait(anchored, periods=2).mean_speed == pytest.approx(v_cos, rel=1e-6)


def test_anchor_is_a_gauge_on_the_homogeneous_sleigh():
    """Without slip the sleigh is autonomous: the anchor only fixes the time shift."""
    free = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, compare=False)
    anchored = optimize_gait(FIG2, Omega=1.0, tau_max=1.0, anchor_phase=True, compare=False)
    assert _sim_speed(anchored, None) == pytest.approx(_sim_speed(free, None), rel=1e-6)


def test_anchor_phase_is_validated():
    with pytest.raises(InvalidParameterError, match="anchor_phase"):
        optimize_gait(FIG2, Omega=1.0, tau_max=1.0, anchor_phase="yes", compare=False)
